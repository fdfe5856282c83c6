#pragma once
// Lie groups SO(3), SE(3) and Sim(3) on Eigen, in double precision.
//
// Responsible for: group elements, composition, inverse, exp/log, hat/vee, adjoints, the
// Jacobians the estimators need, and Umeyama alignment (with and without scale).
// Not responsible for: interpolation, covariance propagation, or anything about cameras.
//
// Conventions (docs/conventions.md):
//   - T_a_b maps a point in frame b into frame a: p_a = T_a_b * p_b.
//   - Tangent vectors are ordered translation first, as in Sophus:
//       se(3):  xi = (upsilon, omega)          in R^6
//       sim(3): xi = (upsilon, omega, sigma)   in R^7, scale = exp(sigma)
//   - Perturbations are applied on the left: T' = exp(delta) * T, unless a name says "right".
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "aeroptam/core/types.hpp"

namespace aeroptam {

/// Skew-symmetric matrix of v: hat(v) * u == v.cross(u).
Mat3 hat(const Vec3& v);
/// Inverse of hat for a skew-symmetric matrix.
Vec3 vee(const Mat3& m);

/// Rotation group SO(3), stored as a unit quaternion.
class SO3 {
 public:
  SO3() = default;
  /// From a unit quaternion (normalised here; a zero quaternion is a bug).
  explicit SO3(const Eigen::Quaterniond& q);
  /// From a rotation matrix (projected to the nearest rotation).
  static SO3 from_matrix(const Mat3& R);
  static SO3 exp(const Vec3& omega);
  Vec3 log() const;

  SO3 inverse() const { return SO3(q_.conjugate(), kNoNormalise); }
  SO3 operator*(const SO3& o) const { return SO3(q_ * o.q_, kNoNormalise); }
  Vec3 operator*(const Vec3& p) const { return q_ * p; }
  Mat3 matrix() const { return q_.toRotationMatrix(); }
  const Eigen::Quaterniond& quaternion() const { return q_; }
  /// Adjoint: R * exp(w) * R^-1 == exp(Adj * w); for SO(3) it is R itself.
  Mat3 adjoint() const { return matrix(); }

  /// Left Jacobian J_l(w): exp(w + dw) ~= exp(J_l(w) dw) * exp(w).
  static Mat3 left_jacobian(const Vec3& omega);
  static Mat3 left_jacobian_inverse(const Vec3& omega);
  /// Right Jacobian J_r(w) = J_l(-w): exp(w + dw) ~= exp(w) * exp(J_r(w) dw).
  static Mat3 right_jacobian(const Vec3& omega) { return left_jacobian(-omega); }
  static Mat3 right_jacobian_inverse(const Vec3& omega) { return left_jacobian_inverse(-omega); }

 private:
  struct NoNormalise {};
  static constexpr NoNormalise kNoNormalise{};
  SO3(const Eigen::Quaterniond& q, NoNormalise) : q_(q) {}
  Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();
};

/// Rigid-body motion group SE(3).
class SE3 {
 public:
  SE3() = default;
  SE3(const SO3& R, const Vec3& t) : R_(R), t_(t) {}
  static SE3 from_matrix(const Mat4& T);
  static SE3 exp(const Vec6& xi);
  Vec6 log() const;

  SE3 inverse() const;
  SE3 operator*(const SE3& o) const { return SE3(R_ * o.R_, R_ * o.t_ + t_); }
  Vec3 operator*(const Vec3& p) const { return R_ * p + t_; }
  Mat4 matrix() const;
  Eigen::Matrix<double, 3, 4> matrix3x4() const;
  const SO3& so3() const { return R_; }
  Mat3 rotation() const { return R_.matrix(); }
  const Vec3& translation() const { return t_; }
  /// Adjoint (6x6, translation-first): T * exp(xi) * T^-1 == exp(Adj * xi).
  Mat6 adjoint() const;

  /// d(exp(delta) * T * p) / d(delta) at delta = 0, with q = T * p: [I | -hat(q)].
  static Mat36 point_jacobian_left(const Vec3& q);

 private:
  SO3 R_;
  Vec3 t_ = Vec3::Zero();
};

/// Similarity group Sim(3): p -> s R p + t.
class Sim3 {
 public:
  Sim3() = default;
  Sim3(double scale, const SO3& R, const Vec3& t);
  explicit Sim3(const SE3& T) : Sim3(1.0, T.so3(), T.translation()) {}
  static Sim3 exp(const Vec7& xi);
  Vec7 log() const;

  Sim3 inverse() const;
  Sim3 operator*(const Sim3& o) const;
  Vec3 operator*(const Vec3& p) const { return s_ * (R_ * p) + t_; }
  /// Applies the similarity to a camera pose T_w_c (maps the world): the result's rotation is
  /// R * R_wc and its position s R t_wc + t. Used to align an estimated trajectory.
  SE3 transform_pose(const SE3& T_w_c) const;
  Mat4 matrix() const;
  double scale() const { return s_; }
  const SO3& so3() const { return R_; }
  const Vec3& translation() const { return t_; }
  /// Adjoint (7x7, (upsilon, omega, sigma)): S * exp(xi) * S^-1 == exp(Adj * xi).
  Mat7 adjoint() const;

 private:
  double s_ = 1.0;
  SO3 R_;
  Vec3 t_ = Vec3::Zero();
};

/// Least-squares similarity (or rigid motion when with_scale is false) mapping src onto dst:
/// dst_i ~= S * src_i (Umeyama 1991, through Eigen::umeyama). Needs >= 3 non-collinear pairs;
/// returns nullopt when the input is degenerate or the sizes differ.
std::optional<Sim3> align_umeyama(const std::vector<Vec3>& src, const std::vector<Vec3>& dst,
                                  bool with_scale);

}  // namespace aeroptam
