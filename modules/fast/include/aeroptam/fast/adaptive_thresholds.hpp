#pragma once
// The paper's adaptive FAST thresholds (improved PTAM, Sec. III.A, Fig. 1, steps 1-4) as an
// image::ThresholdPolicy.
//
// Responsible for: choosing the per-level FAST threshold thresh_i from the corner counts num_pyr_i
// (lowering it on frames that may become keyframes until num_pyr_i >= num_i or thresh_i <=
// min_thresh_i, raising it again when counts show the light has returned), and the least_num
// keyframe test. Not responsible for: detecting corners (image::FastDetector runs the rounds this
// policy asks for), deciding keyframes (the tracker; it asks is_keyframe_candidate() as one more
// condition), recording the pose (step 4 is the tracker adding the keyframe with its pose).
//
// The paper's procedure, per keyframe: (1) count num_pyr_i on levels 0..3; (2) if num_pyr_0 +
// num_pyr_1 < least_num the frame is not a keyframe; (3) where num_pyr_i < num_i, "an adaptive
// method" lowers thresh_i until num_pyr_i >= num_i or thresh_i <= min_thresh_i; (4) record the pose.
// How it maps onto the per-frame protocol of image::ThresholdPolicy:
//  - The lowering loop (step 3) runs on frames the tracker flags is_keyframe_candidate (PTAM's
//    keyframe preconditions that do not need this frame's tracking result), and on every frame
//    when apply_every_frame is set. One detection round is one pass of the loop: update() lowers
//    every level still short of num_i and above min_thresh_i, wants_redetect() asks FastDetector
//    for another round on the same frame; at most max_rounds rounds per frame (the paper gives no
//    bound). The lowered thresholds PERSIST to the following frames, so a dim scene keeps low
//    thresholds and the next candidate frame starts where the last one stopped.
//  - Step 2 is applied to the FINAL counts, after the loop (is_keyframe_candidate()): the paper
//    lists the test before the loop, but taken literally a scene too dim to pass least_num at the
//    current thresholds would never get lower thresholds, which is exactly the scene the mechanism
//    is for. least_num_before_adapting = true restores the literal order (no loop on a frame whose
//    first-round counts fail least_num) for the study.
//  - The paper adapts "both num_i and thresh_i" without saying how; num_i stays fixed here (it is
//    the target; lowering it would only redefine success) and min_thresh_i ends the loop instead.
//  - Raising (not in the paper; the issue asks for it so that bright scenes are not flooded): at
//    the end of every frame (raise_every_frame; otherwise only of frames that ran the loop), a
//    level with num_pyr_i > raise_factor * num_i that was not lowered during this frame gets
//    thresh_i += raise_step, at most max_thresh_i. Raising never re-detects the current frame; it
//    takes effect from the next frame, one step per frame. The band [num_i, raise_factor * num_i]
//    is the hysteresis between lowering and raising: it must be wider than the change of the count
//    over one threshold step (measured on our real sequences: x1.1-1.5 per step, up to x2 at
//    thresholds 3-4 on noisy frames; raise_factor = 3 leaves room).
//
// Threading: one policy per FastDetector, called on the tracker's thread only.
#include <array>
#include <string>
#include <string_view>

#include "aeroptam/core/result.hpp"
#include "aeroptam/image/fast_detector.hpp"

namespace aeroptam::fast {

using image::LevelCounts;
using image::LevelThresholds;

/// One integer per pyramid level (index = level).
using PerLevel = std::array<int, image::kMaxLevels>;

/// How the loop lowers thresh_i in one round (the paper: "an adaptive method").
enum class StepPolicy {
  /// thresh' = floor(thresh * max(min_factor, (num_pyr_i / num_i)^gamma)), at least 1 lower and
  /// not below min_thresh_i. Rationale: on our real frames the FAST count grows roughly as
  /// thresh^-k with k ~ 1.6 between thresholds 12 and 4, so (num_pyr/num)^(1/k) would land on the
  /// target in one round; gamma = 0.5 < 1/k under-steps slightly (never lower than needed, at the
  /// cost of a second round now and then), min_factor bounds one round to halving.
  proportional,
  /// thresh' = max(min_thresh_i, thresh - fixed_step): the simplest controller, one grey level (or
  /// fixed_step) per round.
  fixed_step,
};

/// "proportional" / "fixed_step".
std::string to_string(StepPolicy policy);
/// Parses to_string()'s names; the error names `field` and lists the accepted names.
Result<StepPolicy> parse_step_policy(std::string_view text, const std::string& field = "fast.adaptive.step_policy");

/// Parameters of the adaptive policy, with the paper's names (num_i, thresh_i, min_thresh_i,
/// least_num). Counts are corners per level; thresholds are FAST grey-level differences [0, 255].
/// The count defaults are for a 640x480 level 0; scale_targets_to_image() adapts them to another
/// image size (by area).
struct AdaptiveFastConfig {
  /// Target corner counts num_i per level: FAST should find at least this many. 0 switches level
  /// i's control off (use it for levels the pyramid does not have). Default 4000, 1000, 400, 150
  /// for 640x480 (3000, 750, 300, 112 at 640x360). Chosen by measurement (bench/fast_study.sh):
  /// the patch search only looks at FAST corners, so a map point is found only where a corner
  /// fired; in the dim meeting room 1000, 500, 250, 125 left 0.39 of the frames GOOD, these keep
  /// 1.00 (ATE 19 % -> 6.6 % of the path). Bright scenes are above them at PTAM's thresholds (the
  /// real clips have 14k-22k level-0 corners, the simulated survey 4.3k at 640x360) and are left
  /// alone; level 0 of the normal-light meeting room (2.8k) gets a lower threshold and tracks the
  /// whole approach (554 vs 200 frames, and less error on the frames both track).
  PerLevel num_i{4000, 1000, 400, 150};
  /// Initial thresholds thresh_i: PTAM's 10, 15, 15, 10.
  LevelThresholds thresh_i = image::kPtamFastThresholds;
  /// Floors min_thresh_i: the loop stops at these. Default 3, 3, 2, 2. On a flat image with
  /// Gaussian sensor noise sigma = 2 grey levels FAST-9 finds 1249 / 243 / 42 noise corners on a
  /// 640x480 level 0 at thresholds 4 / 5 / 6, so low floors admit noise corners; but the loop stops
  /// as soon as num_i is reached, and on noisy dim frames the noise itself reaches it above the
  /// floor (the darkened real clips, noise sigma 4, stop at 4-7). Floors of 5, 4, 3, 3 kept the dim
  /// meeting room at ~1000 level-0 corners, a third of the target: too few to track it well.
  LevelThresholds min_thresh_i{3, 3, 2, 2};
  /// Ceilings for raising. Default = PTAM's thresholds: in a bright scene the policy returns to
  /// exactly PTAM's behaviour and never finds fewer corners than PTAM would.
  LevelThresholds max_thresh_i = image::kPtamFastThresholds;
  /// least_num: a frame with num_pyr_0 + num_pyr_1 < least_num is not a keyframe candidate (the
  /// paper gives no value). Default 150 = 10 % of num_0 + num_1: below that the mapper would get a
  /// few dozen candidates (after non-max suppression and the Shi-Tomasi test), too few to pay for
  /// the keyframe's bundle adjustment.
  int least_num = 150;

  /// Lowering rule, see StepPolicy.
  StepPolicy step_policy = StepPolicy::proportional;
  /// proportional: exponent gamma, > 0.
  double gamma = 0.5;
  /// proportional: smallest factor of one round, in (0, 1).
  double min_factor = 0.5;
  /// fixed_step: grey levels per round, >= 1.
  int fixed_step = 1;

  /// Raise thresh_i when num_pyr_i > raise_factor * num_i. > 1.
  double raise_factor = 3.0;
  /// Grey levels added per frame when raising; 0 disables raising. >= 0.
  int raise_step = 1;
  /// Raise at the end of every frame (true) or only of frames that ran the lowering loop.
  bool raise_every_frame = true;

  /// Run the lowering loop on every frame, not only on keyframe candidates (the paper: keyframes).
  bool apply_every_frame = false;
  /// Paper-literal order: skip the loop on a frame whose first-round counts fail least_num.
  bool least_num_before_adapting = false;
  /// Detection rounds per frame including the first, >= 1. Keep <= FastConfig::max_redetect_rounds
  /// + 1 (default 8 <= 9) or call AdaptiveThresholds::begin_frame() before every detection.
  int max_rounds = 8;

  /// Names the first bad field ("fast.adaptive.<field>[<level>]"), or success.
  Status validate() const;
};

/// `config` with num_i and least_num scaled by the image area relative to 640x480 (rounded; a
/// non-zero target stays >= 1). 640x360 gives 750, 375, 188, 94 and least_num 113. width, height
/// > 0 (checked).
AdaptiveFastConfig scale_targets_to_image(AdaptiveFastConfig config, int width, int height);

/// The lowering rule of one round for one level (config.step_policy), for a level with
/// count < num_i[level] and thresh > min_thresh_i[level]. Exposed so that tests and tools can
/// reproduce the sequence. Returns a value in [min_thresh_i[level], thresh - 1].
int lowered_threshold(const AdaptiveFastConfig& config, int level, int thresh, int count);

/// What happened on the latest frame (for logs, tests and the study's tables).
struct AdaptiveFrameRecord {
  LevelCounts first_counts{};               ///< counts of the first round (initial thresholds)
  LevelThresholds first_thresholds{};       ///< thresholds of the first round
  LevelCounts final_counts{};               ///< counts of the last round (the frame's corners)
  LevelThresholds final_thresholds{};       ///< thresholds of the last round
  LevelThresholds next_thresholds{};        ///< thresholds the next frame starts with (after raising)
  int rounds = 0;                           ///< detection rounds on this frame
  bool adapted = false;                     ///< the lowering loop was allowed to run on this frame
  bool keyframe_candidate = false;          ///< is_keyframe_candidate(final_counts)
  std::array<bool, image::kMaxLevels> lowered{};  ///< level lowered during this frame
  std::array<bool, image::kMaxLevels> raised{};   ///< level raised at the end of this frame
};

/// The paper's adaptive thresholds. State: the current thresholds (persist across frames) and the
/// current frame's loop. Not thread-safe; owned by one FastDetector.
class AdaptiveThresholds final : public image::ThresholdPolicy {
 public:
  /// `config` must be valid (checked; validate() it when loading).
  explicit AdaptiveThresholds(AdaptiveFastConfig config = {});

  LevelThresholds thresholds() const override { return thresh_; }
  /// One round of the loop. The first call of a frame (the previous call did not ask for a
  /// re-detection, or begin_frame() was called) starts a new frame.
  void update(const LevelCounts& counts, bool is_keyframe_candidate) override;
  /// True while the last round lowered some level (it was short of num_i and above min_thresh_i)
  /// and fewer than max_rounds rounds were done on this frame.
  bool wants_redetect() const override { return redetect_; }
  std::string name() const override { return "adaptive"; }

  /// Marks a frame boundary explicitly: the next update() starts a new frame even if the detector
  /// stopped a loop early (FastConfig::max_redetect_rounds smaller than max_rounds - 1); an
  /// unfinished frame is finished first (its raising applied). Optional with matching bounds.
  void begin_frame();

  /// The paper's step 2: num_pyr_0 + num_pyr_1 >= least_num.
  bool is_keyframe_candidate(const LevelCounts& counts) const;

  /// Counts of the latest update() (the latest detection round).
  const LevelCounts& last_counts() const { return last_counts_; }
  /// The latest frame; complete once wants_redetect() is false.
  const AdaptiveFrameRecord& last_frame() const { return record_; }
  const AdaptiveFastConfig& config() const { return config_; }

 private:
  void start_frame(const LevelCounts& counts, bool is_keyframe_candidate);
  void finish_frame();

  AdaptiveFastConfig config_;
  LevelThresholds thresh_{};
  LevelCounts last_counts_{};
  AdaptiveFrameRecord record_{};
  bool redetect_ = false;   // the frame's loop continues with the next update()
  bool in_frame_ = false;   // a frame was started and not finished
};

}  // namespace aeroptam::fast
