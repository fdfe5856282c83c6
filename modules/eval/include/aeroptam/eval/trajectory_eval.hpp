#pragma once
// Trajectory evaluation: association by timestamp, Sim(3)/SE(3) alignment, absolute trajectory
// error (ATE) and relative pose error (RPE), and a top-view plot of estimate vs ground truth.
//
// Responsible for: the numbers `aeroptam eval` prints and the plot it draws.
// Not responsible for: reading trajectory files (io) or running the system.
// Units: whatever the ground truth uses (metres for the mocap sequences); the estimate is brought
// into the ground truth's frame and scale by the alignment.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "aeroptam/core/lie.hpp"
#include "aeroptam/core/result.hpp"
#include "aeroptam/io/groundtruth.hpp"

namespace aeroptam::eval {

enum class Alignment {
  kSim3,  ///< rotation, translation and scale (monocular default: the map has no metric scale)
  kSE3,   ///< rotation and translation only
  kNone,  ///< compare as given
};

/// Parses "sim3", "se3" or "none".
Result<Alignment> parse_alignment(const std::string& name);

struct EvalOptions {
  /// Largest |t_est - t_gt| (s) for two poses to be associated.
  double max_dt_s = 0.02;
  Alignment alignment = Alignment::kSim3;
  /// Time span (s) of the relative pose error.
  double rpe_delta_s = 1.0;
  Status validate() const;
};

/// Statistics of a set of error values.
struct ErrorStats {
  double rmse = 0, mean = 0, median = 0, max = 0;
  size_t count = 0;
};
ErrorStats compute_stats(std::vector<double> values);
/// The q-quantile (0..1) with linear interpolation between order statistics; 0 for no values.
double percentile(std::vector<double> values, double q);

struct TrajectoryErrors {
  size_t estimated = 0;        ///< poses in the estimate
  size_t ground_truth = 0;     ///< poses in the ground truth
  size_t matched = 0;          ///< associated pairs
  Sim3 S_gt_est;               ///< alignment applied to the estimate
  double scale = 1.0;          ///< S_gt_est.scale()
  ErrorStats ate;              ///< position error after alignment (gt units)
  ErrorStats rpe_trans;        ///< translation error over rpe_delta_s (gt units)
  ErrorStats rpe_rot_deg;      ///< rotation error over rpe_delta_s (degrees)
  ErrorStats rpe_frame_trans;  ///< translation error between consecutive matched poses
  ErrorStats rpe_frame_rot_deg;
  double gt_path_length = 0;   ///< length of the matched ground-truth path (gt units)
  std::vector<double> t;                 ///< timestamps of the matched pairs
  std::vector<Vec3> p_gt;                ///< matched ground-truth positions
  std::vector<Vec3> p_est_aligned;       ///< matched estimated positions after alignment
  std::vector<double> ate_per_pose;      ///< |p_est_aligned - p_gt| per pair
};

/// Pairs (i_est, i_gt) of nearest timestamps within max_dt_s, each pose used at most once, in time
/// order. Both inputs must be sorted by time.
std::vector<std::pair<size_t, size_t>> associate(const std::vector<io::StampedPose>& est,
                                                 const std::vector<io::StampedPose>& gt, double max_dt_s);

/// Full evaluation. Fails (as a value) when fewer than 3 poses match or the alignment is
/// degenerate (e.g. a static camera with Sim3: the scale is unobservable), with a clear message.
Result<TrajectoryErrors> evaluate(const std::vector<io::StampedPose>& est, const std::vector<io::StampedPose>& gt,
                                  const EvalOptions& options);

/// Top view (x-y of the ground-truth frame, or the two axes of largest spread) of ground truth and
/// aligned estimate. The format follows the extension: .svg (vector) or .png.
Status write_top_view(const std::filesystem::path& path, const TrajectoryErrors& errors, const std::string& title);

}  // namespace aeroptam::eval
