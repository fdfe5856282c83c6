// Vertical, speed window, levelled body frame, scale.
#include "aeroptam/perception/motion.hpp"

#include <gtest/gtest.h>

#include <random>

#include "scenes.hpp"

namespace aeroptam::perception {
namespace {

using testing_scenes::box_points;
using testing_scenes::camera_looking_along_x;
constexpr double kPi = 3.14159265358979323846;

TEST(SpeedEstimator, ConstantVelocityIsExactAndVerticalIsRemoved) {
  SpeedEstimator s;
  const Vec3 v(0.3, -0.4, 0.25);
  for (int i = 0; i < 60; ++i) s.add(i / 30.0, Vec3(1, 2, 3) + v * (i / 30.0));
  EXPECT_LT((s.velocity() - v).norm(), 1e-9);
  EXPECT_NEAR(s.horizontal_speed(Vec3::UnitZ()), 0.5, 1e-9);
  EXPECT_NEAR(s.horizontal_speed(Vec3::UnitX()), std::hypot(0.4, 0.25), 1e-9);
  // 1 s window at 30 Hz holds 31 samples (t - 1 <= t_i <= t).
  EXPECT_EQ(s.samples(), 31u);
}

TEST(SpeedEstimator, WindowForgetsOldMotionAndGapsRestart) {
  SpeedEstimator s;  // 1 s window
  double t = 0.0;
  Vec3 p = Vec3::Zero();
  for (int i = 0; i < 30; ++i, t += 0.1) {
    s.add(t, p);
    p += Vec3(0.1, 0, 0);  // 1 unit/s along x
  }
  EXPECT_NEAR(s.velocity().x(), 1.0, 1e-9);
  for (int i = 0; i < 11; ++i, t += 0.1) {
    s.add(t, p);
    p += Vec3(0, 0.05, 0);  // then 0.5 unit/s along y
  }
  // After a full window of the new motion the old one is forgotten.
  EXPECT_NEAR(s.velocity().x(), 0.0, 1e-9);
  EXPECT_NEAR(s.velocity().y(), 0.5, 1e-9);
  // A gap longer than max_gap_s (0.5 s) restarts: one sample, no speed.
  s.add(t + 2.0, p);
  EXPECT_EQ(s.samples(), 1u);
  EXPECT_FALSE(s.valid());
  EXPECT_EQ(s.velocity(), Vec3::Zero());
  // Time going backwards restarts too.
  s.add(t + 2.1, p + Vec3(0.1, 0, 0));
  EXPECT_TRUE(s.valid());
  s.add(t, p);
  EXPECT_EQ(s.samples(), 1u);
}

TEST(SpeedEstimator, LeastSquaresAveragesJitter) {
  SpeedEstimator s;
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0.0, 0.002);
  for (int i = 0; i <= 30; ++i) s.add(i / 30.0, Vec3(0.6 * i / 30.0 + g(rng), g(rng), g(rng)));
  EXPECT_NEAR(s.velocity().x(), 0.6, 0.01);
}

TEST(VerticalEstimator, FirstCameraAttitudeGivesUp) {
  VerticalEstimator v;
  PerceptionInput in;
  in.T_w_c = camera_looking_along_x(Vec3(0, 0, 1));
  EXPECT_LT((v.update(in) - Vec3::UnitZ()).norm(), 1e-12);
  // Later attitudes do not change it (the first camera is the reference).
  in.T_w_c = SE3(SO3::exp(Vec3(0.3, 0.2, 0.1)), Vec3::Zero());
  EXPECT_LT((v.update(in) - Vec3::UnitZ()).norm(), 1e-12);
  EXPECT_EQ(v.last_source(), VerticalSource::kFirstCamera);
  // Identity first camera (the SLAM world is the first camera frame): up = -y.
  VerticalEstimator w;
  EXPECT_LT((w.update(PerceptionInput{}) - Vec3(0, -1, 0)).norm(), 1e-12);
}

TEST(VerticalEstimator, GivenAndInputSources) {
  VerticalConfig c;
  c.source = VerticalSource::kGiven;
  c.up_w = Vec3(0, 0, 2);
  EXPECT_EQ(VerticalEstimator(c).update(PerceptionInput{}), Vec3::UnitZ());
  c.source = VerticalSource::kInput;
  VerticalEstimator v(c);
  PerceptionInput in;
  EXPECT_LT((v.update(in) - Vec3(0, -1, 0)).norm(), 1e-12);  // no input: first camera
  EXPECT_EQ(v.last_source(), VerticalSource::kFirstCamera);
  in.up_w = Vec3(1, 0, 0);
  EXPECT_EQ(v.update(in), Vec3::UnitX());
  EXPECT_EQ(v.last_source(), VerticalSource::kInput);
}

TEST(VerticalEstimator, DominantPlaneIsUsedOnlyWhenItIsTheFloor) {
  // Floor at z = 0 tilted slightly about x (0.1 rad), camera 1 unit above, first camera level.
  const SO3 tilt = SO3::exp(Vec3(0.1, 0, 0));
  std::vector<Vec3> pts;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int i = 0; i < 800; ++i) pts.push_back(tilt * Vec3(u(rng), u(rng), 0.0));
  box_points(Vec3(2, 0, 1.0), Vec3(0.3, 0.3, 0.4), 200, 5, pts);  // a table top, clear of the floor
  VerticalConfig c;
  c.source = VerticalSource::kDominantPlane;
  VerticalEstimator v(c);
  PerceptionInput in;
  in.points_w = pts;
  in.T_w_c = camera_looking_along_x(Vec3(0, 0, 1));
  const Vec3 up = v.update(in);
  EXPECT_EQ(v.last_source(), VerticalSource::kDominantPlane);
  EXPECT_LT((up - tilt * Vec3::UnitZ()).norm(), 1e-3);
  // A wall (plane normal horizontal) is not a floor: fall back to the first camera.
  std::vector<Vec3> wall;
  for (int i = 0; i < 800; ++i) wall.emplace_back(3.0, u(rng), u(rng));
  VerticalEstimator w(c);
  in.points_w = wall;
  EXPECT_LT((w.update(in) - Vec3::UnitZ()).norm(), 1e-12);
  EXPECT_EQ(w.last_source(), VerticalSource::kFirstCamera);
}

TEST(BodyFrame, LevelledFrdAndBearingSigns) {
  // Camera looking along world +x, pitched down by 20 degrees: the levelled frame ignores pitch.
  const SE3 T = camera_looking_along_x(Vec3(0, 0, 1));
  const SE3 pitched(T.so3() * SO3::exp(Vec3(-20.0 * kPi / 180.0, 0, 0)), T.translation());
  for (const SE3& pose : {T, pitched}) {
    const BodyFrame b = level_body_frame(pose, Vec3::UnitZ(), Vec3(0, 0, 1));
    EXPECT_LT((b.R_w_b.col(0) - Vec3::UnitX()).norm(), 1e-12);   // forward = world x
    EXPECT_LT((b.R_w_b.col(1) - Vec3(0, -1, 0)).norm(), 1e-12);  // right = world -y
    EXPECT_LT((b.R_w_b.col(2) - Vec3(0, 0, -1)).norm(), 1e-12);  // down
    // A point ahead and to the right, above the camera: azimuth +45 deg, elevation > 0.
    const Vec3 p_b = b.to_body(Vec3(2, -2, 1.5));
    EXPECT_NEAR(azimuth_of(p_b), kPi / 4, 1e-12);
    EXPECT_NEAR(elevation_of(p_b), std::atan2(0.5, std::sqrt(8.0)), 1e-12);
    EXPECT_NEAR(azimuth_of(b.to_body(Vec3(2, 2, 1))), -kPi / 4, 1e-12);  // left: negative
  }
  // A camera looking straight down uses the image-up direction as forward.
  Mat3 R;
  R.col(0) = Vec3(0, -1, 0);
  R.col(1) = Vec3(-1, 0, 0);
  R.col(2) = Vec3(0, 0, -1);
  const BodyFrame down = level_body_frame(SE3(SO3::from_matrix(R), Vec3::Zero()), Vec3::UnitZ(), Vec3(0, 0, 1));
  EXPECT_LT((down.R_w_b.col(0) - Vec3::UnitX()).norm(), 1e-12);
}

TEST(ScaleEstimator, FixedExternalSpeedAndHeight) {
  ScaleConfig c;
  c.metres_per_map_unit = 0.25;
  EXPECT_EQ(ScaleEstimator(c).metres_per_map_unit(), 0.25);
  EXPECT_DOUBLE_EQ(scale_from_baseline(0.1, 0.5), 0.2);

  ScaleEstimator s{ScaleConfig{}};
  PerceptionInput in;
  in.external_horizontal_speed_mps = 1.0;  // 1 m/s while the map says 2 mu/s: 0.5 m per mu
  for (int i = 0; i < 10; ++i) s.update(in, 0.04, 2.0, 0.0);
  EXPECT_FALSE(s.metres_per_map_unit());  // 0.4 m travelled: below min_travel_m = 0.5
  for (int i = 0; i < 3; ++i) s.update(in, 0.04, 2.0, 0.0);
  ASSERT_TRUE(s.metres_per_map_unit());
  EXPECT_NEAR(*s.metres_per_map_unit(), 0.5, 1e-12);

  ScaleEstimator h{ScaleConfig{}};
  PerceptionInput hin;
  for (int i = 0; i <= 20; ++i) {
    hin.external_height_m = 1.0 + 0.05 * (i % 10);
    h.update(hin, 0.05, 0.0, 4.0 * (1.0 + 0.05 * (i % 10)));  // 4 mu per metre
  }
  ASSERT_TRUE(h.metres_per_map_unit());
  EXPECT_NEAR(*h.metres_per_map_unit(), 0.25, 1e-12);
}

}  // namespace
}  // namespace aeroptam::perception
