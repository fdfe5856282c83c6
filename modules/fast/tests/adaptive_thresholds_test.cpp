#include "aeroptam/fast/adaptive_thresholds.hpp"

#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "synthetic_contrast.hpp"
#include "test_support.hpp"

namespace aeroptam::fast {
namespace {

using image::LevelCounts;
using image::LevelThresholds;
using testing::Round;

LevelCounts counts(int a, int b, int c, int d) { return LevelCounts{{a, b, c, d}}; }

// ---------------------------------------------------------------------------------------------
// Configuration

TEST(AdaptiveFastConfig, DefaultsAreValidAndDocumented) {
  const AdaptiveFastConfig c;
  EXPECT_TRUE(c.validate().ok());
  EXPECT_EQ(c.num_i, (PerLevel{4000, 1000, 400, 150}));
  EXPECT_EQ(c.thresh_i, (LevelThresholds{10, 15, 15, 10}));
  EXPECT_EQ(c.min_thresh_i, (LevelThresholds{3, 3, 2, 2}));
  EXPECT_EQ(c.max_thresh_i, (LevelThresholds{10, 15, 15, 10}));
  EXPECT_EQ(c.least_num, 150);
  EXPECT_EQ(c.step_policy, StepPolicy::proportional);
  EXPECT_FALSE(c.apply_every_frame);
}

TEST(AdaptiveFastConfig, ValidateNamesTheBadField) {
  struct Case {
    void (*mutate)(AdaptiveFastConfig&);
    const char* field;
  };
  const Case cases[] = {
      {[](AdaptiveFastConfig& c) { c.num_i[2] = -1; }, "fast.adaptive.num_i[2]"},
      {[](AdaptiveFastConfig& c) { c.min_thresh_i[1] = -1; }, "fast.adaptive.min_thresh_i[1]"},
      {[](AdaptiveFastConfig& c) { c.thresh_i[3] = 2; }, "fast.adaptive.thresh_i[3]"},  // below min 3
      {[](AdaptiveFastConfig& c) { c.max_thresh_i[0] = 9; }, "fast.adaptive.max_thresh_i[0]"},  // below thresh 10
      {[](AdaptiveFastConfig& c) { c.max_thresh_i[0] = 256; }, "fast.adaptive.max_thresh_i[0]"},
      {[](AdaptiveFastConfig& c) { c.least_num = -5; }, "fast.adaptive.least_num"},
      {[](AdaptiveFastConfig& c) { c.gamma = 0.0; }, "fast.adaptive.gamma"},
      {[](AdaptiveFastConfig& c) { c.min_factor = 1.0; }, "fast.adaptive.min_factor"},
      {[](AdaptiveFastConfig& c) { c.fixed_step = 0; }, "fast.adaptive.fixed_step"},
      {[](AdaptiveFastConfig& c) { c.raise_factor = 1.0; }, "fast.adaptive.raise_factor"},
      {[](AdaptiveFastConfig& c) { c.raise_step = -1; }, "fast.adaptive.raise_step"},
      {[](AdaptiveFastConfig& c) { c.max_rounds = 0; }, "fast.adaptive.max_rounds"},
  };
  for (const Case& k : cases) {
    AdaptiveFastConfig c = testing::hand_config();
    k.mutate(c);
    const Status s = c.validate();
    ASSERT_FALSE(s.ok()) << k.field;
    EXPECT_EQ(s.error().message.rfind(k.field, 0), 0u) << s.error().message;
    EXPECT_EQ(s.error().message.find('\n'), std::string::npos);
  }
}

TEST(AdaptiveFastConfig, TargetsScaleWithImageArea) {
  const AdaptiveFastConfig c = scale_targets_to_image(testing::hand_config(), 640, 360);
  EXPECT_EQ(c.num_i, (PerLevel{750, 375, 188, 94}));
  EXPECT_EQ(c.least_num, 113);
  EXPECT_EQ(scale_targets_to_image(AdaptiveFastConfig{}, 640, 480).num_i, AdaptiveFastConfig{}.num_i);
  AdaptiveFastConfig off = testing::hand_config();
  off.num_i[3] = 0;
  EXPECT_EQ(scale_targets_to_image(off, 64, 48).num_i[3], 0);  // off stays off
  EXPECT_EQ(scale_targets_to_image(off, 64, 48).num_i[2], 3);  // 250 / 100 = 2.5 -> 3
}

TEST(StepPolicy, NamesRoundTripAndErrorsNameTheField) {
  for (StepPolicy p : {StepPolicy::proportional, StepPolicy::fixed_step}) {
    const Result<StepPolicy> r = parse_step_policy(to_string(p));
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(*r, p);
  }
  const Result<StepPolicy> bad = parse_step_policy("halving");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message, "fast.adaptive.step_policy: expected one of proportional, fixed_step, got 'halving'");
}

// ---------------------------------------------------------------------------------------------
// The step rule

TEST(LoweredThreshold, ProportionalRuleByHand) {
  const AdaptiveFastConfig c = testing::hand_config();  // gamma 0.5, min_factor 0.5, num 1000/500/250/125, floors 5/4/3/3
  EXPECT_EQ(lowered_threshold(c, 0, 10, 0), 5);      // factor clamped to 0.5
  EXPECT_EQ(lowered_threshold(c, 0, 10, 100), 5);    // sqrt(0.1) = 0.316 -> 0.5
  EXPECT_EQ(lowered_threshold(c, 0, 10, 250), 5);    // sqrt(0.25) = 0.5 exactly
  EXPECT_EQ(lowered_threshold(c, 0, 10, 640), 8);    // sqrt(0.64) = 0.8 exactly: 8, not 7
  EXPECT_EQ(lowered_threshold(c, 0, 10, 900), 9);    // 9.49 -> 9
  EXPECT_EQ(lowered_threshold(c, 0, 10, 999), 9);    // 9.995 -> 9: at least one lower
  EXPECT_EQ(lowered_threshold(c, 1, 15, 0), 7);      // 7.5 -> 7
  EXPECT_EQ(lowered_threshold(c, 1, 15, 490), 14);   // 14.85 -> 14
  EXPECT_EQ(lowered_threshold(c, 1, 15, 320), 12);   // 15 * 0.8 = 12
  EXPECT_EQ(lowered_threshold(c, 0, 8, 0), 5);       // 4 -> floor 5
  EXPECT_EQ(lowered_threshold(c, 1, 7, 0), 4);       // 3.5 -> 3 -> floor 4
  EXPECT_EQ(lowered_threshold(c, 3, 6, 0), 3);       // 3
  EXPECT_EQ(lowered_threshold(c, 0, 6, 999), 5);     // 5.99 -> 5
  AdaptiveFastConfig g = c;
  g.gamma = 1.0;
  EXPECT_EQ(lowered_threshold(g, 0, 10, 700), 7);   // linear: 10 * 0.7
  g.min_factor = 0.2;
  EXPECT_EQ(lowered_threshold(g, 2, 15, 0), 3);     // 15 * 0.2 = 3 = floor
}

TEST(LoweredThreshold, FixedStepRuleByHand) {
  AdaptiveFastConfig c = testing::hand_config();
  c.step_policy = StepPolicy::fixed_step;
  EXPECT_EQ(lowered_threshold(c, 0, 10, 0), 9);
  EXPECT_EQ(lowered_threshold(c, 0, 10, 999), 9);
  EXPECT_EQ(lowered_threshold(c, 0, 6, 0), 5);
  c.fixed_step = 2;
  EXPECT_EQ(lowered_threshold(c, 1, 15, 0), 13);
  EXPECT_EQ(lowered_threshold(c, 1, 5, 0), 4);  // floor
}

// ---------------------------------------------------------------------------------------------
// The per-frame protocol, driven by hand (no image)

TEST(AdaptiveThresholds, NonCandidateFrameKeepsThresholds) {
  AdaptiveThresholds p(testing::hand_config());
  p.update(counts(0, 0, 0, 0), /*is_keyframe_candidate=*/false);
  EXPECT_FALSE(p.wants_redetect());
  EXPECT_EQ(p.thresholds(), image::kPtamFastThresholds);
  EXPECT_FALSE(p.last_frame().adapted);
  EXPECT_EQ(p.last_frame().rounds, 1);
  EXPECT_EQ(p.name(), "adaptive");
}

TEST(AdaptiveThresholds, CandidateFrameLowersUntilTargetsAreMet) {
  AdaptiveThresholds p(testing::hand_config());
  p.update(counts(0, 100, 200, 124), true);  // every level short of 1000/500/250/125
  EXPECT_TRUE(p.wants_redetect());
  // 10 * 0.5; 15 * max(0.5, sqrt(0.2) = 0.447) = 7.5; 15 * sqrt(0.8) = 13.4; 10 * sqrt(0.992) = 9.96
  EXPECT_EQ(p.thresholds(), (LevelThresholds{5, 7, 13, 9}));
  p.update(counts(1500, 499, 250, 130), true);  // level 1 still 1 short
  EXPECT_TRUE(p.wants_redetect());
  EXPECT_EQ(p.thresholds(), (LevelThresholds{5, 6, 13, 9}));  // 7 * 0.9990 = 6.99 -> 6
  p.update(counts(1500, 520, 250, 130), true);
  EXPECT_FALSE(p.wants_redetect());
  const AdaptiveFrameRecord& r = p.last_frame();
  EXPECT_EQ(r.rounds, 3);
  EXPECT_TRUE(r.adapted);
  EXPECT_EQ(r.first_thresholds, image::kPtamFastThresholds);
  EXPECT_EQ(r.first_counts.corners, counts(0, 100, 200, 124).corners);
  EXPECT_EQ(r.final_thresholds, (LevelThresholds{5, 6, 13, 9}));
  EXPECT_EQ(r.final_counts.corners, counts(1500, 520, 250, 130).corners);
  EXPECT_EQ(r.next_thresholds, (LevelThresholds{5, 6, 13, 9}));  // persist
  EXPECT_EQ(p.last_counts().corners, r.final_counts.corners);
  EXPECT_TRUE(r.keyframe_candidate);  // 1500 + 520 >= 150
  // The next frame starts where this one stopped.
  p.update(counts(1200, 600, 300, 200), false);
  EXPECT_FALSE(p.wants_redetect());
  EXPECT_EQ(p.last_frame().first_thresholds, (LevelThresholds{5, 6, 13, 9}));
  EXPECT_EQ(p.last_frame().rounds, 1);
}

TEST(AdaptiveThresholds, FloorsEndTheLoop) {
  AdaptiveThresholds p(testing::hand_config());
  const LevelCounts none = counts(0, 0, 0, 0);
  p.update(none, true);
  EXPECT_EQ(p.thresholds(), (LevelThresholds{5, 7, 7, 5}));
  p.update(none, true);
  EXPECT_EQ(p.thresholds(), (LevelThresholds{5, 4, 3, 3}));  // level 0 already at its floor
  EXPECT_TRUE(p.wants_redetect());
  p.update(none, true);
  EXPECT_FALSE(p.wants_redetect());  // every level at its floor
  EXPECT_EQ(p.last_frame().rounds, 3);
  EXPECT_EQ(p.thresholds(), p.config().min_thresh_i);
  EXPECT_FALSE(p.last_frame().keyframe_candidate);
}

TEST(AdaptiveThresholds, MaxRoundsBoundsOneFrameAndTheNextFrameContinues) {
  AdaptiveFastConfig c = testing::hand_config();
  c.step_policy = StepPolicy::fixed_step;
  c.max_rounds = 3;
  AdaptiveThresholds p(c);
  const LevelCounts low = counts(0, 1000, 1000, 1000);  // only level 0 short
  p.update(low, true);
  p.update(low, true);
  EXPECT_TRUE(p.wants_redetect());
  p.update(low, true);                // third round: lowers again but may not ask for another
  EXPECT_FALSE(p.wants_redetect());
  EXPECT_EQ(p.last_frame().rounds, 3);
  EXPECT_EQ(p.last_frame().final_thresholds[0], 8);  // thresholds of the frame's last corners
  EXPECT_EQ(p.thresholds()[0], 7);                   // the lowering of round 3 applies next frame
  p.update(low, true);                               // next frame
  EXPECT_EQ(p.last_frame().first_thresholds[0], 7);
  EXPECT_EQ(p.thresholds()[0], 6);
}

TEST(AdaptiveThresholds, ZeroTargetSwitchesALevelOff) {
  AdaptiveFastConfig c = testing::hand_config();
  c.num_i = {1000, 500, 0, 0};  // a two-level pyramid
  AdaptiveThresholds p(c);
  p.update(counts(2000, 1000, 0, 0), true);
  EXPECT_FALSE(p.wants_redetect());
  EXPECT_EQ(p.thresholds(), image::kPtamFastThresholds);
}

TEST(AdaptiveThresholds, LeastNumClassifiesOnLevelsZeroAndOne) {
  AdaptiveFastConfig c = testing::hand_config();
  c.least_num = 150;
  const AdaptiveThresholds p(c);
  EXPECT_FALSE(p.is_keyframe_candidate(counts(100, 49, 5000, 5000)));  // levels 2-3 do not count
  EXPECT_TRUE(p.is_keyframe_candidate(counts(100, 50, 0, 0)));
  EXPECT_TRUE(p.is_keyframe_candidate(counts(0, 150, 0, 0)));
  EXPECT_FALSE(p.is_keyframe_candidate(counts(0, 0, 0, 0)));
}

TEST(AdaptiveThresholds, LeastNumIsTestedOnTheFinalCountsByDefault) {
  AdaptiveThresholds p(testing::hand_config());
  p.update(counts(60, 40, 300, 200), true);  // 100 < least_num 150: lowered all the same
  EXPECT_TRUE(p.wants_redetect());
  p.update(counts(1100, 600, 300, 200), true);
  EXPECT_TRUE(p.last_frame().keyframe_candidate);
  EXPECT_FALSE(p.is_keyframe_candidate(p.last_frame().first_counts));
}

TEST(AdaptiveThresholds, PaperLiteralOrderSkipsTheLoopBelowLeastNum) {
  AdaptiveFastConfig c = testing::hand_config();
  c.least_num_before_adapting = true;
  AdaptiveThresholds p(c);
  p.update(counts(60, 40, 300, 200), true);  // fails least_num: "return to keyframe acquisition"
  EXPECT_FALSE(p.wants_redetect());
  EXPECT_FALSE(p.last_frame().adapted);
  EXPECT_FALSE(p.last_frame().keyframe_candidate);
  EXPECT_EQ(p.thresholds(), image::kPtamFastThresholds);
  p.update(counts(600, 400, 100, 200), true);  // passes: levels 0-2 lowered
  EXPECT_TRUE(p.last_frame().adapted);
  EXPECT_TRUE(p.wants_redetect());
  EXPECT_EQ(p.thresholds(), (LevelThresholds{7, 13, 9, 10}));  // 10*sqrt(.6)=7.7; 15*sqrt(.8)=13.4; 15*sqrt(.4)=9.5
}

TEST(AdaptiveThresholds, ApplyEveryFrameLowersOnOrdinaryFrames) {
  AdaptiveFastConfig c = testing::hand_config();
  c.apply_every_frame = true;
  AdaptiveThresholds p(c);
  p.update(counts(0, 500, 250, 125), false);
  EXPECT_TRUE(p.last_frame().adapted);
  EXPECT_EQ(p.thresholds()[0], 5);
}

TEST(AdaptiveThresholds, RaisesOneStepPerFrameUpToTheCeiling) {
  AdaptiveFastConfig c = testing::hand_config();
  c.thresh_i = {5, 4, 3, 3};
  AdaptiveThresholds p(c);
  const LevelCounts bright = counts(3001, 1501, 751, 375);  // level 3 exactly at 3 * 125: no raise
  for (int frame = 1; frame <= 12; ++frame) {
    p.update(bright, false);
    EXPECT_FALSE(p.wants_redetect());
    const LevelThresholds expect{std::min(10, 5 + frame), std::min(15, 4 + frame), std::min(15, 3 + frame), 3};
    EXPECT_EQ(p.thresholds(), expect) << "frame " << frame;
  }
  EXPECT_EQ(p.last_frame().raised, (std::array<bool, 4>{false, false, true, false}));  // 3 + 12 = 15 reached now
}

TEST(AdaptiveThresholds, RaiseOptions) {
  AdaptiveFastConfig c = testing::hand_config();
  c.thresh_i = {5, 4, 3, 3};
  c.raise_every_frame = false;
  AdaptiveThresholds p(c);
  p.update(counts(5000, 5000, 5000, 5000), false);  // not a candidate: no raise
  EXPECT_EQ(p.thresholds(), c.thresh_i);
  p.update(counts(5000, 5000, 5000, 5000), true);   // a candidate frame raises
  EXPECT_EQ(p.thresholds(), (LevelThresholds{6, 5, 4, 4}));
  c.raise_every_frame = true;
  c.raise_step = 0;
  AdaptiveThresholds off(c);
  off.update(counts(5000, 5000, 5000, 5000), true);
  EXPECT_EQ(off.thresholds(), c.thresh_i);
  c.raise_step = 3;
  AdaptiveThresholds big(c);
  big.update(counts(5000, 5000, 5000, 5000), false);
  EXPECT_EQ(big.thresholds(), (LevelThresholds{8, 7, 6, 6}));
}

TEST(AdaptiveThresholds, ALevelLoweredInAFrameIsNotRaisedAtItsEnd) {
  AdaptiveThresholds p(testing::hand_config());
  p.update(counts(900, 5000, 5000, 5000), true);  // level 0 short; levels 1-3 flooded but at max
  EXPECT_TRUE(p.wants_redetect());
  EXPECT_EQ(p.thresholds(), (LevelThresholds{9, 15, 15, 10}));
  p.update(counts(4000, 5000, 5000, 5000), true);  // overshoot on level 0
  EXPECT_FALSE(p.wants_redetect());
  EXPECT_EQ(p.thresholds()[0], 9);                 // not raised in the same frame
  p.update(counts(4000, 5000, 5000, 5000), false);
  EXPECT_EQ(p.thresholds()[0], 10);                // the next frame raises it
}

TEST(AdaptiveThresholds, BeginFrameClosesAnInterruptedLoop) {
  AdaptiveThresholds p(testing::hand_config());
  p.update(counts(0, 500, 250, 125), true);
  ASSERT_TRUE(p.wants_redetect());  // a detector with max_redetect_rounds = 0 would stop here
  p.begin_frame();
  EXPECT_FALSE(p.wants_redetect());
  EXPECT_EQ(p.last_frame().rounds, 1);
  p.update(counts(0, 500, 250, 125), true);  // a new frame, not round 2 of the old one
  EXPECT_EQ(p.last_frame().rounds, 1);
  EXPECT_EQ(p.last_frame().first_thresholds[0], 5);
  p.begin_frame();  // harmless between complete frames
  p.begin_frame();
  EXPECT_FALSE(p.wants_redetect());
}

// ---------------------------------------------------------------------------------------------
// With images and the real FastDetector

// The ladder's corners per block on levels 0..3 (see contrast_ladder()).
constexpr int kPerBlock[4] = {24, 16, 4, 1};

std::vector<int> ladder_4_to_13() {  // block k has contrast 4 + k % 10: seven blocks of each 4..13
  std::vector<int> c;
  for (int k = 0; k < 70; ++k) c.push_back(4 + k % 10);
  return c;
}

int ladder_count(int level, int t) {  // #corners on `level` at threshold t for ladder_4_to_13()
  const int above = t < 4 ? 10 : std::max(0, 13 - t);
  return kPerBlock[level] * 7 * above;
}

// Runs one frame through a FastDetector whose policy logs into `log`.
struct Harness {
  explicit Harness(AdaptiveFastConfig c) : policy(c) {}
  std::vector<Round> frame(const image::ImagePyramid& pyr, bool kf) {
    log.clear();
    image::FastDetector det({}, std::make_unique<testing::RecordingPolicy>(&policy, &log));
    det.detect(pyr, corners, kf);
    return log;
  }
  AdaptiveThresholds policy;
  std::vector<Round> log;
  image::FrameCorners corners;
};

TEST(AdaptiveWithImages, LadderCountsAreExact) {
  const image::ImagePyramid pyr = testing::pyramid_of(testing::contrast_ladder(ladder_4_to_13()));
  for (int l = 0; l < 4; ++l) {
    for (int t : {0, 3, 4, 5, 7, 10, 12, 13, 15}) EXPECT_EQ(testing::count_at(pyr, l, t), ladder_count(l, t)) << l << " " << t;
  }
}

AdaptiveFastConfig ladder_config() {
  AdaptiveFastConfig c = testing::hand_config();
  c.num_i = {1000, 500, 150, 40};
  return c;
}

TEST(AdaptiveWithImages, LadderProportionalSequenceByHand) {
  const image::ImagePyramid pyr = testing::pyramid_of(testing::contrast_ladder(ladder_4_to_13()));
  Harness h(ladder_config());
  const std::vector<Round> log = h.frame(pyr, true);
  ASSERT_EQ(log.size(), 2u);
  // Round 1 at PTAM's thresholds: 24*7*3, 0, 0, 7*3.
  EXPECT_EQ(log[0].thresholds, (LevelThresholds{10, 15, 15, 10}));
  EXPECT_EQ(log[0].counts.corners, counts(504, 0, 0, 21).corners);
  // 10*sqrt(504/1000) = 7.10 -> 7; 15*0.5 = 7.5 -> 7 (twice); 10*sqrt(21/40) = 7.25 -> 7.
  EXPECT_EQ(log[1].thresholds, (LevelThresholds{7, 7, 7, 7}));
  EXPECT_EQ(log[1].counts.corners, counts(1008, 672, 168, 42).corners);  // all >= num_i: done
  EXPECT_EQ(h.corners.thresholds, (LevelThresholds{7, 7, 7, 7}));
  EXPECT_EQ(h.corners.rounds, 2);
  EXPECT_EQ(h.corners.counts().corners, log[1].counts.corners);
  EXPECT_FALSE(h.policy.wants_redetect());
}

TEST(AdaptiveWithImages, LadderFixedStepSequenceByHandAndTheRoundBound) {
  const image::ImagePyramid pyr = testing::pyramid_of(testing::contrast_ladder(ladder_4_to_13()));
  AdaptiveFastConfig c = ladder_config();
  c.step_policy = StepPolicy::fixed_step;  // -1 per round, max_rounds 8
  Harness h(c);
  const std::vector<Round> log = h.frame(pyr, true);
  ASSERT_EQ(log.size(), 8u);
  // Level 0: 10 9 8 7 (1008 >= 1000) then stays; level 1: 15 .. 8 (560 >= 500 in round 8);
  // level 2 needs 7 (168 >= 150) but round 8 at 8 (140) is the last: 7 applies to the next frame;
  // level 3: 10 9 8 7 (42 >= 40).
  const int l0[8] = {10, 9, 8, 7, 7, 7, 7, 7};
  const int l3[8] = {10, 9, 8, 7, 7, 7, 7, 7};
  for (int r = 0; r < 8; ++r) {
    const auto u = static_cast<std::size_t>(r);
    EXPECT_EQ(log[u].thresholds, (LevelThresholds{l0[r], 15 - r, 15 - r, l3[r]})) << "round " << r;
    for (int l = 0; l < 4; ++l) {
      EXPECT_EQ(log[u].counts.corners[static_cast<std::size_t>(l)], ladder_count(l, log[u].thresholds[static_cast<std::size_t>(l)]));
    }
  }
  EXPECT_EQ(h.policy.last_frame().final_thresholds, (LevelThresholds{7, 8, 8, 7}));
  EXPECT_EQ(h.policy.thresholds(), (LevelThresholds{7, 8, 7, 7}));
  // The next candidate frame: one round at the carried-over thresholds, all targets met.
  const std::vector<Round> next = h.frame(pyr, true);
  ASSERT_EQ(next.size(), 1u);
  EXPECT_EQ(next[0].counts.corners, counts(1008, 560, 168, 42).corners);
}

TEST(AdaptiveWithImages, TooLittleContrastStopsAtTheFloors) {
  // Every block has contrast 3: no corner at any threshold >= 3.
  const image::ImagePyramid pyr = testing::pyramid_of(testing::contrast_ladder(std::vector<int>(70, 3)));
  Harness h(ladder_config());
  const std::vector<Round> log = h.frame(pyr, true);
  ASSERT_EQ(log.size(), 3u);
  EXPECT_EQ(log[0].thresholds, (LevelThresholds{10, 15, 15, 10}));
  EXPECT_EQ(log[1].thresholds, (LevelThresholds{5, 7, 7, 5}));
  EXPECT_EQ(log[2].thresholds, (LevelThresholds{5, 4, 3, 3}));  // floors: 3.5 -> 4, 3.5 -> 3, 2.5 -> 3
  for (const Round& r : log) EXPECT_EQ(r.counts.corners, counts(0, 0, 0, 0).corners);
  EXPECT_FALSE(h.policy.wants_redetect());
  EXPECT_FALSE(h.policy.last_frame().keyframe_candidate);
  // Later candidate frames do not loop again: one round each.
  EXPECT_EQ(h.frame(pyr, true).size(), 1u);
}

// Checks a frame's log against the documented rule and independent counts.
void expect_follows_rule(const image::ImagePyramid& pyr, const AdaptiveFastConfig& c, const std::vector<Round>& log) {
  ASSERT_FALSE(log.empty());
  for (std::size_t r = 0; r < log.size(); ++r) {
    EXPECT_EQ(log[r].counts.corners, testing::counts_at(pyr, log[r].thresholds).corners) << "round " << r;
    if (r + 1 == log.size()) break;
    for (int l = 0; l < 4; ++l) {
      const auto i = static_cast<std::size_t>(l);
      const int t = log[r].thresholds[i];
      const int n = log[r].counts.corners[i];
      const int expect = (n < c.num_i[i] && t > c.min_thresh_i[i]) ? lowered_threshold(c, l, t, n) : t;
      EXPECT_EQ(log[r + 1].thresholds[i], expect) << "round " << r + 1 << " level " << l;
    }
  }
  for (int l = 0; l < 4; ++l) {  // the loop ended: every level reached its target or its floor
    const auto i = static_cast<std::size_t>(l);
    EXPECT_TRUE(log.back().counts.corners[i] >= c.num_i[i] || log.back().thresholds[i] == c.min_thresh_i[i]) << l;
  }
}

TEST(AdaptiveWithImages, DimTextureReachesTargetsWhereFixedThresholdsDoNot) {
  const testing::RandomChecker texture(7, 640, 480);
  const image::ImagePyramid dim = testing::pyramid_of(texture.render(128.0, 20.0));
  const AdaptiveFastConfig c = testing::hand_config();  // num_i 1000, 500, 250, 125
  Harness h(c);
  const std::vector<Round> log = h.frame(dim, true);
  expect_follows_rule(dim, c, log);
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log[1].thresholds, (LevelThresholds{5, 7, 7, 5}));  // all far short: halved
  const LevelCounts fixed = testing::counts_at(dim, image::kPtamFastThresholds);
  const LevelCounts adaptive = h.corners.counts();
  std::printf("dim checker (amplitude 20): fixed 10/15/15/10 -> %d %d %d %d; adaptive %d/%d/%d/%d -> %d %d %d %d\n",
              fixed.corners[0], fixed.corners[1], fixed.corners[2], fixed.corners[3], h.corners.thresholds[0],
              h.corners.thresholds[1], h.corners.thresholds[2], h.corners.thresholds[3], adaptive.corners[0],
              adaptive.corners[1], adaptive.corners[2], adaptive.corners[3]);
  for (int l = 0; l < 4; ++l) {
    const auto i = static_cast<std::size_t>(l);
    EXPECT_GE(adaptive.corners[i], c.num_i[i]) << l;
    EXPECT_LT(fixed.corners[i] * 4, c.num_i[i]) << l;  // fixed finds under a quarter of the target
  }
  EXPECT_TRUE(h.policy.last_frame().keyframe_candidate);
}

TEST(AdaptiveWithImages, ThresholdsPersistRiseWhenContrastReturnsAndFallAgain) {
  const testing::RandomChecker texture(11, 640, 480);
  const image::ImagePyramid dim = testing::pyramid_of(texture.render(60.0, 20.0));
  const image::ImagePyramid bright = testing::pyramid_of(texture.render(128.0, 100.0));
  const AdaptiveFastConfig c = testing::hand_config();
  Harness h(c);
  expect_follows_rule(dim, c, h.frame(dim, true));
  const LevelThresholds adapted = h.policy.last_frame().final_thresholds;
  for (int l = 0; l < 4; ++l) EXPECT_LT(adapted[static_cast<std::size_t>(l)], c.thresh_i[static_cast<std::size_t>(l)]);

  // Ordinary dim frames keep the thresholds (raising by the rule after an overshoot of the
  // halving step); they never lower them and never re-detect.
  LevelThresholds t = h.policy.thresholds();
  for (int frame = 0; frame < 5; ++frame) {
    const std::vector<Round> log = h.frame(dim, false);
    ASSERT_EQ(log.size(), 1u);
    for (int l = 0; l < 4; ++l) {
      const auto i = static_cast<std::size_t>(l);
      const bool raise = log[0].counts.corners[i] > 3 * c.num_i[i] && t[i] < c.max_thresh_i[i];
      EXPECT_EQ(h.policy.thresholds()[i], t[i] + (raise ? 1 : 0)) << "frame " << frame << " level " << l;
    }
    t = h.policy.thresholds();
  }

  // Light returns: +1 per frame on every flooded level, back to PTAM's thresholds, then exactly
  // PTAM's corners (a bright scene is not flooded).
  for (int frame = 0; frame < 12; ++frame) {
    const std::vector<Round> log = h.frame(bright, frame % 4 == 0);  // candidates among them
    ASSERT_EQ(log.size(), 1u);
    for (int l = 0; l < 4; ++l) {
      const auto i = static_cast<std::size_t>(l);
      ASSERT_GT(log[0].counts.corners[i], 3 * c.num_i[i]);
      EXPECT_EQ(h.policy.thresholds()[i], std::min(c.max_thresh_i[i], t[i] + 1)) << "frame " << frame << " level " << l;
    }
    t = h.policy.thresholds();
  }
  EXPECT_EQ(t, image::kPtamFastThresholds);
  h.frame(bright, true);
  EXPECT_EQ(h.corners.counts().corners, testing::counts_at(bright, image::kPtamFastThresholds).corners);

  // Dark again: the next candidate frame lowers again by the rule.
  const std::vector<Round> again = h.frame(dim, true);
  expect_follows_rule(dim, c, again);
  EXPECT_GT(again.size(), 1u);
}

TEST(AdaptiveWithImages, NoisyDimTextureStaysAboveTheNoiseFloor) {
  // A dim texture with sensor noise sigma = 2: the floors keep the detector out of the noise.
  const testing::RandomChecker texture(5, 640, 480);
  const image::ImagePyramid pyr = testing::pyramid_of(testing::add_noise(texture.render(40.0, 8.0), 2.0, 99));
  const AdaptiveFastConfig c = testing::hand_config();
  Harness h(c);
  const std::vector<Round> log = h.frame(pyr, true);
  expect_follows_rule(pyr, c, log);
  for (int l = 0; l < 4; ++l) {
    EXPECT_GE(h.corners.thresholds[static_cast<std::size_t>(l)], c.min_thresh_i[static_cast<std::size_t>(l)]);
  }
}

}  // namespace
}  // namespace aeroptam::fast
