#pragma once
// ObstacleTracker: keeps obstacle ids stable across frames.
//
// Responsible for: associating this frame's obstacles with last frames' tracks by nearest centre
// within a gate, giving new obstacles new ids (never reused), dropping tracks unseen for too long.
// Not responsible for: clustering (detectors), motion prediction of the obstacles (they are static
// map structure; the drone moves, not them).
//
// Association: every (track, obstacle) pair whose centre distance is within the gate, greedily by
// increasing distance (ties: lower track id, then lower obstacle index), one obstacle per track.
// The gate is scale-free: gate_factor x the larger of the two clusters' half box diagonals, so a
// cluster may move by about its own size (map refinement, K-means re-partitioning).
//
// Thread: one caller.
#include <cstdint>
#include <vector>

#include "aeroptam/core/result.hpp"
#include "aeroptam/perception/types.hpp"

namespace aeroptam::perception {

struct TrackerConfig {
  double gate_factor = 1.0;
  /// A track not matched for more than this many consecutive frames is dropped.
  int max_missed_frames = 15;
  Status validate() const;
};

class ObstacleTracker {
 public:
  explicit ObstacleTracker(TrackerConfig config = {});
  /// Sets Obstacle::id on every obstacle of this frame.
  void update(std::vector<Obstacle>& obstacles);
  void reset();
  /// Tracks currently alive (matched within the last max_missed_frames frames).
  size_t track_count() const { return tracks_.size(); }
  int next_id() const { return next_id_; }

 private:
  struct Track {
    int id;
    Vec3 centre;
    double radius;
    int missed;
  };
  TrackerConfig config_;
  std::vector<Track> tracks_;
  int next_id_ = 0;
};

}  // namespace aeroptam::perception
