// `aeroptam darken` end to end on a synthetic sequence folder: the documented transform
// out = clamp(round(255 (exposure in/255)^gamma + N(0, noise^2)), 0, 255) pixel for pixel and in
// the mean, the files of the output folder, byte-identical output for a seed, and one-line errors.
// The binary comes from $AEROPTAM_BIN (set by CMake for integration tests).
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "aeroptam/testing/cli.hpp"
#include "aeroptam/testing/data.hpp"

namespace {

namespace fs = std::filesystem;

using aeroptam::testing::CliRun;
using aeroptam::testing::slurp;
CliRun run(const std::string& args, const fs::path& dir) { return aeroptam::testing::run_cli(args, dir); }
#define REQUIRE_BIN() AEROPTAM_REQUIRE_BIN()

// darken's errors exit with 1.
::testing::AssertionResult error_line_exit1(const CliRun& r, std::initializer_list<const char*> parts) {
  return aeroptam::testing::one_error_line(r, parts, 1);
}

constexpr int kW = 128, kH = 96;
constexpr int kConstant = 160;

/// A sequence folder of three frames: frame 0 constant grey kConstant, frame 1 a horizontal ramp
/// 0..255, frame 2 a checkerboard 40/220; calib.yaml, frames.txt and groundtruth.txt.
fs::path make_input(const fs::path& dir) {
  const fs::path in = dir / "input";
  fs::create_directories(in / "images");
  cv::Mat constant(kH, kW, CV_8UC1, cv::Scalar(kConstant));
  cv::Mat ramp(kH, kW, CV_8UC1), checker(kH, kW, CV_8UC1);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      ramp.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(x * 255 / (kW - 1));
      checker.at<std::uint8_t>(y, x) = ((x / 8 + y / 8) % 2) ? 220 : 40;
    }
  const std::vector<cv::Mat> images = {constant, ramp, checker};
  std::ostringstream frames, gt;
  frames << "# timestamp image\n";
  gt << "# t tx ty tz qx qy qz qw\n";
  for (size_t i = 0; i < images.size(); ++i) {
    std::ostringstream name;
    name << "f" << i << ".png";
    EXPECT_TRUE(cv::imwrite((in / "images" / name.str()).string(), images[i]));
    const double t = 100.0 + 0.05 * static_cast<double>(i);
    frames << std::fixed << std::setprecision(6) << t << " images/" << name.str() << "\n";
    gt << std::fixed << std::setprecision(6) << t << " " << 0.1 * static_cast<double>(i) << " 0 0 0 0 0 1\n";
  }
  std::ofstream(in / "frames.txt") << frames.str();
  std::ofstream(in / "groundtruth.txt") << gt.str();
  std::ofstream(in / "calib.yaml") << "# synthetic camera\ncamera_model: pinhole\nwidth: " << kW << "\nheight: " << kH
                                   << "\nfx: 100\nfy: 100\ncx: 63.5\ncy: 47.5\ndistortion_model: none\n"
                                      "distortion_coeffs: []\nrate_hz: 20\n";
  return in;
}

/// The non-comment lines of a frames.txt.
std::string frame_lines(const fs::path& p) {
  std::istringstream in(slurp(p));
  std::string line, kept;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#') kept += line + "\n";
  return kept;
}

cv::Mat grey(const fs::path& p) { return cv::imread(p.string(), cv::IMREAD_UNCHANGED); }

/// The documented transform without noise: round(255 (exposure v/255)^gamma).
int expected(int v, double exposure, double gamma) {
  return static_cast<int>(std::floor(255.0 * std::pow(exposure * v / 255.0, gamma) + 0.5));
}

TEST(DarkenCli, ExactTransformWithoutNoiseAndMeanFactorWithNoise) {
  REQUIRE_BIN();
  const fs::path dir = aeroptam::testing::temp_dir();
  const fs::path in = make_input(dir);
  const double e = 0.25, g = 1.6;

  // Without noise every pixel is the tone curve of its input value.
  const CliRun exact = run("darken '" + in.string() + "' --out '" + (dir / "exact").string() + "' --noise 0 --quiet", dir);
  ASSERT_EQ(exact.code, 0) << exact.err;
  const std::vector<std::string> names = {"000000.png", "000001.png", "000002.png"};
  const std::vector<std::string> inputs = {"f0.png", "f1.png", "f2.png"};
  for (size_t i = 0; i < names.size(); ++i) {
    const cv::Mat src = grey(in / "images" / inputs[i]);
    const cv::Mat out = grey(dir / "exact" / "images" / names[i]);
    ASSERT_FALSE(out.empty()) << names[i];
    ASSERT_EQ(out.type(), CV_8UC1);
    ASSERT_EQ(out.size(), src.size());
    int wrong = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) wrong += out.at<std::uint8_t>(y, x) != expected(src.at<std::uint8_t>(y, x), e, g);
    EXPECT_EQ(wrong, 0) << names[i];
  }
  // The mean of the constant frame drops by (e 160/255)^g * 255 / 160 = 0.0825 (160 -> 13.2).
  const double factor = 255.0 * std::pow(e * kConstant / 255.0, g) / kConstant;
  EXPECT_NEAR(factor, 0.0825, 0.0005);
  EXPECT_NEAR(cv::mean(grey(dir / "exact" / "images" / names[0]))[0] / kConstant, factor, 0.5 / kConstant);

  // With the default noise (4 grey levels) the mean keeps the factor and the spread is the noise.
  const CliRun noisy = run("darken '" + in.string() + "' --out '" + (dir / "noisy").string() + "'", dir);
  ASSERT_EQ(noisy.code, 0) << noisy.err;
  EXPECT_NE(noisy.out.find("3 frames"), std::string::npos) << noisy.out;
  cv::Scalar mean, stddev;
  cv::meanStdDev(grey(dir / "noisy" / "images" / names[0]), mean, stddev);
  EXPECT_NEAR(mean[0], factor * kConstant, 0.15);  // 12288 pixels: std of the mean 0.036
  EXPECT_NEAR(stddev[0], std::sqrt(16.0 + 1.0 / 12.0), 0.25);  // noise plus rounding
  // A brighter setting keeps the order: exposure 0.5, gamma 1 halves the mean.
  const CliRun half = run("darken '" + in.string() + "' --out '" + (dir / "half").string() +
                              "' --exposure 0.5 --gamma 1 --noise 0 --quiet",
                          dir);
  ASSERT_EQ(half.code, 0) << half.err;
  EXPECT_NEAR(cv::mean(grey(dir / "half" / "images" / names[1]))[0], 0.5 * cv::mean(grey(in / "images/f1.png"))[0], 0.5);
}

TEST(DarkenCli, WritesASequenceFolderAndIsDeterministicForASeed) {
  REQUIRE_BIN();
  const fs::path dir = aeroptam::testing::temp_dir();
  const fs::path in = make_input(dir);
  const CliRun a = run("darken '" + in.string() + "' --out '" + (dir / "a").string() + "' --seed 7 --quiet", dir);
  ASSERT_EQ(a.code, 0) << a.err;
  for (const char* f : {"frames.txt", "calib.yaml", "groundtruth.txt", "darken.yaml", "images/000000.png", "images/000002.png"})
    EXPECT_TRUE(fs::exists(dir / "a" / f)) << f;
  EXPECT_EQ(slurp(dir / "a" / "calib.yaml"), slurp(in / "calib.yaml"));
  EXPECT_EQ(slurp(dir / "a" / "groundtruth.txt"), slurp(in / "groundtruth.txt"));
  const std::string frames = slurp(dir / "a" / "frames.txt");
  EXPECT_NE(frames.find("\n100.000000 images/000000.png\n"), std::string::npos) << frames;
  EXPECT_NE(frames.find("\n100.100000 images/000002.png\n"), std::string::npos) << frames;
  const std::string meta = slurp(dir / "a" / "darken.yaml");
  for (const char* s : {"exposure: 0.25", "gamma: 1.6", "noise: 4", "seed: 7", "frames: 3"})
    EXPECT_NE(meta.find(s), std::string::npos) << s << " in " << meta;

  // The same seed gives byte-identical files; another seed other noise on the same frames.
  ASSERT_EQ(run("darken '" + in.string() + "' --out '" + (dir / "b").string() + "' --seed 7 --quiet", dir).code, 0);
  ASSERT_EQ(run("darken '" + in.string() + "' --out '" + (dir / "c").string() + "' --seed 8 --quiet", dir).code, 0);
  for (const auto& e : fs::recursive_directory_iterator(dir / "a")) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), dir / "a");
    EXPECT_EQ(slurp(e.path()), slurp(dir / "b" / rel)) << rel;
  }
  EXPECT_NE(slurp(dir / "a" / "images/000001.png"), slurp(dir / "c" / "images/000001.png"));
  EXPECT_EQ(frame_lines(dir / "a" / "frames.txt"), frame_lines(dir / "c" / "frames.txt"));  // header names the seed

  // The output is an input again: the identity transform reproduces it pixel for pixel.
  const CliRun again = run("darken '" + (dir / "a").string() + "' --out '" + (dir / "id").string() +
                               "' --exposure 1 --gamma 1 --noise 0 --quiet",
                           dir);
  ASSERT_EQ(again.code, 0) << again.err;
  for (const char* f : {"images/000000.png", "images/000001.png", "images/000002.png"})
    EXPECT_EQ(cv::norm(grey(dir / "a" / f), grey(dir / "id" / f), cv::NORM_INF), 0.0) << f;
  EXPECT_EQ(slurp(dir / "id" / "groundtruth.txt"), slurp(in / "groundtruth.txt"));
}

TEST(DarkenCli, BadValuesAndMissingInputEndWithOneErrorLine) {
  REQUIRE_BIN();
  const fs::path dir = aeroptam::testing::temp_dir();
  const fs::path in = make_input(dir);
  const std::string args = "darken '" + in.string() + "' --out '" + (dir / "x").string() + "'";
  EXPECT_TRUE(error_line_exit1(run(args + " --gamma 0", dir), {"--gamma", "'0'", "(0, 10]"}));
  EXPECT_TRUE(error_line_exit1(run(args + " --gamma bright", dir), {"--gamma", "'bright'"}));
  EXPECT_TRUE(error_line_exit1(run(args + " --exposure 1.5", dir), {"--exposure", "'1.5'"}));
  EXPECT_TRUE(error_line_exit1(run(args + " --noise -1", dir), {"--noise", "'-1'"}));
  EXPECT_TRUE(error_line_exit1(run(args + " --seed x", dir), {"--seed", "'x'"}));
  EXPECT_FALSE(fs::exists(dir / "x")) << "nothing is written for bad values";
  EXPECT_TRUE(error_line_exit1(run("darken '" + in.string() + "' --out '" + in.string() + "'", dir), {"own folder"}));
  EXPECT_TRUE(fs::exists(in / "images/f0.png")) << "the input is left alone";
  EXPECT_TRUE(error_line_exit1(run("darken '" + (dir / "nowhere").string() + "' --out '" + (dir / "y").string() + "'", dir),
                             {"nowhere"}));
  // A folder of the user's is not written into; an earlier darken output is replaced whole.
  fs::create_directories(dir / "mine");
  std::ofstream(dir / "mine" / "notes.txt") << "keep";
  EXPECT_TRUE(error_line_exit1(run("darken '" + in.string() + "' --out '" + (dir / "mine").string() + "'", dir),
                               {"mine", "expected a new or empty folder", "darken.yaml"}));
  EXPECT_TRUE(fs::exists(dir / "mine" / "notes.txt"));
  EXPECT_FALSE(fs::exists(dir / "mine" / "frames.txt"));
  const std::string again = "darken '" + in.string() + "' --out '" + (dir / "d").string() + "'";
  ASSERT_EQ(run(again, dir).code, 0);
  std::ofstream(dir / "d" / "images" / "stale.png") << "old";
  ASSERT_EQ(run(again, dir).code, 0);
  EXPECT_FALSE(fs::exists(dir / "d" / "images" / "stale.png"));
  EXPECT_TRUE(fs::exists(dir / "d" / "frames.txt"));
}

}  // namespace
