#include <gtest/gtest.h>

#include <string>

#include "aeroptam/system/config_yaml.hpp"

namespace aeroptam::system {
namespace {

TEST(ConfigYaml, LoadSaveLoadRoundTrip) {
  SystemConfig c;
  c.deterministic = true;
  c.tracker.fine_max_points = 777;
  c.tracker.initialiser.two_view.min_parallax_deg = 1.7;
  c.mapper.local_ba_neighbours = 6;
  c.relocaliser.max_candidates = 5;
  c.tracker.rolling_shutter_estimate = tracking::TrackerConfig::ReadoutEstimation::kOff;
  c.tracker.rolling_shutter_prior_information = 3e4;
  const std::string text = dump_system_config(c);
  auto back = parse_system_config(text, "roundtrip.yaml");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(dump_system_config(*back), text);
  EXPECT_TRUE(back->deterministic);
  EXPECT_EQ(back->tracker.fine_max_points, 777);
  EXPECT_DOUBLE_EQ(back->tracker.initialiser.two_view.min_parallax_deg, 1.7);
  EXPECT_EQ(back->mapper.local_ba_neighbours, 6);
  EXPECT_EQ(back->relocaliser.max_candidates, 5);
  EXPECT_EQ(back->tracker.rolling_shutter_estimate, tracking::TrackerConfig::ReadoutEstimation::kOff);
  EXPECT_DOUBLE_EQ(back->tracker.rolling_shutter_prior_information, 3e4);
  // The default is auto; YAML 1.1's booleans are read as off and on.
  EXPECT_EQ(SystemConfig{}.tracker.rolling_shutter_estimate, tracking::TrackerConfig::ReadoutEstimation::kAuto);
  for (const auto& [text_value, want] : {std::pair{"true", tracking::TrackerConfig::ReadoutEstimation::kOn},
                                         std::pair{"false", tracking::TrackerConfig::ReadoutEstimation::kOff},
                                         std::pair{"auto", tracking::TrackerConfig::ReadoutEstimation::kAuto}}) {
    auto e = parse_system_config(std::string("tracker:\n  rolling_shutter_estimate: ") + text_value + "\n", "e.yaml");
    ASSERT_TRUE(e.ok()) << e.error().message;
    EXPECT_EQ(e->tracker.rolling_shutter_estimate, want) << text_value;
  }
}

TEST(ConfigYaml, SubsetKeepsDefaults) {
  auto c = parse_system_config("tracker:\n  fine_radius_px: 12\n", "subset.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_DOUBLE_EQ(c->tracker.fine_radius_px, 12);
  EXPECT_EQ(c->tracker.fine_max_points, SystemConfig{}.tracker.fine_max_points);
}

TEST(ConfigYaml, ErrorsNameFileLineAndKey) {
  auto unknown = parse_system_config("tracker:\n  fine_radius: 12\n", "bad.yaml");
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.error().message, "bad.yaml:2: tracker.fine_radius: unknown setting");
  auto type = parse_system_config("mapper:\n  max_queue: lots\n", "bad.yaml");
  ASSERT_FALSE(type.ok());
  EXPECT_EQ(type.error().message, "bad.yaml:2: mapper.max_queue: expected an integer");
  auto invalid = parse_system_config("mapper:\n  initial_baseline: -2\n", "bad.yaml");
  ASSERT_FALSE(invalid.ok());
  EXPECT_NE(invalid.error().message.find("initial_baseline"), std::string::npos);
  // Session 12's and 16's tracker options name themselves when out of range.
  for (const char* bad : {"consistent_min_fraction: 1.5", "consistent_min_inliers: -1", "coarse_min_previous_ratio: -0.1",
                          "coarse_blind_max_speed: -1", "coarse_compare_max_interval_s: -0.1", "template_refresh_limit: -0.01"}) {
    auto r = parse_system_config(std::string("tracker:\n  ") + bad + "\n", "bad.yaml");
    ASSERT_FALSE(r.ok()) << bad;
    const std::string field = std::string(bad).substr(0, std::string(bad).find(':'));
    EXPECT_NE(r.error().message.find(field), std::string::npos) << r.error().message;
  }
  auto syntax = parse_system_config("tracker: [1, 2\n", "bad.yaml");
  ASSERT_FALSE(syntax.ok());
  EXPECT_EQ(syntax.error().message.rfind("bad.yaml:", 0), 0u);
}

}  // namespace
}  // namespace aeroptam::system

namespace aeroptam::system {
namespace {
TEST(ConfigYaml, FastPolicyByNameAndPerLevelLists) {
  auto c = parse_system_config(
      "tracker:\n  corner_policy:\n    policy: fixed\n    fixed:\n      thresh_i: [12, 14, 16, 18]\n"
      "    adaptive:\n      min_thresh_i: [6, 5, 4, 3]\n",
      "fast.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->tracker.corner_policy.policy, fast::FastPolicy::fixed);
  EXPECT_EQ(c->tracker.corner_policy.fixed.thresh_i, (image::LevelThresholds{12, 14, 16, 18}));
  EXPECT_EQ(c->tracker.corner_policy.adaptive.min_thresh_i, (image::LevelThresholds{6, 5, 4, 3}));
  const auto again = parse_system_config(dump_system_config(*c), "again.yaml");
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(dump_system_config(*again), dump_system_config(*c));
  auto bad = parse_system_config("tracker:\n  corner_policy:\n    policy: magic\n", "fast.yaml");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("fast.yaml:3"), std::string::npos);
  auto short_list = parse_system_config("tracker:\n  corner_policy:\n    fixed:\n      thresh_i: [1, 2]\n", "fast.yaml");
  EXPECT_FALSE(short_list.ok());
}

TEST(ConfigYaml, DetectionMaskRectanglesRoundTripAndNameBadOnes) {
  auto c = parse_system_config("tracker:\n  fast:\n    mask: [[45, 240, 180, 480], [0, 232, 300, 258]]\n", "mask.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  ASSERT_EQ(c->tracker.fast.mask.size(), 2u);
  EXPECT_EQ(c->tracker.fast.mask[1], (std::array<int, 4>{0, 232, 300, 258}));
  const auto again = parse_system_config(dump_system_config(*c), "again.yaml");
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(again->tracker.fast.mask, c->tracker.fast.mask);
  EXPECT_TRUE(SystemConfig{}.tracker.fast.mask.empty());
  auto shape = parse_system_config("tracker:\n  fast:\n    mask: [[1, 2, 3]]\n", "mask.yaml");
  ASSERT_FALSE(shape.ok());
  EXPECT_EQ(shape.error().message, "mask.yaml:3: tracker.fast.mask: expected a list of rectangles [x0, y0, x1, y1] (level-0 pixels)");
  auto empty = parse_system_config("tracker:\n  fast:\n    mask: [[10, 10, 5, 20]]\n", "mask.yaml");
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.error().message.find("fast.mask[0]"), std::string::npos) << empty.error().message;
}
}  // namespace
}  // namespace aeroptam::system

namespace aeroptam::system {
namespace {

TEST(ConfigYaml, PerceptionSectionRoundTripsAndNamesBadFields) {
  SystemConfig c;
  c.perception.detector.kmeans.clu_thresh = 25;
  c.perception.warning.warning_factor_s = 2.5;
  c.perception.warning.distance = perception::DistanceMode::kNearest;
  c.perception.warning.tracking_lost_timeout_s = 0.0;
  const std::string text = dump_system_config(c);
  EXPECT_NE(text.find("perception:"), std::string::npos);
  auto back = parse_system_config(text, "p.yaml");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(dump_system_config(*back), text);
  EXPECT_EQ(back->perception.detector.kmeans.clu_thresh, 25);
  EXPECT_DOUBLE_EQ(back->perception.warning.warning_factor_s, 2.5);
  EXPECT_EQ(back->perception.warning.distance, perception::DistanceMode::kNearest);
  EXPECT_DOUBLE_EQ(back->perception.warning.tracking_lost_timeout_s, 0.0);
  // A subset keeps the other defaults.
  auto subset = parse_system_config("perception:\n  warning:\n    warning_factor_s: 4\n", "s.yaml");
  ASSERT_TRUE(subset.ok()) << subset.error().message;
  EXPECT_DOUBLE_EQ(subset->perception.warning.warning_factor_s, 4.0);
  EXPECT_EQ(subset->perception.detector.kmeans.clu_thresh, perception::PerceptionConfig{}.detector.kmeans.clu_thresh);
  // Bad fields are named.
  auto unknown = parse_system_config("perception:\n  warning:\n    factor: 4\n", "u.yaml");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().message.find("u.yaml"), std::string::npos) << unknown.error().message;
  EXPECT_NE(unknown.error().message.find("factor"), std::string::npos) << unknown.error().message;
  auto type = parse_system_config("perception:\n  warning:\n    warning_factor_s: soon\n", "t.yaml");
  ASSERT_FALSE(type.ok());
  EXPECT_NE(type.error().message.find("warning_factor_s"), std::string::npos) << type.error().message;
  auto invalid = parse_system_config("perception:\n  warning:\n    warning_factor_s: -1\n", "v.yaml");
  ASSERT_FALSE(invalid.ok());
  EXPECT_NE(invalid.error().message.find("warning_factor_s"), std::string::npos) << invalid.error().message;
}

}  // namespace
}  // namespace aeroptam::system
