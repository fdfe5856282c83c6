#include <cmath>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "aeroptam/eval/obstacle_eval.hpp"
#include "aeroptam/testing/data.hpp"

namespace aeroptam::eval {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// 10 Hz, 1 m/s towards an obstacle from t = 1 s (distance 6 - t): the TTC is below 3 s for
// t in (3.0, 4.0], closest at 4.0 s; then the drone stops.
std::vector<TruthFrame> scripted_truth() {
  std::vector<TruthFrame> out;
  for (int k = 0; k < 80; ++k) {
    const double t = 0.1 * k;
    TruthFrame f{k, t, 5.0, kInf};
    if (t >= 1.0 && t < 4.05) {
      f.distance = 5.0 - (t - 1.0);
      f.ttc = f.distance / 1.0;  // 1 m/s towards it
    } else if (t >= 4.05) {
      f.distance = 2.0;
    }
    out.push_back(f);
  }
  return out;
}

TEST(ObstacleEval, WarnedApproachGivesRecallAndLeadTime) {
  const auto truth = scripted_truth();
  const auto r = evaluate_warnings(truth, {{1, 2.5, 4.5}});
  EXPECT_EQ(r.approaches, 1);
  EXPECT_EQ(r.warned, 1);
  EXPECT_DOUBLE_EQ(r.recall, 1.0);
  ASSERT_EQ(r.lead_times.size(), 1u);
  EXPECT_NEAR(r.lead_times[0], 4.0 - 2.5, 1e-9);
  // Active from 4.1 to 4.4 s while the true TTC is infinite: 4 false frames of 80.
  EXPECT_EQ(r.false_frames, 4);
}

TEST(ObstacleEval, MissedApproachAndEarlyWarnings) {
  const auto truth = scripted_truth();
  EXPECT_EQ(evaluate_warnings(truth, {}).warned, 0);
  EXPECT_DOUBLE_EQ(evaluate_warnings(truth, {}).recall, 0.0);
  // A warning that ended more than 3 s before the approach (first frame 3.1 s) does not count.
  EXPECT_EQ(evaluate_warnings(truth, {{1, 0.0, 0.05}}).warned, 0);
  // One that ended within 3 s before it does, with the earlier start as lead.
  const auto r = evaluate_warnings(truth, {{1, 0.0, 1.5}});
  EXPECT_EQ(r.warned, 1);
  EXPECT_NEAR(r.lead_times[0], 4.0, 1e-9);
}

TEST(ObstacleEval, ReadsTruthAndWarningFiles) {
  const auto dir = testing::temp_dir();
  {
    std::ofstream t(dir / "truth.csv");
    t << "frame,t,nearest_id,distance,ttc\n0,0.0,1,2.0,inf\n1,0.1,1,1.9,2.5\n";
    std::ofstream w(dir / "warnings.jsonl");
    w << R"({"event":"start","obstacle_id":3,"t":0.05})" << "\n" << R"({"event":"end","obstacle_id":3,"t":0.2})" << "\n";
  }
  auto truth = load_sim_truth(dir / "truth.csv");
  ASSERT_TRUE(truth.ok()) << truth.error().message;
  ASSERT_EQ(truth->size(), 2u);
  EXPECT_TRUE(std::isinf((*truth)[0].ttc));
  auto w = load_warning_intervals(dir / "warnings.jsonl");
  ASSERT_TRUE(w.ok());
  ASSERT_EQ(w->size(), 1u);
  EXPECT_DOUBLE_EQ((*w)[0].t_end, 0.2);
  {
    std::ofstream bad(dir / "bad.csv");
    bad << "frame,t,distance\n";
  }
  auto bad = load_sim_truth(dir / "bad.csv");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("ttc"), std::string::npos);
}

}  // namespace
}  // namespace aeroptam::eval

namespace aeroptam::eval {
namespace {

TEST(ObstacleEval, DistanceErrorAtTheAlignmentScale) {
  // Truth: the camera closes in from 3 m to 1 m over 2 s (30 Hz). The run perceives half the
  // distance in map units, plus 0.05 mu too far on every frame: at 2 m per map unit the error
  // is +0.1 m everywhere.
  std::vector<TruthFrame> truth;
  std::vector<PerceivedDistance> perceived;
  for (int i = 0; i <= 60; ++i) {
    const double t = i / 30.0, d = 3.0 - t;
    truth.push_back({i, t, d, d / 1.0});
    if (i % 2 == 0) perceived.push_back({t + 0.001, d / 2.0 + 0.05});  // every other frame seen
  }
  perceived.push_back({10.0, 1.0});  // no truth frame near t = 10 s: not matched
  const auto r = evaluate_distances(truth, perceived, 2.0);
  EXPECT_EQ(r.frames, 31);
  EXPECT_NEAR(r.median_abs_m, 0.1, 1e-9);
  EXPECT_NEAR(r.p90_abs_m, 0.1, 1e-9);
  EXPECT_NEAR(r.median_signed_m, 0.1, 1e-9);
  EXPECT_NEAR(r.median_rel, 0.1 / 2.0, 0.01);  // truth distances 1..3 m, median 2 m
  // The wrong scale shows.
  EXPECT_GT(evaluate_distances(truth, perceived, 1.0).median_abs_m, 0.5);
  // Nothing matched: NaN statistics, no crash.
  const auto none = evaluate_distances(truth, {{100.0, 1.0}}, 2.0);
  EXPECT_EQ(none.frames, 0);
  EXPECT_TRUE(std::isnan(none.median_abs_m));
}

TEST(ObstacleEval, ReadsPerceivedDistancesAndNamesBadLines) {
  const auto dir = testing::temp_dir();
  {
    std::ofstream f(dir / "obstacles.jsonl");
    f << R"({"t":0.5,"obstacles":[{"distance_nearest_mu":2.0},{"distance_nearest_mu":1.5}]})" << "\n";
    f << R"({"t":0.6,"obstacles":[]})" << "\n";
    f << R"({"t":0.7,"obstacles":[{"distance_nearest_mu":null}]})" << "\n";
  }
  auto d = load_perceived_distances(dir / "obstacles.jsonl");
  ASSERT_TRUE(d.ok()) << d.error().message;
  ASSERT_EQ(d->size(), 1u);
  EXPECT_DOUBLE_EQ((*d)[0].distance_mu, 1.5);
  {
    std::ofstream f(dir / "bad.jsonl");
    f << R"({"t":0.5,"obstacles":[]})" << "\n" << "{oops" << "\n";
  }
  auto bad = load_perceived_distances(dir / "bad.jsonl");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("bad.jsonl:2"), std::string::npos) << bad.error().message;
  EXPECT_FALSE(load_perceived_distances(dir / "missing.jsonl").ok());
}

}  // namespace
}  // namespace aeroptam::eval
