#pragma once
// Joining a new map to the one the tracker gave up (tracker.new_map_after_lost_s): the new map
// has its own world frame (its first keyframe's camera) and its own unit (its first baseline), so
// its poses are expressed in the old map's frame through a similarity estimated at the junction.
//
// Responsible for: that similarity from what both maps know at the junction. Not responsible for:
// deciding to start a new map (the tracker) or applying the similarity to outputs (System, apps).
//
// Nothing is shared between the maps, so the join is an estimate, each part from what holds
// physically over the second or two the camera was lost:
// - Position: the last tracked camera moved on at its last velocity, slowing down at its last
//   deceleration until it stops (a drone brakes into a hover when it meets an obstacle), never
//   extrapolating an acceleration.
// - Rotation: the rotation chained frame to frame over the frames in between (matched corners,
//   image/corner_rotation.hpp, from the thumbnails' guess), which explains the image motion as a
//   rotation: only when the camera's translation over the gap is small against the scene depth
//   (below max_translation_depth_ratio), else none (flying up to a wall, the chained "rotation" is
//   the translation's parallax: 46 degrees for a 4-degree turn).
// - Unit: where the old map has enough points in the new first keyframe's view (placed by the
//   position and rotation above), the ratio of their median depth to the new map's: both maps
//   measure the same scene (the meeting room's turn to the desks: the old map saw the desks from
//   the side). Else the ratio of the speeds before (the last tracked second) and after (the new
//   map's first baseline over its time) keeps the drone's speed through the gap, which is right
//   when it flies on (a turn into a deeper corridor); the ratio of the scene depths before and
//   after keeps the view's depth, which is right when the drone stopped in front of what it saw.
//   The two ratios differ by the change of speed over depth; the speeds are used while that change
//   stays within max_relative_speed_change, the depths otherwise (braked into a hover: 57x).
#include <deque>
#include <optional>
#include <vector>

#include "aeroptam/core/lie.hpp"

namespace aeroptam::system {

/// What the old map knew when the tracker gave it up (its units and frame).
struct OldMapEnd {
  SE3 T_w_c;                           ///< last tracked camera
  double t = 0;                        ///< its time
  double depth = 0;                    ///< median scene depth there
  std::optional<Vec3> velocity_w;      ///< camera velocity at the end, units/s
  std::optional<Vec3> acceleration_w;  ///< camera acceleration at the end, units/s^2
  std::vector<Vec3> points_w;          ///< the old map's points (its scene)
};

/// A tracked frame of the old map.
struct TrackedPose {
  double t = 0;
  SE3 T_w_c;
  double depth = 0;  ///< median scene depth
};

/// How the old map ended, from its tracked frames of the last second (oldest first, not empty):
/// the last pose and depth; the velocity over the later half of the frames and the acceleration
/// between the two halves (over all of them, no acceleration, when they cannot be halved; none
/// for a single frame).
OldMapEnd old_map_end(const std::deque<TrackedPose>& recent);

/// The new map's start (its units and frame).
struct NewMapStart {
  SE3 T_c0_w, T_c1_w;  ///< its first two keyframes
  double t0 = 0, t1 = 0;
  double depth0 = 0;   ///< median depth of the first keyframe's points
  SO3 R_c0_clast;      ///< first keyframe's camera from the last tracked one (thumbnail chain)
};

struct JunctionConfig {
  double max_translation_depth_ratio = 1.0;
  double max_relative_speed_change = 4.0;
  double max_baseline_s = 3.0;  ///< a slower first baseline says nothing about a speed
  /// Unit from the old map's own scene where the new map starts: the median depth of the old
  /// points within view_cone_deg of the new first keyframe's optical axis (placed by the position
  /// and rotation estimates) against the new map's median depth, when at least view_min_points
  /// old points are there (0 = off).
  double view_cone_deg = 30.0;
  int view_min_points = 20;
};

/// Displacement over dt of a camera moving at v with acceleration a: constant velocity, or, when
/// a slows it down, decelerating along v until it stops.
Vec3 coast(const Vec3& v, const std::optional<Vec3>& a, double dt);

/// S_wold_wnew: maps new-map points into the old map's frame and units.
Sim3 join_new_map(const OldMapEnd& old_end, const NewMapStart& start, const JunctionConfig& config = {});

}  // namespace aeroptam::system
