#include "aeroptam/geometry/triangulate.hpp"

#include <algorithm>
#include <limits>
#include <cmath>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/SVD>

#include "aeroptam/core/result.hpp"
#include "common.hpp"

namespace aeroptam {
namespace {

/// Orthonormal basis (3x2) of the plane perpendicular to the unit vector b.
Eigen::Matrix<double, 3, 2> tangent_basis(const Vec3& b) {
  // Pick the axis least aligned with b to build the first tangent.
  Vec3 a = std::abs(b.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  Vec3 e1 = b.cross(a).normalized();
  Vec3 e2 = b.cross(e1);
  Eigen::Matrix<double, 3, 2> B;
  B << e1, e2;
  return B;
}

bool all_finite(const Vec3& v) { return v.allFinite(); }

/// DLT in the frame of view 0: rows [b_i]x [R_i | t_i] with (R_i, t_i) = T_ci_c0. Returns the
/// point in the c0 frame, or nullopt when the solution is at infinity. Fixed-size for two views.
template <class Matrix>
std::optional<Vec3> dlt_solve(const Matrix& A) {
  Eigen::JacobiSVD<Matrix> svd(A, Eigen::ComputeFullV);
  const Vec4 X = svd.matrixV().col(3);
  const double w = X(3);
  if (!(std::abs(w) > 1e-12 * X.head<3>().norm())) return std::nullopt;
  const Vec3 p = X.head<3>() / w;
  if (!p.allFinite()) return std::nullopt;
  return p;
}

std::optional<Vec3> dlt(const std::vector<SE3>& T_ci_c0, const std::vector<Vec3>& bearings) {
  const int n = static_cast<int>(T_ci_c0.size());
  if (n == 2) {
    Eigen::Matrix<double, 6, 4> A;
    A.topRows<3>() = hat(bearings[0]) * T_ci_c0[0].matrix3x4();
    A.bottomRows<3>() = hat(bearings[1]) * T_ci_c0[1].matrix3x4();
    return dlt_solve(A);
  }
  Eigen::MatrixXd A(3 * n, 4);
  for (int i = 0; i < n; ++i) A.middleRows<3>(3 * i) = hat(bearings[i]) * T_ci_c0[i].matrix3x4();
  return dlt_solve(A);
}

/// Fills the checks of `info` (parallax, depth, residual, status) for p_w over all views.
void evaluate(const std::vector<SE3>& T_c_w, const std::vector<Vec3>& bearings, const Vec3& p_w,
              const TriangulationOptions& options, TriangulationInfo& info) {
  info.p_w = p_w;
  const int n = static_cast<int>(T_c_w.size());
  double max_angle = 0.0;
  for (int i = 0; i < n; ++i) {
    const Vec3 ri = T_c_w[i].so3().inverse() * bearings[i];
    for (int j = i + 1; j < n; ++j) {
      const Vec3 rj = T_c_w[j].so3().inverse() * bearings[j];
      max_angle = std::max(max_angle, ray_angle_deg(ri, rj));
    }
  }
  info.parallax_deg = max_angle;
  double min_depth = std::numeric_limits<double>::infinity();
  double max_residual = 0.0;
  for (int i = 0; i < n; ++i) {
    const Vec3 p_c = T_c_w[i] * p_w;
    min_depth = std::min(min_depth, bearings[i].dot(p_c));
    max_residual = std::max(max_residual, ray_angle_deg(bearings[i], p_c) * kDegToRad);
  }
  info.min_depth = min_depth;
  info.max_residual_rad = max_residual;
  if (options.min_parallax_deg > 0 && info.parallax_deg < options.min_parallax_deg) {
    info.status = TriangulationStatus::kLowParallax;
  } else if (!(info.min_depth > 0)) {
    info.status = TriangulationStatus::kBehindCamera;
  } else if (options.max_residual_rad > 0 && info.max_residual_rad > options.max_residual_rad) {
    info.status = TriangulationStatus::kLargeResidual;
  } else {
    info.status = TriangulationStatus::kOk;
  }
}

/// Sum of squared tangent-plane residuals and (optionally) the Gauss-Newton system.
double angular_cost(const std::vector<SE3>& T_c_w, const std::vector<Eigen::Matrix<double, 3, 2>>& B,
                    const Vec3& p_w, Mat3* H, Vec3* g) {
  double cost = 0.0;
  if (H) H->setZero();
  if (g) g->setZero();
  for (size_t i = 0; i < T_c_w.size(); ++i) {
    const Vec3 p_c = T_c_w[i] * p_w;
    const double r = p_c.norm();
    if (!(r > 0)) return std::numeric_limits<double>::infinity();
    const Vec3 u = p_c / r;
    const Vec2 e = B[i].transpose() * u;
    cost += e.squaredNorm();
    if (H && g) {
      // d(u)/d(p_c) = (I - u u^T) / r, d(p_c)/d(p_w) = R.
      const Eigen::Matrix<double, 2, 3> J =
          B[i].transpose() * ((Mat3::Identity() - u * u.transpose()) / r) * T_c_w[i].rotation();
      *H += J.transpose() * J;
      *g += J.transpose() * e;
    }
  }
  return cost;
}

std::optional<Vec3> finish(TriangulationInfo& result, TriangulationInfo* info) {
  if (info) *info = result;
  if (result.status != TriangulationStatus::kOk) return std::nullopt;
  return result.p_w;
}

}  // namespace

const char* to_string(TriangulationStatus status) {
  switch (status) {
    case TriangulationStatus::kOk: return "ok";
    case TriangulationStatus::kDegenerate: return "degenerate";
    case TriangulationStatus::kLowParallax: return "low parallax";
    case TriangulationStatus::kBehindCamera: return "behind camera";
    case TriangulationStatus::kLargeResidual: return "large residual";
  }
  return "unknown";
}

Status TriangulationOptions::validate() const {
  if (!(min_parallax_deg >= 0 && min_parallax_deg < 180))
    return make_error("", "triangulation.min_parallax_deg", "expected 0 <= value < 180 degrees, got " + fmt_double(min_parallax_deg));
  if (!std::isfinite(max_residual_rad))
    return make_error("", "triangulation.max_residual_rad", "expected a finite angle in radians, got " + fmt_double(max_residual_rad));
  if (gauss_newton_iterations < 0 || gauss_newton_iterations > 100)
    return make_error("", "triangulation.gauss_newton_iterations",
                      "expected 0..100, got " + std::to_string(gauss_newton_iterations));
  return {};
}

double ray_angle_deg(const Vec3& a, const Vec3& b) {
  const double na = a.norm(), nb = b.norm();
  if (!(na > 0) || !(nb > 0)) return 0.0;
  // atan2 of |a x b| and a.b is accurate for small angles (acos of the dot is not).
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kRadToDeg;
}

std::optional<Vec3> triangulate(const SE3& T_c0_w, const SE3& T_c1_w, const Vec3& bearing0,
                                const Vec3& bearing1, const TriangulationOptions& options,
                                TriangulationInfo* info) {
  TriangulationInfo result;
  if (!all_finite(bearing0) || !all_finite(bearing1) || !(bearing0.norm() > 0) || !(bearing1.norm() > 0)) {
    return finish(result, info);
  }
  const std::vector<Vec3> b{bearing0.normalized(), bearing1.normalized()};
  const SE3 T_w_c0 = T_c0_w.inverse();
  const auto p_c0 = dlt({SE3(), T_c1_w * T_w_c0}, b);
  if (!p_c0) return finish(result, info);
  evaluate({T_c0_w, T_c1_w}, b, T_w_c0 * *p_c0, options, result);
  return finish(result, info);
}

std::optional<Vec3> triangulate_multiview(const std::vector<SE3>& T_c_w,
                                          const std::vector<Vec3>& bearings,
                                          const TriangulationOptions& options,
                                          TriangulationInfo* info) {
  TriangulationInfo result;
  const size_t n = T_c_w.size();
  if (n < 2 || bearings.size() != n) return finish(result, info);
  std::vector<Vec3> b(n);
  for (size_t i = 0; i < n; ++i) {
    if (!all_finite(bearings[i]) || !(bearings[i].norm() > 0)) return finish(result, info);
    b[i] = bearings[i].normalized();
  }
  // DLT in the first camera's frame (better conditioned than world coordinates far from 0).
  const SE3 T_w_c0 = T_c_w[0].inverse();
  std::vector<SE3> T_ci_c0(n);
  for (size_t i = 0; i < n; ++i) T_ci_c0[i] = T_c_w[i] * T_w_c0;
  const auto p_c0 = dlt(T_ci_c0, b);
  if (!p_c0) return finish(result, info);
  Vec3 p_w = T_w_c0 * *p_c0;

  // Gauss-Newton on the tangent-plane (angular) error; a step is kept only if it lowers the cost.
  std::vector<Eigen::Matrix<double, 3, 2>> B(n);
  for (size_t i = 0; i < n; ++i) B[i] = tangent_basis(b[i]);
  Mat3 H;
  Vec3 g;
  double cost = angular_cost(T_c_w, B, p_w, &H, &g);
  for (int it = 0; it < options.gauss_newton_iterations && std::isfinite(cost); ++it) {
    const Eigen::LDLT<Mat3> ldlt(H);
    if (ldlt.info() != Eigen::Success) break;
    const Vec3 dp = -ldlt.solve(g);
    if (!dp.allFinite()) break;
    const Vec3 candidate = p_w + dp;
    Mat3 H_new;
    Vec3 g_new;
    const double new_cost = angular_cost(T_c_w, B, candidate, &H_new, &g_new);
    if (!(new_cost < cost)) break;
    const bool converged = dp.norm() < 1e-12 * (1.0 + p_w.norm());
    p_w = candidate;
    cost = new_cost;
    H = H_new;
    g = g_new;
    if (converged) break;
  }
  evaluate(T_c_w, b, p_w, options, result);
  return finish(result, info);
}

}  // namespace aeroptam
