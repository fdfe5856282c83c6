#pragma once
// Obstacle-warning evaluation against the simulator's truth (truth.csv): recall of close
// approaches, lead time, false-warning frames.
//
// Definitions (the issue fixes the rule, these fix the bookkeeping):
//   - A close approach is a maximal run of frames whose true time to collision along the current
//     velocity is below ttc_threshold_s (3 s: the paper's warning_thresh = 3 x speed).
//   - It is warned about when some warning interval [t_start, t_end] overlaps
//     [t_first - ttc_threshold_s, t_last] of the run (a warning up to 3 s early counts).
//   - Its lead time is t_closest - t_start, t_closest being the run's frame nearest to the obstacle
//     and t_start the earliest start of the overlapping warnings.
//   - A frame is a false-warning frame when a warning is active and the true TTC is above
//     false_ttc_factor x ttc_threshold_s (or infinite).
//   - Distance error: per frame of the run with an obstacle, the perceived distance to the
//     nearest obstacle (the smallest distance_nearest_mu of obstacles.jsonl) times the run's
//     metres per map unit (the scale of the Sim(3) alignment of its trajectory to the ground
//     truth) against the true distance from the camera centre to the nearest obstacle surface
//     (truth.csv), matched by timestamp.
// Not responsible for: running perception (System).
#include <filesystem>
#include <vector>

#include "aeroptam/core/result.hpp"

namespace aeroptam::eval {

struct TruthFrame {
  int frame = 0;
  double t = 0;
  double distance = 0;  ///< camera centre to the nearest obstacle surface, m
  double ttc = 0;       ///< time to collision along the velocity, s (inf when none)
};

struct WarningInterval {
  int obstacle_id = -1;
  double t_start = 0;
  double t_end = 0;
};

struct ObstacleEvalOptions {
  double ttc_threshold_s = 3.0;
  double false_ttc_factor = 1.5;
};

struct ObstacleEvalResult {
  int approaches = 0;
  int warned = 0;
  double recall = 0;                ///< warned / approaches (1 when there are none)
  std::vector<double> lead_times;   ///< one per warned approach, s
  double median_lead_s = 0;
  double min_lead_s = 0;
  int frames = 0;
  int false_frames = 0;
  double false_fraction = 0;
  int warnings = 0;                 ///< warning intervals in the run
};

/// Reads a simulator truth.csv (columns frame, t, distance, ttc by name).
Result<std::vector<TruthFrame>> load_sim_truth(const std::filesystem::path& csv);
/// Reads a run's warnings.jsonl into intervals (a start without an end lasts to +inf).
Result<std::vector<WarningInterval>> load_warning_intervals(const std::filesystem::path& jsonl);

/// Per frame of a run: time and the smallest distance_nearest_mu among its obstacles (frames
/// without an obstacle are left out). Reads a run's obstacles.jsonl.
struct PerceivedDistance {
  double t = 0;
  double distance_mu = 0;
};
Result<std::vector<PerceivedDistance>> load_perceived_distances(const std::filesystem::path& jsonl);

struct DistanceErrorResult {
  int frames = 0;               ///< run frames matched to a truth frame (|dt| <= max_dt)
  double metres_per_map_unit = 0;
  double median_abs_m = 0;      ///< median |scale * d_perceived - d_true|
  double p90_abs_m = 0;
  double median_rel = 0;        ///< median |scale * d_perceived - d_true| / d_true
  double median_signed_m = 0;   ///< median (scale * d_perceived - d_true): > 0 = perceived farther
};
/// Distance errors at `metres_per_map_unit`; frames whose truth distance is not finite are skipped.
DistanceErrorResult evaluate_distances(const std::vector<TruthFrame>& truth, const std::vector<PerceivedDistance>& perceived,
                                       double metres_per_map_unit, double max_dt_s = 0.02);

ObstacleEvalResult evaluate_warnings(const std::vector<TruthFrame>& truth, const std::vector<WarningInterval>& warnings,
                                     const ObstacleEvalOptions& options = {});

}  // namespace aeroptam::eval
