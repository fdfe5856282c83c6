#include "aeroptam/io/calibration.hpp"

#include <array>
#include <fstream>
#include <variant>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "aeroptam/testing/data.hpp"

namespace aeroptam::io {
namespace {

using ::testing::HasSubstr;

std::filesystem::path write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
  return p;
}

// Made-up values in the sequence-folder format (not any real camera's).
const char* kSequenceRadtan = R"(# a comment
camera_model: pinhole
width: 320
height: 240
fx: 300.0
fy: 310.0
cx: 161.5
cy: 118.5
distortion_model: radtan   # k1 k2 p1 p2
distortion_coeffs: [-0.1, 0.02, 0.001, -0.002]
rate_hz: 15
color: mono8
shutter: rolling (a remark after the word)
T_body_cam0: [0.0, -1.0, 0.0, 0.1,
              1.0,  0.0, 0.0, 0.2,
              0.0,  0.0, 1.0, 0.3,
              0.0,  0.0, 0.0, 1.0]
)";

TEST(Calibration, SequenceYamlRadtanWithExtrinsic) {
  const auto p = write_file(testing::temp_dir() / "calib.yaml", kSequenceRadtan);
  auto c = load_calibration(p);
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->format, "sequence-yaml");
  EXPECT_EQ(c->path, p.string());
  EXPECT_EQ(c->camera.width(), 320);
  EXPECT_EQ(c->camera.height(), 240);
  EXPECT_DOUBLE_EQ(c->camera.fx(), 300.0);
  EXPECT_DOUBLE_EQ(c->camera.fy(), 310.0);
  EXPECT_DOUBLE_EQ(c->camera.cx(), 161.5);
  EXPECT_DOUBLE_EQ(c->camera.cy(), 118.5);
  EXPECT_DOUBLE_EQ(c->rate_hz, 15.0);
  EXPECT_EQ(c->shutter, Shutter::kRolling);
  const auto* rt = std::get_if<RadTanParams>(&c->camera.params());
  ASSERT_NE(rt, nullptr);
  EXPECT_DOUBLE_EQ(rt->k1, -0.1);
  EXPECT_DOUBLE_EQ(rt->k2, 0.02);
  EXPECT_DOUBLE_EQ(rt->p1, 0.001);
  EXPECT_DOUBLE_EQ(rt->p2, -0.002);
  EXPECT_DOUBLE_EQ(rt->k3, 0.0);
  ASSERT_TRUE(c->T_body_cam.has_value());
  EXPECT_NEAR(c->T_body_cam->translation().x(), 0.1, 1e-12);
  EXPECT_NEAR(c->T_body_cam->translation().z(), 0.3, 1e-12);
  EXPECT_NEAR(c->T_body_cam->rotation()(1, 0), 1.0, 1e-6);
}

TEST(Calibration, SequenceYamlNoneAtanEquidistant) {
  const auto dir = testing::temp_dir();
  auto none = load_calibration(write_file(dir / "a.yaml",
                                          "camera_model: pinhole\nwidth: 640\nheight: 480\nfx: 500\nfy: 501\ncx: 320\n"
                                          "cy: 240\ndistortion_model: none\ndistortion_coeffs: [0.0, 0.0, 0.0, 0.0, 0.0]\n"));
  ASSERT_TRUE(none.ok()) << none.error().message;
  EXPECT_TRUE(std::holds_alternative<PinholeParams>(none->camera.params()));
  EXPECT_DOUBLE_EQ(none->rate_hz, 0.0);
  EXPECT_FALSE(none->T_body_cam.has_value());
  EXPECT_EQ(none->shutter, Shutter::kUnknown);  // not said

  auto atan = load_calibration(write_file(dir / "b.yaml",
                                          "width: 320\nheight: 240\nfx: 200\nfy: 200\ncx: 160\ncy: 120\n"
                                          "distortion_model: fov\ndistortion_coeffs: [0.93]\nshutter: global   # a comment\n"));
  ASSERT_TRUE(atan.ok()) << atan.error().message;
  EXPECT_EQ(atan->shutter, Shutter::kGlobal);
  const auto* a = std::get_if<AtanParams>(&atan->camera.params());
  ASSERT_NE(a, nullptr);
  EXPECT_DOUBLE_EQ(a->w, 0.93);

  auto eq = load_calibration(write_file(dir / "c.yaml",
                                        "width: 320\nheight: 240\nfx: 200\nfy: 200\ncx: 160\ncy: 120\n"
                                        "distortion_model: equidistant\ndistortion_coeffs: [0.1, -0.01, 0.002, -0.0003]\nshutter: unknown\n"));
  ASSERT_TRUE(eq.ok()) << eq.error().message;
  EXPECT_EQ(eq->shutter, Shutter::kUnknown);
  const auto* e = std::get_if<EquidistantParams>(&eq->camera.params());
  ASSERT_NE(e, nullptr);
  EXPECT_DOUBLE_EQ(e->k4, -0.0003);
}

// The EuRoC ASL sensor.yaml keys (OpenCV's "%YAML:1.0" directive first) with made-up values; the
// real file is read in tests/realdata/io_realdata_test.cpp.
const char* kEurocSensor = R"(%YAML:1.0
camera_model: pinhole
resolution: [320, 240]
intrinsics: [300.0, 310.0, 161.5, 118.5]
distortion_model: radial-tangential
distortion_coefficients: [-0.1, 0.02, 0.001, -0.002]
rate_hz: 15
sensor_type: camera
T_BS:
  rows: 4
  cols: 4
  data: [0.0, 0.0, 1.0000004, 0.1,
         -1.0, 0.0000005, 0.0, 0.2,
         0.0000005, -0.9999995, 0.0, 0.3,
         0.0, 0.0, 0.0, 1.0]
)";

TEST(Calibration, EurocSensorYaml) {
  auto c = load_calibration(write_file(testing::temp_dir() / "sensor.yaml", kEurocSensor));
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->format, "euroc-yaml");
  EXPECT_EQ(c->camera.width(), 320);
  EXPECT_DOUBLE_EQ(c->camera.fx(), 300.0);
  EXPECT_DOUBLE_EQ(c->camera.cy(), 118.5);
  EXPECT_DOUBLE_EQ(c->rate_hz, 15.0);
  EXPECT_EQ(c->camera.model_name(), "radtan");
  ASSERT_TRUE(c->T_body_cam.has_value());
  EXPECT_NEAR(c->T_body_cam->translation().y(), 0.2, 1e-12);
  // The rotation block is orthonormal to ~1e-6 in the file; from_matrix projects it.
  EXPECT_NEAR((c->T_body_cam->rotation() * c->T_body_cam->rotation().transpose() - Mat3::Identity()).norm(), 0, 1e-9);
}

TEST(Calibration, OpenCvYamlAndXmlFromFileStorage) {
  const auto dir = testing::temp_dir();
  const cv::Mat K = (cv::Mat_<double>(3, 3) << 520.5, 0, 321.25, 0, 519.75, 240.5, 0, 0, 1);
  const cv::Mat D = (cv::Mat_<double>(1, 5) << 0.1, -0.2, 0.001, -0.002, 0.03);
  for (const char* name : {"cam.yaml", "cam.xml"}) {
    const auto p = dir / name;
    {
      cv::FileStorage fs(p.string(), cv::FileStorage::WRITE);
      fs << "image_width" << 640 << "image_height" << 480 << "camera_matrix" << K << "distortion_coefficients" << D;
    }
    auto c = load_calibration(p);
    ASSERT_TRUE(c.ok()) << name << ": " << c.error().message;
    EXPECT_EQ(c->format, std::string(name) == "cam.yaml" ? "opencv-yaml" : "opencv-xml");
    EXPECT_EQ(c->camera.width(), 640);
    EXPECT_EQ(c->camera.height(), 480);
    EXPECT_DOUBLE_EQ(c->camera.fx(), 520.5);
    EXPECT_DOUBLE_EQ(c->camera.fy(), 519.75);
    EXPECT_DOUBLE_EQ(c->camera.cx(), 321.25);
    EXPECT_DOUBLE_EQ(c->camera.cy(), 240.5);
    const auto* rt = std::get_if<RadTanParams>(&c->camera.params());
    ASSERT_NE(rt, nullptr) << name;
    EXPECT_DOUBLE_EQ(rt->k3, 0.03);
    EXPECT_DOUBLE_EQ(rt->p2, -0.002);
  }
}

TEST(Calibration, OpenCvRationalTermsMustBeZero) {
  const auto p = testing::temp_dir() / "cam.yaml";
  {
    cv::FileStorage fs(p.string(), cv::FileStorage::WRITE);
    const cv::Mat K = (cv::Mat_<double>(3, 3) << 500, 0, 320, 0, 500, 240, 0, 0, 1);
    const cv::Mat D = (cv::Mat_<double>(1, 8) << 0.1, -0.2, 0, 0, 0.03, 0.5, 0, 0);
    fs << "image_width" << 640 << "image_height" << 480 << "camera_matrix" << K << "distortion_coefficients" << D;
  }
  auto c = load_calibration(p);
  ASSERT_FALSE(c.ok());
  EXPECT_THAT(c.error().message, HasSubstr(p.string()));
  EXPECT_THAT(c.error().message, HasSubstr("distortion_coefficients"));
  EXPECT_THAT(c.error().message, HasSubstr("coefficient 6"));
}

// OpenCV's calibration JSON keys (as MonoNav's demo_intrinsics.json) with made-up values.
const char* kMonoNavJson = R"({
  "CameraMatrix": [[180.0, 0.0, 160.25], [0.0, 181.5, 120.75], [0.0, 0.0, 1.0]],
  "DistortionCoefficients": [0.15, -0.1, 0.002, 0.001, 0.03],
  "RMS": 0.5
})";

TEST(Calibration, OpenCvJsonNeedsSizeHint) {
  const auto p = write_file(testing::temp_dir() / "intrinsics.json", kMonoNavJson);
  auto missing = load_calibration(p);
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(missing.error().message, HasSubstr(p.string()));
  EXPECT_THAT(missing.error().message, HasSubstr("image size"));

  auto c = load_calibration(p, ImageSize{320, 240});
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->format, "opencv-json");
  EXPECT_EQ(c->camera.width(), 320);
  EXPECT_DOUBLE_EQ(c->camera.fx(), 180.0);
  EXPECT_DOUBLE_EQ(c->camera.cy(), 120.75);
  const auto* rt = std::get_if<RadTanParams>(&c->camera.params());
  ASSERT_NE(rt, nullptr);
  EXPECT_DOUBLE_EQ(rt->k1, 0.15);
  EXPECT_DOUBLE_EQ(rt->k3, 0.03);
}

TEST(Calibration, PtamCameraCfgConvertsPixelCentre) {
  const auto p = write_file(testing::temp_dir() / "camera.cfg",
                            "// PTAM camera file\nCamera.Parameters=[ 0.9 1.2 0.5 0.55 0.93 ]\n");
  auto missing = load_calibration(p);
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(missing.error().message, HasSubstr(p.string()));
  EXPECT_THAT(missing.error().message, HasSubstr("image size"));

  auto c = load_calibration(p, ImageSize{640, 480});
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->format, "ptam-cfg");
  EXPECT_DOUBLE_EQ(c->camera.fx(), 0.9 * 640);
  EXPECT_DOUBLE_EQ(c->camera.fy(), 1.2 * 480);
  EXPECT_DOUBLE_EQ(c->camera.cx(), 0.5 * 640 - 0.5);
  EXPECT_DOUBLE_EQ(c->camera.cy(), 0.55 * 480 - 0.5);
  const auto* a = std::get_if<AtanParams>(&c->camera.params());
  ASSERT_NE(a, nullptr);
  EXPECT_DOUBLE_EQ(a->w, 0.93);

  auto pin = load_calibration(write_file(testing::temp_dir() / "pin.cfg", "Camera.Parameters = [0.9 1.2 0.5 0.5 0]\n"),
                              ImageSize{320, 240});
  ASSERT_TRUE(pin.ok()) << pin.error().message;
  EXPECT_TRUE(std::holds_alternative<PinholeParams>(pin->camera.params()));

  auto negative = load_calibration(write_file(testing::temp_dir() / "neg.cfg", "Camera.Parameters=[ -0.9 1.2 0.5 0.5 0.9 ]\n"),
                                   ImageSize{320, 240});
  ASSERT_FALSE(negative.ok());
  EXPECT_THAT(negative.error().message, HasSubstr("neg.cfg: fx: expected a finite positive focal length"));

  auto bad = load_calibration(write_file(testing::temp_dir() / "bad.cfg", "x = 1\nCamera.Parameters=[ 0.9 abc 0.5 0.5 0.9 ]\n"),
                              ImageSize{320, 240});
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(bad.error().message, HasSubstr("bad.cfg:2: Camera.Parameters"));
}

struct BadCase {
  std::string text;
  std::string expect_where;  // substring after the file name
};

TEST(Calibration, BadFilesNameFileLineAndField) {
  const auto dir = testing::temp_dir();
  const std::string base = "camera_model: pinhole\nwidth: 640\nheight: 480\n";
  const std::vector<BadCase> cases = {
      {base + "fx: .nan\nfy: 500\ncx: 320\ncy: 240\n", ":4: fx: expected a finite number"},
      {base + "fx: nan\nfy: 500\ncx: 320\ncy: 240\n", ":4: fx: expected a finite number"},
      {base + "fx: -500\nfy: 500\ncx: 320\ncy: 240\n", ":4: fx: expected a finite positive focal length"},
      {base + "fx: 0\nfy: 500\ncx: 320\ncy: 240\n", "fx: expected a finite positive focal length"},
      {base + "fx: 500\ncx: 320\ncy: 240\n", "fy: missing"},
      {base + "fx: abc\nfy: 500\ncx: 320\ncy: 240\n", ":4: fx: expected a number, got 'abc'"},
      {"camera_model: pinhole\nwidth: 640.5\nheight: 480\nfx: 1\nfy: 1\ncx: 1\ncy: 1\n", ":2: width: expected an integer"},
      {base + "fx: 500\nfy: 500\ncx: 320\ncy: 240\ndistortion_model: none\ndistortion_coeffs: [0.1, 0, 0, 0]\n",
       "distortion_coeffs: distortion_model is none"},
      {base + "fx: 500\nfy: 500\ncx: 320\ncy: 240\ndistortion_model: radtan\ndistortion_coeffs: [0.1, 0]\n",
       "distortion_coeffs: expected 4 or 5"},
      {base + "fx: 500\nfy: 500\ncx: 320\ncy: 240\ndistortion_model: weird\n", ":8: distortion_model: expected none, radtan"},
      {"camera_model: omni\nwidth: 640\nheight: 480\nfx: 1\nfy: 1\ncx: 1\ncy: 1\n", ":1: camera_model: expected pinhole"},
      {base + "fx: 500\nfy: 500\ncx: 320\ncy: 240\nT_body_cam: [1, 0, 0]\n", "T_body_cam: expected 16 numbers"},
      {base + "fx: 500\nfy: 500\ncx: 320\ncy: 240\nT_body_cam: [2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]\n",
       "T_body_cam: the 3x3 block is not a rotation"},
      {base + "fx: 500\nfy: 500\ncx: 320\ncy: 240\nshutter: electronic\n", ":8: shutter: expected global, rolling or unknown, got 'electronic'"},
      {base + "fx: 500\nfy: 500\ncx: 320\ncy: 240\nshutter: [rolling]\n", ":8: shutter: expected a string"},
      {"resolution: [320, 240]\nintrinsics: [.nan, 310.0, 161.5, 118.5]\n", ":2: intrinsics[0]: expected a finite number"},
      {"resolution: [320, 240]\nintrinsics: [300.0, 310.0, 161.5]\n", ":2: intrinsics: expected 4 values"},
      {"resolution: [320, 240]\nintrinsics: [-300.0, 310.0, 161.5, 118.5]\n", "fx: expected a finite positive focal length"},
      {"resolution: [320, 240]\nintrinsics: [300.0, 310.0, 161.5, 118.5]\ndistortion_model: omni\n",
       ":3: distortion_model: expected radial-tangential"},
      {"resolution: [320, 240]\nintrinsics: [300.0, 310.0, 161.5, 118.5]\nT_BS:\n  rows: 4\n  cols: 4\n  data: [1, 2]\n",
       "T_BS: data has 2 values, expected rows*cols = 16"},
      {"foo: 1\nbar: [1, 2]\n", "unknown calibration format"},
      {"just some text\n", "unknown calibration format"},
      {"a: [1, 2\n", "invalid YAML"},
      {"", "empty file"},
  };
  int i = 0;
  for (const auto& c : cases) {
    const auto p = write_file(dir / ("bad" + std::to_string(i++) + ".yaml"), c.text);
    auto r = load_calibration(p);
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_THAT(r.error().message, HasSubstr(p.string())) << c.text;
    EXPECT_THAT(r.error().message, HasSubstr(c.expect_where)) << c.text;
    EXPECT_EQ(r.error().message.find('\n'), std::string::npos) << "one line: " << r.error().message;
  }
  auto none = load_calibration(dir / "does_not_exist.yaml");
  ASSERT_FALSE(none.ok());
  EXPECT_THAT(none.error().message, HasSubstr("does_not_exist.yaml: no such file"));
}

TEST(Calibration, SaveLoadRoundTripEveryModel) {
  const auto dir = testing::temp_dir();
  const std::vector<CameraParams> models = {
      PinholeParams{500.125, 501.5, 319.75, 239.25},
      RadTanParams{300.0, 310.0, 161.5, 118.5, -0.1, 0.02, 0.001, -0.002, 0.001},
      AtanParams{205.5, 207.25, 322.0, 246.0, 0.92345678901234},
      EquidistantParams{300, 301, 320, 240, 0.1, -0.01, 0.002, -0.0003},
  };
  int i = 0;
  for (const auto& params : models) {
    auto cam = Camera::create(640, 480, params);
    ASSERT_TRUE(cam.ok()) << cam.error().message;
    Calibration calib{*cam, 25.5, std::nullopt, "test", ""};
    if (i == 1) calib.T_body_cam = SE3(SO3::exp(Vec3(0.1, -0.2, 0.3)), Vec3(0.01, -0.02, 0.03));
    calib.shutter = std::array{Shutter::kUnknown, Shutter::kRolling, Shutter::kGlobal, Shutter::kRolling}[static_cast<std::size_t>(i)];
    const auto p = dir / ("calib" + std::to_string(i++) + ".yaml");
    ASSERT_TRUE(save_calib_yaml(p, calib, "first note\nsecond note").ok());
    EXPECT_FALSE(std::filesystem::exists(p.string() + ".tmp"));
    auto back = load_calibration(p);
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(back->format, "sequence-yaml");
    EXPECT_EQ(back->camera.model_name(), cam->model_name());
    EXPECT_EQ(back->camera.width(), 640);
    EXPECT_EQ(back->camera.fx(), cam->fx());
    EXPECT_EQ(back->camera.fy(), cam->fy());
    EXPECT_EQ(back->camera.cx(), cam->cx());
    EXPECT_EQ(back->camera.cy(), cam->cy());
    EXPECT_EQ(back->rate_hz, 25.5);
    EXPECT_EQ(back->shutter, calib.shutter);
    EXPECT_EQ(describe(back->camera), describe(cam.value()));
    // Same projection everywhere means the same distortion coefficients.
    const Vec3 p_c(0.3, -0.2, 1.0);
    ASSERT_TRUE(back->camera.project(p_c).has_value());
    EXPECT_EQ(*back->camera.project(p_c), *cam->project(p_c));
    EXPECT_EQ(back->T_body_cam.has_value(), calib.T_body_cam.has_value());
    if (calib.T_body_cam) {
      EXPECT_NEAR((back->T_body_cam->matrix() - calib.T_body_cam->matrix()).norm(), 0, 1e-12);
    }
  }
}

}  // namespace
}  // namespace aeroptam::io
