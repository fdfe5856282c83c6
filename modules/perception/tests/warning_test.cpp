// The warning rule on scripted scenes (approach, retreat, pass-by, stop), through the whole
// pipeline, and the hysteresis details on the engine alone.
#include "aeroptam/perception/warning.hpp"

#include <gtest/gtest.h>

#include <functional>

#include "aeroptam/perception/perception.hpp"
#include "scenes.hpp"

namespace aeroptam::perception {
namespace {

using testing_scenes::box_points;
using testing_scenes::camera_looking_along_x;

constexpr double kFps = 30.0;

struct Flight {
  std::vector<PerceptionFrame> frames;
  std::vector<WarningEvent> events;
  std::vector<Vec3> camera;
};

// One box of points at `centre`; the camera (looking along +x, z up) follows position(t).
// The paper's rule (000_c343fcac66caaa4b.txt III.B): distance to the cluster centre, every
// direction. The defaults (nearest point, corridor) are tested against it below.
WarningConfig paper_warning() {
  WarningConfig w;
  w.distance = DistanceMode::kCentre;
  w.corridor = false;
  return w;
}
PerceptionConfig paper() {
  PerceptionConfig c;
  c.warning = paper_warning();
  return c;
}

Flight fly(PerceptionConfig cfg, const Vec3& centre, int frames, const std::function<Vec3(double)>& position,
           std::vector<Vec3>* points_out = nullptr, bool precise_tracking = true,
           const std::vector<Vec3>& stray = {}) {
  std::vector<Vec3> pts;
  box_points(centre, Vec3(0.3, 0.3, 0.4), 200, 1, pts);
  pts.insert(pts.end(), stray.begin(), stray.end());
  if (points_out) *points_out = pts;
  cfg.detector.kmeans.k_choice = KChoice::kFixed;  // one cluster = the box
  cfg.detector.kmeans.k_fixed = 1;
  Perception perception(cfg);
  Flight run;
  for (int i = 0; i < frames; ++i) {
    PerceptionInput in;
    in.t = i / kFps;
    in.frame_index = i;
    in.points_w = pts;
    in.T_w_c = camera_looking_along_x(position(in.t));
    in.precise_tracking = precise_tracking;
    run.camera.push_back(position(in.t));
    run.frames.push_back(perception.process(in));
    for (const auto& e : run.frames.back().events) run.events.push_back(e);
  }
  return run;
}

Vec3 mean(const std::vector<Vec3>& pts) {
  Vec3 s = Vec3::Zero();
  for (const auto& p : pts) s += p;
  return s / static_cast<double>(pts.size());
}

TEST(WarningScene, ApproachStartsExactlyWhenDistanceDropsBelowThreeTimesSpeed) {
  const Vec3 box(10, 0, 1);
  std::vector<Vec3> pts;
  const double v = 1.0;
  const Flight run = fly(
      paper(), box, 300, [&](double t) { return Vec3(v * t, 0, 1); }, &pts);
  const Vec3 c = mean(pts);
  // The expected frame from the rule itself: first frame (with a speed) where d < 3 v.
  int expected = -1;
  for (int i = 1; i < 300 && expected < 0; ++i)
    if ((c - run.camera[static_cast<size_t>(i)]).norm() < 3.0 * v) expected = i;
  ASSERT_GT(expected, 0);
  ASSERT_FALSE(run.events.empty());
  const WarningEvent& start = run.events.front();
  EXPECT_EQ(start.kind, WarningEvent::Kind::kStart);
  EXPECT_EQ(start.frame, expected);
  EXPECT_NEAR(start.speed, v, 1e-9);
  EXPECT_NEAR(start.warning_thresh, 3.0, 1e-9);
  EXPECT_LT(start.distance_centre, 3.0);
  EXPECT_GT(start.distance_centre, 3.0 - v / kFps - 1e-9);
  EXPECT_LT(start.distance_nearest, start.distance_centre);
  // Head-on: the predicted TTC (lead time) is about 3 s.
  EXPECT_NEAR(start.lead_time, start.distance_centre, 1e-3);
  EXPECT_GT(start.lead_time, 2.9);
  // Frames before: no warning; at and after: active while approaching.
  for (int i = 0; i < expected; ++i) EXPECT_TRUE(run.frames[static_cast<size_t>(i)].active_warnings.empty()) << i;
  EXPECT_EQ(run.frames[static_cast<size_t>(expected)].active_warnings.size(), 1u);
  EXPECT_TRUE(run.frames[static_cast<size_t>(expected)].obstacles[0].warning);
}

TEST(WarningScene, RetreatEndsPerTheHysteresisRule) {
  const Vec3 box(10, 0, 1);
  std::vector<Vec3> pts;
  const double v = 1.0;
  const Flight run = fly(
      paper(), box, 150, [&](double t) { return Vec3(8.5 - v * t, 0, 1); }, &pts);
  const Vec3 c = mean(pts);
  // Frame 0 has no speed; frame 1 (d ~ 1.5 < 3) starts: the paper's rule ignores the direction.
  ASSERT_EQ(run.events.size(), 2u);
  EXPECT_EQ(run.events[0].kind, WarningEvent::Kind::kStart);
  EXPECT_EQ(run.events[0].frame, 1);
  EXPECT_TRUE(std::isinf(run.events[0].lead_time));  // not closing
  // End: d > (3 + 0.5) v on clear_frames = 3 consecutive frames.
  int first_clear = -1;
  for (int i = 1; i < 150 && first_clear < 0; ++i)
    if ((c - run.camera[static_cast<size_t>(i)]).norm() > 3.5 * v) first_clear = i;
  ASSERT_GT(first_clear, 0);
  EXPECT_EQ(run.events[1].kind, WarningEvent::Kind::kEnd);
  EXPECT_EQ(run.events[1].frame, first_clear + 2);
  EXPECT_EQ(run.events[1].reason, "clear");
  EXPECT_EQ(run.events[1].frame_start, 1);
  EXPECT_NEAR(run.events[1].t_start, 1.0 / kFps, 1e-12);
  EXPECT_NEAR(run.events[1].min_distance, (c - run.camera[1]).norm(), 1e-9);

  // With require_closing, moving away never warns.
  PerceptionConfig closing = paper();
  closing.warning.require_closing = true;
  EXPECT_TRUE(fly(closing, box, 150, [&](double t) { return Vec3(8.5 - v * t, 0, 1); }).events.empty());
}

TEST(WarningScene, PassByWarnsOnlyWithoutCorridor) {
  const Vec3 box(10, 0, 1);
  const double v = 1.0;
  auto path = [&](double t) { return Vec3(v * t, 2.0, 1); };  // passes 2 units to the side
  const Flight plain = fly(paper(), box, 600, path);
  ASSERT_GE(plain.events.size(), 2u);  // the paper's rule warns (d < 3 v near the pass)
  EXPECT_EQ(plain.events[0].kind, WarningEvent::Kind::kStart);
  EXPECT_EQ(plain.events[1].kind, WarningEvent::Kind::kEnd);
  // Corridor of +-30 degrees: at d = 3 the box is asin(2/3) = 42 degrees off the path, and the
  // angle only grows as the drone passes.
  PerceptionConfig corridor = paper();
  corridor.warning.corridor = true;
  const Flight c = fly(corridor, box, 600, path);
  EXPECT_TRUE(c.events.empty());
  for (const auto& f : c.frames)
    for (const auto& o : f.obstacles) EXPECT_FALSE(o.in_corridor && o.distance_centre < 3.0);
  // Head-on with the corridor on: same start as without.
  const Flight head = fly(corridor, box, 300, [&](double t) { return Vec3(v * t, 0, 1); });
  const Flight head_plain = fly(paper(), box, 300, [&](double t) { return Vec3(v * t, 0, 1); });
  ASSERT_FALSE(head.events.empty());
  EXPECT_EQ(head.events[0].frame, head_plain.events[0].frame);
}

TEST(WarningScene, DefaultsWarnHeadOnNotOnAPassBy) {
  // The defaults (nearest point, 30-degree corridor) against the paper's rule, the scenes of
  // PassByWarnsOnlyWithoutCorridor: the head-on approach warns (earlier than the paper's rule, the
  // nearest point being closer than the centre), the pass-by does not.
  const Vec3 box(10, 2, 1);
  const double v = 1.0;
  const WarningConfig defaults;
  EXPECT_EQ(defaults.distance, DistanceMode::kNearest);
  EXPECT_TRUE(defaults.corridor);
  const Flight pass = fly({}, box, 600, [&](double t) { return Vec3(v * t, 0, 1); });
  EXPECT_TRUE(pass.events.empty());
  const Vec3 ahead(10, 0, 1);
  const Flight head = fly({}, ahead, 300, [&](double t) { return Vec3(v * t, 0, 1); });
  const Flight head_paper = fly(paper(), ahead, 300, [&](double t) { return Vec3(v * t, 0, 1); });
  ASSERT_FALSE(head.events.empty());
  ASSERT_FALSE(head_paper.events.empty());
  EXPECT_LT(head.events.front().t, head_paper.events.front().t);
}

TEST(WarningScene, ThePathTestWarnsAboutWhatIsOnTheFlightPathNotBesideIt) {
  // A box whose near face is 0.2 units beside the path (its centre 0.5 to the side, half width
  // 0.3): its nearest point is inside the 30-degree corridor from 3 units away, so the corridor
  // alone warns; the path (0.15 s x 1 unit/s half width, 3 degrees) misses it. A box 0.1 to the
  // side overlaps the path and is warned about, as head-on.
  const double v = 1.0;
  auto path = [&](double t) { return Vec3(v * t, 0, 1); };
  const WarningConfig defaults;
  EXPECT_GT(defaults.path_half_width_s, 0.0);
  PerceptionConfig corridor_only;
  corridor_only.warning.path_half_width_s = 0.0;
  const Vec3 beside(10, 0.5, 1);
  const Flight wide = fly(corridor_only, beside, 300, path);
  ASSERT_FALSE(wide.events.empty());
  const Flight narrow = fly({}, beside, 300, path);
  EXPECT_TRUE(narrow.events.empty());
  // Where tracking could not verify its matches (no energy gate ran on the frame) the map is not
  // precise enough for the path: the corridor alone decides.
  const Flight imprecise = fly({}, beside, 300, path, nullptr, false);
  ASSERT_FALSE(imprecise.events.empty());
  EXPECT_EQ(imprecise.events.front().frame, wide.events.front().frame);
  const Flight overlapping = fly({}, Vec3(10, 0.1, 1), 300, path);
  ASSERT_FALSE(overlapping.events.empty());
  const Flight head_on = fly({}, Vec3(10, 0, 1), 300, path);
  ASSERT_FALSE(head_on.events.empty());
  EXPECT_NEAR(static_cast<double>(overlapping.events.front().frame), static_cast<double>(head_on.events.front().frame), 2.0);
}

TEST(WarningScene, ThePathTestNeedsMoreThanAStrayPointOnThePath) {
  // The box beside the path of the test above, with two stray points of its cluster 0.2 in front
  // of its near face, on the path (a mis-triangulated point of a pillar passed by does that): one
  // point on the path is enough to warn with path_min_points 1, the default 3 is not fooled. A
  // box on the path has dozens.
  const double v = 1.0;
  auto path = [&](double t) { return Vec3(v * t, 0, 1); };
  const Vec3 beside(10, 0.5, 1);
  const std::vector<Vec3> stray = {Vec3(9.9, 0.0, 1.0), Vec3(10.1, 0.02, 1.05)};
  PerceptionConfig one;
  one.warning.path_min_points = 1;
  const Flight fooled = fly(one, beside, 300, path, nullptr, true, stray);
  EXPECT_FALSE(fooled.events.empty());
  const WarningConfig defaults;
  EXPECT_EQ(defaults.path_min_points, 3);
  const Flight robust = fly({}, beside, 300, path, nullptr, true, stray);
  EXPECT_TRUE(robust.events.empty());
  const Flight head_on = fly({}, Vec3(10, 0, 1), 300, path, nullptr, true, stray);
  EXPECT_FALSE(head_on.events.empty());
}

TEST(WarningScene, TheCorridorsVerticalHalfAngleIgnoresWhatIsFarBelowTheFlight) {
  // A box 2.5 units below the flight level, straight ahead: flying over it, the distance falls
  // under 3 v but its elevation stays steeper than -30 degrees whenever it is that close.
  const Vec3 box(10, 0, -1.5);
  const double v = 1.0;
  auto path = [&](double t) { return Vec3(v * t, 0, 1); };
  const Flight level = fly({}, box, 300, path);
  EXPECT_TRUE(level.events.empty());
  PerceptionConfig any_height;
  any_height.warning.corridor_half_angle_vertical_deg = 180.0;
  const Flight tall = fly(any_height, box, 300, path);
  ASSERT_FALSE(tall.events.empty());
  EXPECT_EQ(tall.events.front().kind, WarningEvent::Kind::kStart);
}

TEST(WarningScene, NearestPointModeStartsEarlierForABigObstacle) {
  const Vec3 box(10, 0, 1);
  PerceptionConfig nearest = paper();
  nearest.warning.distance = DistanceMode::kNearest;
  auto path = [](double t) { return Vec3(t, 0, 1); };
  const Flight a = fly(paper(), box, 300, path);
  const Flight b = fly(nearest, box, 300, path);
  ASSERT_FALSE(a.events.empty());
  ASSERT_FALSE(b.events.empty());
  EXPECT_LT(b.events[0].frame, a.events[0].frame);
  EXPECT_LT(b.events[0].distance, 3.0);
  EXPECT_NEAR(b.events[0].distance, b.events[0].distance_nearest, 1e-12);
}

TEST(WarningScene, StoppingEndsTheWarningAndNothingFlickers) {
  const Vec3 box(10, 0, 1);
  // Approach at 1 unit/s for 8 s, then hover 2 units from the box for 3 s.
  const Flight run = fly(paper(), box, 330, [](double t) { return Vec3(std::min(t, 8.0), 0, 1); });
  ASSERT_EQ(run.events.size(), 2u);
  EXPECT_EQ(run.events[0].kind, WarningEvent::Kind::kStart);
  EXPECT_EQ(run.events[1].kind, WarningEvent::Kind::kEnd);
  EXPECT_EQ(run.events[1].reason, "clear");
  // It ends while hovering, within the 1 s speed window after the stop.
  EXPECT_GT(run.events[1].t, 8.0);
  EXPECT_LT(run.events[1].t, 9.0);
}

// ---- engine-level hysteresis ------------------------------------------------------------------
Obstacle at(int id, double d) {
  Obstacle o;
  o.id = id;
  o.distance_centre = d;
  o.distance_nearest = d - 0.2;
  o.closing_speed = 1.0;
  o.ttc = d;
  o.in_corridor = true;
  return o;
}

TEST(WarningEngine, NoFlickerBetweenThresholds) {
  WarningEngine e(paper_warning());  // f = 3, h = 0.5, clear_frames = 3
  const std::vector<double> d = {3.2, 2.95, 3.05, 2.9, 3.3, 3.49, 3.6, 3.4, 3.6, 3.7, 3.8, 2.9};
  std::vector<std::pair<int, WarningEvent::Kind>> got;
  for (size_t i = 0; i < d.size(); ++i) {
    std::vector<Obstacle> obs = {at(7, d[i])};
    for (const auto& ev : e.update(0.1 * static_cast<double>(i), static_cast<int64_t>(i), 1.0, obs))
      got.emplace_back(static_cast<int>(ev.frame), ev.kind);
  }
  // Start at frame 1; 3.6 at frame 6 is interrupted by 3.4; frames 8, 9, 10 are clear: end at 10;
  // frame 11 starts again.
  const std::vector<std::pair<int, WarningEvent::Kind>> want = {
      {1, WarningEvent::Kind::kStart}, {10, WarningEvent::Kind::kEnd}, {11, WarningEvent::Kind::kStart}};
  EXPECT_EQ(got, want);
}

TEST(WarningEngine, LostObstacleEndsAfterClearFramesAndStartFramesDelay) {
  WarningConfig c = paper_warning();
  c.start_frames = 2;
  WarningEngine e(c);
  std::vector<Obstacle> obs = {at(1, 2.0)};
  EXPECT_TRUE(e.update(0.0, 0, 1.0, obs).empty());  // 1 of 2 frames
  auto ev = e.update(0.1, 1, 1.0, obs);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, WarningEvent::Kind::kStart);
  std::vector<Obstacle> none;
  EXPECT_TRUE(e.update(0.2, 2, 1.0, none).empty());
  EXPECT_TRUE(e.update(0.3, 3, 1.0, none).empty());
  ev = e.update(0.4, 4, 1.0, none);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, WarningEvent::Kind::kEnd);
  EXPECT_EQ(ev[0].reason, "lost");
  EXPECT_EQ(ev[0].frame, 4);
  EXPECT_EQ(ev[0].frame_start, 1);
  EXPECT_DOUBLE_EQ(ev[0].distance, 2.0);  // last seen values
  EXPECT_TRUE(e.active_ids().empty());
  // Zero speed: nothing starts however close.
  std::vector<Obstacle> close = {at(2, 0.1)};
  EXPECT_TRUE(e.update(0.5, 5, 0.0, close).empty());
  EXPECT_TRUE(e.update(0.6, 6, 0.0, close).empty());
  // finish() ends what is active.
  e.update(0.7, 7, 1.0, close);
  e.update(0.8, 8, 1.0, close);
  ASSERT_EQ(e.active_ids(), std::vector<int>{2});
  ev = e.finish(1.0, 10);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].reason, "finish");
}

}  // namespace
}  // namespace aeroptam::perception

namespace aeroptam::perception {
namespace {

TEST(WarningScene, TrackingLostEndsActiveWarningsAfterTheTimeout) {
  // Approach a box at 1 m/s until the warning is on, then frames without a pose.
  std::vector<Vec3> pts;
  testing_scenes::box_points(Vec3(10, 0, 1), Vec3(0.3, 0.3, 0.4), 200, 1, pts);
  PerceptionConfig cfg = paper();
  cfg.detector.kmeans.k_choice = KChoice::kFixed;
  cfg.detector.kmeans.k_fixed = 1;
  ASSERT_DOUBLE_EQ(cfg.warning.tracking_lost_timeout_s, 1.0);
  Perception perception(cfg);
  int i = 0;
  bool active = false;
  for (; i < 300 && !active; ++i) {
    PerceptionInput in;
    in.t = i / kFps;
    in.frame_index = i;
    in.points_w = pts;
    in.T_w_c = testing_scenes::camera_looking_along_x(Vec3(in.t, 0, 1));
    active = !perception.process(in).active_warnings.empty();
  }
  ASSERT_TRUE(active);
  const double t_last = (i - 1) / kFps;
  // Lost for less than the timeout: the warning stays.
  EXPECT_TRUE(perception.untracked(t_last + 0.5, i).empty());
  EXPECT_TRUE(perception.untracked(t_last + 0.99, i + 1).empty());
  // At the timeout it ends, once, with its own reason.
  const auto ends = perception.untracked(t_last + 1.0, i + 2);
  ASSERT_EQ(ends.size(), 1u);
  EXPECT_EQ(ends[0].kind, WarningEvent::Kind::kEnd);
  EXPECT_EQ(ends[0].reason, "tracking-lost");
  EXPECT_DOUBLE_EQ(ends[0].t, t_last + 1.0);
  EXPECT_TRUE(perception.untracked(t_last + 1.5, i + 3).empty());
  EXPECT_TRUE(perception.finish(t_last + 2.0, i + 4).empty());
  // 0 keeps warnings while lost.
  cfg.warning.tracking_lost_timeout_s = 0.0;
  Perception keep(cfg);
  for (int k = 0; k < i; ++k) {
    PerceptionInput in;
    in.t = k / kFps;
    in.frame_index = k;
    in.points_w = pts;
    in.T_w_c = testing_scenes::camera_looking_along_x(Vec3(in.t, 0, 1));
    (void)keep.process(in);
  }
  EXPECT_TRUE(keep.untracked(t_last + 100.0, i).empty());
  EXPECT_EQ(keep.finish(t_last + 100.0, i + 1).size(), 1u);
  PerceptionConfig bad = paper();
  bad.warning.tracking_lost_timeout_s = -1;
  EXPECT_FALSE(bad.validate().ok());
}

}  // namespace
}  // namespace aeroptam::perception
