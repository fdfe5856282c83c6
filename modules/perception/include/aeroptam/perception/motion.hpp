#pragma once
// The drone's motion as perception needs it: which way is up, the average horizontal speed, the
// levelled body frame, and the metric scale when one is known.
//
// Responsible for: the vertical (from the first camera attitude, a given vector, the dominant
// plane when it is the floor, or an external source per frame), the windowed average velocity
// from camera positions, the levelled FRD body frame (types.hpp), the metres-per-map-unit scale.
// Not responsible for: poses (tracking gives them), obstacle geometry, warnings.
//
// Why no metric scale is needed for warnings: the paper's rule warns when relative_dis <
// warning_thresh = 3 x the average horizontal speed. Distance (map units) and speed (map units/s)
// share the map's unknown scale, so the rule is "the obstacle is less than 3 seconds away at the
// current speed", a time-to-collision rule that holds in any scale. The scale is only used to
// report metres (and for MAVLink, which needs centimetres).
//
// Thread: each estimator is used by one thread (the one calling Perception::process).
#include <cstdint>
#include <deque>
#include <optional>
#include <span>

#include "aeroptam/core/lie.hpp"
#include "aeroptam/core/result.hpp"
#include "aeroptam/perception/types.hpp"

namespace aeroptam::perception {

enum class VerticalSource {
  kFirstCamera,    ///< up = R_w_c0 * up_in_first_camera (drone level at take-off; default)
  kGiven,          ///< up = VerticalConfig::up_w (e.g. a levelled map whose z is up)
  kDominantPlane,  ///< normal of the dominant plane if it is the floor, else kFirstCamera
  kInput,          ///< PerceptionInput::up_w each frame (simulator, IMU), else kFirstCamera
};

struct VerticalConfig {
  VerticalSource source = VerticalSource::kFirstCamera;
  /// Up in the first camera's frame. Camera y points down, so a camera level at take-off has
  /// up = (0, -1, 0); a camera pitched down by a fixed mount angle needs the rotated vector.
  Vec3 up_in_first_camera{0.0, -1.0, 0.0};
  /// Up in the world frame for kGiven (normalised when used).
  Vec3 up_w{0.0, 0.0, 1.0};
  /// kDominantPlane: the plane is taken as the floor when its normal is within this angle of the
  /// first-camera up, the camera is above it, and it holds at least min_inlier_fraction of the
  /// points. Inliers lie within inlier_factor x the median nearest-neighbour distance.
  double plane_max_tilt_deg = 20.0;
  double plane_min_inlier_fraction = 0.2;
  double plane_inlier_factor = 2.0;
  int plane_ransac_iterations = 200;
  uint32_t plane_seed = 7u;
  Status validate() const;
};

/// Resolves the up vector each frame (see VerticalSource). The first call records the first
/// camera attitude; reset() forgets it (e.g. when the map is rebuilt in a new world frame).
class VerticalEstimator {
 public:
  explicit VerticalEstimator(VerticalConfig config = {});
  /// Unit up vector in the world frame for this frame.
  Vec3 update(const PerceptionInput& input);
  /// The source that produced the last result (shows fallbacks, e.g. kFirstCamera when the
  /// dominant plane was not the floor).
  VerticalSource last_source() const { return last_source_; }
  void reset();
  /// The first-camera vertical of a new map, known from the previous one (instead of taking the
  /// new map's first camera as level).
  void set_first_up(const Vec3& up_w) { first_up_ = up_w.normalized(); }

 private:
  VerticalConfig config_;
  std::optional<Vec3> first_up_;
  std::optional<Vec3> plane_up_;
  size_t plane_points_ = 0;
  uint64_t plane_version_ = 0;
  VerticalSource last_source_ = VerticalSource::kFirstCamera;
};

/// Dominant plane by RANSAC (deterministic seed): unit normal n and offset d with n.p + d = 0, and
/// the inlier fraction. nullopt for fewer than 3 points or a degenerate cloud.
struct Plane {
  Vec3 normal;
  double offset = 0.0;
  double inlier_fraction = 0.0;
};
std::optional<Plane> dominant_plane(std::span<const Vec3> points, double inlier_distance, int iterations,
                                    uint32_t seed);

struct SpeedConfig {
  /// Averaging window, seconds (the paper's "average horizontal speed").
  double window_s = 1.0;
  /// A gap in the pose stream longer than this restarts the window (tracking was lost).
  double max_gap_s = 0.5;
  Status validate() const;
};

/// Average velocity over the last window_s seconds of camera positions: the least-squares slope of
/// position against time (robust to per-frame jitter, exact for constant velocity). Feed only
/// poses from good tracking. Timestamps must increase; a repeated or earlier one restarts.
class SpeedEstimator {
 public:
  explicit SpeedEstimator(SpeedConfig config = {});
  void add(double t, const Vec3& position_w);
  /// World-frame average velocity, map units/s; zero with fewer than 2 samples.
  Vec3 velocity() const { return velocity_; }
  /// Velocity with the vertical component removed (up_w unit).
  Vec3 horizontal_velocity(const Vec3& up_w) const;
  double horizontal_speed(const Vec3& up_w) const { return horizontal_velocity(up_w).norm(); }
  size_t samples() const { return window_.size(); }
  bool valid() const { return window_.size() >= 2; }
  void reset();

 private:
  void refit();
  SpeedConfig config_;
  std::deque<std::pair<double, Vec3>> window_;
  Vec3 velocity_ = Vec3::Zero();
};

/// Levelled FRD body frame (types.hpp): R_w_b's columns are forward, right, down in the world.
struct BodyFrame {
  Mat3 R_w_b = Mat3::Identity();
  Vec3 origin_w = Vec3::Zero();
  Vec3 to_body(const Vec3& p_w) const { return R_w_b.transpose() * (p_w - origin_w); }
};
/// forward_in_camera: the drone's forward axis in the camera frame ((0,0,1) for a front camera).
/// When it is (nearly) vertical, the camera's -y axis (image up) is used as forward instead.
BodyFrame level_body_frame(const SE3& T_w_c, const Vec3& up_w, const Vec3& forward_in_camera);
/// Azimuth (rad, 0 forward, + clockwise/right) and elevation (rad, + up) of a body-frame vector.
double azimuth_of(const Vec3& p_b);
double elevation_of(const Vec3& p_b);

struct ScaleConfig {
  /// Known scale (m per map unit), e.g. scale_from_baseline() of a known initial baseline;
  /// 0 = unknown. Takes precedence over the external estimates.
  double metres_per_map_unit = 0.0;
  /// Estimate the scale from PerceptionInput::external_horizontal_speed_mps (ratio of travelled
  /// distances) and/or external_height_m (ratio of accumulated height changes).
  bool from_external_speed = true;
  bool from_external_height = true;
  /// An external estimate is used once the external source has seen this much motion (metres).
  double min_travel_m = 0.5;
  Status validate() const;
};

/// metres per map unit from a known initial baseline (both > 0).
inline double scale_from_baseline(double baseline_m, double baseline_map_units) {
  return baseline_m / baseline_map_units;
}

/// Metres per map unit: fixed, or the ratio of accumulated external to map motion.
class ScaleEstimator {
 public:
  explicit ScaleEstimator(ScaleConfig config = {});
  /// dt: seconds since the previous frame; map_speed: horizontal speed in map units/s;
  /// height_mu: camera height along up in map units (any origin).
  void update(const PerceptionInput& input, double dt, double map_speed, double height_mu);
  std::optional<double> metres_per_map_unit() const;
  void reset();

 private:
  ScaleConfig config_;
  double speed_m_ = 0.0, speed_mu_ = 0.0;    // accumulated travel from speeds
  double height_m_ = 0.0, height_mu_ = 0.0;  // accumulated |dh|
  std::optional<double> last_h_m_, last_h_mu_;
};

}  // namespace aeroptam::perception
