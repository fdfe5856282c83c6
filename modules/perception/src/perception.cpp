#include "aeroptam/perception/perception.hpp"

#include <chrono>
#include <cmath>
#include <limits>

namespace aeroptam::perception {
namespace {
constexpr double kPi = 3.14159265358979323846;
}

Status BodyConfig::validate() const {
  if (!forward_in_camera.allFinite() || forward_in_camera.norm() < 1e-12)
    return make_error("", "perception.body.forward_in_camera", "expected a finite non-zero vector");
  return {};
}

Status PerceptionConfig::validate() const {
  for (const Status& s : {detector.validate(), tracker.validate(), vertical.validate(), speed.validate(),
                          warning.validate(), scale.validate(), body.validate()})
    if (!s) return s;
  return {};
}

namespace {
const PerceptionConfig& checked(const PerceptionConfig& c) {
  const Status s = c.validate();
  AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
  return c;
}
}  // namespace

Perception::Perception(PerceptionConfig config) : Perception(config, make_detector(checked(config).detector)) {}

Perception::Perception(PerceptionConfig config, std::unique_ptr<ObstacleDetector> detector)
    : config_(checked(config)),
      detector_(std::move(detector)),
      tracker_(config_.tracker),
      vertical_(config_.vertical),
      speed_(config_.speed),
      scale_(config_.scale),
      warnings_(config_.warning) {
  AEROPTAM_CHECK(detector_ != nullptr, "Perception needs a detector");
}

void Perception::reset() {
  detector_->reset();
  tracker_.reset();
  vertical_.reset();
  speed_.reset();
  scale_.reset();
  warnings_.reset();
  last_t_.reset();
}

std::vector<WarningEvent> Perception::finish(double t, int64_t frame) { return warnings_.finish(t, frame); }

std::vector<WarningEvent> Perception::new_map(double t, int64_t frame) {
  auto events = warnings_.end_all(t, frame, "new-map");
  reset();
  return events;
}

std::vector<WarningEvent> Perception::untracked(double t, int64_t frame) {
  const double timeout = config_.warning.tracking_lost_timeout_s;
  if (timeout <= 0 || !last_t_ || t - *last_t_ < timeout) return {};
  return warnings_.end_all(t, frame, "tracking-lost");
}

bool Perception::on_path(const Obstacle& o, std::span<const Vec3> points_w, const Vec3& camera_w, const Vec3& dir_h,
                         const Vec3& up_w, double half_width) const {
  const double tan_a = std::tan(config_.warning.path_half_angle_deg * kPi / 180.0);
  const double tan_v = std::tan(std::min(config_.warning.corridor_half_angle_vertical_deg, 89.9) * kPi / 180.0);
  int on = 0;
  for (const uint32_t i : o.members) {
    if (i >= points_w.size()) continue;
    const Vec3 rel = points_w[i] - camera_w;
    const double along = rel.dot(dir_h);
    if (along <= 0.0) continue;
    const double height = rel.dot(up_w);
    const Vec3 rel_h = rel - height * up_w;
    if (std::abs(height) > tan_v * rel_h.norm()) continue;
    if ((rel_h - along * dir_h).norm() <= std::max(half_width, tan_a * along) && ++on >= config_.warning.path_min_points)
      return true;
  }
  return false;
}

PerceptionFrame Perception::process(const PerceptionInput& input) {
  const auto t0 = std::chrono::steady_clock::now();
  PerceptionFrame f;
  f.t = input.t;
  f.frame_index = input.frame_index;
  f.detector = std::string(detector_->name());
  f.map_points = input.points_w.size();
  f.camera_w = input.T_w_c.translation();

  // Vertical, body frame, speed window, scale.
  f.up_w = vertical_.update(input);
  f.up_source = vertical_.last_source();
  f.body = level_body_frame(input.T_w_c, f.up_w, config_.body.forward_in_camera);
  speed_.add(input.t, f.camera_w);
  f.velocity_w = speed_.velocity();
  const Vec3 v_h = speed_.horizontal_velocity(f.up_w);
  f.horizontal_speed = v_h.norm();
  f.warning_thresh = config_.warning.warning_factor_s * f.horizontal_speed;
  const double dt = last_t_ && input.t > *last_t_ ? input.t - *last_t_ : 0.0;
  last_t_ = input.t;
  scale_.update(input, dt, f.horizontal_speed, f.camera_w.dot(f.up_w));
  f.metres_per_map_unit = scale_.metres_per_map_unit();

  // Detect with the resolved vertical, then keep ids stable.
  PerceptionInput in = input;
  in.up_w = f.up_w;
  f.obstacles = detector_->detect(in);
  tracker_.update(f.obstacles);

  // Describe each obstacle relative to the drone.
  const double cos_corridor = std::cos(config_.warning.corridor_half_angle_deg * kPi / 180.0);
  const double max_elevation = config_.warning.corridor_half_angle_vertical_deg * kPi / 180.0;
  for (Obstacle& o : f.obstacles) {
    if (o.centre_w.allFinite()) o.centre_b = f.body.to_body(o.centre_w);
    if (o.nearest_w.allFinite()) o.nearest_b = f.body.to_body(o.nearest_w);
    const Vec3& ref_w = config_.warning.distance == DistanceMode::kNearest ? o.nearest_w : o.centre_w;
    if (ref_w.allFinite()) {
      const Vec3 los = ref_w - f.camera_w;
      const double dist = los.norm();
      const Vec3 ref_b = f.body.to_body(ref_w);
      o.azimuth = azimuth_of(ref_b);
      o.elevation = elevation_of(ref_b);
      o.closing_speed = dist > 0.0 ? f.velocity_w.dot(los) / dist : 0.0;
      o.ttc = o.closing_speed > 0.0 ? dist / o.closing_speed : std::numeric_limits<double>::infinity();
      const Vec3 los_h = los - los.dot(f.up_w) * f.up_w;
      const double nl = los_h.norm();
      o.in_corridor = f.horizontal_speed > 0.0 && nl > 0.0 && los_h.dot(v_h) >= cos_corridor * nl * f.horizontal_speed &&
                      std::abs(o.elevation) <= max_elevation;
      if (o.in_corridor && input.precise_tracking && config_.warning.path_half_width_s > 0.0 && !o.members.empty())
        o.in_corridor = on_path(o, input.points_w, f.camera_w, v_h / f.horizontal_speed, f.up_w,
                                config_.warning.path_half_width_s * f.horizontal_speed);
    }
    if (f.metres_per_map_unit) {
      o.distance_centre_m = o.distance_centre * *f.metres_per_map_unit;
      o.distance_nearest_m = o.distance_nearest * *f.metres_per_map_unit;
    }
  }

  f.events = warnings_.update(input.t, input.frame_index, f.horizontal_speed, f.obstacles,
                              f.metres_per_map_unit.value_or(0.0));
  f.active_warnings = warnings_.active_ids();
  f.process_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return f;
}

}  // namespace aeroptam::perception
