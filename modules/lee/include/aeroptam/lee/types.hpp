#pragma once
// Plain data of the Lee et al. baseline: triangulated points, outlines and typed obstacles.
//
// Frames and units: points are in the first view's camera frame ("c0": x right, y down, z
// forward), in units of the baseline |t_1_0| (1 unless the caller passes a known baseline).
// Pixels are level-0 pixels of view 0 (centre of the top-left pixel at (0, 0)). Distances D are
// Euclidean distances from the view-0 camera centre, |p_c0|.
#include <cstdint>
#include <limits>
#include <vector>

#include "aeroptam/core/types.hpp"
#include "aeroptam/perception/types.hpp"

namespace aeroptam::lee {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

enum class FeatureKind : uint8_t { kMops, kSift };
/// "mops" or "sift".
const char* to_string(FeatureKind kind);

/// One match that triangulated (in front of both views, reprojection within the gate, enough
/// parallax).
struct LeePoint {
  FeatureKind kind = FeatureKind::kSift;
  int match = -1;     ///< index into LeeResult::mops_matches or sift_matches
  int feature0 = -1;  ///< index into view 0's MOPS features or SIFT keypoints
  int feature1 = -1;  ///< the same in view 1
  Vec2 uv0 = Vec2::Zero();  ///< view-0 pixels
  Vec2 uv1 = Vec2::Zero();  ///< view-1 pixels
  Vec3 p_c0 = Vec3::Zero();  ///< view-0 camera frame, baseline units
  double distance = 0.0;     ///< |p_c0|
  double reprojection_px = 0.0;  ///< larger of the two views' reprojection errors, pixels
  double parallax_deg = 0.0;     ///< angle between the two viewing rays
  /// View-0 orientation in radians, image frame (atan2 of the blurred gradient for MOPS; the
  /// keypoint angle for SIFT, converted from OpenCV's degrees).
  double orientation = kNaN;
};

/// An object outline in view 0.
struct Outline {
  std::vector<Vec2> polygon;  ///< convex polygon, view-0 pixels, vertices in cv::convexHull order
  std::vector<int> points;    ///< outline features: indices into the point list (ascending)
  double distance = kNaN;     ///< D_M: median distance of the outline features
  double area_px = 0.0;       ///< polygon area, pixels^2
  Vec2 centroid_px = Vec2::Zero();  ///< mean view-0 position of the outline features
  int contour = -1;           ///< contour variant: index into the contour list; -1 for MOPS outlines
};

/// The obstacle type of Lee et al. from |D_M - D_S| against T1 < T2 (here relative to D_M).
enum class ObstacleType : uint8_t {
  kClosed,        ///< eq. (1): |D_M - D_S| <= T1: closed interior
  kClosedConvex,  ///< eq. (2): T1 < |D_M - D_S| <= T2: closed interior, possibly a convex shape
  kOpen,          ///< eq. (3): T2 < |D_M - D_S|: open interior (look behind the opening)
  kUnknown,       ///< no (or too few) SIFT points inside the outline: the type is not measurable
};
/// "closed", "closed_convex", "open" or "unknown".
const char* to_string(ObstacleType type);

/// One outline with its type and geometry.
struct LeeObstacle {
  int outline = -1;  ///< index into the outline list
  ObstacleType type = ObstacleType::kUnknown;
  /// The open obstacle this one is seen through (the paper's "repeat behind the opening"); -1 when
  /// none. depth_level counts the openings in front of it (0 = in front).
  int parent = -1;
  int depth_level = 0;
  std::vector<int> interior;  ///< SIFT points inside the outline (not outline features), ascending
  /// Interior points per equation (1), (2), (3).
  int case1 = 0, case2 = 0, case3 = 0;
  /// Median over the interior of |D_M - D_S| / D_M (NaN without interior points).
  double median_relative_difference = kNaN;
  /// Open obstacles: median distance of the interior points beyond the T2 band (what is seen
  /// through the opening); NaN otherwise.
  double behind_distance = kNaN;
  /// Points giving the geometry: the outline features plus, unless open, the interior points
  /// within T2 of D_M. Indices into the point list, ascending.
  std::vector<int> members;
  /// The geometry in the perception module's format, in the view-0 camera frame (the *_w fields
  /// hold c0 coordinates; the caller transforms): centre = mean of the members, axis-aligned box,
  /// nearest member and both distances to the view-0 camera centre, point_count = members.size().
  /// cluster = this obstacle's index; id = -1; members (map point indices) empty.
  perception::Obstacle geometry;
};

}  // namespace aeroptam::lee
