#pragma once
// Perception: obstacles and warnings for one frame, from a map snapshot and the tracked pose
// (the paper, section III.B).
//
// Responsible for: running the configured detector on the snapshot, keeping obstacle ids stable,
// the vertical and the average horizontal speed, each obstacle's bearing (levelled FRD body
// frame), closing speed, TTC and corridor flag, metric distances where a scale is known, and the
// warning rule with hysteresis (warning.hpp). Not responsible for: reading the map or taking the
// snapshot (the system does, after tracking, and passes plain data), writing files (json.hpp turns
// results into JSON; the system writes them through io sinks), MAVLink (mavlink.hpp subscribes).
//
// Per frame, in order: up vector -> speed window -> scale -> detect -> track ids -> describe
// (bearing, closing speed = average velocity projected on the line of sight to the rule's
// reference point, TTC = distance / closing speed) -> warnings.
//
// Cost: pure computation on the snapshot, no locks, no I/O. bench/perception_bench.cpp, 5000
// points, default config (K-means, k = 100, noise filter on), one core of the 2.6 GHz dev VM:
//   unchanged snapshot (most frames)                        ~0.08 ms
//   refined positions, same points (after a BA step)        ~0.22 ms
//   points added/removed (a keyframe)                       ~1.5 ms  (~0.3 ms without the noise
//                                                                     filter: its k-d tree build
//                                                                     and radius counts are ~1.1)
//   first frame of a map (k-means++ and Lloyd from scratch) ~7..9 ms, once per map.
//
// Thread: one Perception is used by one thread (it keeps state between frames). It never blocks.
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "aeroptam/core/result.hpp"
#include "aeroptam/perception/detector.hpp"
#include "aeroptam/perception/motion.hpp"
#include "aeroptam/perception/tracker.hpp"
#include "aeroptam/perception/types.hpp"
#include "aeroptam/perception/warning.hpp"

namespace aeroptam::perception {

struct BodyConfig {
  /// The drone's forward axis in the camera frame; (0, 0, 1) for a front camera.
  Vec3 forward_in_camera{0.0, 0.0, 1.0};
  Status validate() const;
};

struct PerceptionConfig {
  DetectorConfig detector{};
  TrackerConfig tracker{};
  VerticalConfig vertical{};
  SpeedConfig speed{};
  WarningConfig warning{};
  ScaleConfig scale{};
  BodyConfig body{};
  /// Names the first bad field ("perception.<group>.<field>: expected ...").
  Status validate() const;
};

/// Result of one frame.
struct PerceptionFrame {
  /// False for the frame without a pose that only carries "tracking-lost" end events.
  bool tracked = true;
  double t = 0.0;
  int64_t frame_index = -1;
  std::string detector;          ///< detector name
  Vec3 camera_w = Vec3::Zero();  ///< camera centre, world, map units
  Vec3 up_w = Vec3::UnitZ();     ///< resolved up vector, world
  VerticalSource up_source = VerticalSource::kFirstCamera;
  BodyFrame body;                  ///< levelled FRD body frame of this frame
  Vec3 velocity_w = Vec3::Zero();  ///< average velocity, map units/s
  double horizontal_speed = 0.0;   ///< average horizontal speed, map units/s
  double warning_thresh = 0.0;     ///< warning_factor_s x horizontal_speed, map units
  std::optional<double> metres_per_map_unit;
  size_t map_points = 0;             ///< points in the snapshot
  double process_ms = 0.0;           ///< wall time of Perception::process for this frame
  std::vector<Obstacle> obstacles;   ///< suspicious obstacles (>= clu_thresh points)
  std::vector<WarningEvent> events;  ///< warnings started/ended at this frame
  std::vector<int> active_warnings;  ///< ids with an active warning after this frame
};

class Perception {
 public:
  /// config must be valid (validate() first; an invalid config here is a bug).
  explicit Perception(PerceptionConfig config);
  /// With a custom detector (e.g. the Lee et al. image baseline); config.detector is ignored.
  Perception(PerceptionConfig config, std::unique_ptr<ObstacleDetector> detector);

  PerceptionFrame process(const PerceptionInput& input);
  /// Ends active warnings (reason "finish") at the end of a run.
  std::vector<WarningEvent> finish(double t, int64_t frame);
  /// A frame without a pose (tracking lost or not initialised) at time t: once nothing was tracked
  /// for warning.tracking_lost_timeout_s, ends the active warnings (reason "tracking-lost").
  std::vector<WarningEvent> untracked(double t, int64_t frame);
  /// Forgets everything carried across frames (map reset / new world frame).
  void reset();
  /// The tracker gave its map up for a new one: ends the active warnings (reason "new-map") and
  /// forgets everything carried across frames.
  std::vector<WarningEvent> new_map(double t, int64_t frame);
  /// The vertical of the new map's world, when the junction to the previous map gives it.
  void set_first_up(const Vec3& up_w) { vertical_.set_first_up(up_w); }

  const PerceptionConfig& config() const { return config_; }
  const ObstacleDetector& detector() const { return *detector_; }

 private:
  // The path test of WarningConfig::path_half_width_s: path_min_points member points ahead on
  // the flight path.
  bool on_path(const Obstacle& o, std::span<const Vec3> points_w, const Vec3& camera_w, const Vec3& dir_h,
               const Vec3& up_w, double half_width) const;
  PerceptionConfig config_;
  std::unique_ptr<ObstacleDetector> detector_;
  ObstacleTracker tracker_;
  VerticalEstimator vertical_;
  SpeedEstimator speed_;
  ScaleEstimator scale_;
  WarningEngine warnings_;
  std::optional<double> last_t_;
};

}  // namespace aeroptam::perception
