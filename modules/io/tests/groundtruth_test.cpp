#include "aeroptam/io/groundtruth.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "aeroptam/testing/data.hpp"

namespace aeroptam::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path write_file(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
  return p;
}

TEST(GroundTruth, TumTrajectory) {
  const auto p = write_file(testing::temp_dir() / "gt.txt",
                            "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n"
                            "1300000102.1758 1.25 0.52 1.5 0.64 0.62 -0.28 -0.33\n\n"
                            "1300000102.1858 1.23 0.51 1.49 0.0 0.0 0.0 2.0\n");
  auto gt = load_tum_trajectory(p);
  ASSERT_TRUE(gt.ok()) << gt.error().message;
  ASSERT_EQ(gt->size(), 2u);
  EXPECT_DOUBLE_EQ((*gt)[0].t, 1300000102.1758);
  EXPECT_DOUBLE_EQ((*gt)[0].T_w_c.translation().y(), 0.52);
  const auto& q = (*gt)[0].T_w_c.so3().quaternion();
  const double n = std::sqrt(0.64 * 0.64 + 0.62 * 0.62 + 0.28 * 0.28 + 0.33 * 0.33);
  EXPECT_NEAR(q.x(), 0.64 / n, 1e-12);
  EXPECT_NEAR(q.w(), -0.33 / n, 1e-12);
  // A non-unit quaternion is normalised.
  EXPECT_NEAR((*gt)[1].T_w_c.so3().quaternion().w(), 1.0, 1e-12);
}

TEST(GroundTruth, TumErrorsNameTheLine) {
  const auto dir = testing::temp_dir();
  struct Case {
    std::string text, expect;
  };
  const std::vector<Case> cases = {
      {"# c\n1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n", ":3: expected 8 numbers"},
      {"1 0 0 0 0 0 0 1\n2 0 x 0 0 0 0 1\n", ":2: field 3: expected a finite number, got 'x'"},
      {"1 0 0 nan 0 0 0 1\n", ":1: field 4: expected a finite number"},
      {"2 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n", ":2: timestamp 1 is before the previous one"},
      {"1 0 0 0 0 0 0 0\n", ":1: quaternion has zero length"},
      {"# nothing\n", ": no poses"},
  };
  int i = 0;
  for (const auto& c : cases) {
    const auto p = write_file(dir / ("gt" + std::to_string(i++) + ".txt"), c.text);
    auto r = load_tum_trajectory(p);
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_THAT(r.error().message, HasSubstr(p.string() + c.expect)) << r.error().message;
  }
  auto missing = load_tum_trajectory(dir / "none.txt");
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(missing.error().message, HasSubstr("none.txt: no such file"));
}

TEST(GroundTruth, EurocMovedToCameraFrame) {
  const SE3 T_w_b(SO3::exp(Vec3(0.1, 0.2, -0.3)), Vec3(1.25, -0.4, 0.8));
  const SE3 T_b_c(SO3::exp(Vec3(-0.02, 0.01, 1.57)), Vec3(0.03, -0.05, 0.012));
  const auto& q = T_w_b.so3().quaternion();
  char line[512];
  std::snprintf(line, sizeof(line), "1400000273262142976,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,0,0,0,0,0,0,0,0,0\n",
                T_w_b.translation().x(), T_w_b.translation().y(), T_w_b.translation().z(), q.w(), q.x(), q.y(), q.z());
  const auto dir = testing::temp_dir();
  const auto p = write_file(dir / "mav0/state_groundtruth_estimate0/data.csv",
                            std::string("#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], "
                                        "q_RS_y [], q_RS_z [], v_RS_R_x [m s^-1], ...\n") +
                                line);
  auto body = load_euroc_groundtruth(p);
  ASSERT_TRUE(body.ok()) << body.error().message;
  ASSERT_EQ(body->size(), 1u);
  EXPECT_NEAR((*body)[0].t, 1400000273.262142976, 1e-6);
  EXPECT_NEAR(((*body)[0].T_w_c.matrix() - T_w_b.matrix()).norm(), 0, 1e-12);

  auto cam = load_euroc_groundtruth(p, T_b_c);
  ASSERT_TRUE(cam.ok());
  EXPECT_NEAR(((*cam)[0].T_w_c.matrix() - (T_w_b * T_b_c).matrix()).norm(), 0, 1e-12);

  // find_groundtruth sees the EuRoC layout from the sequence root.
  auto found = find_groundtruth(dir);
  ASSERT_TRUE(found);
  EXPECT_EQ(found->format, GroundTruthFile::Format::kEuroc);
  auto loaded = load_groundtruth(*found, T_b_c);
  ASSERT_TRUE(loaded.ok());
  EXPECT_EQ(loaded->size(), 1u);
}

TEST(GroundTruth, EurocErrors) {
  const auto dir = testing::temp_dir();
  auto short_row = load_euroc_groundtruth(write_file(dir / "a.csv", "#h\n1,2,3\n"));
  ASSERT_FALSE(short_row.ok());
  EXPECT_THAT(short_row.error().message, HasSubstr("a.csv:2: expected >= 8"));
  auto bad_ns = load_euroc_groundtruth(write_file(dir / "b.csv", "1.5e9,0,0,0,1,0,0,0\n"));
  ASSERT_FALSE(bad_ns.ok());
  EXPECT_THAT(bad_ns.error().message, HasSubstr("b.csv:1: expected a timestamp in integer nanoseconds"));
}

TEST(GroundTruth, FindGroundTruth) {
  const auto dir = testing::temp_dir();
  EXPECT_FALSE(find_groundtruth(dir).has_value());
  write_file(dir / "groundtruth.txt", "1 0 0 0 0 0 0 1\n");
  auto f = find_groundtruth(dir);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->path, dir / "groundtruth.txt");
  EXPECT_EQ(f->format, GroundTruthFile::Format::kTum);
  // A file inside the folder (e.g. its video) finds the same ground truth.
  auto g = find_groundtruth(dir / "video.mp4");
  ASSERT_TRUE(g);
  EXPECT_EQ(g->path, dir / "groundtruth.txt");
}

}  // namespace
}  // namespace aeroptam::io
