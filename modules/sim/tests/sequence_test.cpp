// write_sequence: the folder layout, byte-identical reruns, and truth.csv distances checked against
// an independent point-to-box / point-to-cylinder computation from obstacles.yaml and
// groundtruth.txt.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <yaml-cpp/yaml.h>

#include "aeroptam/sim/sequence.hpp"
#include "aeroptam/testing/data.hpp"

namespace aeroptam::sim {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> lines(const fs::path& p, bool skip_comments) {
  std::vector<std::string> out;
  std::ifstream in(p);
  for (std::string l; std::getline(in, l);)
    if (!(skip_comments && (l.empty() || l[0] == '#'))) out.push_back(l);
  return out;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string f; std::getline(ss, f, sep);) out.push_back(f);
  return out;
}

std::string fmt_name(int k) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06d.png", k);
  return buf;
}

struct Written {
  Scene scene;
  SequenceSummary summary;
};

Written write(const fs::path& dir, int width, int height, double rate, std::vector<std::pair<double, double>> blackouts = {}) {
  auto scene = load_builtin_scene("meeting-room");
  EXPECT_TRUE(scene.ok());
  auto flight = make_flight("approach-chairs", *scene, 3);
  EXPECT_TRUE(flight.ok());
  auto cam = default_camera("radtan", width, height);
  EXPECT_TRUE(cam.ok());
  SequenceOptions opt;
  opt.seed = 3;
  opt.rate_hz = rate;
  opt.blackouts = std::move(blackouts);
  auto s = write_sequence(*scene, *flight, *cam, opt, dir);
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  return {std::move(scene.value()), s.ok() ? *s : SequenceSummary{}};
}

TEST(Sequence, WritesTheSharedDataLayoutByteIdenticallyTwice) {
  const fs::path root = testing::temp_dir();
  const Written a = write(root / "a", 160, 90, 3.0, {{6.0, 1.0}});
  write(root / "b", 160, 90, 3.0, {{6.0, 1.0}});
  const int frames = a.summary.frames;
  EXPECT_EQ(frames, 59);  // 19.44 s at 3 Hz
  for (const char* f : {"frames.txt", "groundtruth.txt", "calib.yaml", "obstacles.yaml", "truth.csv", "flight.csv", "sim.yaml"}) {
    ASSERT_TRUE(fs::exists(root / "a" / f)) << f;
    EXPECT_EQ(slurp(root / "a" / f), slurp(root / "b" / f)) << f;
  }
  int images = 0;
  for (const auto& e : fs::directory_iterator(root / "a" / "images")) {
    ++images;
    EXPECT_EQ(slurp(e.path()), slurp(root / "b" / "images" / e.path().filename())) << e.path();
  }
  EXPECT_EQ(images, frames);

  // frames.txt: "t images/NNNNNN.png", image 8-bit grey of the camera size.
  const auto fl = lines(root / "a" / "frames.txt", true);
  ASSERT_EQ(static_cast<int>(fl.size()), frames);
  EXPECT_EQ(fl[4], "1.333333 images/000004.png");
  const cv::Mat img = cv::imread((root / "a" / "images" / "000004.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(img.type(), CV_8UC1);
  EXPECT_EQ(img.cols, 160);
  EXPECT_EQ(img.rows, 90);

  // groundtruth.txt: TUM, unit quaternions, 9 decimals.
  const auto gl = lines(root / "a" / "groundtruth.txt", true);
  ASSERT_EQ(static_cast<int>(gl.size()), frames);
  for (const auto& l : gl) {
    const auto f = split(l, ' ');
    ASSERT_EQ(f.size(), 8u) << l;
    EXPECT_EQ(f[1].size() - f[1].find('.') - 1, 9u);
    const double qn = std::hypot(std::hypot(std::stod(f[4]), std::stod(f[5])), std::hypot(std::stod(f[6]), std::stod(f[7])));
    EXPECT_NEAR(qn, 1.0, 1e-8);
  }

  // calib.yaml in the shared-data format.
  const YAML::Node calib = YAML::LoadFile((root / "a" / "calib.yaml").string());
  EXPECT_EQ(calib["camera_model"].as<std::string>(), "pinhole");
  EXPECT_EQ(calib["width"].as<int>(), 160);
  EXPECT_EQ(calib["height"].as<int>(), 90);
  EXPECT_DOUBLE_EQ(calib["fx"].as<double>(), 80.0);  // 90 deg horizontal field of view
  EXPECT_DOUBLE_EQ(calib["cx"].as<double>(), 79.5);
  EXPECT_EQ(calib["distortion_model"].as<std::string>(), "radtan");
  ASSERT_EQ(calib["distortion_coeffs"].size(), 5u);
  EXPECT_LT(calib["distortion_coeffs"][0].as<double>(), 0.0);  // barrel
  EXPECT_DOUBLE_EQ(calib["rate_hz"].as<double>(), 3.0);

  // Blackout frames: flagged in truth.csv and black.
  const auto tl = lines(root / "a" / "truth.csv", false);
  ASSERT_EQ(static_cast<int>(tl.size()), frames + 1);
  EXPECT_EQ(tl[0], "frame,t,nearest_id,nearest_name,distance,horizontal_speed,speed,closing_speed,ttc,ttc_id,blackout");
  int black = 0;
  for (int k = 1; k <= frames; ++k) {
    const auto f = split(tl[static_cast<std::size_t>(k)], ',');
    ASSERT_EQ(f.size(), 11u);
    const double t = std::stod(f[1]);
    const bool expect_black = t >= 6.0 && t < 7.0;
    EXPECT_EQ(f[10], expect_black ? "1" : "0") << t;
    if (expect_black) {
      ++black;
      const cv::Mat b = cv::imread((root / "a" / "images" / fmt_name(k - 1)).string(), cv::IMREAD_GRAYSCALE);
      EXPECT_LT(cv::mean(b)[0], 3.0);
    }
  }
  EXPECT_EQ(black, 3);
  EXPECT_EQ(a.summary.blackout_frames, 3);
  EXPECT_EQ(static_cast<int>(lines(root / "a" / "flight.csv", false).size()), frames + 1);
}

/// Independent distances: our own point-to-box and point-to-cylinder, from obstacles.yaml.
double box_distance(const Vec3& p, const Vec3& c, const Vec3& size, double yaw_deg) {
  const double a = -yaw_deg * std::numbers::pi / 180.0;
  const Vec3 d = p - c;
  const Vec3 local(std::cos(a) * d.x() - std::sin(a) * d.y(), std::sin(a) * d.x() + std::cos(a) * d.y(), d.z());
  const Vec3 out = (local.cwiseAbs() - 0.5 * size).cwiseMax(0.0);
  return out.norm();  // the camera is never inside a solid
}

double cylinder_distance(const Vec3& p, const Vec3& base, double radius, double height) {
  const double dr = std::max(std::hypot(p.x() - base.x(), p.y() - base.y()) - radius, 0.0);
  const double dz = std::max({base.z() - p.z(), p.z() - base.z() - height, 0.0});
  return std::hypot(dr, dz);
}

Vec3 vec3(const YAML::Node& n) { return Vec3(n[0].as<double>(), n[1].as<double>(), n[2].as<double>()); }

TEST(Sequence, TruthDistancesAgreeWithAnIndependentComputation) {
  const fs::path dir = testing::temp_dir() / "seq";
  write(dir, 64, 36, 10.0);
  const YAML::Node obstacles = YAML::LoadFile((dir / "obstacles.yaml").string());
  const auto gt = lines(dir / "groundtruth.txt", true);
  const auto truth = lines(dir / "truth.csv", false);
  ASSERT_EQ(gt.size() + 1, truth.size());
  double min_seen = 1e9;
  int closing = 0;
  for (std::size_t k = 0; k < gt.size(); ++k) {
    const auto g = split(gt[k], ' ');
    const Vec3 c(std::stod(g[1]), std::stod(g[2]), std::stod(g[3]));
    double best = 1e300;
    int best_id = -1;
    for (const auto& o : obstacles["objects"]) {
      if (!o["obstacle"].as<bool>()) continue;
      for (const auto& part : o["parts"]) {
        double d;
        if (part["box"])
          d = box_distance(c, vec3(part["box"]["centre"]), vec3(part["box"]["size"]), part["box"]["yaw"].as<double>());
        else
          d = cylinder_distance(c, vec3(part["cylinder"]["base"]), part["cylinder"]["radius"].as<double>(),
                                part["cylinder"]["height"].as<double>());
        if (d < best) {
          best = d;
          best_id = o["id"].as<int>();
        }
      }
    }
    const auto t = split(truth[k + 1], ',');
    EXPECT_EQ(std::stoi(t[2]), best_id) << "frame " << k;
    EXPECT_NEAR(std::stod(t[4]), best, 2e-5) << "frame " << k;  // 6 decimals in both files
    EXPECT_EQ(t[3], obstacles["objects"][best_id]["name"].as<std::string>());
    min_seen = std::min(min_seen, best);
    closing += std::stod(t[7]) > 0.3;
  }
  EXPECT_LT(min_seen, 0.5);  // the approach ends within 0.5 m of the chair
  EXPECT_GT(closing, 10);    // and closes in at a walking pace for a while
}

// The meeting room's approach to the chairs with a default camera (nullopt members on failure).
struct ApproachChairs {
  std::optional<Scene> scene;
  std::optional<Flight> flight;
  std::optional<Camera> cam;
};
ApproachChairs approach_chairs(std::uint64_t seed, const std::string& model, int width, int height) {
  ApproachChairs a;
  if (auto scene = load_builtin_scene("meeting-room")) a.scene = std::move(*scene);
  if (!a.scene) return a;
  if (auto flight = make_flight("approach-chairs", *a.scene, seed)) a.flight = std::move(*flight);
  if (auto cam = default_camera(model, width, height)) a.cam = *cam;
  return a;
}

TEST(Sequence, ARollingShutterExposesEachBandOfRowsAtItsOwnTime) {
  // 2 Hz, so that 12 frames span the take-off and the approach and a 0.2 s readout moves the
  // camera visibly between the first and the last rows; 15 bands of 6 of the 90 rows: the middle
  // band (rows 42..47, centred on row 44.5) is exposed at the frame's time, the others are not.
  const auto [scene, flight, cam] = approach_chairs(3, "radtan", 160, 90);
  ASSERT_TRUE(scene && flight && cam);
  SequenceOptions opt;
  opt.light = LightMode::kNormal;
  opt.rate_hz = 2;
  opt.max_frames = 12;
  const fs::path dir = testing::temp_dir();
  ASSERT_TRUE(write_sequence(*scene, *flight, *cam, opt, dir / "global").ok());
  opt.rolling_shutter_readout = 0.2;
  opt.rolling_shutter_bands = 15;
  ASSERT_TRUE(write_sequence(*scene, *flight, *cam, opt, dir / "rolling").ok());
  EXPECT_NE(slurp(dir / "rolling" / "calib.yaml").find("shutter: rolling"), std::string::npos);
  EXPECT_NE(slurp(dir / "global" / "calib.yaml").find("shutter: global"), std::string::npos);
  EXPECT_NE(slurp(dir / "rolling" / "sim.yaml").find("rolling_shutter_readout_s: 0.2"), std::string::npos);
  // The same poses at the frames' times: groundtruth.txt is the middle row's.
  EXPECT_EQ(slurp(dir / "rolling" / "groundtruth.txt"), slurp(dir / "global" / "groundtruth.txt"));
  auto image = [&](const char* which, int k) {
    return cv::imread((dir / which / "images" / fmt_name(k)).string(), cv::IMREAD_UNCHANGED);
  };
  int moving = 0;
  for (int k = 0; k < 12; ++k) {
    const cv::Mat g = image("global", k);
    const cv::Mat r = image("rolling", k);
    ASSERT_FALSE(g.empty());
    ASSERT_EQ(g.size(), r.size());
    EXPECT_EQ(cv::norm(g.rowRange(42, 48), r.rowRange(42, 48), cv::NORM_INF), 0.0) << "frame " << k;
    // The first and last bands see the camera 0.1 s before and after: different images wherever
    // it moves.
    if (cv::norm(g.rowRange(0, 6), r.rowRange(0, 6), cv::NORM_L1) > 0 && cv::norm(g.rowRange(84, 90), r.rowRange(84, 90), cv::NORM_L1) > 0)
      ++moving;
  }
  EXPECT_GE(moving, 8);
  // The top rows are exposed first: the first band is exactly the image of the camera 0.2 x
  // (2.5 - 44.5) / 90 s before the frame's time, the last band 0.2 x 42 / 90 s after.
  auto renderer = Renderer::create(*scene, *cam);
  ASSERT_TRUE(renderer.ok());
  FrameSettings fs;
  fs.light = LightMode::kNormal;
  fs.noise_seed = 5;
  fs.want_depth = false;
  const double t = 5.0;  // the approach
  const cv::Mat frame = render_frame(*renderer, *flight, t, opt, fs).image;
  const cv::Mat before = renderer->render(flight->camera_pose(t - 0.2 * 42 / 90), fs).image;
  const cv::Mat after = renderer->render(flight->camera_pose(t + 0.2 * 42 / 90), fs).image;
  EXPECT_EQ(cv::norm(frame.rowRange(0, 6), before.rowRange(0, 6), cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(frame.rowRange(84, 90), after.rowRange(84, 90), cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(frame.rowRange(0, 6), after.rowRange(0, 6), cv::NORM_L1), 0.0);
}

TEST(Sequence, BadOptionsAreRejected) {
  const auto [scene, flight, cam] = approach_chairs(1, "pinhole", 64, 36);
  ASSERT_TRUE(scene && flight && cam);
  SequenceOptions opt;
  opt.rate_hz = -1;
  auto r = write_sequence(*scene, *flight, *cam, opt, testing::temp_dir());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message.rfind("rate", 0), 0u) << r.error().message;
  opt.rate_hz = 30;
  opt.blackouts = {{2.0, -1.0}};
  r = write_sequence(*scene, *flight, *cam, opt, testing::temp_dir());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("blackout"), std::string::npos);
  opt.blackouts.clear();
  opt.rolling_shutter_readout = 1.0 / 30;  // the whole frame interval: impossible for a video camera
  r = write_sequence(*scene, *flight, *cam, opt, testing::temp_dir());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("rolling-shutter"), std::string::npos) << r.error().message;
  opt.rolling_shutter_readout = 0.01;
  opt.rolling_shutter_bands = 1;
  r = write_sequence(*scene, *flight, *cam, opt, testing::temp_dir());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("rolling_shutter_bands"), std::string::npos) << r.error().message;
  EXPECT_FALSE(default_camera("fisheye-ish").ok());
  EXPECT_FALSE(default_camera("radtan", 0, 360).ok());
}

}  // namespace
}  // namespace aeroptam::sim
