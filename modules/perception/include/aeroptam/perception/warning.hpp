#pragma once
// WarningEngine: the paper's warning rule with hysteresis, per obstacle id.
//
// Responsible for: deciding, frame by frame, when a warning for an obstacle starts and ends, and
// describing each start and end event. Not responsible for: showing it (UI), sending it (MAVLink),
// writing it (the system writes warnings.jsonl through an io sink).
//
// The rule. The paper warns when relative_dis < warning_thresh with warning_thresh = 3 x the
// drone's average horizontal speed v. Distance and speed share the map's scale, so this is a
// 3-second time-to-collision rule that needs no metric scale (motion.hpp). With
// f = warning_factor_s (3 s) and h = hysteresis_s (0.5 s):
//   start: d < f * v                       on start_frames consecutive frames (default 1: at once)
//   end:   d > (f + h) * v                 on clear_frames consecutive frames (default 3), where a
//          frame in which the obstacle is missing, or (corridor mode) outside the corridor, or
//          (require_closing) not closing, also counts as clear.
// Between f * v and (f + h) * v a warning keeps its state, so a distance or speed that wobbles
// around the threshold does not flicker; clear_frames rejects single-frame dropouts. With v = 0
// (hovering) the threshold is 0: nothing starts, and a running warning ends after clear_frames,
// as the TTC reading of the rule says (no motion, no collision).
// d is the distance to the cluster centre (the paper's relative_dis) or, with
// DistanceMode::kNearest, to the cluster's nearest point (closer to the truth for big objects).
// Corridor mode counts only obstacles whose horizontal bearing is within corridor_half_angle_deg
// of the horizontal velocity and whose elevation is within corridor_half_angle_vertical_deg of
// the horizontal, and, on precisely tracked frames, that have a point on the flight path
// (path_half_width_s; Obstacle::in_corridor, filled by Perception).
//
// Defaults: nearest point + corridor (30 degrees either way), not the paper's rule (centre, every direction:
// distance = kCentre, corridor = false). Measured on the eight simulated flights (README,
// `aeroptam eval-obstacles`): the paper's rule warns about every close approach but 16-72 % of
// the frames of five flights carry a false warning (obstacles beside and behind count); corridor
// + centre cuts that to 0-27 % but misses the dim hallway's approach and warns late (the centre of
// a big cluster is farther than its surface: 1.1 s lead in the dim meeting room); corridor +
// nearest warns about all five approaches at least 2.8 s before the closest point.
//
// Lead time: the TTC predicted when the warning starts (distance / closing speed at that frame);
// the evaluation measures the true lead time against ground truth.
//
// Thread: one caller.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "aeroptam/core/result.hpp"
#include "aeroptam/perception/types.hpp"

namespace aeroptam::perception {

enum class DistanceMode {
  kCentre,   ///< distance to the cluster centre (the paper's relative_dis)
  kNearest,  ///< distance to the cluster's nearest point
};

struct WarningConfig {
  /// warning_thresh = warning_factor_s x average horizontal speed (the paper: 3).
  double warning_factor_s = 3.0;
  /// End threshold = (warning_factor_s + hysteresis_s) x speed.
  double hysteresis_s = 0.5;
  int start_frames = 1;
  int clear_frames = 3;
  DistanceMode distance = DistanceMode::kNearest;
  bool corridor = true;
  double corridor_half_angle_deg = 30.0;
  /// The corridor's vertical half angle: the reference point's elevation in the levelled body
  /// frame must be within +- this (180 = any height). Default 30: the floor ahead and a table
  /// top below the flight level are not in the way of a level flight.
  double corridor_half_angle_vertical_deg = 30.0;
  /// Path test (corridor mode; 0 = off; only on frames with PerceptionInput::precise_tracking):
  /// an obstacle in the corridor counts only when path_min_points of its
  /// points ahead lie on the flight path: a point's horizontal distance from the line of the
  /// horizontal velocity is below max(path_half_width_s x speed, tan(path_half_angle_deg) x its distance
  /// along it), and it is within the vertical half angle. Flying past a pillar or a desk whose
  /// nearest point enters the 30-degree corridor then does not warn. Scale-free like the rule (the
  /// width is in seconds of the drone's speed). Default 0.15 s and 3 degrees: a path about as
  /// wide as the evaluation's truth (a ray from the camera centre; README, warning study); a
  /// real drone wants its own half width, e.g. 0.3 m at 1 m/s = 0.3 s.
  double path_half_width_s = 0.15;
  double path_half_angle_deg = 3.0;
  /// Points of the obstacle that must be on the path: more than one, because a single
  /// mis-triangulated point of a pillar passed by lands on the path (the atrium pillars pass:
  /// 10.6 % false-warning frames with 1, 3.1 % with 3; README, warning study).
  int path_min_points = 3;
  /// Warn only while the drone closes in on the obstacle (closing speed > 0). Off by default:
  /// the corridor already leaves out what the drone flies away from.
  bool require_closing = false;
  /// Active warnings end (reason "tracking-lost") once no frame has been tracked for this long,
  /// s: without a pose there is no distance to show, and a warning frozen at its last value
  /// would stay up for the rest of the flight. The station still shows "lost" loudly.
  /// 0 = keep warnings while lost (until tracking returns or the run ends).
  double tracking_lost_timeout_s = 1.0;
  Status validate() const;
};

/// Distance the rule uses for an obstacle (centre or nearest point, map units).
double rule_distance(const Obstacle& o, DistanceMode mode);

struct WarningEvent {
  enum class Kind { kStart, kEnd };
  Kind kind = Kind::kStart;
  int obstacle_id = -1;
  double t = 0.0;  ///< time of this event (start or end), s
  int64_t frame = -1;
  double t_start = 0.0;  ///< when the warning started (= t for start events)
  int64_t frame_start = -1;
  // Values at this event's frame (at the last frame seen for a "lost" end).
  double distance = 0.0;             ///< the rule's distance, map units
  double distance_centre = 0.0;      ///< map units
  double distance_nearest = 0.0;     ///< map units
  double ttc = 0.0;                  ///< s; +inf when not closing
  double speed = 0.0;                ///< average horizontal speed, map units/s
  double warning_thresh = 0.0;       ///< warning_factor_s x speed, map units
  double lead_time = 0.0;            ///< predicted TTC at the start, s (+inf when not closing)
  double min_distance = 0.0;         ///< smallest rule distance during the warning (end events)
  std::string reason;                ///< end: "clear", "lost" (obstacle gone), "tracking-lost", "new-map", "finish"; start: "threshold"
  double metres_per_map_unit = 0.0;  ///< 0 when unknown
};

class WarningEngine {
 public:
  explicit WarningEngine(WarningConfig config = {});
  /// One frame: obstacles carry ids, distances, ttc, in_corridor and closing_speed. Sets
  /// Obstacle::warning and returns this frame's start/end events (ends first, by id).
  /// speed: average horizontal speed, map units/s. metres_per_map_unit: 0 when unknown.
  std::vector<WarningEvent> update(double t, int64_t frame, double speed, std::vector<Obstacle>& obstacles,
                                   double metres_per_map_unit = 0.0);
  /// Ends every active warning (reason "finish"), e.g. at the end of a run.
  std::vector<WarningEvent> finish(double t, int64_t frame);
  /// Ends every active warning with `reason` ("finish", "tracking-lost", "new-map").
  std::vector<WarningEvent> end_all(double t, int64_t frame, const char* reason);
  void reset();
  /// Ids with an active warning, ascending.
  std::vector<int> active_ids() const;
  const WarningConfig& config() const { return config_; }

 private:
  struct State {
    bool active = false;
    int start_count = 0;
    int clear_count = 0;
    WarningEvent start;  // the start event of the active warning
    WarningEvent last;   // values at the last frame the obstacle was seen
    double min_distance = 0.0;
  };
  /// The end event of an active warning: its last values, ended at (t, frame) for `reason`.
  static WarningEvent end_event(const State& st, double t, int64_t frame, const char* reason);
  WarningConfig config_;
  std::map<int, State> states_;
};

}  // namespace aeroptam::perception
