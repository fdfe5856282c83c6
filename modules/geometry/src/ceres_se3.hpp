#pragma once
// Ceres pieces of the bundle adjustment (internal; the tests include it to check Jacobians).
//
// Pose storage: 7 doubles [qx qy qz qw tx ty tz] (Eigen's quaternion coefficient order, then the
// translation) of T_c_w.
//
// SE3LeftManifold: tangent delta = (upsilon, omega) in R^6 (translation first, as lie.hpp), and
//   Plus(x, delta) = exp(delta) * x,   Minus(y, x) = log(y * x^-1).
// Jacobian convention ("lifted" Jacobians, as VINS-Mono's PoseLocalParameterization): Ceres only
// ever uses the product J_ambient * PlusJacobian, the derivative of a residual with respect to
// delta. The cost functions therefore write dr/d(delta) directly into the first six columns of
// their 2x7 pose Jacobian (last column zero) and PlusJacobian is [I_6; 0]. The product is then
// exactly dr/d(delta); the tests check it against numeric differentiation of r(Plus(x, delta)).
// MinusJacobian is [I_6 0] for the same reason. (Ceres's GradientChecker, which differentiates
// with respect to the ambient coordinates, does not apply to lifted Jacobians.)
#include <array>

#include <ceres/manifold.h>
#include <ceres/sized_cost_function.h>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/core/lie.hpp"
#include "aeroptam/geometry/bundle_adjustment.hpp"

namespace aeroptam::geometry_internal {

using PoseParams = std::array<double, 7>;

inline PoseParams pose_to_params(const SE3& T) {
  const Eigen::Quaterniond& q = T.so3().quaternion();
  const Vec3& t = T.translation();
  return {q.x(), q.y(), q.z(), q.w(), t.x(), t.y(), t.z()};
}

inline SE3 pose_from_params(const double* x) {
  // SO3's constructor renormalises the quaternion.
  return SE3(SO3(Eigen::Quaterniond(x[3], x[0], x[1], x[2])), Vec3(x[4], x[5], x[6]));
}

class SE3LeftManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 7; }
  int TangentSize() const override { return 6; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    const Eigen::Map<const Vec6> d(delta);
    const PoseParams p = pose_to_params(SE3::exp(d) * pose_from_params(x));
    std::copy(p.begin(), p.end(), x_plus_delta);
    return true;
  }
  bool PlusJacobian(const double*, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> J(jacobian);
    J.setZero();
    J.topRows<6>().setIdentity();
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    Eigen::Map<Vec6> d(y_minus_x);
    d = (pose_from_params(y) * pose_from_params(x).inverse()).log();
    return true;
  }
  bool MinusJacobian(const double*, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobian);
    J.setZero();
    J.leftCols<6>().setIdentity();
    return true;
  }
};

/// r = (project(T_c_w p_w) - uv) / sigma, parameter blocks: pose (7, lifted Jacobian) and point
/// (3). Evaluate fails (the step is rejected) when the point does not project. The camera is
/// borrowed and must outlive the cost function.
class ReprojectionCost final : public ceres::SizedCostFunction<2, 7, 3> {
 public:
  ReprojectionCost(const Camera* camera, const Vec2& uv, double sigma_px)
      : camera_(camera), uv_(uv), sigma_px_(sigma_px) {}

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const SE3 T_c_w = pose_from_params(parameters[0]);
    const Eigen::Map<const Vec3> p_w(parameters[1]);
    const bool want_pose = jacobians != nullptr && jacobians[0] != nullptr;
    const bool want_point = jacobians != nullptr && jacobians[1] != nullptr;
    Mat26 J_pose;
    Mat23 J_point;
    const auto r = reprojection_residual(*camera_, T_c_w, p_w, uv_, sigma_px_,
                                         want_pose ? &J_pose : nullptr, want_point ? &J_point : nullptr);
    if (!r) return false;
    residuals[0] = r->x();
    residuals[1] = r->y();
    if (want_pose) {
      Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J(jacobians[0]);
      J.leftCols<6>() = J_pose;
      J.col(6).setZero();
    }
    if (want_point) {
      Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J(jacobians[1]);
      J = J_point;
    }
    return true;
  }

 private:
  const Camera* camera_;
  Vec2 uv_;
  double sigma_px_;
};

}  // namespace aeroptam::geometry_internal
