#pragma once
// Two-view initialisation of a monocular map: relative pose and first points from matches.
//
// Responsible for: fitting both a homography and an essential matrix to matched bearings with
// RANSAC (OpenCV), scoring them as ORB-SLAM does (Mur-Artal et al. 2015, section IV), picking one,
// decomposing it (cv::decomposeHomographyMat / cv::decomposeEssentialMat), keeping the motion
// with the most points in front of both cameras, refining it (Sampson error, Ceres), and
// triangulating the inliers -- or refusing with a reason when the views cannot give a reliable
// map (too few matches, too little parallax, an ambiguous decomposition).
// Not responsible for: tracking the matches (the tracker's trails), the map scale (the caller
// scales |t| = 1 to its baseline, e.g. PTAM's 0.1 map units), the dominant-plane alignment, or
// the bundle adjustment that follows.
//
// Frames: p_1 = T_1_0 * p_0 (view 0 into view 1); camera x right, y down, z forward.
// Inputs are unit bearings from Camera::unproject (any model, distortion removed); only bearings
// with z > 0.1 in both views (within about 84 degrees of the axis) are used, as normalised
// coordinates. Pixel thresholds are turned into normalised units by focal_px. Deterministic
// (OpenCV's RANSAC is seeded); pure function, thread-safe.
#include <vector>

#include "aeroptam/core/lie.hpp"
#include "aeroptam/core/result.hpp"
#include "aeroptam/core/types.hpp"

namespace aeroptam {

struct TwoViewConfig {
  /// RANSAC trials for each model (ORB-SLAM: 200; OpenCV stops earlier at `ransac_confidence`).
  int ransac_iterations = 200;
  double ransac_confidence = 0.999;
  /// Measurement noise std-dev, pixels; every chi-square gate below is in units of sigma^2 and
  /// is converted to normalised units with focal_px.
  double sigma_px = 1.0;
  /// Homography gate per direction (symmetric transfer), chi-square 2 dof at 95% (ORB-SLAM 5.991).
  double homography_chi2 = 5.991;
  /// Epipolar gate per image (distance to the epipolar line), chi-square 1 dof at 95% (3.841).
  double epipolar_chi2 = 3.841;
  /// Score of a match: sum over both images of (score_chi2 - chi2) for errors under the gate.
  /// The same constant for both models makes the scores comparable (ORB-SLAM: 5.991).
  double score_chi2 = 5.991;
  /// The homography is chosen when R_H = S_H / (S_H + S_E) > this (ORB-SLAM's paper: 0.45).
  double homography_ratio = 0.45;
  /// Refuse when the median parallax of the good points is below this, degrees (ORB-SLAM: 1).
  double min_parallax_deg = 1.0;
  /// A point with less parallax than this is kept as an inlier (its rays agree) but is not
  /// triangulated and its cheirality is not tested (its depth is noise), degrees.
  double min_point_parallax_deg = 0.5;
  /// Minimum number of usable matches, of model inliers, and of triangulated points (ORB: 50).
  int min_inliers = 50;
  /// The chosen motion must explain (good points) at least this fraction of the model's RANSAC
  /// inliers (ORB-SLAM: 0.9).
  double min_good_fraction = 0.9;
  /// Refuse when the second-best motion of the chosen model explains at least this fraction as
  /// many points as the best (ORB-SLAM: 0.75): the decomposition is ambiguous.
  double ambiguity_ratio = 0.75;
  /// Refine the chosen (R, t) by minimising the Sampson error of the good points.
  bool refine = true;
  int refine_iterations = 20;

  /// Error naming the first bad field, or success.
  Status validate() const;
};

enum class TwoViewModel { kHomography, kEssential };
/// "homography" or "essential".
const char* to_string(TwoViewModel model);

struct TwoViewResult {
  /// View 0 into view 1 (p_1 = T_1_0 * p_0), with |translation| = 1.
  SE3 T_1_0;
  TwoViewModel model = TwoViewModel::kEssential;
  double score_h = 0;       ///< ORB-SLAM's S_H (sum over inliers of score_chi2 - chi2, both images).
  double score_e = 0;       ///< The same for the essential matrix, S_E (ORB-SLAM's S_F).
  double ratio_h = 0;       ///< S_H / (S_H + S_E).
  double median_parallax_deg = 0;  ///< Median parallax over the inliers.
  /// One flag per match: consistent with the final motion (rays agree within the gates and, when
  /// triangulated, the point is in front of both cameras).
  std::vector<bool> inliers;
  /// One flag per match: points_0[i] is valid (inlier with parallax >= min_point_parallax_deg).
  std::vector<bool> triangulated;
  /// One point per match in view 0's frame, units of |t| = 1; zero where not triangulated.
  std::vector<Vec3> points_0;
  int num_inliers = 0;
  int num_triangulated = 0;
};

/// Initialises from matched bearings (bearings0[i] <-> bearings1[i]) seen by cameras with focal
/// length focal_px (used only to express pixel gates in normalised units; use the mean of fx, fy).
/// Returns an Error with a one-line reason on bad input (sizes differ, focal not positive, a bad
/// config field) or when the views cannot be used: too few matches, no model fits, too little
/// parallax (a static camera or a pure rotation), an ambiguous decomposition, or too few points
/// in front of the cameras.
Result<TwoViewResult> initialise_two_view(const std::vector<Vec3>& bearings0, const std::vector<Vec3>& bearings1,
                                          double focal_px, const TwoViewConfig& config = {});

}  // namespace aeroptam
