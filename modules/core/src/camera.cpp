// Camera models: see camera.hpp for the model equations and conventions.
//
// Every model is written as d = distort(n) on the normalised point n = (x/z, y/z) with its 2x2
// Jacobian Jd = dd/dn; the pixel is u = diag(fx, fy) d + (cx, cy), and by the chain rule
//   d(uv)/d(p_c) = diag(fx, fy) Jd dn/dp,   dn/dp = [1/z 0 -x/z^2; 0 1/z -y/z^2].
// The radially symmetric models (ATAN, equidistant) write d = g(r) n with r = |n|, so
//   Jd = g I + (g'(r) / r) n n^T.
// The edge of the monotonic region (radtan, equidistant) is the first positive root of the radial
// derivative, a polynomial in s = r^2 (or theta^2), found once in create() by bracketing between
// its critical points and bisecting.
#include "aeroptam/core/camera.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/LU>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace aeroptam {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kRadTanMaxIterations = 20;
constexpr int kEquidistantMaxIterations = 50;
constexpr double kConvergence = 1e-12;  // normalised-plane units (about 1e-9 pixels)

// ---- polynomials in s, coefficients lowest order first ----------------------------------------

using Poly = std::vector<double>;

double eval(const Poly& c, double s) {
  double v = 0.0;
  for (auto it = c.rbegin(); it != c.rend(); ++it) v = v * s + *it;
  return v;
}

Poly derivative(const Poly& c) {
  Poly d;
  for (std::size_t i = 1; i < c.size(); ++i) d.push_back(static_cast<double>(i) * c[i]);
  return d;
}

// The root of a monotonic c on [a, b] with c(a) and c(b) of opposite signs (c(a) != 0). Returns
// the end of the final bracket on a's side, so c has a's sign there.
double bisect(const Poly& c, double a, double b) {
  const bool a_negative = eval(c, a) < 0.0;
  for (int i = 0; i < 400; ++i) {
    const double m = 0.5 * (a + b);
    if (m <= a || m >= b) break;
    if ((eval(c, m) < 0.0) == a_negative) {
      a = m;
    } else {
      b = m;
    }
  }
  return a;
}

// All real roots of c in (lo, hi], ascending. Exact up to bisection precision: c is monotonic
// between consecutive roots of c' (found recursively), so each such interval holds at most one.
std::vector<double> real_roots(Poly c, double lo, double hi) {
  while (!c.empty() && c.back() == 0.0) c.pop_back();
  if (c.size() <= 1) return {};
  std::vector<double> points{lo};
  for (double r : real_roots(derivative(c), lo, hi)) {
    if (r < hi) points.push_back(r);
  }
  points.push_back(hi);
  std::vector<double> roots;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    const double fa = eval(c, points[i]);
    const double fb = eval(c, points[i + 1]);
    if (fb == 0.0) {
      roots.push_back(points[i + 1]);
    } else if (fa != 0.0 && ((fa < 0.0) != (fb < 0.0))) {
      roots.push_back(bisect(c, points[i], points[i + 1]));
    }
  }
  return roots;
}

// The smallest s > 0 where c (with c(0) = 1) reaches 0, or +inf when it never does. The returned
// value is on the positive side of the root.
double first_positive_root(Poly c) {
  while (!c.empty() && c.back() == 0.0) c.pop_back();
  if (c.size() <= 1) return kInf;
  // Cauchy's bound: every root of c (and, by Gauss-Lucas, of its derivatives) has |s| < hi.
  double m = 0.0;
  for (std::size_t i = 0; i + 1 < c.size(); ++i) m = std::max(m, std::abs(c[i] / c.back()));
  const double hi = 1.0 + m;
  if (!std::isfinite(hi)) return kInf;
  const std::vector<double> roots = real_roots(c, 0.0, hi);
  return roots.empty() ? kInf : roots.front();
}

// Radial derivative d(r_d)/dr of radtan as a polynomial in s = r^2.
Poly radtan_radial_derivative(const RadTanParams& p) {
  return {1.0, 3.0 * p.k1, 5.0 * p.k2, 7.0 * p.k3};
}
// d(theta_d)/d(theta) of the equidistant model as a polynomial in s = theta^2.
Poly equidistant_derivative(const EquidistantParams& p) {
  return {1.0, 3.0 * p.k1, 5.0 * p.k2, 7.0 * p.k3, 9.0 * p.k4};
}

// ---- distortion models on the normalised plane ------------------------------------------------
// distort(): d = distort(n) and, when Jd is given, Jd = dd/dn. Returns false outside the valid
// region (d and Jd are then unspecified).

bool distort(const PinholeParams&, double, const Vec2& n, Vec2& d, Mat2* Jd) {
  d = n;
  if (Jd) Jd->setIdentity();
  return true;
}

// Radial-tangential distortion and its Jacobian (always computed: it is needed for the fold check).
void radtan_distort(const RadTanParams& p, const Vec2& n, Vec2& d, Mat2& Jd) {
  const double x = n.x(), y = n.y();
  const double s = x * x + y * y;
  const double radial = 1.0 + s * (p.k1 + s * (p.k2 + s * p.k3));
  const double dradial = p.k1 + s * (2.0 * p.k2 + 3.0 * s * p.k3);  // d(radial)/ds
  d.x() = x * radial + 2.0 * p.p1 * x * y + p.p2 * (s + 2.0 * x * x);
  d.y() = y * radial + p.p1 * (s + 2.0 * y * y) + 2.0 * p.p2 * x * y;
  const double cross = 2.0 * x * y * dradial + 2.0 * p.p1 * x + 2.0 * p.p2 * y;
  Jd(0, 0) = radial + 2.0 * x * x * dradial + 2.0 * p.p1 * y + 6.0 * p.p2 * x;
  Jd(0, 1) = cross;
  Jd(1, 0) = cross;
  Jd(1, 1) = radial + 2.0 * y * y * dradial + 6.0 * p.p1 * y + 2.0 * p.p2 * x;
}

bool distort(const RadTanParams& p, double max_s, const Vec2& n, Vec2& d, Mat2* Jd) {
  if (!(n.squaredNorm() < max_s)) return false;  // beyond the monotonic radius (or not finite)
  Mat2 J;
  radtan_distort(p, n, d, J);
  if (!(J.determinant() > 0.0)) return false;  // the tangential terms fold the plane here
  if (Jd) *Jd = J;
  return true;
}

// ATAN: g(r) = atan(a r) / (w r), a = 2 tan(w/2); g(0) = a / w.
// g'(r) / r = (a / (1 + a^2 r^2) - w g) / (w r^2), with the limit -2 a^3 / (3 w) at r = 0. The
// direct form loses digits like 1/r^2 as r -> 0, but it is multiplied by n n^T (size r^2), so the
// Jacobian keeps full precision; only r so small that r^2 underflows needs the limit.
bool distort(const AtanParams& p, double, const Vec2& n, Vec2& d, Mat2* Jd) {
  const double a = 2.0 * std::tan(0.5 * p.w);
  const double r2 = n.squaredNorm();
  if (!std::isfinite(r2)) return false;
  const double r = std::sqrt(r2);
  double g, g_over_r;
  if (r < 1e-100) {
    g = a / p.w;
    g_over_r = -2.0 * a * a * a / (3.0 * p.w);
  } else {
    g = std::atan(a * r) / (p.w * r);
    g_over_r = (a / (1.0 + a * a * r2) - p.w * g) / (p.w * r2);
  }
  d = g * n;
  if (Jd) *Jd = g * Mat2::Identity() + g_over_r * n * n.transpose();
  return true;
}

// Equidistant: theta = atan(r), g(r) = theta_d / r; g(0) = 1.
// g'(r) / r = (theta_d'(theta) / (1 + r^2) - g) / r^2, limit 2 (k1 - 1/3) at r = 0 (same
// precision argument as ATAN).
bool distort(const EquidistantParams& p, double max_s, const Vec2& n, Vec2& d, Mat2* Jd) {
  const double r2 = n.squaredNorm();
  if (!std::isfinite(r2)) return false;
  const double r = std::sqrt(r2);
  const double theta = std::atan(r);
  const double s = theta * theta;
  if (!(s < max_s)) return false;  // theta_d no longer increasing
  const double poly = 1.0 + s * (p.k1 + s * (p.k2 + s * (p.k3 + s * p.k4)));
  double g, g_over_r;
  if (r < 1e-100) {
    g = 1.0;
    g_over_r = 2.0 * (p.k1 - 1.0 / 3.0);
  } else {
    const double dtheta_d =
        1.0 + s * (3.0 * p.k1 + s * (5.0 * p.k2 + s * (7.0 * p.k3 + s * 9.0 * p.k4)));
    g = theta * poly / r;
    g_over_r = (dtheta_d / (1.0 + r2) - g) / r2;
  }
  d = g * n;
  if (Jd) *Jd = g * Mat2::Identity() + g_over_r * n * n.transpose();
  return true;
}

// ---- undistortion on the normalised plane: bearing whose distorted point is d -----------------

Vec3 bearing_from_normalised(const Vec2& n) { return Vec3(n.x(), n.y(), 1.0).normalized(); }

// The bearing at polar angle theta from the optical axis in the direction of d.
Vec3 bearing_from_angle(const Vec2& d, double theta) {
  const double rd = d.norm();
  if (rd == 0.0) return Vec3::UnitZ();
  const Vec2 dir = d / rd;
  return Vec3(dir.x() * std::sin(theta), dir.y() * std::sin(theta), std::cos(theta));
}

Vec3 undistort(const PinholeParams&, double, const Vec2& d) { return bearing_from_normalised(d); }

// 2D Newton on distort(n) = d starting at n = d, with the step halved while it leaves the
// monotonic disc.
Vec3 undistort(const RadTanParams& p, double max_s, const Vec2& d) {
  Vec2 n = d;
  if (!(n.squaredNorm() < max_s)) n *= std::sqrt(0.5 * max_s / n.squaredNorm());
  for (int it = 0; it < kRadTanMaxIterations; ++it) {
    Vec2 dn;
    Mat2 J;
    radtan_distort(p, n, dn, J);
    const Vec2 residual = dn - d;
    if (residual.norm() < kConvergence) break;
    const double det = J.determinant();
    if (!(std::abs(det) > 1e-300)) break;
    Vec2 step = J.inverse() * residual;
    Vec2 next = n - step;
    for (int halve = 0; halve < 60 && !(next.squaredNorm() < max_s); ++halve) {
      step *= 0.5;
      next = n - step;
    }
    if (!(next.squaredNorm() < max_s)) break;
    n = next;
    if (step.norm() < kConvergence) break;
  }
  return bearing_from_normalised(n);
}

// Closed form: r = tan(w r_d) / a, i.e. the polar angle is atan2(sin(w r_d), a cos(w r_d)),
// clamped at pi/2 (the edge of the model's field of view).
Vec3 undistort(const AtanParams& p, double, const Vec2& d) {
  const double a = 2.0 * std::tan(0.5 * p.w);
  const double angle = std::min(d.norm() * p.w, 0.5 * std::numbers::pi);
  return bearing_from_angle(d, std::atan2(std::sin(angle), a * std::cos(angle)));
}

// 1D Newton on theta (1 + k1 theta^2 + ...) = theta_d, safeguarded by the bracket [0, theta_max]
// on which the left side is increasing.
Vec3 undistort(const EquidistantParams& p, double max_s, const Vec2& d) {
  const double theta_d = d.norm();
  if (theta_d == 0.0) return Vec3::UnitZ();
  const auto f = [&p, theta_d](double theta) {
    const double s = theta * theta;
    return theta * (1.0 + s * (p.k1 + s * (p.k2 + s * (p.k3 + s * p.k4)))) - theta_d;
  };
  const auto df = [&p](double theta) {
    const double s = theta * theta;
    return 1.0 + s * (3.0 * p.k1 + s * (5.0 * p.k2 + s * (7.0 * p.k3 + s * 9.0 * p.k4)));
  };
  double lo = 0.0;
  double hi = std::min(0.5 * std::numbers::pi, std::sqrt(max_s));
  if (f(hi) <= 0.0) return bearing_from_angle(d, hi);  // beyond the edge: no preimage
  double theta = std::clamp(theta_d, lo, hi);
  for (int it = 0; it < kEquidistantMaxIterations; ++it) {
    const double fv = f(theta);
    if (fv == 0.0) break;
    if (fv < 0.0) {
      lo = theta;
    } else {
      hi = theta;
    }
    const double step = fv / df(theta);
    double next = theta - step;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);  // Newton left the bracket: bisect
    const double moved = std::abs(next - theta);
    theta = next;
    if (moved < kConvergence) break;
  }
  return bearing_from_angle(d, theta);
}

// ---- validation -------------------------------------------------------------------------------

std::string format_number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.10g", v);
  return buf;
}

struct Field {
  const char* name;
  double value;
};

std::vector<Field> distortion_fields(const PinholeParams&) { return {}; }
std::vector<Field> distortion_fields(const RadTanParams& p) {
  return {{"k1", p.k1}, {"k2", p.k2}, {"p1", p.p1}, {"p2", p.p2}, {"k3", p.k3}};
}
std::vector<Field> distortion_fields(const AtanParams&) { return {}; }  // w: its own check
std::vector<Field> distortion_fields(const EquidistantParams& p) {
  return {{"k1", p.k1}, {"k2", p.k2}, {"k3", p.k3}, {"k4", p.k4}};
}

double max_s_of(const PinholeParams&) { return kInf; }
double max_s_of(const RadTanParams& p) { return first_positive_root(radtan_radial_derivative(p)); }
double max_s_of(const AtanParams&) { return kInf; }
double max_s_of(const EquidistantParams& p) {
  return first_positive_root(equidistant_derivative(p));
}

const char* name_of(const PinholeParams&) { return "pinhole"; }
const char* name_of(const RadTanParams&) { return "radtan"; }
const char* name_of(const AtanParams&) { return "atan"; }
const char* name_of(const EquidistantParams&) { return "equidistant"; }

}  // namespace

// ---- Camera -----------------------------------------------------------------------------------

Result<Camera> Camera::create(int width, int height, const CameraParams& params) {
  if (width <= 0) {
    return make_error("", "width",
                      "expected a positive image width in pixels, got " + std::to_string(width));
  }
  if (height <= 0) {
    return make_error("", "height",
                      "expected a positive image height in pixels, got " + std::to_string(height));
  }
  return std::visit(
      [&](const auto& p) -> Result<Camera> {
        for (const Field f : {Field{"fx", p.fx}, Field{"fy", p.fy}}) {
          if (!(std::isfinite(f.value) && f.value > 0.0)) {
            return make_error(
                "", f.name,
                "expected a finite positive focal length, got " + format_number(f.value));
          }
        }
        for (const Field f : {Field{"cx", p.cx}, Field{"cy", p.cy}}) {
          if (!std::isfinite(f.value)) {
            return make_error(
                "", f.name,
                "expected a finite principal point coordinate, got " + format_number(f.value));
          }
        }
        for (const Field f : distortion_fields(p)) {
          if (!std::isfinite(f.value)) {
            return make_error(
                "", f.name,
                "expected a finite distortion coefficient, got " + format_number(f.value));
          }
        }
        if constexpr (std::is_same_v<std::decay_t<decltype(p)>, AtanParams>) {
          if (!(p.w > 0.0 && p.w < std::numbers::pi)) {
            return make_error(
                "", "w",
                "expected a field-of-view parameter in (0, pi) radians, got " + format_number(p.w));
          }
        }
        return Camera(width, height, p, max_s_of(p));
      },
      params);
}

std::string Camera::model_name() const {
  return std::visit([](const auto& p) { return std::string(name_of(p)); }, params_);
}
double Camera::fx() const {
  return std::visit([](const auto& p) { return p.fx; }, params_);
}
double Camera::fy() const {
  return std::visit([](const auto& p) { return p.fy; }, params_);
}
double Camera::cx() const {
  return std::visit([](const auto& p) { return p.cx; }, params_);
}
double Camera::cy() const {
  return std::visit([](const auto& p) { return p.cy; }, params_);
}

Mat3 Camera::K() const {
  Mat3 k;
  k << fx(), 0.0, cx(), 0.0, fy(), cy(), 0.0, 0.0, 1.0;
  return k;
}

Camera Camera::linear() const {
  return Camera(width_, height_, PinholeParams{fx(), fy(), cx(), cy()}, kInf);
}

std::optional<Vec2> Camera::project(const Vec3& p_c, Mat23* J) const {
  const double z = p_c.z();
  if (!(z > kMinDepth)) return std::nullopt;  // also rejects NaN
  const double inv_z = 1.0 / z;
  const Vec2 n(p_c.x() * inv_z, p_c.y() * inv_z);
  return std::visit(
      [&](const auto& p) -> std::optional<Vec2> {
        Vec2 d;
        Mat2 Jd;
        if (!distort(p, max_s_, n, d, J ? &Jd : nullptr)) return std::nullopt;
        const Vec2 uv(p.fx * d.x() + p.cx, p.fy * d.y() + p.cy);
        if (!uv.allFinite()) return std::nullopt;
        if (J) {
          Mat23 dn_dp;
          dn_dp << inv_z, 0.0, -n.x() * inv_z, 0.0, inv_z, -n.y() * inv_z;
          *J = Eigen::DiagonalMatrix<double, 2>(p.fx, p.fy) * Jd * dn_dp;
        }
        return uv;
      },
      params_);
}

Vec3 Camera::unproject(const Vec2& uv) const {
  return std::visit(
      [&](const auto& p) {
        return undistort(p, max_s_, Vec2((uv.x() - p.cx) / p.fx, (uv.y() - p.cy) / p.fy));
      },
      params_);
}

bool Camera::in_image(const Vec2& uv, double border) const {
  return uv.x() >= border && uv.y() >= border && uv.x() <= width_ - 1 - border &&
         uv.y() <= height_ - 1 - border;
}

// ---- Undistorter ------------------------------------------------------------------------------

struct Undistorter::Maps {
  cv::Mat map1;  // CV_16SC2: integer source pixel
  cv::Mat map2;  // CV_16UC1: index of the 1/32-pixel bilinear weights
};

Undistorter::Undistorter(const Camera& src, const Camera& dst)
    : src_(src), dst_(dst), maps_(std::make_unique<Maps>()) {
  // A target pixel with no valid source is sent far outside the source so the constant border
  // (0) fills it; -1000 still fits the fixed-point maps' int16.
  constexpr float kOutside = -1000.0f;
  cv::Mat map(dst.height(), dst.width(), CV_32FC2);
  for (int v = 0; v < dst.height(); ++v) {
    auto* row = map.ptr<cv::Vec2f>(v);
    for (int u = 0; u < dst.width(); ++u) {
      const auto uv = src.project(dst.unproject(Vec2(u, v)));
      const bool inside = uv && std::abs(uv->x()) < 30000.0 && std::abs(uv->y()) < 30000.0;
      row[u] = inside ? cv::Vec2f(static_cast<float>(uv->x()), static_cast<float>(uv->y()))
                      : cv::Vec2f(kOutside, kOutside);
    }
  }
  cv::convertMaps(map, cv::noArray(), maps_->map1, maps_->map2, CV_16SC2, false);
}

Undistorter::~Undistorter() = default;
Undistorter::Undistorter(Undistorter&&) noexcept = default;
Undistorter& Undistorter::operator=(Undistorter&&) noexcept = default;

void Undistorter::apply(const cv::Mat& src, cv::Mat& dst) const {
  AEROPTAM_CHECK(maps_ != nullptr, "Undistorter used after being moved from");
  AEROPTAM_CHECK(src.cols == src_.width() && src.rows == src_.height(),
                 "source image is " + std::to_string(src.cols) + "x" + std::to_string(src.rows) +
                     ", the source camera " + std::to_string(src_.width()) + "x" +
                     std::to_string(src_.height()));
  AEROPTAM_CHECK(src.depth() == CV_8U, "expected an 8-bit image");
  if (src.data == dst.data) {  // cv::remap cannot work in place
    const cv::Mat copy = src.clone();
    cv::remap(copy, dst, maps_->map1, maps_->map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
              cv::Scalar::all(0));
  } else {
    cv::remap(src, dst, maps_->map1, maps_->map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
              cv::Scalar::all(0));
  }
}

}  // namespace aeroptam
