#include "aeroptam/tracking/pose_update.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "aeroptam/core/median.hpp"

namespace aeroptam::tracking {
namespace {

// The inverse square root of a measurement's covariance in units of its sigma_px, I + v v^T with
// v = J a / sigma_px its depth line (J the projection's Jacobian, a the depth axis in the camera
// frame): 1 across v, 1 / sqrt(1 + |v|^2) along it. Callers skip measurements without an axis.
Mat2 whitening(const PoseMeasurement& m, const Mat23& J_proj, const SO3& R_c_w) {
  const Vec2 v = J_proj * (R_c_w * m.depth_axis_w) / m.sigma_px;
  const double n2 = v.squaredNorm();
  if (!(n2 > 0)) return Mat2::Identity();
  return Mat2::Identity() - (1.0 - 1.0 / std::sqrt(1.0 + n2)) / n2 * v * v.transpose();
}

double tukey_sigma2(std::vector<double>& sq_errors) {
  // PTAM's Tukey::FindSigmaSquared: robust scale from the median of squared errors with a small-
  // sample correction.
  const size_t n = sq_errors.size();
  if (n == 0) return 0.0;
  const double median = upper_median(sq_errors);
  const double corr = n > 3 ? 1.0 + 5.0 / (2.0 * static_cast<double>(n) - 6.0) : 2.0;
  return 1.4826 * 1.4826 * corr * corr * median;
}

}  // namespace

PoseUpdateResult update_pose(const Camera& camera, const SE3& T_c_w_init, const std::vector<PoseMeasurement>& ms,
                             const PoseUpdateConfig& config, const SE3* T_c_w_previous) {
  PoseUpdateResult out;
  out.T_c_w = T_c_w_init;
  out.weights.assign(ms.size(), 0.0);
  out.errors.assign(ms.size(), std::numeric_limits<double>::infinity());
  if (ms.size() < 4) return out;

  std::vector<Vec2> err(ms.size());
  std::vector<Mat26> jac(ms.size());
  std::vector<char> valid(ms.size());
  std::vector<double> sq;
  sq.reserve(ms.size());
  double sigma2 = config.min_sigma2;

  // The interval's motion at pose T (rolling shutter), zero without a previous pose.
  const SE3 T_w_c_previous = T_c_w_previous ? T_c_w_previous->inverse() : SE3();
  auto motion_at = [&](const SE3& T) -> Vec6 { return T_c_w_previous ? (T * T_w_c_previous).log() : Vec6::Zero(); };
  auto seen_at = [](const Vec3& p, const Vec6& d, double row_time) -> Vec3 {
    return row_time == 0.0 ? p : Vec3(p + row_time * (d.head<3>() + d.tail<3>().cross(p)));
  };

  for (int it = 0; it < config.iterations; ++it) {
    sq.clear();
    const Vec6 d = motion_at(out.T_c_w);
    for (size_t i = 0; i < ms.size(); ++i) {
      const Vec3 p = out.T_c_w * ms[i].p_w;
      const Vec3 p_c = seen_at(p, d, ms[i].row_time);
      Mat23 J_proj;
      const auto uv = camera.project(p_c, &J_proj);
      valid[i] = uv.has_value();
      if (!uv) continue;
      const double inv_sigma = 1.0 / ms[i].sigma_px;
      err[i] = (ms[i].uv - *uv) * inv_sigma;
      const double follows = T_c_w_previous ? 1.0 + ms[i].row_time : 1.0;  // the motion follows the pose
      jac[i] = (inv_sigma * follows) * J_proj * SE3::point_jacobian_left(p_c);
      if (!ms[i].depth_axis_w.isZero()) {
        const Mat2 W = whitening(ms[i], J_proj, out.T_c_w.so3());
        err[i] = W * err[i];
        jac[i] = W * jac[i];
      }
      sq.push_back(err[i].squaredNorm());
    }
    if (sq.size() < 4) break;
    if (it < config.fix_sigma_after) sigma2 = std::max(tukey_sigma2(sq), config.min_sigma2);
    const double c2 = config.tukey_c * config.tukey_c * sigma2;

    Mat6 H = config.prior * Mat6::Identity();
    Vec6 b = Vec6::Zero();
    for (size_t i = 0; i < ms.size(); ++i) {
      if (!valid[i]) continue;
      const double e2 = err[i].squaredNorm();
      if (e2 >= c2) continue;
      const double t = 1.0 - e2 / c2;
      const double w = t * t;
      // w J^T J on the lower triangle only (all the LDLT reads), coefficient by coefficient as
      // the product expression computes it.
      const Mat26& J = jac[i];
      for (int r = 0; r < 6; ++r) {
        const double w0 = w * J(0, r);
        const double w1 = w * J(1, r);
        for (int c = 0; c <= r; ++c) H(r, c) += w0 * J(0, c) + w1 * J(1, c);
      }
      b.noalias() += w * jac[i].transpose() * err[i];
    }
    const Vec6 delta = H.ldlt().solve(b);
    if (!delta.allFinite()) break;
    out.T_c_w = SE3::exp(delta) * out.T_c_w;
    out.iterations = it + 1;
    if (delta.squaredNorm() < config.converged_step) break;
  }

  // Final weights and statistics at the final pose.
  const double c2 = config.tukey_c * config.tukey_c * sigma2;
  double sum_sq_px = 0;
  out.inliers = 0;
  const Vec6 d_final = motion_at(out.T_c_w);
  for (size_t i = 0; i < ms.size(); ++i) {
    // The projection's Jacobian only for the measurements it whitens.
    const bool axis = !ms[i].depth_axis_w.isZero();
    Mat23 J_proj;
    const auto uv = camera.project(seen_at(out.T_c_w * ms[i].p_w, d_final, ms[i].row_time), axis ? &J_proj : nullptr);
    if (!uv) continue;
    const Vec2 e_px = ms[i].uv - *uv;
    const double e2 = axis ? (whitening(ms[i], J_proj, out.T_c_w.so3()) * e_px / ms[i].sigma_px).squaredNorm()
                           : e_px.squaredNorm() / (ms[i].sigma_px * ms[i].sigma_px);
    out.errors[i] = std::sqrt(e2);
    if (e2 >= c2 || e2 >= config.inlier_max_error * config.inlier_max_error) continue;
    const double t = 1.0 - e2 / c2;
    out.weights[i] = t * t;
    ++out.inliers;
    sum_sq_px += e_px.squaredNorm();
  }
  out.sigma2 = sigma2;
  out.rms_inlier_px = out.inliers > 0 ? std::sqrt(sum_sq_px / out.inliers) : 0.0;
  return out;
}

ReadoutObservation readout_observation(const Camera& camera, const SE3& T_c_w, const SE3& T_c_w_previous,
                                       const std::vector<PoseMeasurement>& ms, const std::vector<double>& weights,
                                       const std::vector<double>& row_per_readout, double readout) {
  ReadoutObservation out;
  out.estimate = readout;
  if (ms.size() != weights.size() || ms.size() != row_per_readout.size()) return out;
  const Vec6 d = (T_c_w * T_c_w_previous.inverse()).log();
  if (!(d.norm() > 1e-9)) return out;  // no motion: every row is seen from the same pose
  Mat6 A = Mat6::Zero();
  Vec6 B = Vec6::Zero(), b_p = Vec6::Zero();
  double C = 0.0, b_r = 0.0;
  int used = 0;
  for (size_t i = 0; i < ms.size(); ++i) {
    if (!(weights[i] > 0)) continue;
    const double row_time = readout * row_per_readout[i];
    const Vec3 p = T_c_w * ms[i].p_w;
    const Vec3 moved = d.head<3>() + d.tail<3>().cross(p);  // the point's motion over the interval
    const Vec3 p_c = p + row_time * moved;
    Mat23 J_proj;
    const auto uv = camera.project(p_c, &J_proj);
    if (!uv) continue;
    const double inv_sigma = 1.0 / ms[i].sigma_px;
    Vec2 e = (ms[i].uv - *uv) * inv_sigma;
    Mat26 J_p = (inv_sigma * (1.0 + row_time)) * J_proj * SE3::point_jacobian_left(p_c);
    Vec2 J_r = (inv_sigma * row_per_readout[i]) * J_proj * moved;
    if (!ms[i].depth_axis_w.isZero()) {
      const Mat2 W = whitening(ms[i], J_proj, T_c_w.so3());
      e = W * e;
      J_p = W * J_p;
      J_r = W * J_r;
    }
    const double w = weights[i];
    A.noalias() += w * J_p.transpose() * J_p;
    B.noalias() += w * J_p.transpose() * J_r;
    b_p.noalias() += w * J_p.transpose() * e;
    C += w * J_r.squaredNorm();
    b_r += w * J_r.dot(e);
    ++used;
  }
  if (used < 4) return out;
  constexpr double kDamping = 1e-9;  // keeps A invertible when a direction has no information
  const auto ldlt = (A + kDamping * Mat6::Identity()).ldlt();
  const double information = C - B.dot(ldlt.solve(B));
  const double gradient = b_r - B.dot(ldlt.solve(b_p));
  if (!(information > 0) || !std::isfinite(gradient)) return out;
  out.information = information;
  out.estimate = readout + gradient / information;
  return out;
}

void ReadoutEstimator::add(const ReadoutObservation& o, double interval_s) {
  if (!(o.information > 0) || !std::isfinite(o.estimate) || !(interval_s > 0)) return;
  // The frame period: the median interval of the last frames (one short interval, a timestamp's
  // jitter, does not cap the readout for good).
  intervals_.push_back(interval_s);
  if (intervals_.size() > kIntervals) intervals_.erase(intervals_.begin());
  std::vector<double> sorted = intervals_;
  max_s_ = upper_median(sorted);
  if (std::abs(o.estimate - readout_) > max_s_) return;
  sum_ += o.information * o.estimate;
  information_ += o.information;
  ++observations_;
  readout_ = std::clamp(sum_ / information_, 0.0, max_s_);
}

}  // namespace aeroptam::tracking
