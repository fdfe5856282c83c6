#pragma once
// Absolute pose from 3D-2D matches (PnP) with RANSAC, for the relocaliser.
//
// Responsible for: T_c_w from world points and the bearings they were seen at, robust to
// outliers (cv::solvePnPRansac on normalised coordinates with an identity K, then motion-only
// BA with a Tukey loss), and the inlier set.
// Not responsible for: finding the matches, deciding whether the pose is good enough to resume
// tracking (the relocaliser's rule).
//
// Bearings come from Camera::unproject (any model); only bearings with z > 0.1 (within about
// 84 degrees of the optical axis) can be written as normalised coordinates and take part.
// Errors are measured on the normalised image plane and expressed in pixels through focal_px
// (a virtual pinhole camera with that focal length). Pure function, thread-safe.
#include <vector>

#include "aeroptam/core/lie.hpp"
#include "aeroptam/core/result.hpp"
#include "aeroptam/core/types.hpp"

namespace aeroptam {

struct PnPConfig {
  /// RANSAC trials (EPnP on 5 points each; OpenCV stops earlier once `confidence` is reached).
  int ransac_iterations = 200;
  /// RANSAC confidence that an all-inlier sample was drawn.
  double confidence = 0.999;
  /// Inlier gate on the reprojection error, pixels at focal_px (about 2.5 sigma at 1 px noise).
  double threshold_px = 2.5;
  /// Fewer inliers than this (after refinement) is a failure.
  int min_inliers = 10;
  /// Refine the RANSAC pose by motion-only BA (Tukey) on the inliers, then re-gate.
  bool refine = true;
  /// Iterations of that refinement.
  int refine_iterations = 10;

  Status validate() const;
};

struct PnPResult {
  SE3 T_c_w;                 ///< World to camera.
  std::vector<bool> inliers; ///< One per input match: reprojection error <= threshold_px.
  int num_inliers = 0;
  double rms_px = 0;         ///< RMS reprojection error over the inliers, pixels at focal_px.
};

/// p_w[i] (world frame) was seen along bearings[i] (camera frame). Fails with a one-line reason
/// on bad input (sizes, non-finite values, focal_px <= 0), too few usable matches (< 4 or
/// < min_inliers), RANSAC failure, or too few inliers.
Result<PnPResult> solve_pnp_ransac(const std::vector<Vec3>& p_w, const std::vector<Vec3>& bearings,
                                   double focal_px, const PnPConfig& config = {});

}  // namespace aeroptam
