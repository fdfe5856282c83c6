// JSON outputs and the config mapping.
#include "aeroptam/perception/json.hpp"

#include <gtest/gtest.h>

#include "scenes.hpp"

namespace aeroptam::perception {
namespace {

TEST(PerceptionConfigJson, SaveLoadSaveIsIdentical) {
  PerceptionConfig c;
  c.detector.kind = DetectorKind::kEuclidean;
  c.detector.kmeans.k_choice = KChoice::kFixed;
  c.detector.kmeans.kmeans.init = KMeansInit::kRandom;
  c.detector.kmeans.noise.radius = 0.25;
  c.vertical.source = VerticalSource::kDominantPlane;
  c.vertical.up_in_first_camera = Vec3(0, -0.9, 0.1);
  c.warning.distance = DistanceMode::kNearest;
  c.warning.corridor = true;
  c.scale.metres_per_map_unit = 0.1;
  const nlohmann::json j = to_json(c);
  const auto loaded = perception_config_from_json(j, "run.yaml");
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  EXPECT_EQ(to_json(*loaded), j);
  EXPECT_EQ(loaded->detector.kind, DetectorKind::kEuclidean);
  EXPECT_EQ(loaded->vertical.up_in_first_camera, Vec3(0, -0.9, 0.1));
  // Defaults survive an empty object.
  const auto empty = perception_config_from_json(nlohmann::json::object());
  ASSERT_TRUE(empty.ok());
  EXPECT_EQ(to_json(*empty), to_json(PerceptionConfig{}));
}

TEST(PerceptionConfigJson, ErrorsNameFileAndField) {
  auto err = [](const char* text) {
    const auto r = perception_config_from_json(nlohmann::json::parse(text), "cfg.yaml");
    return r.ok() ? std::string("ok") : r.error().message;
  };
  EXPECT_EQ(err(R"({"warning": {"warnig_factor_s": 3}})"), "cfg.yaml:perception.warning.warnig_factor_s: unknown key");
  EXPECT_EQ(err(R"({"warning": {"warning_factor_s": "3"}})"),
            "cfg.yaml:perception.warning.warning_factor_s: expected a number");
  EXPECT_EQ(err(R"({"detector": {"kmeans": {"clu_thresh": 1.5}}})"),
            "cfg.yaml:perception.detector.kmeans.clu_thresh: expected an integer");
  EXPECT_EQ(err(R"({"vertical": {"source": "imu"}})"),
            "cfg.yaml:perception.vertical.source: expected one of \"first_camera\", \"given\", \"dominant_plane\", "
            "\"input\"");
  EXPECT_EQ(err(R"({"body": {"forward_in_camera": [0, 1]}})"),
            "cfg.yaml:perception.body.forward_in_camera: expected an array of 3 numbers");
  const std::string bad = err(R"({"speed": {"window_s": 0}})");
  EXPECT_NE(bad.find("cfg.yaml"), std::string::npos) << bad;
  EXPECT_NE(bad.find("perception.speed.window_s"), std::string::npos) << bad;
}

TEST(PerceptionJson, ObstacleAndWarningLinesCarryUnitsAndNulls) {
  std::vector<Vec3> pts;
  testing_scenes::box_points(Vec3(2, 0, 1), Vec3(0.3, 0.3, 0.3), 100, 1, pts);
  PerceptionConfig cfg;
  cfg.detector.kmeans.k_choice = KChoice::kFixed;
  cfg.detector.kmeans.k_fixed = 1;
  Perception p(cfg);
  PerceptionFrame f;
  std::vector<WarningEvent> events;
  for (int i = 0; i < 3; ++i) {
    PerceptionInput in;
    in.t = i * 0.1;
    in.frame_index = i;
    in.points_w = pts;
    in.T_w_c = testing_scenes::camera_looking_along_x(Vec3(0.1 * i, 0, 1));
    f = p.process(in);
    events.insert(events.end(), f.events.begin(), f.events.end());
  }
  const nlohmann::json j = obstacles_line(f);
  EXPECT_EQ(j["frame"], 2);
  EXPECT_EQ(j["detector"], "kmeans");
  EXPECT_EQ(j["up_source"], "first_camera");
  EXPECT_TRUE(j["metres_per_map_unit"].is_null());
  EXPECT_NEAR(j["horizontal_speed_mu_s"].get<double>(), 1.0, 1e-9);
  ASSERT_EQ(j["obstacles"].size(), 1u);
  const auto& o = j["obstacles"][0];
  EXPECT_EQ(o["id"], 0);
  EXPECT_EQ(o["points"], 100);
  EXPECT_TRUE(o["distance_centre_m"].is_null());
  EXPECT_NEAR(o["distance_centre_mu"].get<double>(), f.obstacles[0].distance_centre, 1e-12);
  EXPECT_NEAR(o["azimuth_deg"].get<double>(), f.obstacles[0].azimuth * 180.0 / 3.14159265358979323846, 1e-9);
  EXPECT_EQ(o["centre_w_mu"].size(), 3u);
  EXPECT_TRUE(o["warning"].get<bool>());  // d ~ 1.8 < 3 x 1
  ASSERT_EQ(f.active_warnings.size(), 1u);
  ASSERT_EQ(events.size(), 1u);
  const nlohmann::json w = warning_line(events[0]);
  EXPECT_EQ(w["event"], "start");
  EXPECT_EQ(w["obstacle_id"], 0);
  EXPECT_EQ(w["frame"], 1);
  EXPECT_TRUE(w["distance_centre_m"].is_null());
  EXPECT_FALSE(w.contains("duration_s"));
  WarningEvent end = events[0];
  end.kind = WarningEvent::Kind::kEnd;
  end.t = end.t_start + 1.5;
  end.ttc = std::numeric_limits<double>::infinity();
  end.metres_per_map_unit = 0.5;
  const nlohmann::json we = warning_line(end);
  EXPECT_EQ(we["event"], "end");
  EXPECT_DOUBLE_EQ(we["duration_s"].get<double>(), 1.5);
  EXPECT_TRUE(we["ttc_s"].is_null());
  EXPECT_DOUBLE_EQ(we["distance_centre_m"].get<double>(), 0.5 * end.distance_centre);
  // One line each: dump() has no newlines.
  EXPECT_EQ(j.dump().find('\n'), std::string::npos);
}

TEST(PerceptionJson, MetresAppearWhenTheScaleIsKnown) {
  std::vector<Vec3> pts;
  testing_scenes::box_points(Vec3(4, 0, 1), Vec3(0.3, 0.3, 0.3), 60, 1, pts);
  PerceptionConfig cfg;
  cfg.scale.metres_per_map_unit = 0.2;
  Perception p(cfg);
  PerceptionInput in;
  in.points_w = pts;
  in.T_w_c = testing_scenes::camera_looking_along_x(Vec3(0, 0, 1));
  const PerceptionFrame f = p.process(in);
  ASSERT_FALSE(f.obstacles.empty());
  const nlohmann::json j = obstacles_line(f);
  EXPECT_DOUBLE_EQ(j["metres_per_map_unit"].get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(j["obstacles"][0]["distance_centre_m"].get<double>(), 0.2 * f.obstacles[0].distance_centre);
  EXPECT_DOUBLE_EQ(f.obstacles[0].distance_nearest_m, 0.2 * f.obstacles[0].distance_nearest);
}

}  // namespace
}  // namespace aeroptam::perception
