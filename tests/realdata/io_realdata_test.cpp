// Real-data tests of the io module: every folder of ../shared/data is read end to end (frame
// counts, first and last timestamps, calibration values, ground truth), plus the original EuRoC /
// MonoNav calibration files and an EuRoC ASL layout rebuilt from the originals.
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "aeroptam/io/calibration.hpp"
#include "aeroptam/io/frame_source.hpp"
#include "aeroptam/io/groundtruth.hpp"
#include "aeroptam/testing/data.hpp"

namespace aeroptam::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

using aeroptam::testing::data_lines;
double first_number(const std::string& line) { return std::stod(line.substr(0, line.find_first_of(" ,"))); }

struct Expected {
  const char* name;
  size_t frames;  // the count in the folder's name
  SourceKind kind;
};

const Expected kSequences[] = {
    {"tum_fr1_xyz_37", 37, SourceKind::kSequence},          {"tum_fr2_desk_20", 20, SourceKind::kSequence},
    {"euroc_v101_micro", 95, SourceKind::kSequence},        {"crazyflie_fpv_hallway_91", 91, SourceKind::kSequence},
    {"crazyflie_fpv_office_147", 147, SourceKind::kSequence}, {"visp_cube_orbit_852", 852, SourceKind::kVideo},
};

/// What the folder's calib.yaml says, read with yaml-cpp independently of the io module.
struct CalibYaml {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0, rate_hz = 0;
  std::string model;  // our model name: the distortion model, "pinhole" when there is none
  std::string shutter = "unknown";  // the first word of `shutter`, when there is one
};
CalibYaml read_calib_yaml(const fs::path& p) {
  const YAML::Node n = YAML::LoadFile(p.string());
  CalibYaml c;
  c.width = n["width"].as<int>();
  c.height = n["height"].as<int>();
  c.fx = n["fx"].as<double>();
  c.fy = n["fy"].as<double>();
  c.cx = n["cx"].as<double>();
  c.cy = n["cy"].as<double>();
  c.rate_hz = n["rate_hz"].as<double>();
  const std::string d = n["distortion_model"].as<std::string>();
  c.model = d == "none" ? n["camera_model"].as<std::string>() : d;
  if (n["shutter"]) {
    const std::string text = n["shutter"].as<std::string>();
    c.shutter = text.substr(0, text.find_first_of(" \t("));
  }
  return c;
}

class EverySequence : public ::testing::TestWithParam<Expected> {};

TEST_P(EverySequence, ReadsAllFramesCalibrationAndGroundTruth) {
  const Expected& e = GetParam();
  AEROPTAM_REQUIRE_SEQUENCE(dir, e.name);

  auto opened = open_input(dir.string(), std::nullopt);
  ASSERT_TRUE(opened.ok()) << opened.error().message;
  ASSERT_TRUE(opened->calibration.has_value());
  const Calibration& calib = *opened->calibration;
  EXPECT_EQ(calib.path, (dir / "calib.yaml").string());
  EXPECT_EQ(calib.format, "sequence-yaml");
  const CalibYaml want = read_calib_yaml(dir / "calib.yaml");
  EXPECT_EQ(calib.camera.width(), want.width);
  EXPECT_EQ(calib.camera.height(), want.height);
  EXPECT_DOUBLE_EQ(calib.camera.fx(), want.fx);
  EXPECT_DOUBLE_EQ(calib.camera.fy(), want.fy);
  EXPECT_DOUBLE_EQ(calib.camera.cx(), want.cx);
  EXPECT_DOUBLE_EQ(calib.camera.cy(), want.cy);
  EXPECT_EQ(calib.camera.model_name(), want.model);
  EXPECT_DOUBLE_EQ(calib.rate_hz, want.rate_hz);
  EXPECT_EQ(shutter_name(calib.shutter), want.shutter);

  FrameSource& src = *opened->source;
  EXPECT_EQ(src.kind(), e.kind);
  std::vector<double> t;
  int64_t last_index = -1;
  for (;;) {
    auto r = src.next();
    ASSERT_TRUE(r.ok()) << r.error().message;
    if (!r->has_value()) break;
    const Frame& f = **r;
    ASSERT_EQ(f.grey.type(), CV_8UC1);
    ASSERT_EQ(f.grey.cols, want.width);
    ASSERT_EQ(f.grey.rows, want.height);
    ASSERT_GT(f.index, last_index);
    last_index = f.index;
    if (!t.empty()) {
      ASSERT_GT(f.t_s, t.back()) << f.name;
    }
    t.push_back(f.t_s);
  }
  EXPECT_TRUE(src.skipped().empty()) << src.skipped().front().reason;
  ASSERT_EQ(t.size(), e.frames);
  EXPECT_EQ(src.size_hint(), std::optional<size_t>(e.frames));

  if (e.kind == SourceKind::kSequence) {
    const auto lines = data_lines(dir / "frames.txt");
    ASSERT_EQ(lines.size(), e.frames) << "frames.txt lines";
    EXPECT_DOUBLE_EQ(t.front(), first_number(lines.front()));
    EXPECT_DOUBLE_EQ(t.back(), first_number(lines.back()));
  } else {
    // A video: container timestamps from 0 at the calibration's rate, evenly spaced.
    const double dt = 1.0 / want.rate_hz;
    EXPECT_NEAR(t.front(), 0.0, 1e-9);
    EXPECT_NEAR(t.back(), dt * static_cast<double>(e.frames - 1), 1e-6);
    for (size_t i = 1; i < t.size(); ++i) ASSERT_NEAR(t[i] - t[i - 1], dt, 1e-6) << "frame " << i;
  }

  const fs::path gt_file = dir / "groundtruth.txt";
  if (fs::exists(gt_file)) {
    ASSERT_TRUE(opened->groundtruth.has_value());
    EXPECT_EQ(opened->groundtruth->path, gt_file);
    auto gt = load_groundtruth(*opened->groundtruth);
    ASSERT_TRUE(gt.ok()) << gt.error().message;
    const auto lines = data_lines(gt_file);
    ASSERT_EQ(gt->size(), lines.size());
    EXPECT_DOUBLE_EQ(gt->front().t, first_number(lines.front()));
    EXPECT_DOUBLE_EQ(gt->back().t, first_number(lines.back()));
    // Plausible: the ground truth overlaps the frames in time and moves by at most a few metres.
    EXPECT_LT(gt->front().t, t.back());
    EXPECT_GT(gt->back().t, t.front());
    for (const auto& p : *gt) ASSERT_LT(p.T_w_c.translation().norm(), 20.0);
  } else {
    EXPECT_FALSE(opened->groundtruth.has_value());
  }
}

INSTANTIATE_TEST_SUITE_P(RealData, EverySequence, ::testing::ValuesIn(kSequences),
                         [](const ::testing::TestParamInfo<Expected>& i) { return std::string(i.param.name); });

TEST(IoRealData, PrefetchedAndDirectReadsAreIdentical) {
  AEROPTAM_REQUIRE_SEQUENCE(dir, "crazyflie_fpv_office_147");
  std::vector<cv::Mat> frames[2];
  for (int k = 0; k < 2; ++k) {
    SourceOptions o;
    o.prefetch = k == 1;
    o.queue_capacity = 3;
    auto src = open_source(dir.string(), o);
    ASSERT_TRUE(src.ok()) << src.error().message;
    for (;;) {
      auto r = (*src)->next();
      ASSERT_TRUE(r.ok());
      if (!r->has_value()) break;
      frames[k].push_back((**r).grey);
    }
  }
  ASSERT_EQ(frames[0].size(), 147u);
  ASSERT_EQ(frames[1].size(), 147u);
  for (size_t i = 0; i < frames[0].size(); ++i) ASSERT_EQ(cv::norm(frames[0][i], frames[1][i], cv::NORM_INF), 0) << i;
}

TEST(IoRealData, HallwayFrame30IsAValidJpegAndATruncatedCopyIsSkipped) {
  AEROPTAM_REQUIRE_SEQUENCE(dir, "crazyflie_fpv_hallway_91");
  // Frame 30 carries analog-link colour noise but is a complete JPEG: it is delivered (see the note
  // in frame_source.hpp). Real file-level corruption is exercised on a truncated copy of it.
  const fs::path seq = testing::temp_dir();
  fs::create_directories(seq / "images");
  fs::copy_file(dir / "frames.txt", seq / "frames.txt");
  fs::copy_file(dir / "calib.yaml", seq / "calib.yaml");
  for (const auto& de : fs::directory_iterator(dir / "images")) {
    const auto name = de.path().filename();
    if (name == "crazyflie_frame-000030.rgb.jpg") {
      std::ifstream in(de.path(), std::ios::binary);
      std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      std::ofstream(seq / "images" / name, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size() * 2 / 3));
    } else {
      fs::create_symlink(de.path(), seq / "images" / name);
    }
  }
  for (const fs::path& input : {dir, seq}) {
    std::vector<std::string> warnings;
    SourceOptions o;
    o.on_skip = [&](const SkippedFrame& s) { warnings.push_back(s.reason); };
    auto opened = open_input(input.string(), std::nullopt, o);
    ASSERT_TRUE(opened.ok()) << opened.error().message;
    std::vector<int64_t> indices;
    for (;;) {
      auto r = opened->source->next();
      ASSERT_TRUE(r.ok()) << r.error().message;
      if (!r->has_value()) break;
      indices.push_back((**r).index);
    }
    const bool original = input == dir;
    EXPECT_EQ(indices.size(), original ? 91u : 90u);
    EXPECT_EQ(std::count(indices.begin(), indices.end(), 30), original ? 1 : 0);
    if (original) {
      EXPECT_TRUE(opened->source->skipped().empty());
    } else {
      ASSERT_EQ(opened->source->skipped().size(), 1u);
      const SkippedFrame& s = opened->source->skipped()[0];
      EXPECT_EQ(s.index, 30);
      EXPECT_EQ(s.name, "images/crazyflie_frame-000030.rgb.jpg");
      EXPECT_THAT(s.reason, HasSubstr("crazyflie_frame-000030.rgb.jpg: truncated JPEG"));
      ASSERT_EQ(warnings.size(), 1u);
      EXPECT_EQ(warnings[0], s.reason);
    }
  }
}

TEST(IoRealData, EurocOriginalsSensorYamlAslLayoutAndBodyGroundTruth) {
  AEROPTAM_REQUIRE_SEQUENCE(dir, "euroc_v101_micro");
  // The original sensor.yaml and the sequence calib.yaml agree, T_BS included.
  auto sensor = load_calibration(dir / "original/cam0__sensor.yaml");
  ASSERT_TRUE(sensor.ok()) << sensor.error().message;
  auto calib = load_calibration(dir / "calib.yaml");
  ASSERT_TRUE(calib.ok()) << calib.error().message;
  EXPECT_EQ(sensor->format, "euroc-yaml");
  const CalibYaml want = read_calib_yaml(dir / "calib.yaml");
  EXPECT_EQ(sensor->camera.width(), want.width);
  EXPECT_DOUBLE_EQ(sensor->camera.fx(), want.fx);
  EXPECT_DOUBLE_EQ(sensor->rate_hz, want.rate_hz);
  EXPECT_EQ(describe(sensor->camera), describe(calib->camera));
  ASSERT_TRUE(sensor->T_body_cam && calib->T_body_cam);
  EXPECT_NEAR((sensor->T_body_cam->matrix() - calib->T_body_cam->matrix()).norm(), 0, 1e-12);
  // The translation column of calib.yaml's row-major T_body_cam0, read with yaml-cpp.
  const auto T = YAML::LoadFile((dir / "calib.yaml").string())["T_body_cam0"].as<std::vector<double>>();
  ASSERT_EQ(T.size(), 16u);
  for (int r = 0; r < 3; ++r) EXPECT_NEAR(sensor->T_body_cam->translation()[r], T[static_cast<size_t>(4 * r + 3)], 1e-12) << r;

  // ASL layout rebuilt from the originals: mav0/cam0/{data.csv, sensor.yaml, data/}.
  const fs::path asl = testing::temp_dir();
  const fs::path cam = asl / "mav0" / "cam0";
  fs::create_directories(cam / "data");
  fs::copy_file(dir / "original/cam0__data.csv", cam / "data.csv");
  fs::copy_file(dir / "original/cam0__sensor.yaml", cam / "sensor.yaml");
  for (const auto& de : fs::directory_iterator(dir / "images")) fs::create_symlink(de.path(), cam / "data" / de.path().filename());
  // EuRoC ground truth csv (body frame) written from groundtruth_body.txt.
  auto body = load_tum_trajectory(dir / "groundtruth_body.txt");
  ASSERT_TRUE(body.ok()) << body.error().message;
  {
    fs::create_directories(asl / "mav0/state_groundtruth_estimate0");
    std::ofstream csv(asl / "mav0/state_groundtruth_estimate0/data.csv");
    csv << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []\n";
    for (const auto& p : *body) {
      const auto& q = p.T_w_c.so3().quaternion();
      char line[256];
      std::snprintf(line, sizeof(line), "%lld,%.10f,%.10f,%.10f,%.10f,%.10f,%.10f,%.10f\n",
                    static_cast<long long>(std::llround(p.t * 1e9 / 1000.0) * 1000), p.T_w_c.translation().x(),
                    p.T_w_c.translation().y(), p.T_w_c.translation().z(), q.w(), q.x(), q.y(), q.z());
      csv << line;
    }
  }
  auto opened = open_input(asl.string(), std::nullopt);
  ASSERT_TRUE(opened.ok()) << opened.error().message;
  EXPECT_EQ(opened->source->kind(), SourceKind::kEuroc);
  ASSERT_TRUE(opened->calibration && opened->calibration->T_body_cam);
  const auto lines = data_lines(dir / "frames.txt");
  size_t n = 0;
  for (;;) {
    auto r = opened->source->next();
    ASSERT_TRUE(r.ok()) << r.error().message;
    if (!r->has_value()) break;
    ASSERT_LT(n, lines.size());
    EXPECT_NEAR((**r).t_s, first_number(lines[n]), 1e-6) << n;
    ++n;
  }
  EXPECT_EQ(n, 95u);
  ASSERT_TRUE(opened->groundtruth);
  EXPECT_EQ(opened->groundtruth->format, GroundTruthFile::Format::kEuroc);
  // Body ground truth moved to the camera with T_BS equals the camera ground truth of the folder.
  auto moved = load_groundtruth(*opened->groundtruth, opened->calibration->T_body_cam);
  ASSERT_TRUE(moved.ok()) << moved.error().message;
  auto camera_gt = load_tum_trajectory(dir / "groundtruth.txt");
  ASSERT_TRUE(camera_gt.ok());
  ASSERT_EQ(moved->size(), camera_gt->size());
  for (size_t i = 0; i < moved->size(); ++i) {
    EXPECT_NEAR((*moved)[i].t, (*camera_gt)[i].t, 1e-5);
    EXPECT_NEAR(((*moved)[i].T_w_c.translation() - (*camera_gt)[i].T_w_c.translation()).norm(), 0, 1e-6) << i;
    EXPECT_LT(((*moved)[i].T_w_c.so3().inverse() * (*camera_gt)[i].T_w_c.so3()).log().norm(), 1e-6) << i;
  }
}

TEST(IoRealData, MonoNavJsonMatchesTheSequenceCalibration) {
  AEROPTAM_REQUIRE_SEQUENCE(dir, "crazyflie_fpv_hallway_91");
  const fs::path json = dir / "original/demo_intrinsics.json";
  auto no_size = load_calibration(json);
  ASSERT_FALSE(no_size.ok());
  EXPECT_THAT(no_size.error().message, HasSubstr("demo_intrinsics.json:image size"));
  auto j = load_calibration(json, ImageSize{640, 480});
  ASSERT_TRUE(j.ok()) << j.error().message;
  auto y = load_calibration(dir / "calib.yaml");
  ASSERT_TRUE(y.ok());
  EXPECT_EQ(j->format, "opencv-json");
  EXPECT_EQ(describe(j->camera), describe(y->camera));
  const Vec3 p_c(0.4, -0.3, 1.0);
  EXPECT_EQ(*j->camera.project(p_c), *y->camera.project(p_c));
  // The same file given explicitly to a sequence takes its size from the first image.
  auto opened = open_input(dir.string(), json);
  ASSERT_TRUE(opened.ok()) << opened.error().message;
  EXPECT_EQ(opened->calibration->format, "opencv-json");
  EXPECT_EQ(opened->calibration->camera.width(), 640);
}

}  // namespace
}  // namespace aeroptam::io
