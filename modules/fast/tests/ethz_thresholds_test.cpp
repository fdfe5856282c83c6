#include "aeroptam/fast/ethz_thresholds.hpp"

#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "synthetic_contrast.hpp"
#include "test_support.hpp"

namespace aeroptam::fast {
namespace {

using image::LevelCounts;
using image::LevelThresholds;

TEST(EthzFastConfig, DefaultTargetsAreFiveTimesMaxPatchesHalvedPerLevel) {
  const EthzFastConfig c;
  EXPECT_TRUE(c.validate().ok());
  EXPECT_DOUBLE_EQ(c.target(0), 5000.0);
  EXPECT_DOUBLE_EQ(c.target(1), 2500.0);
  EXPECT_DOUBLE_EQ(c.target(2), 1250.0);
  EXPECT_DOUBLE_EQ(c.target(3), 625.0);
  EXPECT_EQ(c.thresh_i, image::kPtamFastThresholds);
}

TEST(EthzFastConfig, ValidateNamesTheBadField) {
  EthzFastConfig c;
  c.max_patches_per_frame = 0.0;
  EXPECT_EQ(c.validate().error().message.rfind("fast.ethz.max_patches_per_frame:", 0), 0u);
  c = {};
  c.adaptive_thrs_mult = -1.0;
  EXPECT_EQ(c.validate().error().message.rfind("fast.ethz.adaptive_thrs_mult:", 0), 0u);
  c = {};
  c.min_thresh_i[2] = 16;  // above thresh_i[2] = 15
  EXPECT_EQ(c.validate().error().message.rfind("fast.ethz.thresh_i[2]:", 0), 0u);
  c = {};
  c.max_thresh_i[3] = 300;
  EXPECT_EQ(c.validate().error().message.rfind("fast.ethz.max_thresh_i[3]:", 0), 0u);
}

TEST(EthzThresholds, PlusOrMinusOnePerFrameTowardsTheTarget) {
  EthzThresholds p;
  EXPECT_EQ(p.name(), "ethz");
  p.update(LevelCounts{{4999, 2501, 1250, 0}}, false);
  EXPECT_FALSE(p.wants_redetect());
  EXPECT_EQ(p.thresholds(), (LevelThresholds{9, 16, 15, 9}));  // below: -1; above: +1; equal: 0
  p.update(LevelCounts{{4999, 2501, 1250, 0}}, true);          // the keyframe flag changes nothing
  EXPECT_EQ(p.thresholds(), (LevelThresholds{8, 17, 15, 8}));
  p.update(LevelCounts{{5001, 0, 1251, 625}}, false);
  EXPECT_EQ(p.thresholds(), (LevelThresholds{9, 16, 16, 8}));
}

TEST(EthzThresholds, BoundedToMinAndMax) {
  EthzFastConfig c;
  c.thresh_i = {2, 2, 254, 254};
  c.min_thresh_i = {1, 1, 1, 1};
  c.max_thresh_i = {255, 255, 255, 255};
  EthzThresholds p(c);
  for (int i = 0; i < 5; ++i) p.update(LevelCounts{{0, 0, 100000, 100000}}, false);
  EXPECT_EQ(p.thresholds(), (LevelThresholds{1, 1, 255, 255}));
}

TEST(EthzThresholds, WithFastDetectorOneRoundPerFrameAndTheRuleOnRealCounts) {
  const testing::RandomChecker texture(7, 640, 480);
  const image::ImagePyramid dim = testing::pyramid_of(texture.render(128.0, 20.0));
  EthzThresholds policy;
  std::vector<testing::Round> log;
  image::FastDetector det({}, std::make_unique<testing::RecordingPolicy>(&policy, &log));
  image::FrameCorners corners;
  std::vector<int> level0;
  for (int frame = 0; frame < 12; ++frame) {
    log.clear();
    const LevelThresholds before = policy.thresholds();
    det.detect(dim, corners, frame % 3 == 0);
    ASSERT_EQ(log.size(), 1u);  // never re-detects
    EXPECT_EQ(corners.rounds, 1);
    EXPECT_EQ(log[0].counts.corners, testing::counts_at(dim, before).corners);
    for (int l = 0; l < 4; ++l) {
      const auto i = static_cast<std::size_t>(l);
      const double d = log[0].counts.corners[i] - policy.config().target(l);
      EXPECT_EQ(policy.thresholds()[i], before[i] + (d > 0) - (d < 0)) << "frame " << frame << " level " << l;
    }
    level0.push_back(before[0]);
  }
  // Level 0 walks down one per frame from 10 and ends in ethzasl_ptam's limit cycle around the
  // target (here between 6 and 7: 6891 corners at 6 > 5000 > 3013 at 7).
  std::printf("ethz level-0 thresholds over 12 dim frames:");
  for (int t : level0) std::printf(" %d", t);
  std::printf("\n");
  EXPECT_EQ(level0[0], 10);
  EXPECT_EQ(level0[4], 6);
  EXPECT_EQ(level0[5], 7);
  EXPECT_EQ(level0[6], 6);
}

}  // namespace
}  // namespace aeroptam::fast
