#include "aeroptam/perception/motion.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>

#include "aeroptam/perception/detector.hpp"
#include "aeroptam/perception/kdtree.hpp"

namespace aeroptam::perception {
namespace {

constexpr double kPi = 3.14159265358979323846;

Error field_error(const std::string& field, const std::string& what) {
  return make_error("", "perception." + field, what);
}

bool finite_nonzero(const Vec3& v) { return v.allFinite() && v.norm() > 1e-12; }

}  // namespace

// ---------------------------------------------------------------------------------------------
Status VerticalConfig::validate() const {
  if (!finite_nonzero(up_in_first_camera))
    return field_error("vertical.up_in_first_camera", "expected a finite non-zero vector");
  if (!finite_nonzero(up_w)) return field_error("vertical.up_w", "expected a finite non-zero vector");
  if (!(plane_max_tilt_deg > 0.0 && plane_max_tilt_deg < 90.0))
    return field_error("vertical.plane_max_tilt_deg", "expected in (0, 90)");
  if (!(plane_min_inlier_fraction > 0.0 && plane_min_inlier_fraction <= 1.0))
    return field_error("vertical.plane_min_inlier_fraction", "expected in (0, 1]");
  if (!(plane_inlier_factor > 0.0)) return field_error("vertical.plane_inlier_factor", "expected > 0");
  if (plane_ransac_iterations < 1) return field_error("vertical.plane_ransac_iterations", "expected >= 1");
  return {};
}

VerticalEstimator::VerticalEstimator(VerticalConfig config) : config_(std::move(config)) {
  const Status s = config_.validate();
  AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
}

void VerticalEstimator::reset() {
  first_up_.reset();
  plane_up_.reset();
  plane_points_ = 0;
  plane_version_ = 0;
  last_source_ = VerticalSource::kFirstCamera;
}

Vec3 VerticalEstimator::update(const PerceptionInput& in) {
  if (!first_up_) first_up_ = (in.T_w_c.rotation() * config_.up_in_first_camera).normalized();
  switch (config_.source) {
    case VerticalSource::kGiven:
      last_source_ = VerticalSource::kGiven;
      return config_.up_w.normalized();
    case VerticalSource::kInput:
      if (in.up_w && finite_nonzero(*in.up_w)) {
        last_source_ = VerticalSource::kInput;
        return in.up_w->normalized();
      }
      break;
    case VerticalSource::kDominantPlane: {
      const bool changed =
          in.points_w.size() != plane_points_ || in.map_version == 0 || in.map_version != plane_version_;
      if (changed && in.points_w.size() >= 3) {
        plane_points_ = in.points_w.size();
        plane_version_ = in.map_version;
        plane_up_.reset();
        const PointKdTree tree(in.points_w);
        const double inlier = config_.plane_inlier_factor * median_nn_distance(tree);
        if (inlier > 0.0) {
          if (auto plane = dominant_plane(in.points_w, inlier, config_.plane_ransac_iterations, config_.plane_seed)) {
            Vec3 n = plane->normal;
            double d = plane->offset;
            if (n.dot(*first_up_) < 0.0) {
              n = -n;
              d = -d;
            }
            const double tilt = std::acos(std::clamp(n.dot(*first_up_), -1.0, 1.0)) * 180.0 / kPi;
            const bool above = n.dot(in.T_w_c.translation()) + d > 0.0;
            if (tilt <= config_.plane_max_tilt_deg && above &&
                plane->inlier_fraction >= config_.plane_min_inlier_fraction)
              plane_up_ = n;
          }
        }
      }
      if (plane_up_) {
        last_source_ = VerticalSource::kDominantPlane;
        return *plane_up_;
      }
      break;
    }
    case VerticalSource::kFirstCamera:
      break;
  }
  last_source_ = VerticalSource::kFirstCamera;
  return *first_up_;
}

std::optional<Plane> dominant_plane(std::span<const Vec3> points, double inlier_distance, int iterations,
                                    uint32_t seed) {
  if (points.size() < 3 || !(inlier_distance > 0.0)) return std::nullopt;
  // Count on at most 2000 evenly strided points (RANSAC only needs a fair sample).
  const size_t stride = std::max<size_t>(1, points.size() / 2000);
  std::vector<Vec3> sample;
  for (size_t i = 0; i < points.size(); i += stride) sample.push_back(points[i]);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<size_t> pick(0, sample.size() - 1);
  size_t best_count = 0;
  Vec3 best_n = Vec3::Zero();
  double best_d = 0.0;
  for (int it = 0; it < iterations; ++it) {
    const Vec3& a = sample[pick(rng)];
    const Vec3& b = sample[pick(rng)];
    const Vec3& c = sample[pick(rng)];
    Vec3 n = (b - a).cross(c - a);
    const double len = n.norm();
    if (!(len > 1e-12)) continue;
    n /= len;
    const double d = -n.dot(a);
    size_t count = 0;
    for (const Vec3& p : sample) count += std::abs(n.dot(p) + d) <= inlier_distance ? 1 : 0;
    if (count > best_count) {
      best_count = count;
      best_n = n;
      best_d = d;
    }
  }
  if (best_count < 3) return std::nullopt;
  // Least-squares refit on the inliers.
  Vec3 mean = Vec3::Zero();
  size_t m = 0;
  for (const Vec3& p : sample)
    if (std::abs(best_n.dot(p) + best_d) <= inlier_distance) {
      mean += p;
      ++m;
    }
  mean /= static_cast<double>(m);
  Mat3 cov = Mat3::Zero();
  for (const Vec3& p : sample)
    if (std::abs(best_n.dot(p) + best_d) <= inlier_distance) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Mat3> es(cov);
  Vec3 n = es.eigenvectors().col(0);
  if (n.dot(best_n) < 0.0) n = -n;
  Plane plane;
  plane.normal = n.normalized();
  plane.offset = -plane.normal.dot(mean);
  size_t inliers = 0;
  for (const Vec3& p : sample) inliers += std::abs(plane.normal.dot(p) + plane.offset) <= inlier_distance ? 1 : 0;
  plane.inlier_fraction = static_cast<double>(inliers) / static_cast<double>(sample.size());
  return plane;
}

// ---------------------------------------------------------------------------------------------
Status SpeedConfig::validate() const {
  if (!(window_s > 0.0)) return field_error("speed.window_s", "expected > 0 seconds");
  if (!(max_gap_s > 0.0)) return field_error("speed.max_gap_s", "expected > 0 seconds");
  return {};
}

SpeedEstimator::SpeedEstimator(SpeedConfig config) : config_(config) {
  const Status s = config_.validate();
  AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
}

void SpeedEstimator::reset() {
  window_.clear();
  velocity_ = Vec3::Zero();
}

void SpeedEstimator::add(double t, const Vec3& p) {
  if (!window_.empty() && (!(t > window_.back().first) || t - window_.back().first > config_.max_gap_s))
    window_.clear();
  window_.emplace_back(t, p);
  // Keep samples with t_i >= t - window (a 1e-9 s slack absorbs rounding of frame stamps).
  while (window_.size() > 2 && window_.front().first < t - config_.window_s - 1e-9) window_.pop_front();
  refit();
}

void SpeedEstimator::refit() {
  velocity_ = Vec3::Zero();
  const size_t n = window_.size();
  if (n < 2) return;
  double t_mean = 0.0;
  Vec3 p_mean = Vec3::Zero();
  for (const auto& [t, p] : window_) {
    t_mean += t;
    p_mean += p;
  }
  t_mean /= static_cast<double>(n);
  p_mean /= static_cast<double>(n);
  double stt = 0.0;
  Vec3 stp = Vec3::Zero();
  for (const auto& [t, p] : window_) {
    stt += (t - t_mean) * (t - t_mean);
    stp += (t - t_mean) * (p - p_mean);
  }
  if (stt > 0.0) velocity_ = stp / stt;
}

Vec3 SpeedEstimator::horizontal_velocity(const Vec3& up_w) const { return velocity_ - velocity_.dot(up_w) * up_w; }

// ---------------------------------------------------------------------------------------------
BodyFrame level_body_frame(const SE3& T_w_c, const Vec3& up_w, const Vec3& forward_in_camera) {
  const Mat3 R_w_c = T_w_c.rotation();
  auto horizontal = [&](const Vec3& v_c) {
    const Vec3 v = R_w_c * v_c;
    return Vec3(v - v.dot(up_w) * up_w);
  };
  Vec3 f = horizontal(forward_in_camera);
  if (f.norm() < 1e-6) f = horizontal(Vec3(0.0, -1.0, 0.0));  // camera looks straight up/down
  if (f.norm() < 1e-6) f = horizontal(Vec3(1.0, 0.0, 0.0));
  f.normalize();
  const Vec3 down = -up_w;
  const Vec3 right = down.cross(f);
  BodyFrame b;
  b.R_w_b.col(0) = f;
  b.R_w_b.col(1) = right;
  b.R_w_b.col(2) = down;
  b.origin_w = T_w_c.translation();
  return b;
}

double azimuth_of(const Vec3& p_b) { return std::atan2(p_b.y(), p_b.x()); }
double elevation_of(const Vec3& p_b) { return std::atan2(-p_b.z(), std::hypot(p_b.x(), p_b.y())); }

// ---------------------------------------------------------------------------------------------
Status ScaleConfig::validate() const {
  if (!(metres_per_map_unit >= 0.0) || !std::isfinite(metres_per_map_unit))
    return field_error("scale.metres_per_map_unit", "expected >= 0 (0 = unknown)");
  if (!(min_travel_m > 0.0)) return field_error("scale.min_travel_m", "expected > 0 metres");
  return {};
}

ScaleEstimator::ScaleEstimator(ScaleConfig config) : config_(config) {
  const Status s = config_.validate();
  AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
}

void ScaleEstimator::reset() {
  speed_m_ = speed_mu_ = height_m_ = height_mu_ = 0.0;
  last_h_m_.reset();
  last_h_mu_.reset();
}

void ScaleEstimator::update(const PerceptionInput& in, double dt, double map_speed, double height_mu) {
  if (config_.from_external_speed && in.external_horizontal_speed_mps && dt > 0.0 &&
      std::isfinite(*in.external_horizontal_speed_mps) && std::isfinite(map_speed)) {
    speed_m_ += *in.external_horizontal_speed_mps * dt;
    speed_mu_ += map_speed * dt;
  }
  if (config_.from_external_height && in.external_height_m && std::isfinite(*in.external_height_m)) {
    if (last_h_m_) {
      height_m_ += std::abs(*in.external_height_m - *last_h_m_);
      height_mu_ += std::abs(height_mu - *last_h_mu_);
    }
    last_h_m_ = *in.external_height_m;
    last_h_mu_ = height_mu;
  }
}

std::optional<double> ScaleEstimator::metres_per_map_unit() const {
  if (config_.metres_per_map_unit > 0.0) return config_.metres_per_map_unit;
  if (speed_m_ >= config_.min_travel_m && speed_mu_ > 0.0) return speed_m_ / speed_mu_;
  if (height_m_ >= config_.min_travel_m && height_mu_ > 0.0) return height_m_ / height_mu_;
  return std::nullopt;
}

}  // namespace aeroptam::perception
