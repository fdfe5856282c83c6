#pragma once
// Two-view geometry of the Lee et al. baseline, as the seed paper describes it (after PTAM's
// homography initialisation): a homography from the matches, its decomposition into R and t
// (Malis and Vargas 2007, cv::decomposeHomographyMat), the choice of the physically valid
// solution, the projection matrices, and triangulation of every match.
//
// Responsible for: the above on normalised image coordinates (x/z, y/z of Camera::unproject
// bearings, so any camera model and its distortion are handled by the caller's Camera).
// Not responsible for: finding matches, deciding what is an obstacle, bundle adjustment or any
// refinement of (R, t) (the method has none). For the project's own initialisation (homography
// and essential matrix, ORB-SLAM scoring, Ceres refinement) see aeroptam/geometry/two_view.hpp.
//
// Conventions: p_1 = R_1_0 p_0 + t_1_0; x_1 ~ H_1_0 x_0 with H = R + t n^T / d for the plane
// n^T p_0 = d (n a unit normal in view 0, d > 0). |t| is the caller's baseline (1 by default).
//
// Choosing the solution. decomposeHomographyMat gives up to four (R, t/d, n); the two whose
// plane has every homography inlier in front of both views survive
// cv::filterHomographyDecompByVisibleRefpoints (all four are kept when none survives, e.g. with
// noise at a grazing plane). Of those we keep the one that the most matches -- all of them, not
// only the plane's inliers -- support: triangulated in front of both views with a reprojection
// error within max_reprojection_px. Points off the plane are what separate the two candidates;
// for an exactly planar scene both explain everything and `ambiguous` is set (the better total
// error then decides, then the lower index). Ties are deterministic.
//
// Thread: pure functions (OpenCV's RANSAC is seeded), safe from any thread.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "aeroptam/core/result.hpp"
#include "aeroptam/core/types.hpp"

namespace aeroptam::lee {

using Mat34 = Eigen::Matrix<double, 3, 4>;

struct GeometryConfig {
  /// RANSAC inlier threshold of the homography, pixels (converted with the focal length).
  double homography_threshold_px = 3.0;
  int ransac_iterations = 2000;
  double ransac_confidence = 0.995;
  /// Fewer usable matches than this (MOPS + SIFT, or SIFT alone in the contour variant): no
  /// geometry for the pair.
  int min_matches = 15;
  /// Fewer homography inliers than this: no geometry.
  int min_homography_inliers = 10;
  /// A triangulated point is kept when both reprojection errors are within this, pixels.
  double max_reprojection_px = 3.0;
  /// ... and its viewing rays differ by at least this, degrees (depth is noise below it).
  double min_parallax_deg = 0.5;
  /// Bearings closer than this to the image plane (z of the unit bearing) are not used.
  double min_bearing_z = 0.1;
  /// |t/d| below this: (nearly) a pure rotation, no triangulation possible.
  double min_translation = 1e-4;
  /// Error naming the first bad field ("lee.geometry.<field>: expected ..."), or success.
  Status validate() const;
};

/// One solution of the homography decomposition.
struct HomographySolution {
  Mat3 R_1_0 = Mat3::Identity();
  Vec3 t_over_d = Vec3::Zero();  ///< t_1_0 / d
  Vec3 normal_0 = Vec3::UnitZ();  ///< plane normal in view 0
};

/// Triangulation of one match with given projection matrices.
struct TriangulatedMatch {
  Vec3 p_0 = Vec3::Zero();  ///< view-0 frame, units of |t| of P1
  double depth0 = 0.0;      ///< z in view 0
  double depth1 = 0.0;      ///< z in view 1
  double reprojection_px = 0.0;  ///< larger of the two reprojection errors, pixels
  double parallax_deg = 0.0;
  bool in_front = false;  ///< depth0 > 0 and depth1 > 0
  bool valid = false;     ///< in front, reprojection within the gate, parallax at least the minimum
};

struct TwoViewGeometry {
  Mat3 H_1_0 = Mat3::Identity();              ///< normalised coordinates, H(2,2) = 1 when possible
  std::vector<uint8_t> homography_inliers;    ///< one per input match
  int num_homography_inliers = 0;
  std::vector<HomographySolution> solutions;  ///< all of decomposeHomographyMat's
  std::vector<int> visible;                   ///< indices surviving the visibility filter
  std::vector<int> support;                   ///< per solution (0 for those not considered)
  int chosen = -1;
  bool ambiguous = false;  ///< the runner-up's support is at least 90 % of the chosen one's
  Mat3 R_1_0 = Mat3::Identity();
  Vec3 t_1_0 = Vec3::Zero();        ///< |t_1_0| = baseline
  Vec3 normal_0 = Vec3::UnitZ();
  double plane_distance = 0.0;      ///< d, baseline units
  Mat34 P0 = Mat34::Zero();         ///< [I | 0] (normalised coordinates)
  Mat34 P1 = Mat34::Zero();         ///< [R_1_0 | t_1_0]
};

/// RANSAC homography (cv::findHomography) from view-0 to view-1 normalised points; threshold in
/// normalised units. inliers receives one flag per point. Error when fewer than 4 points or no
/// homography is found.
Result<Mat3> estimate_homography(const std::vector<Vec2>& n0, const std::vector<Vec2>& n1, double threshold,
                                 const GeometryConfig& config, std::vector<uint8_t>& inliers);

/// All solutions of cv::decomposeHomographyMat with K = I.
std::vector<HomographySolution> decompose_homography(const Mat3& H_1_0);

/// cv::filterHomographyDecompByVisibleRefpoints over the points flagged in `mask` (all when
/// empty): indices of the solutions with every reference point in front of both views.
std::vector<int> visible_solutions(const std::vector<HomographySolution>& solutions, const std::vector<Vec2>& n0,
                                   const std::vector<Vec2>& n1, const std::vector<uint8_t>& mask = {});

/// Triangulates each match (cv::triangulatePoints, linear) with P0, P1; errors in pixels via
/// focal_px.
std::vector<TriangulatedMatch> triangulate_matches(const Mat34& P0, const Mat34& P1, const std::vector<Vec2>& n0,
                                                   const std::vector<Vec2>& n1, double focal_px,
                                                   const GeometryConfig& config);

/// Homography, decomposition, choice of solution (see the header comment) and projection
/// matrices with |t| = baseline. Errors (one line): sizes differ, too few matches or inliers, a
/// pure rotation, a bad focal length or baseline.
Result<TwoViewGeometry> estimate_two_view(const std::vector<Vec2>& n0, const std::vector<Vec2>& n1, double focal_px,
                                          const GeometryConfig& config = {}, double baseline = 1.0);

}  // namespace aeroptam::lee
