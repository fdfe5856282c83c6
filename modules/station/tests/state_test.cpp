// The station's JSON documents against known inputs.
#include <cmath>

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
}

}  // namespace
}  // namespace aeroptam::station
