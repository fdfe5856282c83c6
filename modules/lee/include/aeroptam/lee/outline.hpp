#pragma once
// Obstacle outlines and the obstacle type of Lee et al. (2011), and the contour variant of the
// seed paper (Canny edges + Suzuki-Abe contours in place of MOPS).
//
// Responsible for: grouping outline features into outlines (MOPS variant), finding contours and
// the SIFT keypoints on them (contour variant), the SIFT points inside each outline, the type
// from |D_M - D_S| against T1 < T2, "behind the opening" for open interiors, and each obstacle's
// geometry in the perception module's Obstacle format.
// Not responsible for: features, matching or triangulation (lee.hpp runs those first).
//
// What the papers leave open and what we chose (deterministic, simple):
//  - "The orientation of the descriptors is used to extract the outlines": no rule is given. Ours:
//    two triangulated MOPS features are linked when (a) they are within link_radius_px in view 0,
//    (b) their distances agree, |D_i - D_j| <= group_depth_ratio min(D_i, D_j), and (c) the
//    segment between them runs along the outline rather than across it: at each end the segment
//    makes at least link_min_angle_deg with the line of that corner's gradient orientation (the
//    blurred gradient points across the object's boundary, so a neighbour lying along it is on the
//    other side of the boundary -- background or another object). An outline is a connected
//    component (union-find; components ordered by their lowest point index) with at least
//    min_outline_points features; its polygon is their convex hull (cv::convexHull), kept when
//    its area is at least min_outline_area_px. The hull cannot follow concavities; Lee et al. give
//    no way to order corners into a non-convex polygon either.
//  - D_M of an outline is the median distance of its features (the paper compares "the distance to
//    a MOPS feature"); T1 and T2 are relative to D_M (monocular: no metric scale), i.e. the test
//    is |D_M - D_S| / D_M against T1, T2. The outline's type is that of the median relative
//    difference of its interior SIFT points (which is the per-point majority for these ordered
//    cases); fewer than min_interior_points interior points give kUnknown.
//  - Open interior, "repeat behind the opening": every outline whose feature centroid lies inside
//    an open outline's polygon and whose D_M exceeds that outline's D_M (1 + T2) is its child
//    (parent = the open outline; of several, the farthest one, i.e. the innermost opening) and is
//    classified the same way with its own interior points. The open obstacle also reports the
//    median distance of its far interior points (behind_distance), what is seen through it.
//  - Contour variant: contours of the Canny edge image (cv::findContours, RETR_LIST, no chain
//    approximation) with at least min_contour_length pixels, longest first; a triangulated SIFT
//    keypoint within contour_keypoint_distance_px of a contour pixel is on that contour. A contour
//    with the same keypoint set as a longer one (the two traces of one closed edge) is dropped.
//    The outline is the contour's convex hull, its features the keypoints on it.
//  - An obstacle's geometry uses its outline features and, unless open, its interior points
//    within T2 of D_M (the object's own surface); an open obstacle's interior is what is seen
//    through it and is left out.
//
// Thread: pure functions, safe from any thread; deterministic.
#include <span>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "aeroptam/core/result.hpp"
#include "aeroptam/lee/types.hpp"

namespace aeroptam::lee {

enum class OutlineVariant : uint8_t {
  kMops,      ///< Lee et al.: outlines from MOPS features and their orientations
  kContours,  ///< seed paper section 3.2: Canny + Suzuki-Abe contours, SIFT keypoints on them
};
/// "mops" or "contours".
const char* to_string(OutlineVariant variant);

struct OutlineConfig {
  OutlineVariant variant = OutlineVariant::kMops;
  // --- MOPS outlines ---
  /// Largest view-0 distance between linked features, level-0 pixels (about 2.5 x the mean
  /// spacing of 500 ANMS points on 640x480; scale it with the image).
  double link_radius_px = 60.0;
  /// Largest relative distance difference of linked features (same object); as T1 by default.
  double group_depth_ratio = 0.1;
  /// Smallest angle between a link and the line of either end's gradient orientation, degrees
  /// (0 disables the orientation test).
  double link_min_angle_deg = 20.0;
  // --- both variants ---
  /// Fewest features of an outline (3 make a polygon).
  int min_outline_points = 3;
  /// Smallest outline polygon area, pixels^2.
  double min_outline_area_px = 100.0;
  // --- contour variant ---
  /// cv::Canny hysteresis thresholds (grey-level gradient units), aperture and L2 gradient flag.
  double canny_low = 50.0;
  double canny_high = 150.0;
  int canny_aperture = 3;
  bool canny_l2 = false;
  /// Shortest contour kept, pixels (points of the unapproximated chain).
  int min_contour_length = 40;
  /// A SIFT keypoint this close to a contour pixel (Chebyshev distance, pixels) is on it.
  int contour_keypoint_distance_px = 2;
  /// Error naming the first bad field ("lee.outline.<field>: expected ..."), or success.
  Status validate() const;
};

struct ClassificationConfig {
  /// T1 and T2 of Lee et al., relative to D_M: |D_M - D_S| / D_M <= t1 is the same surface
  /// (closed), <= t2 the same object with relief (closed, convex), above t2 another object (open).
  double t1 = 0.1;
  double t2 = 0.3;
  /// Fewest interior SIFT points to classify an outline (fewer: kUnknown).
  int min_interior_points = 1;
  /// Error naming the first bad field ("lee.classification.<field>: expected ..."), or success.
  Status validate() const;
};

/// MOPS outlines from the kMops points (see the header comment). Outline::points index `points`.
std::vector<Outline> mops_outlines(std::span<const LeePoint> points, const OutlineConfig& config);

/// Contours of the Canny edges of an 8-bit grey image, at least min_contour_length long, longest
/// first (ties: OpenCV's order).
std::vector<std::vector<cv::Point>> edge_contours(const cv::Mat& grey, const OutlineConfig& config);

/// Contour-variant outlines: the kSift points on each contour (see the header comment).
/// Outline::contour indexes `contours`.
std::vector<Outline> contour_outlines(const std::vector<std::vector<cv::Point>>& contours,
                                      std::span<const LeePoint> points, const OutlineConfig& config);

/// The case of one pair of distances: eq. (1) kClosed, (2) kClosedConvex, (3) kOpen, with the
/// difference relative to d_m.
ObstacleType depth_case(double d_m, double d_s, const ClassificationConfig& config);

/// The type of an outline at distance d_m from its interior distances (median relative
/// difference; kUnknown with fewer than min_interior_points). median_relative, when given,
/// receives the median (NaN when there are no interior points).
ObstacleType classify_interior(double d_m, std::span<const double> d_s, const ClassificationConfig& config,
                               double* median_relative = nullptr);

/// One obstacle per outline: interior SIFT points (kSift points inside the polygon that are not
/// its features), type, parent behind an opening, members and perception geometry (view-0 frame).
std::vector<LeeObstacle> build_obstacles(std::span<const Outline> outlines, std::span<const LeePoint> points,
                                         const ClassificationConfig& config);

}  // namespace aeroptam::lee
