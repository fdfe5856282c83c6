#pragma once
// Triangulation of points from bearings seen by cameras of known pose.
//
// Responsible for: two-view linear (DLT) triangulation on unit bearings with cheirality and
// parallax checks, and N-view triangulation (DLT, then Gauss-Newton on the angular error).
// Not responsible for: finding the matches (mapping's epipolar search), camera models (callers
// pass bearings from Camera::unproject, so any model, with distortion or wider than 180 degrees,
// works), or deciding whether a point is worth keeping in the map.
//
// Frames: T_c_w maps world points into the camera (p_c = T_c_w * p_w); camera x right, y down,
// z forward. Bearings are unit vectors in their camera frame (length is renormalised here).
// All functions are pure and thread-safe.
#include <optional>
#include <vector>

#include "aeroptam/core/lie.hpp"
#include "aeroptam/core/result.hpp"
#include "aeroptam/core/types.hpp"

namespace aeroptam {

/// Why a triangulation was refused (kOk when it was not).
enum class TriangulationStatus {
  kOk,
  kDegenerate,     ///< Input not finite, fewer than 2 views, or the DLT solution is at infinity.
  kLowParallax,    ///< The largest angle between two viewing rays is below min_parallax_deg.
  kBehindCamera,   ///< The point is not in front of (depth along the bearing <= 0) every camera.
  kLargeResidual,  ///< An angular residual exceeds max_residual_rad.
};

/// Human-readable name ("ok", "degenerate", "low parallax", "behind camera", "large residual").
const char* to_string(TriangulationStatus status);

struct TriangulationOptions {
  /// Minimum angle between the two most divergent viewing rays, degrees. Rays closer than this
  /// give a depth dominated by noise (PTAM and ORB-SLAM use about 1 degree for new points).
  /// 0 disables the check (parallax is still reported).
  double min_parallax_deg = 0.0;
  /// Maximum angular residual (angle between a bearing and the direction to the point), radians;
  /// <= 0 disables the check. About 2.5 px / focal_px for a 2.5-sigma gate at 1 px noise.
  double max_residual_rad = 0.0;
  /// Gauss-Newton iterations after the DLT in triangulate_multiview (the two-view function does
  /// not iterate: its DLT on bearings is within noise of the optimum for two rays).
  int gauss_newton_iterations = 5;

  /// Error naming the first bad field, or success.
  Status validate() const;
};

/// Everything a caller may want to know about one triangulation.
struct TriangulationInfo {
  TriangulationStatus status = TriangulationStatus::kDegenerate;
  /// Largest angle between any two viewing rays (world frame), degrees.
  double parallax_deg = 0.0;
  /// Smallest depth along the bearing over all views (units of the poses' translation).
  double min_depth = 0.0;
  /// Largest angle between a bearing and the direction from its camera to the point, radians.
  double max_residual_rad = 0.0;
  /// The estimate, even when status is not kOk (unless kDegenerate); world frame.
  Vec3 p_w = Vec3::Zero();
};

/// Two-view linear triangulation on bearings: the DLT of [b]x (R p + t) = 0 for both views
/// (6x4 system, SVD), so bearings need not have z > 0. Returns p_w when every check passes;
/// `info`, when given, receives the status, parallax, depth and residuals either way.
std::optional<Vec3> triangulate(const SE3& T_c0_w, const SE3& T_c1_w, const Vec3& bearing0,
                                const Vec3& bearing1, const TriangulationOptions& options = {},
                                TriangulationInfo* info = nullptr);

/// N-view triangulation (N >= 2): DLT over all views, then `gauss_newton_iterations` steps
/// minimising the sum of squared angular residuals (tangent-plane error of each bearing), then
/// the same checks as the two-view version over all views. T_c_w and bearings have one entry
/// per view (same size; otherwise kDegenerate).
std::optional<Vec3> triangulate_multiview(const std::vector<SE3>& T_c_w,
                                          const std::vector<Vec3>& bearings,
                                          const TriangulationOptions& options = {},
                                          TriangulationInfo* info = nullptr);

/// Angle between two rays, degrees (0 for a zero vector). Exposed for the mapper's checks.
double ray_angle_deg(const Vec3& a, const Vec3& b);

}  // namespace aeroptam
