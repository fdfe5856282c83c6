// `aeroptam eval --errors`: the per-pose error file of an estimate that is a known similarity of
// the ground truth plus a known offset on one pose, and its one-line error on an unwritable path.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "aeroptam/testing/cli.hpp"
#include "aeroptam/testing/data.hpp"

namespace {

namespace fs = std::filesystem;
using aeroptam::testing::CliRun;

struct Row {
  double t, ate, est[3], gt[3];
};

std::vector<Row> read_errors(const fs::path& path, std::string& header) {
  std::ifstream in(path);
  std::getline(in, header);
  std::vector<Row> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream s(line);
    Row r{};
    s >> r.t >> r.ate >> r.est[0] >> r.est[1] >> r.est[2] >> r.gt[0] >> r.gt[1] >> r.gt[2];
    if (s) rows.push_back(r);
  }
  return rows;
}

TEST(EvalCli, ErrorsFileHoldsEveryMatchedPoseAlignedOntoTheGroundTruth) {
  AEROPTAM_REQUIRE_BIN();
  const fs::path dir = aeroptam::testing::temp_dir() / "eval_cli";
  fs::remove_all(dir);
  fs::create_directories(dir);
  // Ground truth: 20 poses on a curve. Estimate: the same positions at scale 0.5, shifted by
  // (1, 2, 3): Sim3 alignment maps it back exactly, so every error is zero.
  std::ofstream gt(dir / "gt.txt"), est(dir / "est.txt");
  for (int i = 0; i < 20; ++i) {
    const double t = 10.0 + 0.1 * i;
    const double x = 0.1 * i, y = 0.3 * std::sin(0.4 * i), z = 0.02 * i * i;
    gt << std::fixed << t << " " << x << " " << y << " " << z << " 0 0 0 1\n";
    est << std::fixed << t << " " << 0.5 * x + 1 << " " << 0.5 * y + 2 << " " << 0.5 * z + 3 << " 0 0 0 1\n";
  }
  gt.close();
  est.close();
  const CliRun r = aeroptam::testing::run_cli(
      "eval " + (dir / "est.txt").string() + " " + (dir / "gt.txt").string() + " --errors " + (dir / "e.csv").string(), dir);
  ASSERT_EQ(r.code, 0) << r.err;
  std::string header;
  const auto rows = read_errors(dir / "e.csv", header);
  EXPECT_EQ(header, "t,ate,est_x,est_y,est_z,gt_x,gt_y,gt_z");
  ASSERT_EQ(rows.size(), 20u);
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_NEAR(rows[i].t, 10.0 + 0.1 * static_cast<double>(i), 1e-6);
    EXPECT_LT(rows[i].ate, 1e-5);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(rows[i].est[a], rows[i].gt[a], 1e-5);
  }
  EXPECT_NEAR(rows[5].gt[0], 0.5, 1e-5);
  // An unwritable path: one error line naming it, non-zero exit.
  const std::string bad = (dir / "missing" / "e.csv").string();
  const CliRun b = aeroptam::testing::run_cli(
      "eval " + (dir / "est.txt").string() + " " + (dir / "gt.txt").string() + " --errors " + bad, dir);
  EXPECT_TRUE(aeroptam::testing::one_error_line(b, {bad.c_str(), "cannot write"}));
}

TEST(EvalCli, OptionValuesOutOfRangeEndWithOneErrorLine) {
  AEROPTAM_REQUIRE_BIN();
  const fs::path dir = aeroptam::testing::temp_dir();
  using aeroptam::testing::one_error_line;
  using aeroptam::testing::run_cli;
  for (const char* ttc : {"0", "nan", "-1"})
    EXPECT_TRUE(one_error_line(run_cli(std::string("eval-obstacles a b --ttc ") + ttc, dir),
                               {"aeroptam: error:", "--ttc", "expected seconds in [0.01, 3600]"}))
        << ttc;
  EXPECT_TRUE(one_error_line(run_cli("lee a --out b --max-pairs -1", dir), {"aeroptam: error:", "--max-pairs", "1 to"}));
}

}  // namespace
