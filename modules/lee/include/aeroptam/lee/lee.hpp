#pragma once
// The Lee et al. (2011) obstacle baseline, as re-implemented by the seed paper ("Obstacle
// Avoidance for a Quadrotor"): two frames in, typed obstacles out.
//
// Responsible for, per image pair: MOPS (mops.hpp) and SIFT (sift.hpp) on both frames in two
// parallel tasks (MOPS on the calling thread, SIFT on a std::jthread, joined before matching);
// brute-force MOPS matching with the outlier distance constraint and FLANN SIFT matching with the
// ratio test; the homography / Malis-Vargas two-view geometry on normalised coordinates
// (two_view.hpp); triangulation of every match; outlines (MOPS orientations, or the contour
// variant) and the |D_M - D_S| type (outline.hpp); obstacles in the perception Obstacle format;
// per-stage timings. LeeObstacleDetector puts it behind perception::ObstacleDetector.
// Not responsible for: choosing which frames to pair (the caller, or the adapter's frame_gap),
// ids, warnings, TTC (perception::Perception does those for every detector), files, the command.
//
// Frames and units: 3D points and obstacles are in view 0's camera frame, in units of the
// baseline |t_1_0| (1 unless the caller passes a known baseline, e.g. the distance between the
// tracked camera centres). Pixels are level-0 pixels (OpenCV convention). Times in ms.
//
// Cost (bench/lee_bench.cpp, 640x480, default config, the shared 2-core 2.6 GHz dev VM under a
// load of ~3.5, so figures are indicative):
//   MOPS detect (500 points) ~10 ms, describe ~0.4 ms per frame; SIFT (OpenCV, ~900 keypoints)
//   ~67 ms per frame; MOPS brute-force matching 500 x 500 ~5 ms (Haar index ~0.3 ms, 2.5 % fewer
//   matches); SIFT FLANN matching ~15 ms; homography + triangulation ~3 ms; outlines and types
//   < 1 ms (MOPS) / ~6 ms (contours).
//   Whole pair ~200 ms, dominated by SIFT. Running the two tasks in parallel did not pay on that
//   machine (~210 ms parallel vs ~200 ms sequential): OpenCV's SIFT already spreads over both cores
//   and MOPS competes with it. The seed paper's pthreads split helps only where SIFT is
//   single-threaded; `parallel` keeps the method's structure and results are the same either way.
//   A TUM fr1 pair (frames 0 and 10): ~250 ms, 310 MOPS and 656 SIFT putative matches.
//
// Determinism: the two tasks share nothing until they are joined; matching, geometry and outlines
// run after the join on the calling thread. Results are identical run to run and do not depend on
// scheduling or on `parallel` (see sift.hpp for FLANN's seeding).
// Thread: a LeeDetector is immutable; process_pair is const and may be called from several
// threads at once (each call starts and joins its own SIFT thread).
#include <deque>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/core/lie.hpp"
#include "aeroptam/core/result.hpp"
#include "aeroptam/lee/mops.hpp"
#include "aeroptam/lee/outline.hpp"
#include "aeroptam/lee/sift.hpp"
#include "aeroptam/lee/two_view.hpp"
#include "aeroptam/lee/types.hpp"
#include "aeroptam/perception/detector.hpp"

namespace aeroptam::lee {

/// Every setting of the method; defaults as documented in each group.
struct LeeConfig {
  MopsConfig mops{};
  MopsMatchConfig mops_match{};
  SiftConfig sift{};
  GeometryConfig geometry{};
  /// Includes the variant (MOPS outlines or contours) and the Canny settings.
  OutlineConfig outline{};
  /// T1, T2.
  ClassificationConfig classification{};
  /// Run the MOPS (or contour) task and the SIFT task in parallel (true, as the seed paper);
  /// false runs them one after the other on the calling thread (same results).
  bool parallel = true;
  /// Error naming the first bad field ("lee.<group>.<field>: expected ..."), or success.
  Status validate() const;
};

/// Wall-clock time of each stage, milliseconds. mops_detect, mops_describe (both frames, MOPS
/// task) and contours (contour variant) run in parallel with sift (both frames, SIFT task), so
/// their sum can exceed `total`.
struct LeeTimings {
  double mops_detect = 0.0;
  double mops_describe = 0.0;
  double contours = 0.0;  ///< Canny + findContours on view 0 (contour variant only)
  double sift = 0.0;
  double matching_mops = 0.0;
  double matching_sift = 0.0;
  double homography = 0.0;  ///< RANSAC, decomposition and the choice of solution
  double triangulation = 0.0;
  double outlines = 0.0;
  double classification = 0.0;
  double total = 0.0;
};

/// Counts of one feature type through the pipeline.
struct MatchStats {
  int features0 = 0;  ///< detected in view 0
  int features1 = 0;
  int putative = 0;   ///< after the ratio / outlier distance test
  int usable = 0;     ///< of those, with both bearings in front (z >= min_bearing_z)
  int homography_inliers = 0;
  int triangulated = 0;  ///< valid points (in front, reprojection, parallax)
  double inlier_ratio = 0.0;             ///< triangulated / putative (0 when no putative match)
  double homography_inlier_ratio = 0.0;  ///< homography_inliers / usable
};

/// Everything one pair gives. The feature lists and matches are kept for figures and reports.
struct LeeResult {
  double t0 = 0.0;  ///< timestamps as passed, seconds
  double t1 = 0.0;
  OutlineVariant variant = OutlineVariant::kMops;
  /// False when the pair gave no geometry (too few matches, no homography, a pure rotation);
  /// `failure` then says why in one line, and points/outlines/obstacles are empty.
  bool geometry_ok = false;
  std::string failure;
  LeeTimings timings;
  MatchStats mops;
  MatchStats sift;

  std::vector<MopsFeature> mops_features0, mops_features1;
  std::vector<cv::KeyPoint> sift_keypoints0, sift_keypoints1;
  std::vector<cv::DMatch> mops_matches;  ///< queryIdx: view 0, trainIdx: view 1
  std::vector<cv::DMatch> sift_matches;
  std::vector<std::vector<cv::Point>> contours;  ///< contour variant: view-0 contours kept

  /// Two-view geometry (valid when geometry_ok): normalised homography, the chosen decomposition
  /// (p_1 = R_1_0 p_0 + t_1_0, |t_1_0| = baseline), its plane, and projection matrices in
  /// normalised coordinates (P0 = [I|0], P1 = [R|t]) and in pixels of the linear camera
  /// (K [I|0], K [R|t]; exact for a pinhole camera, the linear part otherwise).
  Mat3 H_1_0 = Mat3::Identity();
  Mat3 R_1_0 = Mat3::Identity();
  Vec3 t_1_0 = Vec3::Zero();
  Vec3 plane_normal_0 = Vec3::UnitZ();
  double plane_distance = 0.0;
  double baseline = 1.0;
  Mat34 P0 = Mat34::Zero(), P1 = Mat34::Zero();
  Mat34 P0_px = Mat34::Zero(), P1_px = Mat34::Zero();
  int solutions = 0;          ///< decompositions found
  int visible_solutions = 0;  ///< surviving the visibility filter
  bool ambiguous = false;     ///< see two_view.hpp

  std::vector<LeePoint> points;      ///< triangulated MOPS then SIFT points (view-0 frame)
  std::vector<Outline> outlines;     ///< Outline::points index `points`
  std::vector<LeeObstacle> obstacles;  ///< one per outline, same order

  /// The obstacles in the perception format, view-0 camera frame (the caller transforms).
  std::vector<perception::Obstacle> perception_obstacles() const;
};

class LeeDetector {
 public:
  /// config must be valid (validate() first; an invalid config here is a bug).
  explicit LeeDetector(LeeConfig config = {});
  const LeeConfig& config() const { return config_; }

  /// Runs the method on two 8-bit grey frames of `camera`'s size (grey0 is view 0, the frame the
  /// results are expressed in). baseline: |t_1_0| in the caller's units (e.g. map units from
  /// tracking); unit length when absent. Error (one line) on bad input: an empty image, not
  /// CV_8UC1, a size other than the camera's, a non-positive baseline. A pair that gives no
  /// geometry is not an error: see LeeResult::geometry_ok.
  Result<LeeResult> process_pair(const cv::Mat& grey0, const cv::Mat& grey1, const Camera& camera, double t0,
                                 double t1, std::optional<double> baseline = std::nullopt) const;

 private:
  LeeConfig config_;
  Mops mops_;
};

/// The Lee et al. detector behind the perception interface (pairs the current frame with the one
/// frame_gap frames before it).
struct LeeObstacleDetectorConfig {
  LeeConfig lee{};
  /// The pair is (frame i - frame_gap, frame i). 1 = consecutive frames.
  int frame_gap = 1;
  /// Below this distance between the two tracked camera centres (map units) no pair is run and
  /// no obstacle reported (no parallax). Must be > 0.
  double min_baseline = 1e-6;
  Status validate() const;
};

/// Each detect() copies the frame's image (PerceptionInput::image, required: without one it
/// reports nothing), runs process_pair against the frame frame_gap frames before with the
/// tracked baseline |C_i - C_{i-gap}| (map units), and maps the obstacles into the world with the
/// earlier frame's T_w_c; distances are measured from the current camera centre. Obstacle fields
/// that need map points (members) stay empty. Thread: one thread, as every ObstacleDetector.
class LeeObstacleDetector final : public perception::ObstacleDetector {
 public:
  /// config must be valid.
  LeeObstacleDetector(Camera camera, LeeObstacleDetectorConfig config = {});
  std::vector<perception::Obstacle> detect(const perception::PerceptionInput& input) override;
  /// "lee" or "lee_contours".
  std::string_view name() const override;
  void reset() override;
  /// The last pair's full result (nullopt before the first pair or after a frame without one).
  const std::optional<LeeResult>& last_result() const { return last_; }
  /// Why the last frame gave no obstacles, one line ("" when it gave a result): no image yet,
  /// no earlier frame, too small a baseline, a bad image (process_pair's error) or no geometry.
  const std::string& last_error() const { return last_error_; }

 private:
  struct Frame {
    cv::Mat grey;
    SE3 T_w_c;
    double t = 0.0;
  };
  Camera camera_;
  LeeObstacleDetectorConfig config_;
  LeeDetector detector_;
  std::deque<Frame> history_;
  std::optional<LeeResult> last_;
  std::string last_error_;
};

}  // namespace aeroptam::lee
