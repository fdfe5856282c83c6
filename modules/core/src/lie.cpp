#include "aeroptam/core/lie.hpp"

#include <cmath>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "aeroptam/core/result.hpp"

namespace aeroptam {
namespace {
constexpr double kSmallAngle = 1e-8;
constexpr double kSmallScale = 1e-8;
}  // namespace

Mat3 hat(const Vec3& v) {
  Mat3 m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Vec3 vee(const Mat3& m) { return {m(2, 1), m(0, 2), m(1, 0)}; }

// ---------------------------------------------------------------------------------------- SO3
SO3::SO3(const Eigen::Quaterniond& q) : q_(q) {
  const double n = q_.norm();
  AEROPTAM_CHECK(n > 1e-12 && std::isfinite(n), "SO3 from a zero or non-finite quaternion");
  q_.coeffs() /= n;
}

SO3 SO3::from_matrix(const Mat3& R) {
  // Project onto SO(3) (nearest rotation in the Frobenius sense) before converting.
  Eigen::JacobiSVD<Mat3> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 Rn = svd.matrixU() * svd.matrixV().transpose();
  if (Rn.determinant() < 0) {
    Mat3 U = svd.matrixU();
    U.col(2) *= -1;
    Rn = U * svd.matrixV().transpose();
  }
  return SO3(Eigen::Quaterniond(Rn));
}

SO3 SO3::exp(const Vec3& omega) {
  const double theta = omega.norm();
  const double half = 0.5 * theta;
  double imag_factor;
  double real;
  if (theta < kSmallAngle) {
    const double t2 = theta * theta;
    imag_factor = 0.5 - t2 / 48.0;
    real = 1.0 - t2 / 8.0;
  } else {
    imag_factor = std::sin(half) / theta;
    real = std::cos(half);
  }
  Eigen::Quaterniond q(real, imag_factor * omega.x(), imag_factor * omega.y(), imag_factor * omega.z());
  return SO3(q);
}

Vec3 SO3::log() const {
  // Use the quaternion with non-negative real part so that theta lies in [0, pi].
  Eigen::Quaterniond q = q_;
  if (q.w() < 0) q.coeffs() *= -1;
  const Vec3 v = q.vec();
  const double n = v.norm();
  const double w = q.w();
  if (n < kSmallAngle) {
    // theta ~= 2 n / w; first-order series keeps the derivative exact near identity.
    return (2.0 / w - 2.0 * n * n / (3.0 * w * w * w)) * v;
  }
  const double theta = 2.0 * std::atan2(n, w);
  return (theta / n) * v;
}

Mat3 SO3::left_jacobian(const Vec3& omega) {
  const double theta = omega.norm();
  const Mat3 W = hat(omega);
  if (theta < 1e-5) return Mat3::Identity() + 0.5 * W + (1.0 / 6.0) * W * W;
  const double t2 = theta * theta;
  return Mat3::Identity() + ((1 - std::cos(theta)) / t2) * W + ((theta - std::sin(theta)) / (t2 * theta)) * W * W;
}

Mat3 SO3::left_jacobian_inverse(const Vec3& omega) {
  const double theta = omega.norm();
  const Mat3 W = hat(omega);
  if (theta < 1e-5) return Mat3::Identity() - 0.5 * W + (1.0 / 12.0) * W * W;
  const double half = 0.5 * theta;
  const double cot = std::cos(half) / std::sin(half);
  return Mat3::Identity() - 0.5 * W + ((1.0 - half * cot) / (theta * theta)) * W * W;
}

// ---------------------------------------------------------------------------------------- SE3
SE3 SE3::from_matrix(const Mat4& T) { return SE3(SO3::from_matrix(T.topLeftCorner<3, 3>()), T.topRightCorner<3, 1>()); }

SE3 SE3::exp(const Vec6& xi) {
  const Vec3 upsilon = xi.head<3>();
  const Vec3 omega = xi.tail<3>();
  return SE3(SO3::exp(omega), SO3::left_jacobian(omega) * upsilon);
}

Vec6 SE3::log() const {
  const Vec3 omega = R_.log();
  Vec6 xi;
  xi.head<3>() = SO3::left_jacobian_inverse(omega) * t_;
  xi.tail<3>() = omega;
  return xi;
}

SE3 SE3::inverse() const {
  const SO3 Ri = R_.inverse();
  return SE3(Ri, -(Ri * t_));
}

Mat4 SE3::matrix() const {
  Mat4 T = Mat4::Identity();
  T.topLeftCorner<3, 3>() = R_.matrix();
  T.topRightCorner<3, 1>() = t_;
  return T;
}

Eigen::Matrix<double, 3, 4> SE3::matrix3x4() const { return matrix().topRows<3>(); }

Mat6 SE3::adjoint() const {
  const Mat3 R = R_.matrix();
  Mat6 A = Mat6::Zero();
  A.topLeftCorner<3, 3>() = R;
  A.topRightCorner<3, 3>() = hat(t_) * R;
  A.bottomRightCorner<3, 3>() = R;
  return A;
}

Mat36 SE3::point_jacobian_left(const Vec3& q) {
  Mat36 J;
  J.leftCols<3>() = Mat3::Identity();
  J.rightCols<3>() = -hat(q);
  return J;
}

// --------------------------------------------------------------------------------------- Sim3
namespace {
// Coefficients of W = A I + B hat(w) + C hat(w)^2 = integral_0^1 exp(sigma tau) exp(tau hat(w)) dtau,
// which maps the translational tangent part to the translation: t = W upsilon (Strasdat 2012).
struct SimW {
  double a, b, c;
};
SimW sim3_w_coefficients(double sigma, double theta) {
  const bool small_s = std::abs(sigma) < kSmallScale;
  const bool small_t = theta < 1e-5;
  if (small_s && small_t) return {1.0, 0.5, 1.0 / 6.0};
  if (small_s) {
    const double t2 = theta * theta;
    return {1.0, (1 - std::cos(theta)) / t2, (theta - std::sin(theta)) / (t2 * theta)};
  }
  const double es = std::exp(sigma);
  const double a = (es - 1.0) / sigma;
  if (small_t) {
    const double s2 = sigma * sigma;
    const double b = (es * (sigma - 1.0) + 1.0) / s2;
    const double c = (es * (s2 - 2.0 * sigma + 2.0) - 2.0) / (2.0 * s2 * sigma);
    return {a, b, c};
  }
  const double st = std::sin(theta);
  const double ct = std::cos(theta);
  const double d = sigma * sigma + theta * theta;
  const double int_sin = (es * (sigma * st - theta * ct) + theta) / d;  // integral e^{s tau} sin(theta tau)
  const double int_cos = (es * (sigma * ct + theta * st) - sigma) / d;  // integral e^{s tau} cos(theta tau)
  return {a, int_sin / theta, (a - int_cos) / (theta * theta)};
}
Mat3 sim3_w(const Vec3& omega, double sigma) {
  const SimW k = sim3_w_coefficients(sigma, omega.norm());
  const Mat3 W = hat(omega);
  return k.a * Mat3::Identity() + k.b * W + k.c * W * W;
}
}  // namespace

Sim3::Sim3(double scale, const SO3& R, const Vec3& t) : s_(scale), R_(R), t_(t) {
  AEROPTAM_CHECK(scale > 0 && std::isfinite(scale), "Sim3 scale must be finite and positive");
}

Sim3 Sim3::exp(const Vec7& xi) {
  const Vec3 upsilon = xi.head<3>();
  const Vec3 omega = xi.segment<3>(3);
  const double sigma = xi(6);
  return Sim3(std::exp(sigma), SO3::exp(omega), sim3_w(omega, sigma) * upsilon);
}

Vec7 Sim3::log() const {
  const Vec3 omega = R_.log();
  const double sigma = std::log(s_);
  Vec7 xi;
  xi.head<3>() = sim3_w(omega, sigma).inverse() * t_;
  xi.segment<3>(3) = omega;
  xi(6) = sigma;
  return xi;
}

Sim3 Sim3::inverse() const {
  const SO3 Ri = R_.inverse();
  const double si = 1.0 / s_;
  return Sim3(si, Ri, -si * (Ri * t_));
}

Sim3 Sim3::operator*(const Sim3& o) const { return Sim3(s_ * o.s_, R_ * o.R_, s_ * (R_ * o.t_) + t_); }

SE3 Sim3::transform_pose(const SE3& T_w_c) const { return SE3(R_ * T_w_c.so3(), (*this) * T_w_c.translation()); }

Mat4 Sim3::matrix() const {
  Mat4 T = Mat4::Identity();
  T.topLeftCorner<3, 3>() = s_ * R_.matrix();
  T.topRightCorner<3, 1>() = t_;
  return T;
}

Mat7 Sim3::adjoint() const {
  const Mat3 R = R_.matrix();
  Mat7 A = Mat7::Zero();
  A.topLeftCorner<3, 3>() = s_ * R;
  A.block<3, 3>(0, 3) = hat(t_) * R;
  A.block<3, 1>(0, 6) = -t_;
  A.block<3, 3>(3, 3) = R;
  A(6, 6) = 1.0;
  return A;
}

std::optional<Sim3> align_umeyama(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, bool with_scale) {
  if (src.size() != dst.size() || src.size() < 3) return std::nullopt;
  Eigen::Matrix3Xd S(3, static_cast<Eigen::Index>(src.size()));
  Eigen::Matrix3Xd D(3, static_cast<Eigen::Index>(dst.size()));
  for (size_t i = 0; i < src.size(); ++i) {
    S.col(static_cast<Eigen::Index>(i)) = src[i];
    D.col(static_cast<Eigen::Index>(i)) = dst[i];
  }
  // Degenerate when the source points are (nearly) collinear: the second singular value of the
  // centred cloud vanishes.
  const Eigen::Matrix3Xd Sc = S.colwise() - S.rowwise().mean();
  Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(Sc);
  const auto sv = svd.singularValues();
  if (!(sv(0) > 0) || sv(1) < 1e-9 * sv(0)) return std::nullopt;
  const Mat4 T = Eigen::umeyama(S, D, with_scale);
  if (!T.allFinite()) return std::nullopt;
  const Mat3 sR = T.topLeftCorner<3, 3>();
  const double s = std::cbrt(sR.determinant());
  if (!(s > 0)) return std::nullopt;
  return Sim3(s, SO3::from_matrix(sR / s), T.topRightCorner<3, 1>());
}

}  // namespace aeroptam
