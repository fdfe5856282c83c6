#pragma once
// Joining a new map to the one the tracker gave up (tracker.new_map_after_lost_s): the new map
// has its own world frame (its first keyframe's camera) and its own unit (its first baseline), so
// its poses are expressed in the old map's frame through a similarity estimated at the junction.
//
// Responsible for: that similarity from what both maps know at the junction. Not responsible for:
// deciding to start a new map (the tracker) or applying the similarity to outputs (System, apps).
//
// Nothing is shared between the maps, so the join is an estimate: the first keyframe's camera is
// put where the last tracked camera would be after moving on at its last velocity, rotated by the
// rotation chained from the thumbnails of the frames in between; the unit is the ratio of the
// speeds before and after (the old map's last second against the new map's first baseline over
// its time) when the camera was moving, else the ratio of the scene depths seen before and after.
#include <optional>

#include "aeroptam/core/lie.hpp"

namespace aeroptam::system {

/// What the old map knew when the tracker gave it up (its units and frame).
struct OldMapEnd {
  SE3 T_w_c;                         ///< last tracked camera
  double t = 0;                      ///< its time
  double depth = 0;                  ///< median scene depth there
  std::optional<Vec3> velocity_w;    ///< camera velocity over the last tracked second, units/s
};

/// The new map's start (its units and frame).
struct NewMapStart {
  SE3 T_c0_w, T_c1_w;  ///< its first two keyframes
  double t0 = 0, t1 = 0;
  double depth0 = 0;   ///< median depth of the first keyframe's points
  SO3 R_c0_clast;      ///< first keyframe's camera from the last tracked one (thumbnail chain)
};

struct JunctionConfig {
  /// The camera counts as moving (speeds give the unit) when it covered at least this fraction
  /// of the scene depth in the last tracked second, and the new map's first baseline took at most
  /// max_baseline_s.
  double min_motion_depth_fraction = 0.05;
  double max_baseline_s = 3.0;
};

/// S_wold_wnew: maps new-map points into the old map's frame and units.
Sim3 join_new_map(const OldMapEnd& old_end, const NewMapStart& start, const JunctionConfig& config = {});

}  // namespace aeroptam::system
