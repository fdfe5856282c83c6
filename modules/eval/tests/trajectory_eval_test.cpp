#include <cmath>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "aeroptam/eval/trajectory_eval.hpp"
#include "aeroptam/testing/data.hpp"

namespace aeroptam::eval {
namespace {

std::vector<io::StampedPose> make_gt(int n) {
  std::vector<io::StampedPose> gt;
  for (int i = 0; i < n; ++i) {
    const double t = 100.0 + 0.05 * i;
    const Vec3 p(std::sin(0.3 * i * 0.05 * 6) * 2.0, 0.5 * i * 0.05, 1.0 + 0.3 * std::cos(i * 0.05 * 2));
    gt.push_back({t, SE3(SO3::exp(Vec3(0.01 * i, 0.2, -0.005 * i)), p)});
  }
  return gt;
}

TEST(TrajectoryEval, GroundTruthAgainstItselfIsZero) {
  const auto gt = make_gt(200);
  auto r = evaluate(gt, gt, {});
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->matched, 200u);
  EXPECT_LT(r->ate.rmse, 1e-9);
  EXPECT_NEAR(r->scale, 1.0, 1e-9);
  EXPECT_LT(r->rpe_trans.rmse, 1e-9);
  EXPECT_LT(r->rpe_rot_deg.rmse, 1e-6);
  EXPECT_GT(r->rpe_trans.count, 100u);
}

TEST(TrajectoryEval, RecoversKnownSim3AndNoiseLevel) {
  const auto gt = make_gt(2000);
  const Sim3 S(0.25, SO3::exp(Vec3(0.3, -1.0, 0.4)), Vec3(3, -2, 1));  // est = S * gt
  std::mt19937 rng(9);
  const double sigma_gt = 0.01;  // per axis, in ground-truth units
  std::normal_distribution<double> g(0.0, sigma_gt * S.scale());
  std::vector<io::StampedPose> est;
  for (const auto& p : gt) {
    SE3 T = S.transform_pose(p.T_w_c);
    T = SE3(T.so3(), T.translation() + Vec3(g(rng), g(rng), g(rng)));
    est.push_back({p.t + 0.003, T});  // a small clock offset within the tolerance
  }
  auto r = evaluate(est, gt, {});
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->matched, 2000u);
  EXPECT_NEAR(r->scale, 1.0 / S.scale(), 0.01 / S.scale());
  // Isotropic noise of sigma per axis: RMS of the 3D error is sigma sqrt(3).
  EXPECT_NEAR(r->ate.rmse, sigma_gt * std::sqrt(3.0), 0.1 * sigma_gt * std::sqrt(3.0));
  // SE3 alignment cannot absorb the scale: a much larger error.
  EvalOptions se3;
  se3.alignment = Alignment::kSE3;
  auto r2 = evaluate(est, gt, se3);
  ASSERT_TRUE(r2.ok());
  EXPECT_GT(r2->ate.rmse, 10 * r->ate.rmse);
  EXPECT_DOUBLE_EQ(r2->scale, 1.0);
}

TEST(TrajectoryEval, AssociationRespectsTolerance) {
  const auto gt = make_gt(10);
  std::vector<io::StampedPose> est = gt;
  for (auto& p : est) p.t += 0.022;  // beyond the default 0.02 s tolerance, nearer its own pose than the next (0.05 s)
  EXPECT_EQ(associate(est, gt, 0.02).size(), 0u);
  EXPECT_FALSE(evaluate(est, gt, {}).ok());
  EXPECT_EQ(associate(est, gt, 0.04).size(), 10u);
}

TEST(TrajectoryEval, StaticTrajectoryIsDegenerateForSim3) {
  std::vector<io::StampedPose> gt;
  for (int i = 0; i < 20; ++i) gt.push_back({0.1 * i, SE3()});
  auto r = evaluate(gt, gt, {});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("degenerate"), std::string::npos);
}

TEST(TrajectoryEval, WritesSvgAndPngPlots) {
  const auto gt = make_gt(100);
  auto r = evaluate(gt, gt, {});
  ASSERT_TRUE(r.ok());
  const auto dir = testing::temp_dir();
  ASSERT_TRUE(write_top_view(dir / "top.svg", *r, "test").ok());
  ASSERT_TRUE(write_top_view(dir / "top.png", *r, "test").ok());
  std::ifstream svg(dir / "top.svg");
  std::string text((std::istreambuf_iterator<char>(svg)), {});
  EXPECT_NE(text.find("<polyline"), std::string::npos);
  EXPECT_GT(std::filesystem::file_size(dir / "top.png"), 1000u);
  EXPECT_FALSE(write_top_view(dir / "top.txt", *r, "test").ok());
}

TEST(ErrorStats, MedianOfEvenAndOddCounts) {
  EXPECT_DOUBLE_EQ(compute_stats({3, 1, 2}).median, 2.0);
  EXPECT_DOUBLE_EQ(compute_stats({4, 1, 3, 2}).median, 2.5);
  EXPECT_DOUBLE_EQ(compute_stats({3, 4}).rmse, std::sqrt(12.5));
}

}  // namespace
}  // namespace aeroptam::eval
