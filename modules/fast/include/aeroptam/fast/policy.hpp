#pragma once
// Selection of the FAST threshold scheme by name, and the tracker's one corner detector for all of
// them.
//
// Responsible for: the policy names ("fixed", "adaptive", "ethz", "orb-grid"), the plain config
// struct that holds every scheme's parameters (YAML-friendly; the loader lives elsewhere), the
// factory of image::ThresholdPolicy objects, and CornerDetector, which hides whether a frame's
// corners come from image::FastDetector with a policy or from the ORB-SLAM grid detector. Not
// responsible for: YAML parsing, or deciding keyframes.
//
// Suggested YAML layout (names as the fields below):
//   fast:
//     policy: adaptive            # fixed | adaptive | ethz | orb-grid
//     fixed:    { thresh_i: [10, 15, 15, 10] }
//     adaptive: { num_i: [4000, 1000, 400, 150], thresh_i: [10, 15, 15, 10], min_thresh_i: [3, 3, 2, 2],
//                 max_thresh_i: [10, 15, 15, 10], least_num: 150, step_policy: proportional, ... }
//     ethz:     { max_patches_per_frame: 1000, adaptive_thrs_mult: 5, ... }
//     orb_grid: { cell_size: 30, ini_th_fast: 20, min_th_fast: 7, nonmax_suppression: false }
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "aeroptam/core/result.hpp"
#include "aeroptam/fast/adaptive_thresholds.hpp"
#include "aeroptam/fast/ethz_thresholds.hpp"
#include "aeroptam/fast/orb_grid.hpp"
#include "aeroptam/image/fast_detector.hpp"

namespace aeroptam::fast {

/// The threshold schemes of the study.
enum class FastPolicy {
  fixed,     ///< PTAM: thresholds 10, 15, 15, 10 on every frame
  adaptive,  ///< the paper's mechanism (AdaptiveThresholds); the default of `aeroptam run`
  ethz,      ///< ethzasl_ptam's +-1-per-frame controller (EthzThresholds)
  orb_grid,  ///< ORB-SLAM's per-cell retry (OrbGridDetector; not a ThresholdPolicy)
};

/// "fixed", "adaptive", "ethz", "orb-grid".
std::string to_string(FastPolicy policy);
/// Parses to_string()'s names; the one-line error names `field` and lists the accepted names.
Result<FastPolicy> parse_fast_policy(std::string_view text, const std::string& field = "fast.policy");

/// PTAM's fixed thresholds.
struct FixedFastConfig {
  /// Thresholds of levels 0..3, each in [0, 255]. PTAM: 10, 15, 15, 10.
  image::LevelThresholds thresh_i = image::kPtamFastThresholds;
  /// Names the first bad field ("fast.fixed.thresh_i[<level>]"), or success.
  Status validate() const;
};

/// Every scheme's parameters; `policy` selects one.
struct FastPolicyConfig {
  /// The scheme in use. Default: the paper's adaptive thresholds.
  FastPolicy policy = FastPolicy::adaptive;
  FixedFastConfig fixed;
  AdaptiveFastConfig adaptive;
  EthzFastConfig ethz;
  OrbGridConfig orb_grid;

  /// Validates every scheme's block (a typo in an unused block is still reported); names the first
  /// bad field, or success.
  Status validate() const;
};

/// A threshold policy for FastDetector: "fixed", "adaptive" or "ethz" (with its block of
/// `config`, validated here). "orb-grid" is an error: it is a detector, not a per-level threshold;
/// use CornerDetector. Unknown names are an error listing the accepted names.
Result<std::unique_ptr<image::ThresholdPolicy>> make_threshold_policy(const std::string& name,
                                                                      const FastPolicyConfig& config);
/// Same, for config.policy.
Result<std::unique_ptr<image::ThresholdPolicy>> make_threshold_policy(const FastPolicyConfig& config);

/// The tracker's corner detector for any scheme: FastDetector with the scheme's ThresholdPolicy,
/// or the ORB-SLAM grid detector when the scheme is orb-grid. Mapper candidates come from
/// FastDetector::detect_candidates in every case (it works on any FrameCorners). One per tracker;
/// not thread-safe; two are independent. Movable.
class CornerDetector {
 public:
  /// Errors (one line naming the field) if `config` or `fast_config` is invalid.
  static Result<CornerDetector> create(const FastPolicyConfig& config, const image::FastConfig& fast_config = {});

  /// The tracker's corners of every level of `pyramid` into `out` (buffers reused); returns the
  /// final counts. `is_keyframe_candidate` is the tracker's flag that this frame may become a
  /// keyframe (the adaptive policy runs its lowering loop on such frames). For the adaptive
  /// policy a frame boundary is marked (AdaptiveThresholds::begin_frame()) before detecting.
  image::LevelCounts detect(const image::ImagePyramid& pyramid, image::FrameCorners& out,
                            bool is_keyframe_candidate = false);

  /// Mapper candidates of a keyframe (FastDetector::detect_candidates).
  void detect_candidates(const image::ImagePyramid& pyramid, const image::FrameCorners& corners,
                         image::FrameCandidates& out, bool with_weak = false);

  /// The paper's least_num test for the adaptive policy (AdaptiveThresholds::is_keyframe_candidate);
  /// true for the other schemes, which have no such test.
  bool is_keyframe_candidate(const image::LevelCounts& counts) const;

  FastPolicy policy() const { return policy_; }
  /// Name for logs and tables (the policy's name(), or "orb-grid").
  std::string name() const;
  /// The threshold policy in use; null for orb-grid.
  const image::ThresholdPolicy* threshold_policy() const;
  /// The adaptive policy's state (last_frame() etc.); null for the other schemes.
  const AdaptiveThresholds* adaptive() const { return adaptive_; }
  /// The grid detector (last_stats()); null unless orb-grid.
  const OrbGridDetector* orb_grid() const { return grid_ ? &*grid_ : nullptr; }
  image::FastDetector& fast_detector() { return fast_; }

 private:
  CornerDetector(FastPolicy policy, image::FastDetector fast, AdaptiveThresholds* adaptive,
                 std::optional<OrbGridDetector> grid);

  FastPolicy policy_;
  image::FastDetector fast_;
  AdaptiveThresholds* adaptive_ = nullptr;  // owned by fast_ (its policy), stable across moves
  std::optional<OrbGridDetector> grid_;
};

}  // namespace aeroptam::fast
