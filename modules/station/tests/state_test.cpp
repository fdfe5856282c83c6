// The station's JSON documents against known inputs.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "aeroptam/station/state.hpp"
#include "aeroptam/station/station.hpp"

namespace aeroptam::station {
namespace {

Camera pinhole() { return *Camera::create(640, 480, PinholeParams{500, 500, 319.5, 239.5}); }

TEST(StationState, ProjectsABoxInFrontAndRejectsOneBehind) {
  const Camera cam = pinhole();
  // Identity pose: camera at the origin looking along +z. A 0.2 m box 2 m ahead, centred.
  const auto b = project_box(cam, SE3(), Vec3(-0.1, -0.1, 1.9), Vec3(0.1, 0.1, 2.1));
  ASSERT_TRUE(b.has_value());
  // The near face spans +-0.1/1.9*500 = +-26.3 px around the centre.
  EXPECT_NEAR((*b)[0], 319.5 - 500 * 0.1 / 1.9, 1e-6);
  EXPECT_NEAR((*b)[3], 239.5 + 500 * 0.1 / 1.9, 1e-6);
  EXPECT_FALSE(project_box(cam, SE3(), Vec3(-0.1, -0.1, -2.1), Vec3(0.1, 0.1, -1.9)).has_value());
  EXPECT_FALSE(project_box(cam, SE3(), Vec3(30, -0.1, 1.9), Vec3(31, 0.1, 2.1)).has_value());  // off to the side
  // Clipped to the image when it overlaps an edge.
  const auto c = project_box(cam, SE3(), Vec3(-5, -0.1, 1.9), Vec3(0.1, 0.1, 2.1));
  ASSERT_TRUE(c.has_value());
  EXPECT_DOUBLE_EQ((*c)[0], 0.0);
}

TEST(StationState, StateCarriesTrackingObstaclesAndWarningsSortedByTtc) {
  const Camera cam = pinhole();
  FrameCapture cap;
  cap.result.index = 42;
  cap.result.t = 1.4;
  cap.result.status = tracking::TrackingStatus::kGood;
  cap.result.T_c_w = SE3();
  cap.result.corners = {100, 50, 25, 12};
  cap.result.measurements.push_back({7, Vec2(10.04, 20.06), 2, false});
  cap.keyframes = 5;
  cap.map_points = 300;
  perception::PerceptionFrame pf;
  pf.horizontal_speed = 0.5;
  pf.warning_thresh = 1.5;
  perception::Obstacle far, near, still;
  far.id = 1, far.ttc = 8.0, far.distance_centre = 4.0, far.distance_nearest = 3.5;
  near.id = 2, near.ttc = 2.0, near.distance_centre = 1.2, near.distance_nearest = 1.0, near.warning = true;
  still.id = 3, still.ttc = std::numeric_limits<double>::infinity(), still.distance_centre = 0.5, still.distance_nearest = 0.4;
  near.box_min_w = Vec3(-0.1, -0.1, 1.0);
  near.box_max_w = Vec3(0.1, 0.1, 1.2);
  pf.obstacles = {far, still, near};
  pf.active_warnings = {2};
  cap.perception = std::make_shared<const perception::PerceptionFrame>(pf);
  PlaybackState pb;
  pb.paused = true;
  StationTelemetry tel;
  tel.seq = 9;
  const auto j = state_json(cap, cam, pb, tel);
  EXPECT_EQ(j["seq"], 9);
  EXPECT_EQ(j["frame"], 42);
  EXPECT_EQ(j["status"], "good");
  EXPECT_EQ(j["paused"], true);
  EXPECT_EQ(j["corners"][1], 50);
  ASSERT_EQ(j["points"].size(), 1u);
  EXPECT_DOUBLE_EQ(j["points"][0][0].get<double>(), 10.0);
  EXPECT_EQ(j["points"][0][2], 2);
  EXPECT_EQ(j["units"], "map units");
  ASSERT_EQ(j["obstacles"].size(), 3u);
  EXPECT_EQ(j["obstacles"][0]["id"], 2);  // TTC 2 s
  EXPECT_EQ(j["obstacles"][1]["id"], 1);  // TTC 8 s
  EXPECT_EQ(j["obstacles"][2]["id"], 3);  // not closing: last
  EXPECT_TRUE(j["obstacles"][2]["ttc"].is_null());  // +inf is not JSON
  EXPECT_FALSE(j["obstacles"][0]["box_uv"].is_null());
  ASSERT_EQ(j["warnings"].size(), 1u);
  EXPECT_EQ(j["warnings"][0]["obstacle_id"], 2);
  EXPECT_DOUBLE_EQ(j["warnings"][0]["distance"].get<double>(), 1.2);  // the centre rule (default)
  EXPECT_DOUBLE_EQ(j["warnings"][0]["ttc"].get<double>(), 2.0);
  // The pose goes out camera-to-world, row-major.
  ASSERT_EQ(j["pose"]["T_w_c"].size(), 16u);
  EXPECT_DOUBLE_EQ(j["pose"]["T_w_c"][15].get<double>(), 1.0);
  // Metric distances when the scale is known.
  pf.metres_per_map_unit = 2.0;
  cap.perception = std::make_shared<const perception::PerceptionFrame>(pf);
  const auto m = state_json(cap, cam, pb, tel);
  EXPECT_EQ(m["units"], "m");
  EXPECT_DOUBLE_EQ(m["warnings"][0]["distance"].get<double>(), 2.4);
}

perception::WarningEvent warning_event(perception::WarningEvent::Kind kind, int id, double t, double t_start,
                                       double distance, const char* reason) {
  perception::WarningEvent e;
  e.kind = kind;
  e.obstacle_id = id;
  e.t = t;
  e.t_start = t_start;
  e.distance = e.min_distance = distance;
  e.ttc = 1.5;
  e.reason = reason;
  return e;
}

perception::PerceptionFrame tracked_frame(double t, int id, double distance_centre) {
  perception::PerceptionFrame f;
  f.t = t;
  perception::Obstacle o;
  o.id = id;
  o.distance_centre = distance_centre;
  o.distance_nearest = distance_centre - 0.3;
  o.ttc = 0.9;
  f.obstacles.push_back(o);
  return f;
}

TEST(StationState, WarningLogHoldsAnEndedWarningForItsHoldTimeOfInputTime) {
  using Kind = perception::WarningEvent::Kind;
  WarningLog log(2.0, perception::DistanceMode::kCentre);
  auto f = tracked_frame(1.0, 4, 1.4);
  f.events.push_back(warning_event(Kind::kStart, 4, 1.0, 1.0, 1.4, "threshold"));
  log.add(f);
  log.add(tracked_frame(1.1, 4, 0.8));  // closest point of the approach
  log.add(tracked_frame(1.2, 4, 1.0));
  auto r = log.recent(1.2);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_FALSE(r[0].t_end.has_value());
  EXPECT_DOUBLE_EQ(r[0].distance, 1.0);  // the rule's (centre) distance at the last frame
  EXPECT_DOUBLE_EQ(r[0].min_distance, 0.8);
  EXPECT_DOUBLE_EQ(r[0].ttc, 0.9);

  // It ends at 1.3 s; another obstacle's warning starts at 1.5 s; an end of a warning the log
  // never saw start (the station attached later) is ignored.
  auto g = tracked_frame(1.3, 4, 1.6);
  g.events.push_back(warning_event(Kind::kEnd, 4, 1.3, 1.0, 1.6, "clear"));
  g.events.push_back(warning_event(Kind::kEnd, 9, 1.3, 0.2, 1.0, "clear"));
  log.add(g);
  auto h = tracked_frame(1.5, 7, 2.0);
  h.events.push_back(warning_event(Kind::kStart, 7, 1.5, 1.5, 2.0, "threshold"));
  log.add(h);
  r = log.recent(1.5);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].obstacle_id, 4);  // by start time
  ASSERT_TRUE(r[0].t_end.has_value());
  EXPECT_DOUBLE_EQ(*r[0].t_end, 1.3);
  EXPECT_EQ(r[0].end_reason, "clear");
  EXPECT_DOUBLE_EQ(r[0].distance, 1.6);      // at the end
  EXPECT_DOUBLE_EQ(r[0].min_distance, 0.8);  // kept from the frames before the end
  EXPECT_EQ(r[1].obstacle_id, 7);
  EXPECT_FALSE(r[1].t_end.has_value());

  // Held until 2 s after its end, then gone; the active one stays however long it lasts.
  EXPECT_EQ(log.recent(3.3).size(), 2u);
  log.add(tracked_frame(3.4, 7, 2.0));
  r = log.recent(3.4);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].obstacle_id, 7);
  // Untracked frames carry only end events (tracking-lost): the distance stays the last seen.
  perception::PerceptionFrame lost;
  lost.tracked = false;
  lost.t = 4.0;
  lost.events.push_back(warning_event(Kind::kEnd, 7, 4.0, 1.5, 2.0, "tracking-lost"));
  log.add(lost);
  r = log.recent(4.0);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].end_reason, "tracking-lost");
  // Gone 2 s after that end.
  log.add(tracked_frame(6.1, 7, 2.0));
  EXPECT_TRUE(log.recent(6.1).empty());
}

TEST(StationState, StateListsRecentWarningsInTheirOwnUnits) {
  FrameCapture cap;
  cap.result.t = 5.0;
  WarningEpisode ended;
  ended.obstacle_id = 3;
  ended.t_start = 3.0;
  ended.t_end = 4.2;
  ended.end_reason = "clear";
  ended.distance = 1.5;
  ended.min_distance = 0.5;
  ended.ttc = std::numeric_limits<double>::infinity();
  ended.metres_per_map_unit = 2.0;
  WarningEpisode active;
  active.obstacle_id = 8;
  active.t_start = 4.9;
  active.distance = active.min_distance = 0.7;
  active.ttc = 1.1;
  cap.recent_warnings = {ended, active};
  const auto j = state_json(cap, pinhole(), PlaybackState{}, StationTelemetry{});
  ASSERT_EQ(j["recent_warnings"].size(), 2u);
  const auto& e = j["recent_warnings"][0];
  EXPECT_EQ(e["obstacle_id"], 3);
  EXPECT_EQ(e["active"], false);
  EXPECT_DOUBLE_EQ(e["t_end"].get<double>(), 4.2);
  EXPECT_EQ(e["reason"], "clear");
  EXPECT_EQ(e["units"], "m");
  EXPECT_DOUBLE_EQ(e["distance"].get<double>(), 3.0);
  EXPECT_DOUBLE_EQ(e["min_distance"].get<double>(), 1.0);
  EXPECT_TRUE(e["ttc"].is_null());
  const auto& a = j["recent_warnings"][1];
  EXPECT_EQ(a["active"], true);
  EXPECT_TRUE(a["t_end"].is_null());
  EXPECT_TRUE(a["reason"].is_null());
  EXPECT_EQ(a["units"], "map units");
  EXPECT_DOUBLE_EQ(a["distance"].get<double>(), 0.7);
}

TEST(StationState, MapDocumentHasPointsKeyframesAndTrajectory) {
  map::MapSnapshot snap;
  snap.version = 3;
  map::MapPoint p;
  p.p_w = Vec3(1, 2, 3);
  p.source_level = 1;
  snap.points = {p};
  map::MapSnapshot::KeyFrameView kf;
  kf.id = 0;
  kf.T_c_w = SE3(SO3(), Vec3(0, 0, -1));
  snap.keyframes = {kf};
  const auto j = map_json(snap, {{0.5, Vec3(0, 0, 1)}});
  EXPECT_EQ(j["version"], 3);
  ASSERT_EQ(j["points"].size(), 1u);
  EXPECT_EQ(j["points"][0][3], 1);
  ASSERT_EQ(j["keyframes"].size(), 1u);
  EXPECT_DOUBLE_EQ(j["keyframes"][0]["T_w_c"][11].get<double>(), 1.0);  // camera centre z = +1
  ASSERT_EQ(j["trajectory"].size(), 1u);
  EXPECT_DOUBLE_EQ(j["trajectory"][0][3].get<double>(), 1.0);
}

TEST(StationConfig, ListenAddressesAndTheLoopbackRule) {
  StationConfig c;
  ASSERT_TRUE(parse_listen_address("127.0.0.1:9000", c).ok());
  EXPECT_EQ(c.host, "127.0.0.1");
  EXPECT_EQ(c.port, 9000);
  ASSERT_TRUE(parse_listen_address(":9100", c).ok());
  EXPECT_EQ(c.port, 9100);
  ASSERT_TRUE(parse_listen_address("[::1]:9200", c).ok());
  EXPECT_EQ(c.host, "::1");
  EXPECT_EQ(c.port, 9200);
  EXPECT_FALSE(parse_listen_address("127.0.0.1:http", c).ok());
  EXPECT_FALSE(parse_listen_address("127.0.0.1:70000", c).ok());
  EXPECT_FALSE(parse_listen_address("::1:80", c).ok());
  EXPECT_FALSE(parse_listen_address("127.0.0.1:", c).ok());
  // A non-loopback address must be asked for.
  StationConfig remote;
  ASSERT_TRUE(parse_listen_address("0.0.0.0:8080", remote).ok());
  remote.web_root = "/nonexistent";
  const auto st = remote.validate();
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("--allow-remote"), std::string::npos) << st.error().message;
  remote.allow_remote = true;
  const auto st2 = remote.validate();
  ASSERT_FALSE(st2.ok());  // now only the missing web root is wrong
  EXPECT_NE(st2.error().message.find("index.html"), std::string::npos) << st2.error().message;
  StationConfig hold;
  hold.warning_hold_s = -1;
  const auto st3 = hold.validate();
  ASSERT_FALSE(st3.ok());
  EXPECT_NE(st3.error().message.find("warning_hold_s"), std::string::npos) << st3.error().message;
}

}  // namespace
}  // namespace aeroptam::station
