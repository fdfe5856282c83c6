#pragma once
// Robust camera pose update from 2D-3D measurements (PTAM's Tracker::CalcPoseUpdate): Gauss-Newton
// on the 6-DoF pose with Tukey M-estimator weights, the scale estimated from the median residual.
//
// Model: for measurement i with world point p_i, observed level-0 pixel z_i and pyramid-level
// noise sigma_i = 2^level_i, the residual is e_i = (z_i - project(T_c_w p_i)) / sigma_i. The pose
// is updated on the left, T_c_w <- exp(delta) T_c_w, solving
//   (J^T W J + prior I) delta = J^T W e,   J_i = (1/sigma_i) dproject/dp_c [I | -hat(p_c)],
// with Tukey weights w_i = (1 - (|e_i|/c)^2)^2 for |e_i| < c, c = 4.6851 sigma_hat, and
//   sigma_hat^2 = (1.4826 (1 + 5/(2n - 6)))^2 median(|e_i|^2)      (PTAM's Tukey::FindSigmaSquared)
// re-estimated each iteration until `fix_sigma_after`, then held at max(sigma_hat^2, min_sigma2).
// A measurement with a depth axis (below) is whitened by its covariance instead of divided by
// sigma_i: its residual and Jacobian rows are multiplied by the covariance's inverse square root,
// so an uncertain point's error along its depth line counts for less.
//
// Rolling shutter (readout_observation): with measurement i's row time tau_i = r k_i (k_i its
// row's offset from the middle row over the interval and the image height, r the readout), the
// point is seen at p_c = p + tau_i (upsilon + omega x p), p = T_c_w p_w, d = (upsilon, omega) =
// log(T_c_w T_c_w_previous^-1). Around the final pose the 7-parameter normal equations are
//   [A  B] [delta]   [b_p]     A = sum w J_p^T J_p, B = sum w J_p^T J_r, C = sum w J_r^T J_r,
//   [B' C] [  dr ] = [b_r],    b_p = sum w J_p^T e, b_r = sum w J_r^T e,
// J_p update_pose's pose Jacobian, J_r = (1/sigma_i) k_i dproject/dp_c (upsilon + omega x p); the
// pose eliminated, dr = (b_r - B^T A^-1 b_p) / (C - B^T A^-1 B), with information C - B^T A^-1 B.
#include <vector>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/core/lie.hpp"

namespace aeroptam::tracking {

struct PoseMeasurement {
  Vec3 p_w = Vec3::Zero();  ///< map point, world frame
  Vec2 uv = Vec2::Zero();   ///< observed level-0 pixel (distorted image)
  double sigma_px = 1.0;    ///< measurement noise, pixels (2^level)
  /// Rolling shutter: when this measurement's row was exposed, relative to the pose's time, in
  /// units of the interval to the previous pose given to update_pose (0: at the pose's time).
  double row_time = 0.0;
  /// The point's position uncertainty along its source keyframe's ray: that ray's direction times
  /// the standard deviation along it (map units, world frame; zero = a precise point). A point
  /// triangulated from a short baseline is uncertain in depth; seen from elsewhere that becomes
  /// an error along the line its depth projects to, so the measurement's covariance is
  /// sigma_px^2 I + (J a)(J a)^T, a = this axis, J the projection's Jacobian at the point.
  Vec3 depth_axis_w = Vec3::Zero();
};

struct PoseUpdateConfig {
  int iterations = 10;          ///< Gauss-Newton iterations (PTAM: 10 per stage)
  int fix_sigma_after = 5;      ///< iterations after which sigma is no longer re-estimated
  double min_sigma2 = 1.0;      ///< floor of sigma_hat^2 in normalised units (PTAM: 1 coarse, 16 fine)
  double prior = 1e-6;          ///< diagonal damping keeping the normal equations well conditioned
  double tukey_c = 4.6851;      ///< Tukey constant (95% efficiency)
  double converged_step = 1e-10;  ///< stop when |delta|^2 falls below this
  /// After the last iteration a measurement counts as an inlier only when its error is below this
  /// many sigma_px, whatever the robust scale says. The Tukey scale follows the data: when every
  /// match is wrong (a black or noise-only frame, a wrong relocalisation guess) it grows to the
  /// search radius and would accept them all; this absolute gate keeps such frames from looking
  /// well tracked.
  double inlier_max_error = 6.0;
};

struct PoseUpdateResult {
  SE3 T_c_w;
  int iterations = 0;
  int inliers = 0;              ///< measurements with non-zero final weight (see inlier_max_error)
  double sigma2 = 0;            ///< final robust scale (normalised units^2)
  double rms_inlier_px = 0;     ///< RMS reprojection error of inliers, level-0 pixels
  std::vector<double> weights;  ///< final Tukey weight per measurement (0 = outlier)
  std::vector<double> errors;   ///< final error per measurement, in units of its sigma_px (inf if it does not project)
};

/// Robust Gauss-Newton pose refinement starting from T_c_w_init. Measurements that do not project
/// (behind the camera) get weight 0. With fewer than 4 usable measurements the pose is returned
/// unchanged with inliers = 0.
///
/// With `T_c_w_previous` (the pose one interval earlier), measurement i is seen from the pose moved
/// on by row_time_i of the interval's motion, d = log(T_c_w * T_c_w_previous^-1), to first order:
/// p_c = T_c_w p_w + row_time_i (upsilon + omega x T_c_w p_w); the motion follows the pose being
/// solved for (the Jacobian carries 1 + row_time_i). Without it the row times are ignored.
PoseUpdateResult update_pose(const Camera& camera, const SE3& T_c_w_init, const std::vector<PoseMeasurement>& ms,
                             const PoseUpdateConfig& config, const SE3* T_c_w_previous = nullptr);

/// What one frame says about a rolling shutter's readout time, the pose left free.
struct ReadoutObservation {
  double estimate = 0.0;     ///< readout time (s) that fits this frame best, to first order
  double information = 0.0;  ///< its information, 1 / variance in s^-2 at unit residual scale; 0: none
};

/// The readout time's Gauss-Newton step at the final pose of update_pose, with the pose's six
/// degrees of freedom eliminated (Schur complement): how much a different readout would explain
/// of the residuals that no single pose explains. Measurement i's row time is `readout` x
/// row_per_readout[i] (its ms[i].row_time, or zero for readout 0); `weights` are update_pose's
/// final weights (0 = not used); the motion is that of update_pose's rolling-shutter form, from
/// T_c_w_previous. A frame without motion, or with fewer than 4 weighted measurements, has no
/// information.
ReadoutObservation readout_observation(const Camera& camera, const SE3& T_c_w, const SE3& T_c_w_previous,
                                       const std::vector<PoseMeasurement>& ms, const std::vector<double>& weights,
                                       const std::vector<double>& row_per_readout, double readout);

/// The camera's readout time from the frames' ReadoutObservations: their information-weighted
/// mean with a prior, r = (I_0 r_0 + sum I_f r_f) / (I_0 + sum I_f), clamped to [0, the frame
/// period] (a video camera reads a frame out within its frame period; the period is the median of
/// the last 64 intervals). An observation more than one period from the current estimate is
/// ignored (a frame whose pose is wrong says nothing about the camera). The observations'
/// information is not scaled by each frame's robust residual scale: a noisy frame weighs as much
/// as a clean one with the same geometry.
class ReadoutEstimator {
 public:
  ReadoutEstimator(double prior_s, double prior_information)
      : sum_(prior_s * prior_information), information_(prior_information), readout_(prior_s) {}
  /// One frame's observation; `interval_s` is the time since the frame its motion is measured from.
  void add(const ReadoutObservation& o, double interval_s);
  double readout() const { return readout_; }
  double information() const { return information_; }
  int observations() const { return observations_; }

 private:
  double sum_;
  double information_;
  double readout_;
  static constexpr size_t kIntervals = 64;
  std::vector<double> intervals_;  // the last kIntervals frame intervals
  double max_s_ = 0.0;             // their median
  int observations_ = 0;
};

}  // namespace aeroptam::tracking
