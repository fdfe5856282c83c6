#pragma once
// Plain data shared by the perception module: what a detector gets (PerceptionInput) and what it
// gives back (Obstacle).
//
// Units: "map units" (mu) are the SLAM map's lengths (monocular: no metric scale); fields in map
// units carry no suffix in the API and the suffix "_mu" in files. Metres appear only in fields
// named *_m, and only when a scale is known. Times in seconds, angles in radians (degrees only in
// files, suffix "_deg"). Frames: docs/conventions.md; the body frame used here is described below.
//
// Levelled body frame "b" (FRD, as MAVLink's MAV_FRAME_BODY_FRD): origin at the camera centre,
// x = the drone's forward direction projected on the horizontal plane, z = down (minus the
// estimated up vector), y = z x x = right. Roll and pitch are removed, so azimuth is a heading
// angle (0 = forward, positive clockwise seen from above, i.e. to the right, as MAVLink's
// angle_offset) and elevation is positive upwards. Note: the simulator's body frame is FLU
// (conventions.md); this FRD frame exists for MAVLink and for bearings.
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "aeroptam/core/lie.hpp"
#include "aeroptam/core/types.hpp"

namespace aeroptam::perception {

/// A non-owning view of an 8-bit grey image (e.g. a cv::Mat's data/cols/rows/step), so that
/// image-based detectors (the Lee et al. MOPS/SIFT baseline) can sit behind the same interface
/// without this module depending on OpenCV. Valid only during the detect() call.
struct ImageView {
  const uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  size_t stride_bytes = 0;  ///< bytes from one row to the next
};

/// Everything a detector may look at for one frame. Non-owning: spans and the image must stay
/// valid for the duration of the call (the caller keeps the map snapshot alive).
struct PerceptionInput {
  double t = 0.0;                       ///< frame timestamp, seconds
  int64_t frame_index = -1;             ///< the frame's index in the run (-1 = unknown)
  SE3 T_w_c;                            ///< camera-to-world pose from tracking (map units)
  std::span<const Vec3> points_w;       ///< map point snapshot, world frame, map units
  std::span<const uint64_t> point_ids;  ///< empty, or one stable id per point
  /// Map structure version (0 = unknown). When non-zero and equal to the previous call's, and the
  /// points are identical, detectors may reuse last frame's clustering.
  uint64_t map_version = 0;
  /// External vertical (unit vector "up" in the world frame), e.g. from the simulator or an IMU
  /// gravity estimate. Used when VerticalConfig::source is kInput; the Perception pipeline fills it
  /// with its resolved up vector before it calls a detector.
  std::optional<Vec3> up_w;
  /// The tracker verified this frame's matches (its energy gate ran, with either ratio), so the
  /// map and the velocity are precise enough for the warning's path test
  /// (WarningConfig::path_half_width_s); false: the wider corridor alone decides.
  bool precise_tracking = true;
  /// External horizontal speed in m/s (simulator, optical flow, autopilot), for the metric scale.
  std::optional<double> external_horizontal_speed_mps;
  /// External height above the floor in metres (altimeter, sonar), for the metric scale.
  std::optional<double> external_height_m;
  /// The frame's grey image, for image-based detectors; point-cloud detectors ignore it.
  std::optional<ImageView> image;
};

/// One suspicious obstacle of one frame. Geometry fields come from the detector; id, bearing,
/// closing speed, TTC, corridor and metric fields are filled by the Perception pipeline.
/// Image-based detectors that cannot measure a field leave it NaN (and point_count 0).
struct Obstacle {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  int id = -1;                            ///< stable across frames (ObstacleTracker); -1 before tracking
  int cluster = -1;                       ///< index of the cluster in this frame's clustering (not stable)
  int point_count = 0;                    ///< clu_num_i of the paper
  Vec3 centre_w = Vec3::Constant(kNaN);   ///< mean of the cluster's points (the paper's "core")
  Vec3 box_min_w = Vec3::Constant(kNaN);  ///< axis-aligned extent in the world frame
  Vec3 box_max_w = Vec3::Constant(kNaN);
  Vec3 nearest_w = Vec3::Constant(kNaN);  ///< the cluster point closest to the camera centre
  double distance_centre = kNaN;          ///< |centre - camera|: the paper's relative_dis (map units)
  double distance_nearest = kNaN;         ///< |nearest point - camera| (map units): better for big objects
  std::vector<uint32_t> members;          ///< indices into PerceptionInput::points_w (ascending)

  // Filled by the pipeline (Perception::process).
  Vec3 centre_b = Vec3::Constant(kNaN);   ///< centre in the levelled FRD body frame (map units)
  Vec3 nearest_b = Vec3::Constant(kNaN);  ///< nearest point in the levelled FRD body frame
  double azimuth = kNaN;                  ///< of the distance reference point: rad, 0 forward, + clockwise (right)
  double elevation = kNaN;                ///< of the distance reference point: rad, + up
  double closing_speed = kNaN;            ///< map units/s, > 0 when the drone approaches the reference point
  double ttc = kNaN;                      ///< time to collision, s: distance / closing_speed; +inf when not closing
  bool in_corridor = false;               ///< within corridor_half_angle of the horizontal velocity
  bool warning = false;                   ///< a warning is active for this obstacle after this frame
  double distance_centre_m = kNaN;        ///< metres, when the scale is known
  double distance_nearest_m = kNaN;       ///< metres, when the scale is known
};

}  // namespace aeroptam::perception
