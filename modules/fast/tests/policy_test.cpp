#include "aeroptam/fast/policy.hpp"

#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "synthetic_contrast.hpp"
#include "test_support.hpp"

namespace aeroptam::fast {
namespace {

using image::LevelCounts;
using image::LevelThresholds;

TEST(FastPolicy, NamesRoundTripAndErrorsListTheChoices) {
  for (FastPolicy p : {FastPolicy::fixed, FastPolicy::adaptive, FastPolicy::ethz, FastPolicy::orb_grid}) {
    const Result<FastPolicy> r = parse_fast_policy(to_string(p));
    ASSERT_TRUE(r.ok()) << to_string(p);
    EXPECT_EQ(*r, p);
  }
  EXPECT_EQ(to_string(FastPolicy::orb_grid), "orb-grid");
  const Result<FastPolicy> bad = parse_fast_policy("orb_grid");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message, "fast.policy: expected one of fixed, adaptive, ethz, orb-grid, got 'orb_grid'");
  EXPECT_EQ(parse_fast_policy("x", "run.fast").error().message.rfind("run.fast: ", 0), 0u);
}

TEST(FastPolicyConfig, DefaultIsTheAdaptivePolicyAndValidateNamesNestedFields) {
  FastPolicyConfig c;
  EXPECT_EQ(c.policy, FastPolicy::adaptive);
  EXPECT_TRUE(c.validate().ok());
  c.fixed.thresh_i[1] = 300;
  EXPECT_EQ(c.validate().error().message.rfind("fast.fixed.thresh_i[1]:", 0), 0u);
  c = {};
  c.adaptive.least_num = -1;
  EXPECT_EQ(c.validate().error().message.rfind("fast.adaptive.least_num:", 0), 0u);
  c = {};
  c.ethz.max_patches_per_frame = -3;
  EXPECT_EQ(c.validate().error().message.rfind("fast.ethz.max_patches_per_frame:", 0), 0u);
  c = {};
  c.policy = FastPolicy::fixed;
  c.orb_grid.cell_size = 0;  // unused block, still reported
  EXPECT_EQ(c.validate().error().message.rfind("fast.orb_grid.cell_size:", 0), 0u);
}

TEST(MakeThresholdPolicy, BuildsEachPerLevelPolicyByName) {
  const FastPolicyConfig c;
  for (const char* name : {"fixed", "adaptive", "ethz"}) {
    Result<std::unique_ptr<image::ThresholdPolicy>> p = make_threshold_policy(name, c);
    ASSERT_TRUE(p.ok()) << name;
    EXPECT_EQ((*p)->name(), name);
    EXPECT_EQ((*p)->thresholds(), image::kPtamFastThresholds);
  }
  FastPolicyConfig f;
  f.fixed.thresh_i = {20, 20, 20, 20};
  EXPECT_EQ((*make_threshold_policy("fixed", f))->thresholds(), f.fixed.thresh_i);
  f.policy = FastPolicy::ethz;
  EXPECT_EQ((*make_threshold_policy(f))->name(), "ethz");
}

TEST(MakeThresholdPolicy, ErrorsAreOneLineNamingTheField) {
  const FastPolicyConfig c;
  const auto grid = make_threshold_policy("orb-grid", c);
  ASSERT_FALSE(grid.ok());
  EXPECT_NE(grid.error().message.find("CornerDetector"), std::string::npos);
  EXPECT_EQ(grid.error().message.rfind("fast.policy:", 0), 0u);
  const auto unknown = make_threshold_policy("ptam", c);
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.error().message.rfind("fast.policy:", 0), 0u);
  FastPolicyConfig bad;
  bad.adaptive.min_thresh_i[0] = 11;  // above thresh_i[0] = 10
  const auto invalid = make_threshold_policy("adaptive", bad);
  ASSERT_FALSE(invalid.ok());
  EXPECT_EQ(invalid.error().message.rfind("fast.adaptive.thresh_i[0]:", 0), 0u);
  EXPECT_TRUE(make_threshold_policy("fixed", bad).ok());  // only the chosen block matters here
}

TEST(CornerDetector, CreateRejectsBadConfigs) {
  FastPolicyConfig c;
  c.orb_grid.min_th_fast = 50;
  const auto r = CornerDetector::create(c);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message.rfind("fast.orb_grid.ini_th_fast:", 0), 0u);
  image::FastConfig fc;
  fc.max_redetect_rounds = -1;
  const auto r2 = CornerDetector::create(FastPolicyConfig{}, fc);
  ASSERT_FALSE(r2.ok());
  EXPECT_EQ(r2.error().message.rfind("fast.max_redetect_rounds:", 0), 0u);
}

// Every scheme on the same dim frame; the adaptive one is what FastDetector + AdaptiveThresholds
// give, the grid one what OrbGridDetector gives.
TEST(CornerDetector, AllSchemesOnADimFrame) {
  const testing::RandomChecker texture(7, 640, 480);
  const image::ImagePyramid dim = testing::pyramid_of(texture.render(128.0, 20.0));
  const AdaptiveFastConfig defaults = testing::hand_config();
  LevelCounts got[4];
  const FastPolicy schemes[4] = {FastPolicy::fixed, FastPolicy::adaptive, FastPolicy::ethz, FastPolicy::orb_grid};
  for (int s = 0; s < 4; ++s) {
    FastPolicyConfig c;
    c.policy = schemes[s];
    c.adaptive = defaults;
    Result<CornerDetector> det = CornerDetector::create(c);
    ASSERT_TRUE(det.ok());
    EXPECT_EQ(det->policy(), schemes[s]);
    EXPECT_EQ(det->name(), to_string(schemes[s]));
    EXPECT_EQ(det->threshold_policy() == nullptr, schemes[s] == FastPolicy::orb_grid);
    EXPECT_EQ(det->adaptive() != nullptr, schemes[s] == FastPolicy::adaptive);
    EXPECT_EQ(det->orb_grid() != nullptr, schemes[s] == FastPolicy::orb_grid);
    image::FrameCorners corners;
    got[s] = det->detect(dim, corners, /*is_keyframe_candidate=*/true);
    EXPECT_EQ(got[s].corners, corners.counts().corners);
    // Mapper candidates work on every scheme's corners.
    image::FrameCandidates cand;
    det->detect_candidates(dim, corners, cand);
    EXPECT_EQ(cand.num_levels, 4);
    EXPECT_LE(cand.levels[0].size(), corners.levels[0].size());
    std::printf("%-8s counts per level: %6d %6d %6d %6d  (thresholds %d %d %d %d, rounds %d)\n",
                det->name().c_str(), got[s].corners[0], got[s].corners[1], got[s].corners[2], got[s].corners[3],
                corners.thresholds[0], corners.thresholds[1], corners.thresholds[2], corners.thresholds[3],
                corners.rounds);
    if (schemes[s] == FastPolicy::adaptive) {
      EXPECT_EQ(det->adaptive()->last_frame().final_counts.corners, got[s].corners);
      EXPECT_TRUE(det->is_keyframe_candidate(got[s]));
      EXPECT_FALSE(det->is_keyframe_candidate(LevelCounts{{100, 49, 0, 0}}));
    } else {
      EXPECT_TRUE(det->is_keyframe_candidate(LevelCounts{}));  // no least_num test
    }
  }
  // fixed == PTAM's thresholds on one frame; ethz too on its first frame (it adapts afterwards).
  EXPECT_EQ(got[0].corners, testing::counts_at(dim, image::kPtamFastThresholds).corners);
  EXPECT_EQ(got[2].corners, got[0].corners);
  for (int l = 0; l < 4; ++l) {
    const auto i = static_cast<std::size_t>(l);
    EXPECT_GE(got[1].corners[i], defaults.num_i[i]);
    EXPECT_LT(got[0].corners[i] * 4, defaults.num_i[i]);
  }
  OrbGridDetector grid;
  image::FrameCorners ref;
  EXPECT_EQ(grid.detect(dim, ref).corners, got[3].corners);
}

TEST(CornerDetector, MarksFrameBoundariesEvenWhenTheDetectorStopsTheLoopEarly) {
  const image::ImagePyramid pyr = testing::pyramid_of(testing::contrast_ladder(std::vector<int>(70, 3)));
  image::FastConfig fc;
  fc.max_redetect_rounds = 0;  // one round per frame: the policy's loop is cut after round 1
  FastPolicyConfig pc;
  pc.adaptive = testing::hand_config();
  Result<CornerDetector> det = CornerDetector::create(pc, fc);
  ASSERT_TRUE(det.ok());
  image::FrameCorners corners;
  det->detect(pyr, corners, true);
  EXPECT_EQ(det->adaptive()->last_frame().rounds, 1);
  EXPECT_EQ(det->adaptive()->thresholds(), (LevelThresholds{5, 7, 7, 5}));
  det->detect(pyr, corners, true);  // a new frame (begin_frame), continuing from the lowered thresholds
  EXPECT_EQ(det->adaptive()->last_frame().rounds, 1);
  EXPECT_EQ(det->adaptive()->last_frame().first_thresholds, (LevelThresholds{5, 7, 7, 5}));
  EXPECT_EQ(corners.thresholds, (LevelThresholds{5, 7, 7, 5}));
  EXPECT_EQ(det->adaptive()->thresholds(), (LevelThresholds{5, 4, 3, 3}));
}

}  // namespace
}  // namespace aeroptam::fast
