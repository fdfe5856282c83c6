// Stable obstacle ids.
#include "aeroptam/perception/tracker.hpp"

#include <gtest/gtest.h>

#include <random>

#include "aeroptam/perception/perception.hpp"
#include "scenes.hpp"

namespace aeroptam::perception {
namespace {

Obstacle blob(const Vec3& c, double half) {
  Obstacle o;
  o.centre_w = c;
  o.box_min_w = c - Vec3::Constant(half);
  o.box_max_w = c + Vec3::Constant(half);
  o.point_count = 20;
  return o;
}

TEST(ObstacleTracker, KeepsIdsThroughSmallMotionAndReordering) {
  ObstacleTracker tr;
  std::vector<Obstacle> f0 = {blob({0, 0, 0}, 0.5), blob({5, 0, 0}, 0.5), blob({0, 5, 0}, 0.5)};
  tr.update(f0);
  EXPECT_EQ(f0[0].id, 0);
  EXPECT_EQ(f0[1].id, 1);
  EXPECT_EQ(f0[2].id, 2);
  // Next frame: reordered, each moved by 0.3 (< gate = half diagonal 0.87).
  std::vector<Obstacle> f1 = {blob({0.3, 5, 0}, 0.5), blob({0, 0.3, 0}, 0.5), blob({5.3, 0, 0}, 0.5)};
  tr.update(f1);
  EXPECT_EQ(f1[0].id, 2);
  EXPECT_EQ(f1[1].id, 0);
  EXPECT_EQ(f1[2].id, 1);
  // A jump beyond the gate is a new obstacle; ids are never reused.
  std::vector<Obstacle> f2 = {blob({0, 0.3, 0}, 0.5), blob({9, 0, 0}, 0.5)};
  tr.update(f2);
  EXPECT_EQ(f2[0].id, 0);
  EXPECT_EQ(f2[1].id, 3);
}

TEST(ObstacleTracker, ClosestPairWinsAndTracksExpire) {
  TrackerConfig c;
  c.max_missed_frames = 2;
  ObstacleTracker tr(c);
  std::vector<Obstacle> f0 = {blob({0, 0, 0}, 1.0)};
  tr.update(f0);
  // Two candidates within the gate: the closer one takes the id.
  std::vector<Obstacle> f1 = {blob({0.8, 0, 0}, 1.0), blob({0.2, 0, 0}, 1.0)};
  tr.update(f1);
  EXPECT_EQ(f1[1].id, 0);
  EXPECT_EQ(f1[0].id, 1);
  // Unseen for 1 and 2 frames: still alive; for 3: dropped, so a return gets a new id.
  std::vector<Obstacle> none;
  tr.update(none);
  tr.update(none);
  EXPECT_EQ(tr.track_count(), 2u);
  std::vector<Obstacle> back = {blob({0.2, 0, 0}, 1.0)};
  tr.update(back);
  EXPECT_EQ(back[0].id, 0);  // 2 missed frames: still matched
  tr.update(none);
  tr.update(none);
  tr.update(none);
  EXPECT_EQ(tr.track_count(), 0u);
  std::vector<Obstacle> again = {blob({0.2, 0, 0}, 1.0)};
  tr.update(again);
  EXPECT_EQ(again[0].id, 2);
}

TEST(ObstacleTracker, IdsStableThroughThePipelineWithJitteringMap) {
  std::vector<Vec3> base;
  for (int b = 0; b < 3; ++b)
    testing_scenes::box_points(Vec3(8, -4.0 + 4.0 * b, 1), Vec3(0.4, 0.4, 0.6), 150, 20u + b, base);
  PerceptionConfig cfg;  // K-means, k = 450 / 50 = 9, warm start
  Perception perception(cfg);
  std::mt19937 rng(2);
  std::normal_distribution<double> g(0.0, 0.003);
  std::vector<int> first_ids;
  for (int i = 0; i < 60; ++i) {
    std::vector<Vec3> pts = base;
    for (auto& p : pts) p += Vec3(g(rng), g(rng), g(rng));
    PerceptionInput in;
    in.t = i / 30.0;
    in.frame_index = i;
    in.points_w = pts;
    in.T_w_c = testing_scenes::camera_looking_along_x(Vec3(0.05 * i, 0, 1));
    const PerceptionFrame f = perception.process(in);
    std::vector<int> ids;
    for (const auto& o : f.obstacles) ids.push_back(o.id);
    std::sort(ids.begin(), ids.end());
    if (i == 0) {
      first_ids = ids;
      EXPECT_EQ(ids.size(), 9u);
    } else {
      EXPECT_EQ(ids, first_ids) << "frame " << i;
    }
  }
}

}  // namespace
}  // namespace aeroptam::perception
