#include <optional>
#include <random>

#include <gtest/gtest.h>

#include "aeroptam/tracking/pose_update.hpp"

namespace aeroptam::tracking {
namespace {

Camera test_camera() {
  return Camera::create(640, 480, RadTanParams{500, 500, 320, 240, -0.1, 0.02, 0.001, -0.001, 0}).value();
}

struct Scene {
  SE3 T_true;
  std::vector<PoseMeasurement> ms;
};

Scene make_scene(int n, double noise_px, double outlier_fraction, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> g(0.0, noise_px);
  const Camera cam = test_camera();
  Scene s;
  s.T_true = SE3(SO3::exp(Vec3(0.05, -0.1, 0.02)), Vec3(0.1, -0.05, 0.2));
  while (static_cast<int>(s.ms.size()) < n) {
    const Vec3 p_c(1.5 * u(rng), 1.0 * u(rng), 3.0 + u(rng));
    const auto uv = cam.project(p_c);
    if (!uv || !cam.in_image(*uv)) continue;
    PoseMeasurement m;
    m.p_w = s.T_true.inverse() * p_c;
    const int level = static_cast<int>(s.ms.size() % 4);
    m.sigma_px = static_cast<double>(1 << level);
    m.uv = *uv + Vec2(g(rng), g(rng)) * m.sigma_px;
    if (u(rng) * 0.5 + 0.5 < outlier_fraction) m.uv += Vec2(40 * u(rng) + 30, 40 * u(rng) - 30);
    s.ms.push_back(m);
  }
  return s;
}

double rot_err_deg(const SE3& a, const SE3& b) { return (a.so3().inverse() * b.so3()).log().norm() * 57.29577951; }

TEST(PoseUpdate, RecoversPerturbedPoseExactlyWithoutNoise) {
  const auto s = make_scene(200, 0.0, 0.0, 1);
  const SE3 init = SE3::exp((Vec6() << 0.03, -0.02, 0.05, 0.02, -0.03, 0.01).finished()) * s.T_true;
  const auto r = update_pose(test_camera(), init, s.ms, {});
  EXPECT_LT((r.T_c_w.translation() - s.T_true.translation()).norm(), 1e-6);
  EXPECT_LT(rot_err_deg(r.T_c_w, s.T_true), 1e-5);
  EXPECT_EQ(r.inliers, 200);
}

TEST(PoseUpdate, RejectsOutliersWithTukeyWeights) {
  const auto s = make_scene(300, 0.5, 0.25, 2);
  const SE3 init = SE3::exp((Vec6() << 0.02, 0.02, -0.03, -0.01, 0.02, 0.015).finished()) * s.T_true;
  const auto r = update_pose(test_camera(), init, s.ms, {});
  EXPECT_LT((r.T_c_w.translation() - s.T_true.translation()).norm(), 5e-3);
  EXPECT_LT(rot_err_deg(r.T_c_w, s.T_true), 0.1);
  // Most of the 25% gross outliers get zero weight.
  int zero = 0;
  for (double w : r.weights) zero += w == 0.0 ? 1 : 0;
  EXPECT_GT(zero, 50);
  // The robust scale stays at the inlier noise (normalised units, floor 1), not the outliers'.
  EXPECT_LE(r.sigma2, 2.0);
}

TEST(PoseUpdate, TooFewMeasurementsLeavePoseUnchanged) {
  auto s = make_scene(3, 0.0, 0.0, 3);
  const SE3 init;
  const auto r = update_pose(test_camera(), init, s.ms, {});
  EXPECT_EQ(r.inliers, 0);
  EXPECT_LT((r.T_c_w.matrix() - init.matrix()).norm(), 1e-15);
}

}  // namespace
}  // namespace aeroptam::tracking

namespace aeroptam::tracking {
namespace {
TEST(PoseUpdate, RandomMatchesAreNotInliers) {
  // Every measurement is a random pixel near its prediction (what a noise-only frame gives):
  // the robust scale grows with the errors, but the absolute gate leaves almost no inliers.
  auto s = make_scene(300, 0.0, 0.0, 4);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  for (auto& m : s.ms) m.uv += Vec2(u(rng), u(rng)) * m.sigma_px * 2.0;  // 20 pixels of the search level
  const auto r = update_pose(test_camera(), s.T_true, s.ms, {});
  EXPECT_LT(r.inliers, 60);
}

TEST(PoseUpdate, RollingShutterFormRecoversThePoseOfAMovingCamera) {
  // A camera moving by d per frame interval, its rows read out over 0.8 of the interval: row v is
  // seen from exp(tau(v) d) T_true, tau(v) = 0.8 (v - 239.5) / 480. The pixels are generated
  // exactly (the row found by fixed-point iteration); the global-shutter update cannot explain
  // them, the rolling-shutter form (first order in the motion) recovers the pose.
  const Camera cam = test_camera();
  const SE3 T_prev(SO3::exp(Vec3(0.02, 0.1, -0.03)), Vec3(-0.1, 0.05, 0.1));
  const Vec6 d = (Vec6() << 0.04, -0.01, 0.02, 0.01, -0.025, 0.005).finished();  // 4.6 cm, 1.6 deg
  const SE3 T_true = SE3::exp(d) * T_prev;
  const double readout_fraction = 0.8;
  auto tau = [&](double v) { return readout_fraction * (v - 239.5) / 480.0; };
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<PoseMeasurement> ms;
  while (ms.size() < 300) {
    const Vec3 p_w = T_true.inverse() * Vec3(1.5 * u(rng), 1.1 * u(rng), 3.0 + u(rng));
    std::optional<Vec2> uv = cam.project(T_true * p_w);
    for (int it = 0; it < 20 && uv; ++it) uv = cam.project(SE3::exp(tau(uv->y()) * d) * (T_true * p_w));
    if (!uv || !cam.in_image(*uv)) continue;
    ms.push_back({p_w, *uv, 1.0, tau(uv->y())});
  }
  const SE3 init = SE3::exp((Vec6() << 0.01, -0.01, 0.02, 0.01, -0.01, 0.005).finished()) * T_true;
  PoseUpdateConfig config;
  config.iterations = 20;
  const auto global = update_pose(cam, init, ms, config);
  const auto rolling = update_pose(cam, init, ms, config, &T_prev);
  const double global_err = (global.T_c_w.inverse().translation() - T_true.inverse().translation()).norm();
  const double rolling_err = (rolling.T_c_w.inverse().translation() - T_true.inverse().translation()).norm();
  EXPECT_LT(rolling_err, 5e-4);
  EXPECT_LT(rot_err_deg(rolling.T_c_w, T_true), 0.01);
  EXPECT_GT(global_err, 10 * rolling_err);
  EXPECT_LT(rolling.rms_inlier_px, 0.05);
  EXPECT_GT(global.rms_inlier_px, 10 * rolling.rms_inlier_px);
  // Without a previous pose (or with zero row times) the form is the global one.
  auto zero = ms;
  for (auto& m : zero) m.row_time = 0.0;
  const auto same = update_pose(cam, init, zero, config, &T_prev);
  EXPECT_LT((same.T_c_w.translation() - global.T_c_w.translation()).norm(), 1e-12);
}

// Exact pixels of a camera moving by d over a 1/30 s interval whose rows are read out over
// `readout_s` (0: a global shutter); row v is seen from exp(tau(v) d) T_true, tau(v) = readout_s
// (v - 239.5) / (480 dt). Each measurement's row_time is that of `assumed_s`.
struct RollingScene {
  SE3 T_prev, T_true;
  std::vector<PoseMeasurement> ms;
  std::vector<double> row_per_readout;  // tau(v) / readout
};

constexpr double kInterval = 1.0 / 30.0;

RollingScene make_rolling_scene(double readout_s, double assumed_s, const Vec6& d) {
  const Camera cam = test_camera();
  RollingScene s;
  s.T_prev = SE3(SO3::exp(Vec3(0.02, 0.1, -0.03)), Vec3(-0.1, 0.05, 0.1));
  s.T_true = SE3::exp(d) * s.T_prev;
  auto per_readout = [](double v) { return (v - 239.5) / (480.0 * kInterval); };
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  while (s.ms.size() < 300) {
    const Vec3 p_w = s.T_true.inverse() * Vec3(1.5 * u(rng), 1.1 * u(rng), 3.0 + u(rng));
    std::optional<Vec2> uv = cam.project(s.T_true * p_w);
    for (int it = 0; it < 20 && uv; ++it) uv = cam.project(SE3::exp(readout_s * per_readout(uv->y()) * d) * (s.T_true * p_w));
    if (!uv || !cam.in_image(*uv)) continue;
    s.ms.push_back({p_w, *uv, 1.0, assumed_s * per_readout(uv->y())});
    s.row_per_readout.push_back(per_readout(uv->y()));
  }
  return s;
}

ReadoutObservation observe(const RollingScene& s, double assumed_s) {
  const Camera cam = test_camera();
  PoseUpdateConfig config;
  config.iterations = 20;
  const auto upd = update_pose(cam, s.T_true, s.ms, config, assumed_s > 0 ? &s.T_prev : nullptr);
  return readout_observation(cam, upd.T_c_w, s.T_prev, s.ms, upd.weights, s.row_per_readout, assumed_s);
}

TEST(PoseUpdate, ReadoutObservationRecoversTheReadoutTimeOfAMovingCamera) {
  const Vec6 d = (Vec6() << 0.04, -0.01, 0.02, 0.01, -0.025, 0.005).finished();  // 4.6 cm, 1.6 deg per frame
  const double readout = 0.8 * kInterval;
  // Tracked with a global shutter (readout 0) the residuals still tell the readout; from its own
  // value the estimate stays there (the fixed point the tracker's fusion converges to).
  const auto from_zero = observe(make_rolling_scene(readout, 0.0, d), 0.0);
  ASSERT_GT(from_zero.information, 0.0);
  EXPECT_NEAR(from_zero.estimate, readout, 0.1 * readout);
  const auto from_true = observe(make_rolling_scene(readout, readout, d), readout);
  EXPECT_NEAR(from_true.estimate, readout, 0.02 * readout);
  const auto from_half = observe(make_rolling_scene(readout, 0.5 * readout, d), 0.5 * readout);
  EXPECT_NEAR(from_half.estimate, readout, 0.05 * readout);
  // A global-shutter camera: about zero, whatever the starting value.
  EXPECT_NEAR(observe(make_rolling_scene(0.0, 0.0, d), 0.0).estimate, 0.0, 0.02 * readout);
  EXPECT_NEAR(observe(make_rolling_scene(0.0, readout, d), readout).estimate, 0.0, 0.05 * readout);
  // Without motion the rows are all seen from one pose: nothing to tell.
  const auto still = observe(make_rolling_scene(readout, 0.0, Vec6::Zero()), 0.0);
  EXPECT_EQ(still.information, 0.0);
  EXPECT_EQ(still.estimate, 0.0);
  // Faster motion, more information.
  EXPECT_GT(observe(make_rolling_scene(readout, 0.0, 2.0 * d), 0.0).information, 3.0 * from_zero.information);
}

TEST(PoseUpdate, ReadoutEstimatorFusesByInformationClampsAndIgnoresWildFrames) {
  ReadoutEstimator e(0.0, 1.0);
  e.add({0.010, 1.0}, kInterval);
  EXPECT_NEAR(e.readout(), 0.005, 1e-12);  // half prior, half observation
  e.add({0.020, 2.0}, kInterval);
  EXPECT_NEAR(e.readout(), (0.010 + 0.040) / 4.0, 1e-12);
  EXPECT_EQ(e.observations(), 2);
  // More than one frame interval from the estimate: a wrong pose, ignored.
  e.add({0.5, 100.0}, kInterval);
  EXPECT_EQ(e.observations(), 2);
  // No information, or no interval: nothing.
  e.add({0.02, 0.0}, kInterval);
  e.add({0.02, 1.0}, 0.0);
  EXPECT_EQ(e.observations(), 2);
  // Clamped to [0, the shortest interval]: a readout longer than the frame period is impossible.
  ReadoutEstimator f(0.0, 0.0);
  f.add({-0.004, 5.0}, kInterval);
  EXPECT_EQ(f.readout(), 0.0);
  ReadoutEstimator g(0.03, 1.0);
  g.add({0.045, 10.0}, kInterval);
  EXPECT_DOUBLE_EQ(g.readout(), kInterval);
}

}  // namespace
}  // namespace aeroptam::tracking

namespace aeroptam::tracking {
namespace {
// A turn on the spot, as the mapper sees it: 60 points triangulated from a source camera, 25 of
// them from a short baseline with their depths 30 % off along the source camera's rays. The
// current camera is 0.3 m to the side of the source, so the wrong depths move their projections
// by up to ~20 px along the lines their depths project to (each point in the frame measured where
// the true point is). With their depth uncertainty (depth_axis_w) the pose update leaves those
// lines to the precise points.
struct TurnScene {
  SE3 T_true;                          // current camera
  std::vector<PoseMeasurement> ms;     // with wrong depths, no axes
  std::vector<Vec3> axes;              // depth axis per measurement (zero for the precise ones)
};

TurnScene make_turn_scene(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Camera cam = test_camera();
  TurnScene s;
  const SE3 T_src_w;  // the source keyframe's camera is the world frame
  s.T_true = SE3(SO3::exp(Vec3(0.0, 0.15, 0.0)), Vec3(-0.3, 0.0, 0.0));
  while (s.ms.size() < 60) {
    const Vec3 p_w(1.5 * u(rng), 1.0 * u(rng), 3.0 + u(rng));
    const auto uv = cam.project(s.T_true * p_w);
    if (!uv || !cam.in_image(*uv) || !cam.project(T_src_w * p_w)) continue;
    const bool uncertain = s.ms.size() % 12 < 5;  // 25 of 60
    PoseMeasurement m;
    m.uv = *uv;
    m.p_w = uncertain ? Vec3(p_w * (s.ms.size() % 2 == 0 ? 1.3 : 0.75)) : p_w;  // along the source ray
    s.ms.push_back(m);
    s.axes.push_back(uncertain ? Vec3(p_w.normalized() * (0.3 * p_w.norm())) : Vec3::Zero());
  }
  return s;
}

TEST(PoseUpdate, ADepthAxisKeepsPointsWithWrongDepthsFromPullingThePosition) {
  for (unsigned seed : {1u, 2u, 3u}) {
    TurnScene s = make_turn_scene(seed);
    const SE3 init = SE3::exp((Vec6() << 0.02, -0.01, 0.02, 0.01, -0.01, 0.005).finished()) * s.T_true;
    PoseUpdateConfig cfg;
    cfg.inlier_max_error = 1e9;  // keep every measurement in the final count
    const auto without = update_pose(test_camera(), init, s.ms, cfg);
    for (size_t i = 0; i < s.ms.size(); ++i) s.ms[i].depth_axis_w = s.axes[i];
    const auto with = update_pose(test_camera(), init, s.ms, cfg);
    const double err_without = (without.T_c_w.inverse().translation() - s.T_true.inverse().translation()).norm();
    const double err_with = (with.T_c_w.inverse().translation() - s.T_true.inverse().translation()).norm();
    // Measured: 13-17 cm without the axes, 2-3 mm with them.
    EXPECT_GT(err_without, 0.05) << "seed " << seed;
    EXPECT_LT(err_with, 0.01) << "seed " << seed;
    EXPECT_LT(rot_err_deg(with.T_c_w, s.T_true), 0.1) << "seed " << seed;
    // Whitened errors: the uncertain points' errors along their depth lines count for little, so
    // they are not outliers of the pose with the axes.
    int uncertain_inliers = 0;
    for (size_t i = 0; i < s.ms.size(); ++i)
      if (!s.axes[i].isZero() && with.weights[i] > 0) ++uncertain_inliers;
    EXPECT_GE(uncertain_inliers, 20) << "seed " << seed;
  }
}

TEST(PoseUpdate, AZeroDepthAxisChangesNothing) {
  const auto s = make_scene(150, 0.5, 0.1, 7);
  auto with_axes = s.ms;
  for (auto& m : with_axes) m.depth_axis_w = Vec3::Zero();
  const SE3 init = SE3::exp((Vec6() << 0.02, 0.01, -0.02, 0.01, 0.01, -0.01).finished()) * s.T_true;
  const auto a = update_pose(test_camera(), init, s.ms, {});
  const auto b = update_pose(test_camera(), init, with_axes, {});
  EXPECT_EQ((a.T_c_w.matrix() - b.T_c_w.matrix()).norm(), 0.0);
  EXPECT_EQ(a.inliers, b.inliers);
}
}  // namespace
}  // namespace aeroptam::tracking
