#pragma once
// ORB-SLAM's per-cell FAST retry (ORBextractor::ComputeKeyPointsOctTree), a baseline for the
// adaptive-threshold study, producing the tracker's corner lists.
//
// Responsible for: on every pyramid level, splitting the detectable area into a grid of cells of
// about cell_size level pixels, running FAST at ini_th_fast in each cell and again at min_th_fast
// in the cells where the first pass found nothing, and merging the cells' corners into one
// image::LevelCorners per level (the format FastDetector::detect produces, so the tracker and
// FastDetector::detect_candidates take them unchanged). Not responsible for: ORB-SLAM's octree
// distribution to a fixed feature budget, orientation or descriptors (PTAM matches patches, and its
// tracker wants every corner), its 1.2-scale 8-level pyramid (we use our 4-level half pyramid), nor
// a per-level threshold (a single threshold per level does not describe this scheme, which is why
// it is a detector and not an image::ThresholdPolicy; fast::CornerDetector selects it).
//
// Cell layout, as ORB-SLAM (in each level's own pixels): corners can lie in x in [3, w - 4] and y in
// [3, h - 4] (FAST's radius-3 circle). That area of width W = w - 6 is cut into n = max(1, W /
// cell_size) columns of width ceil(W / n) (the last one narrower), likewise rows. ORB-SLAM also
// drops a 16-pixel border for its descriptors; we need only FAST's. FAST runs on each cell's region
// grown by 3 pixels, so the result in a cell equals full-image FAST restricted to that cell, and the
// cells partition the area: no corner is found twice. Same FAST as FastDetector (OpenCV 9-16).
#include <array>
#include <vector>

#include <opencv2/core.hpp>

#include "aeroptam/core/result.hpp"
#include "aeroptam/image/fast_detector.hpp"

namespace aeroptam::fast {

/// ORB-SLAM's grid parameters (ORB_SLAM2 defaults; its names in the comments).
struct OrbGridConfig {
  /// Cell side in level pixels (ORBextractor W = 30), >= 1.
  int cell_size = 30;
  /// First-pass threshold (ORBextractor.iniThFAST = 20), in [min_th_fast, 255].
  int ini_th_fast = 20;
  /// Retry threshold in cells with no corner (ORBextractor.minThFAST = 7), in [0, ini_th_fast].
  int min_th_fast = 7;
  /// FAST non-maximum suppression. ORB-SLAM: true; default false because the PTAM tracker searches
  /// at every corner (FastDetector::detect does not suppress either).
  bool nonmax_suppression = false;

  /// Names the first bad field ("fast.orb_grid.<field>"), or success.
  Status validate() const;
};

/// Cell bookkeeping of one level after detect().
struct OrbGridLevelStats {
  int cells = 0;    ///< cells on this level
  int retried = 0;  ///< cells with no corner at ini_th_fast (detected again at min_th_fast)
  int empty = 0;    ///< cells with no corner at min_th_fast either
};

/// Cell bookkeeping of one frame.
struct OrbGridStats {
  std::array<OrbGridLevelStats, image::kMaxLevels> levels{};
};

/// The grid detector. Keeps scratch buffers: not thread-safe; two detectors are independent.
class OrbGridDetector {
 public:
  /// `config` must be valid (checked; validate() it when loading).
  explicit OrbGridDetector(OrbGridConfig config = {});

  /// Corners of every level of `pyramid` into `out` (buffers reused). out.thresholds holds
  /// ini_th_fast on every level present (the per-cell thresholds are ini_th_fast or min_th_fast;
  /// see last_stats()); out.rounds is 2 if some cell was retried, else 1. Returns the counts.
  image::LevelCounts detect(const image::ImagePyramid& pyramid, image::FrameCorners& out);

  /// Corners of one grey CV_8UC1 image into `out`, sorted by (y, x) with the row index; the
  /// level's cell statistics into `stats` if not null.
  void detect_level(const cv::Mat& image, image::LevelCorners& out, OrbGridLevelStats* stats = nullptr);

  /// The cells of an image of `size`, as rectangles of corner positions (x in [r.x, r.x + r.width),
  /// likewise y), row-major. Empty if the image is smaller than 7x7.
  std::vector<cv::Rect> cells(cv::Size size) const;

  /// Statistics of the latest detect() (levels absent from that pyramid are zero).
  const OrbGridStats& last_stats() const { return stats_; }
  const OrbGridConfig& config() const { return config_; }

 private:
  OrbGridConfig config_;
  OrbGridStats stats_{};
  std::vector<cv::KeyPoint> keypoints_;  // scratch: one cell's FAST output
  std::vector<image::Corner> corners_;   // scratch: one level's corners before sorting
  std::vector<cv::Rect> cells_;          // scratch: one level's cells
};

}  // namespace aeroptam::fast
