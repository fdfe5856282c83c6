#pragma once
// FAST corners on every pyramid level with a per-level threshold chosen by a pluggable policy
// (PTAM's KeyFrame::MakeKeyFrame_Lite / MakeKeyFrame_Rest corner parts).
//
// Responsible for: the tracker's corner lists (all FAST corners, no non-max suppression, with a
// row index for radius queries), the mapper's candidate lists (non-max-suppressed corners with a
// Shi-Tomasi score above a minimum, away from the border), and the ThresholdPolicy interface that
// chooses the per-level thresholds. Not responsible for: adaptive threshold policies (another
// component implements ThresholdPolicy; only PTAM's fixed thresholds live here), deciding
// keyframes, or thinning candidates near existing map points (mapper).
//
// Detector: OpenCV's cv::FAST with TYPE_9_16 (9 contiguous pixels of the 16-pixel Bresenham
// circle of radius 3, strictly brighter than centre + t or darker than centre - t). PTAM uses
// FAST-10 (10 of 16); OpenCV offers only 9_16 / 7_12 / 5_8. Every FAST-10 corner is a FAST-9
// corner at the same threshold, so 9_16 finds a superset: somewhat more corners than PTAM at
// equal thresholds. Corners lie at least 3 pixels from the border.
#include <array>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "aeroptam/core/result.hpp"
#include "aeroptam/image/corners.hpp"
#include "aeroptam/image/pyramid.hpp"

namespace aeroptam::image {

/// Per-level FAST thresholds: intensity difference in grey levels [0, 255], index = level.
using LevelThresholds = std::array<int, kMaxLevels>;

/// PTAM's hand-tuned thresholds for levels 0..3 (KeyFrame.cc).
inline constexpr LevelThresholds kPtamFastThresholds{10, 15, 15, 10};

/// Number of corners found on each level (0 for levels the pyramid does not have). The paper's
/// num_pyr_i.
struct LevelCounts {
  std::array<int, kMaxLevels> corners{};
};

/// Chooses the FAST threshold of every level and receives the resulting corner counts.
///
/// Protocol (FastDetector::detect): thresholds() -> detect every level -> update(counts, kf);
/// then, while wants_redetect() and fewer than FastConfig::max_redetect_rounds rounds were done,
/// the detector re-detects the SAME frame on the levels whose thresholds() changed and calls
/// update() again. This supports per-frame controllers (ethzasl_ptam's +-1 nudging) as well as
/// the paper's keyframe loop ("lower thresh_i until num_pyr_i >= num_i or thresh_i <=
/// min_thresh_i"). Owned by one FastDetector; called on the tracker's thread only.
class ThresholdPolicy {
 public:
  virtual ~ThresholdPolicy() = default;
  /// Thresholds to use for the next detection round.
  virtual LevelThresholds thresholds() const = 0;
  /// Feedback after one detection round: the counts found with thresholds().
  /// `is_keyframe_candidate` is the caller's flag that this frame may become a keyframe.
  virtual void update(const LevelCounts& counts, bool is_keyframe_candidate) = 0;
  /// True to ask for another detection round on the same frame with the new thresholds().
  virtual bool wants_redetect() const { return false; }
  /// Short identifier for logs and benchmark tables, e.g. "fixed".
  virtual std::string name() const = 0;
};

/// PTAM's behaviour: the same thresholds on every frame, feedback ignored.
class FixedThresholds final : public ThresholdPolicy {
 public:
  /// Each threshold must be in [0, 255] (checked).
  explicit FixedThresholds(LevelThresholds thresholds = kPtamFastThresholds);
  LevelThresholds thresholds() const override { return thresholds_; }
  void update(const LevelCounts& /*counts*/, bool /*is_keyframe_candidate*/) override {}
  std::string name() const override { return "fixed"; }

 private:
  LevelThresholds thresholds_;
};

/// Detector settings (PTAM values as defaults).
struct FastConfig {
  /// Upper bound on detection rounds per frame after the first when the policy asks to re-detect
  /// (bounds the paper's adaptive loop). >= 0.
  int max_redetect_rounds = 8;
  /// Mapper candidates need a Shi-Tomasi score (shi_tomasi.hpp units) strictly above this.
  /// PTAM: MapMaker.CandidateMinShiTomasiScore = 70.
  double candidate_min_shi_tomasi = 70.0;
  /// Weak candidates (PTAM: none; 0 = off), for the keyframes that ask for them
  /// (detect_candidates' with_weak; the tracker asks when a keyframe measured few points, see
  /// TrackerConfig::weak_candidates_below_measurements): where fewer than candidate_min_count
  /// corners of level 0 (a quarter of that per level down) pass candidate_min_shi_tomasi, the
  /// best-scoring ones above candidate_floor_shi_tomasi make up the count. A bare wall close
  /// ahead has 0-27 strong corners at level 0 (simulated atrium corner approach: 546 -> 647 of
  /// 647 frames, ATE 2.3 -> 0.26-0.35 % of the path; README).
  int candidate_min_count = 200;
  double candidate_floor_shi_tomasi = 20.0;
  /// Mapper candidates must lie at least this many pixels inside the level image
  /// (PTAM: in_image_with_border(10)). >= kShiTomasiHalfBox + 1.
  int candidate_border = 10;
  /// Half size of the Shi-Tomasi box (PTAM: 3, i.e. 7x7). >= 1 and < candidate_border.
  int shi_tomasi_half_box = 3;
  /// Image regions where no corner is kept, on any level: rectangles {x0, y0, x1, y1} in level-0
  /// pixels, x0 <= x < x1, y0 <= y < y1 (a corner of level L counts at its level-0 position). For
  /// what the camera always sees of the vehicle (the Crazyflie clips' propeller and motor):
  /// corners there move with the camera and would become map points that do not exist.
  std::vector<std::array<int, 4>> mask;

  /// Names the first bad field, or success.
  Status validate() const;
};

/// Whether level-0 position (x, y) lies inside a rectangle of `mask` (FastConfig::mask).
bool in_mask(double x, double y, const std::vector<std::array<int, 4>>& mask);

/// Removes from `corners` (of pyramid level `level`) those inside a rectangle of `mask`
/// (FastConfig::mask); nothing to do for an empty mask.
void remove_masked(LevelCorners& corners, int level, const std::vector<std::array<int, 4>>& mask);

/// FAST 9-16 score of pixel (x, y) of a CV_8UC1 image: the largest threshold t at which it is
/// still a corner (9 contiguous circle pixels all brighter than centre + t or all darker than
/// centre - t), or -1 if it is not a corner even at t = 0. Same value as OpenCV's internal score.
/// Needs 3 pixels of margin (checked).
int fast_score(const cv::Mat& image, int x, int y);

/// The tracker's corners of one frame.
struct FrameCorners {
  std::array<LevelCorners, kMaxLevels> levels{};
  /// The thresholds that produced `levels` (after any re-detection rounds).
  LevelThresholds thresholds{};
  int num_levels = 0;
  /// Number of detection rounds done on this frame (1 without re-detection).
  int rounds = 0;

  LevelCounts counts() const;

  /// Corners of `level` within `radius` level pixels of `centre` (level pixels) into `out`
  /// (cleared; capacity reused). Visits only the rows of the circle (LevelCorners row index).
  void corners_in_circle(int level, const Vec2& centre, double radius, std::vector<Corner>& out) const {
    AEROPTAM_CHECK(level >= 0 && level < num_levels, "corners_in_circle: level out of range");
    levels[static_cast<std::size_t>(level)].in_circle(centre, radius, out);
  }
};

/// A mapper candidate: a non-max-suppressed FAST corner with its Shi-Tomasi score.
struct Candidate {
  Corner pos;               ///< level pixels
  int fast_score = 0;       ///< fast_score() at pos
  double shi_tomasi = 0.0;  ///< shi_tomasi_score() at pos
};

/// Mapper candidates of one frame, per level, in (y, x) order.
struct FrameCandidates {
  std::array<std::vector<Candidate>, kMaxLevels> levels{};
  int num_levels = 0;
};

/// Runs FAST on every level. One detector per tracker (it keeps scratch buffers and the policy's
/// state): not thread-safe, but two detectors are fully independent.
class FastDetector {
 public:
  /// `config` must be valid (checked; validate() it when loading). A null policy means
  /// FixedThresholds with PTAM's values.
  explicit FastDetector(FastConfig config = {}, std::unique_ptr<ThresholdPolicy> policy = nullptr);

  /// Tracker corners of every level of `pyramid` into `out` (buffers reused), using and informing
  /// the policy as described at ThresholdPolicy. Returns the final counts.
  LevelCounts detect(const ImagePyramid& pyramid, FrameCorners& out, bool is_keyframe_candidate = false);

  /// All FAST corners of one grey CV_8UC1 image at `threshold`, no non-max suppression, into
  /// `out` with its row index. No policy involved.
  void detect_level(const cv::Mat& image, int threshold, LevelCorners& out);

  /// Mapper candidates (PTAM's MakeKeyFrame_Rest) from the tracker corners `corners` of the same
  /// `pyramid`: per level, the corners whose FAST score (fast_score()) is a maximum among their
  /// 8-neighbour corners (ties: the first in (y, x) order wins, so a plateau keeps one corner;
  /// PTAM/Rosten keep every tied corner, OpenCV's own suppression keeps none), at least
  /// candidate_border pixels inside the image and with Shi-Tomasi score >
  /// candidate_min_shi_tomasi (with_weak: see candidate_min_count). Called for keyframes only.
  void detect_candidates(const ImagePyramid& pyramid, const FrameCorners& corners, FrameCandidates& out,
                         bool with_weak = false);

  const FastConfig& config() const { return config_; }
  ThresholdPolicy& policy() { return *policy_; }
  const ThresholdPolicy& policy() const { return *policy_; }

 private:
  FastConfig config_;
  std::unique_ptr<ThresholdPolicy> policy_;
  std::vector<cv::KeyPoint> keypoints_;  // scratch, reused across calls
  std::vector<int> scores_;              // scratch: FAST scores of one level's corners
};

}  // namespace aeroptam::image
