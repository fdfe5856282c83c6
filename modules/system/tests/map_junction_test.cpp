// Joining a new map to the old one: the similarity recovered from what both maps know.
#include <gtest/gtest.h>

#include "aeroptam/system/map_junction.hpp"

namespace aeroptam::system {
namespace {
constexpr double kPi = 3.14159265358979323846;

// A camera flying along world x at 0.5 m/s, looking along x (camera z), scene 2 m away. The old
// map is the world in metres; the new map's frame is its first keyframe's camera at t0 with its
// unit `unit` metres (so new-map coordinates = camera-frame metres / unit).
struct Scene {
  double speed = 0.5, depth = 2.0, unit = 0.25;
  double t_last = 10.0, t0 = 11.0, t1 = 11.4;
  SO3 R_w_c() const { return SO3::exp(Vec3(0, 0.5 * kPi, 0)); }  // camera z -> world x
  SE3 T_w_c(double t) const { return SE3(R_w_c(), Vec3(speed * t, 0, 1)); }
};

TEST(MapJunction, AfterATurnTheUnitComesFromTheSpeedsAndThePositionFromTheVelocity) {
  const Scene sc;
  OldMapEnd end{sc.T_w_c(sc.t_last), sc.t_last, sc.depth, Vec3(sc.speed, 0, 0), std::nullopt, {}};
  // The camera turned 50 degrees about its y axis while lost, flying on at the same velocity.
  const SO3 R_c0_clast = SO3::exp(Vec3(0, 50.0 * kPi / 180.0, 0));
  const SO3 R_w_c0 = end.T_w_c.so3() * R_c0_clast.inverse();
  auto T_w_c_turned = [&](double t) { return SE3(R_w_c0, sc.T_w_c(t).translation()); };
  const SE3 T_w_c0 = T_w_c_turned(sc.t0);
  auto in_new = [&](const SE3& T_w_c) {  // camera pose in the new map's frame and unit
    const SE3 T_c0_c = T_w_c0.inverse() * T_w_c;
    return SE3(T_c0_c.so3(), T_c0_c.translation() / sc.unit);
  };
  NewMapStart start;
  start.T_c0_w = in_new(T_w_c0).inverse();
  start.T_c1_w = in_new(T_w_c_turned(sc.t1)).inverse();
  start.t0 = sc.t0;
  start.t1 = sc.t1;
  start.depth0 = 0.5 * sc.depth / sc.unit;  // another scene after the turn: the depths must not be used
  start.R_c0_clast = R_c0_clast;
  const Sim3 S = join_new_map(end, start);
  EXPECT_NEAR(S.scale(), sc.unit, 1e-9);
  // A point 2 m ahead of the first keyframe's camera lands where it is in the world.
  const Vec3 p_c0(0, 0, sc.depth);
  EXPECT_LT((S * (p_c0 / sc.unit) - T_w_c0 * p_c0).norm(), 1e-9);
  EXPECT_LT((S.transform_pose(in_new(T_w_c_turned(12.0))).translation() - sc.T_w_c(12.0).translation()).norm(), 1e-9);
}

TEST(MapJunction, AfterBrakingIntoAHoverTheUnitComesFromTheDepths) {
  // Braking into a hover when the map was lost: the new map is built while hovering, its first
  // baseline is a slow drift (speed over depth 8x lower), so the speed ratio would be far off.
  const Scene sc;
  OldMapEnd end{sc.T_w_c(sc.t_last), sc.t_last, sc.depth, Vec3(sc.speed, 0, 0), std::nullopt, {}};
  NewMapStart start;
  start.T_c0_w = SE3();
  start.T_c1_w = SE3(SO3(), Vec3(0.1, 0, 0));  // 0.1 new units in 0.4 s: no relation to 0.5 m/s
  start.t0 = sc.t0;
  start.t1 = sc.t1;
  start.depth0 = sc.depth / sc.unit;
  EXPECT_NEAR(join_new_map(end, start).scale(), sc.unit, 1e-9);
}

TEST(MapJunction, AStillCameraGivesTheUnitFromTheDepthsAndKeepsTheRotationSeen) {
  const Scene sc;
  OldMapEnd end{sc.T_w_c(sc.t_last), sc.t_last, sc.depth, Vec3::Zero(), std::nullopt, {}};
  // The camera turned 40 degrees about its y axis while lost, without moving.
  const SO3 R_c0_clast = SO3::exp(Vec3(0, 40.0 * kPi / 180.0, 0));
  const SE3 T_w_c0(end.T_w_c.so3() * R_c0_clast.inverse(), end.T_w_c.translation());
  NewMapStart start;
  start.T_c0_w = SE3();
  start.T_c1_w = SE3(SO3(), Vec3(0.1, 0, 0));  // the new map's baseline: not a speed, the camera is still
  start.t0 = sc.t0;
  start.t1 = sc.t1;
  start.depth0 = sc.depth / sc.unit;
  start.R_c0_clast = R_c0_clast;
  const Sim3 S = join_new_map(end, start);
  EXPECT_NEAR(S.scale(), sc.unit, 1e-9);
  const Vec3 p_c0(0.3, -0.2, sc.depth);
  EXPECT_LT((S * (p_c0 / sc.unit) - T_w_c0 * p_c0).norm(), 1e-9);
  // Without a velocity (a single tracked frame before the loss) the depths are used too.
  end.velocity_w.reset();
  EXPECT_NEAR(join_new_map(end, start).scale(), sc.unit, 1e-9);
}

TEST(MapJunction, CoastingKeepsTheVelocityOrBrakesToAStop) {
  EXPECT_LT((coast(Vec3(1, 0, 0), std::nullopt, 2.0) - Vec3(2, 0, 0)).norm(), 1e-12);
  // Accelerating: never extrapolated.
  EXPECT_LT((coast(Vec3(1, 0, 0), Vec3(3, 0, 0), 2.0) - Vec3(2, 0, 0)).norm(), 1e-12);
  // 1 m/s braking at 2 m/s^2 stops after 0.5 s and 0.25 m.
  EXPECT_LT((coast(Vec3(1, 0, 0), Vec3(-2, 0, 0), 2.0) - Vec3(0.25, 0, 0)).norm(), 1e-12);
  EXPECT_LT((coast(Vec3(1, 0, 0), Vec3(-2, 0, 0), 0.25) - Vec3(0.1875, 0, 0)).norm(), 1e-12);
}

TEST(MapJunction, TheThumbnailRotationIsIgnoredWhenTheTranslationDominated) {
  // 2 m/s towards a wall 0.5 m away for a second: the thumbnails' motion is parallax.
  OldMapEnd end{SE3(), 0.0, 0.5, Vec3(0, 0, 2.0), std::nullopt, {}};
  NewMapStart start;
  start.t0 = 1.0;
  start.t1 = 1.5;
  start.T_c1_w = SE3(SO3(), Vec3(0, 0, -0.1));
  start.depth0 = 0.5;
  start.R_c0_clast = SO3::exp(Vec3(0, 0.8, 0));
  const Sim3 S = join_new_map(end, start);
  EXPECT_LT(S.so3().log().norm(), 1e-12);
  // Slow enough, the same chain is used.
  end.velocity_w = Vec3(0, 0, 0.2);
  EXPECT_NEAR(join_new_map(end, start).so3().log().norm(), 0.8, 1e-9);
}

TEST(MapJunction, AfterATurnOnTheSpotTheUnitComesFromTheOldSceneInTheNewView) {
  // The meeting room's turn to the desks: hovering, the camera looked down the room (3 m) and
  // turned 90 degrees to face a desk 0.8 m away, which the old map saw from the side. Neither the
  // speeds (a hover) nor the depths of the two views (3 m against 0.8 m) give the unit; the old
  // map's points in the new view do.
  const double unit = 0.25;
  OldMapEnd end{SE3(), 10.0, 3.0, Vec3::Zero(), std::nullopt, {}};
  for (int i = 0; i < 30; ++i) {
    end.points_w.push_back(Vec3(0.1 * (i % 6) - 0.25, 0.1 * (i / 6) - 0.2, 3.0));  // down the room
    end.points_w.push_back(Vec3(0.8, 0.1 * (i / 6) - 0.2, 0.1 * (i % 6) - 0.25));  // the desk, to the right
  }
  const SO3 R_c0_clast = SO3::exp(Vec3(0, -0.5 * kPi, 0));  // camera z -> old camera x
  NewMapStart start;
  start.T_c1_w = SE3(SO3(), Vec3(-0.1, 0, 0));
  start.t0 = 11.0;
  start.t1 = 11.5;
  start.depth0 = 0.8 / unit;
  start.R_c0_clast = R_c0_clast;
  const Sim3 S = join_new_map(end, start);
  EXPECT_NEAR(S.scale(), unit, 1e-9);
  EXPECT_LT((S * Vec3(0, 0, 0.8 / unit) - Vec3(0.8, 0, 0)).norm(), 1e-9);
  // Too few old points in the view: the depths of the two views (off by 3 / 0.8).
  end.points_w.resize(20);
  EXPECT_NEAR(join_new_map(end, start).scale(), 3.0 / (0.8 / unit), 1e-9);
}

}  // namespace
}  // namespace aeroptam::system
