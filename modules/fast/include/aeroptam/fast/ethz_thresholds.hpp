#pragma once
// ethzasl_ptam's adaptive FAST thresholds (KeyFrame::MakeKeyFrame_Lite with AdaptiveThrs), a
// baseline for the adaptive-threshold study.
//
// Responsible for: the per-frame +-1 controller. After every frame's detection, each level's
// threshold moves one grey level towards the count target
//   target_i = AdaptiveThrsMult * MaxPatchesPerFrame / 2^i
// (up if the count is above the target, down if below, unchanged if equal), to be used from the
// next frame; no re-detection of the same frame, keyframe flag ignored. ethzasl_ptam keeps the
// offset unbounded; here it is bounded to [min_thresh_i, max_thresh_i] (default FAST's whole range
// [0, 255], i.e. as faithful as a valid threshold allows). Not responsible for: detection
// (image::FastDetector) or keyframe decisions.
//
// Targets with the defaults (MaxPatchesPerFrame = 1000, PTAM's tracker default, and
// AdaptiveThrsMult = 5): 5000, 2500, 1250, 625 corners for levels 0..3. ethzasl_ptam's ROS
// dynamic-reconfigure default MaxPatchesPerFrame is 500 (targets 2500, 1250, 625, 312.5).
// Levels the pyramid does not have count 0 and drift to min_thresh_i; harmless, they are unused.
//
// Threading: one policy per FastDetector, tracker thread only.
#include <string>

#include "aeroptam/core/result.hpp"
#include "aeroptam/image/fast_detector.hpp"

namespace aeroptam::fast {

/// ethzasl_ptam's parameters (its names in the comments).
struct EthzFastConfig {
  /// Tracker.MaxPatchesPerFrame, > 0.
  double max_patches_per_frame = 1000.0;
  /// AdaptiveThrsMult, > 0.
  double adaptive_thrs_mult = 5.0;
  /// Base thresholds Thres_lvl0..3 (PTAM's), the start of the controller.
  image::LevelThresholds thresh_i = image::kPtamFastThresholds;
  /// Bounds of the controlled thresholds, 0 <= min <= thresh_i <= max <= 255.
  image::LevelThresholds min_thresh_i{0, 0, 0, 0};
  image::LevelThresholds max_thresh_i{255, 255, 255, 255};

  /// Count target of `level`: adaptive_thrs_mult * max_patches_per_frame / 2^level.
  double target(int level) const;
  /// Names the first bad field ("fast.ethz.<field>"), or success.
  Status validate() const;
};

/// The +-1-per-frame controller. Not thread-safe; owned by one FastDetector.
class EthzThresholds final : public image::ThresholdPolicy {
 public:
  /// `config` must be valid (checked).
  explicit EthzThresholds(EthzFastConfig config = {});

  image::LevelThresholds thresholds() const override { return thresh_; }
  /// thresh_i += sign(counts_i - target_i), clamped to the bounds.
  void update(const image::LevelCounts& counts, bool is_keyframe_candidate) override;
  std::string name() const override { return "ethz"; }

  const EthzFastConfig& config() const { return config_; }

 private:
  EthzFastConfig config_;
  image::LevelThresholds thresh_{};
};

}  // namespace aeroptam::fast
