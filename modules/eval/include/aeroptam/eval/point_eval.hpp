#pragma once
// Point and obstacle-geometry evaluation of an obstacle detector's output: a PTAM run
// (`aeroptam run`: map.ply, trajectory.txt, frames.csv, obstacles.jsonl) or the Lee et al.
// baseline (`aeroptam lee`: lee_pairs.csv, obstacles.jsonl), against the simulator's scene
// geometry (obstacles.yaml + groundtruth.txt of a simulated sequence) or, on a real clip with
// motion-capture ground truth, against a reference reconstruction (a PTAM run's map aligned to the
// mocap trajectory). The comparison study (bench/obstacle_study.sh) runs it per method x sequence.
//
// Responsible for: reading those files; bringing each method's points into the ground truth's
// world frame; the metrics below. Not responsible for: running the methods, the warning rule's
// bookkeeping (obstacle_eval.hpp evaluate_warnings does it, for the Lee oracle warnings too),
// printing.
//
// Bringing points into the world frame:
//   - PTAM: map points (map.ply) and the obstacles of obstacles.jsonl (centre, nearest point) are
//     in map units, world frame of the map; the Sim(3) alignment of trajectory.txt to the ground
//     truth (eval::evaluate, S_gt_est) maps them: p_gt = S_gt_est * p_map.
//   - Lee: `aeroptam lee` writes, per pair, obstacles whose *_w_mu fields are in the pair's view-0
//     camera frame, in units of the estimated baseline |t_1_0| = 1 (lee/types.hpp). They are
//     mapped with the ground-truth pose of view 0 and the TRUE baseline b = |C_gt(t1) - C_gt(t0)|:
//     p_gt = T_w_c0_gt * (b * p_c0). This gives Lee the benefit of a known metric scale and a
//     known pose of the first view: only the triangulation itself (from its own homography
//     decomposition) is evaluated. Pairs whose true baseline is below min_baseline_m are skipped
//     (counted): the scale would collapse every point onto the camera.
//   `aeroptam lee` does not write its triangulated points, only per obstacle the centre (mean of
//   the members) and the nearest member: the "nearest" points are the Lee points evaluated.
//   - PTAM with Lee's benefit ("local"): the global Sim(3) charges PTAM for its drift over the whole
//     flight, while Lee is given the true pose and scale of each pair. For a like-for-like figure,
//     PTAM's points are also mapped locally: a point tied to time t (an obstacle of the frame at t,
//     or a map point through its source keyframe's time and final pose from keyframes.txt) goes
//     through that frame's estimated pose into the camera, is scaled by the local scale
//     s = |C_gt(t+w) - C_gt(t-w)| / |C_est(t+w) - C_est(t-w)| (w = local_half_window_s, the
//     estimated poses nearest those times: for map points the keyframes' final poses, else those
//     of trajectory.txt) and placed with the ground-truth pose:
//     p_gt = T_w_c_gt(t) * (s * T_w_c_est(t)^-1 * p_map). Times with a true chord below
//     min_baseline_m are skipped, as Lee's pairs are.
//
// Metrics (distances in the ground truth's units, metres):
//   - point error: distance of a point to the nearest scene surface (any object of obstacles.yaml,
//     floor and ceiling included: a floor point where the floor is, is correct), or on a real clip
//     to the nearest point of the reference cloud (a lower bound of the error, floored by the
//     reference's own spacing, which is reported). The same distance to obstacle surfaces only is
//     reported as well.
//   - relative point error: the error divided by the point's distance from the camera it was
//     triangulated from / seen from (depth-normalised: triangulation error grows with depth).
//   - obstacles found: a true obstacle (obstacle: true in obstacles.yaml) is *relevant* when, at
//     some ground-truth frame, its surface point nearest to the camera is within
//     relevant_distance_m and projects into the image; it is *found* when the centre of some
//     detected obstacle (any frame or pair, in the world frame) lies inside its bounds inflated by
//     found_margin_m on every side. Detections on obstacles: the fraction of detected centres
//     inside some obstacle's inflated bounds.
//   - matches: PTAM: map points found / attempted by the tracker (frames.csv, every level); Lee:
//     triangulated / putative matches (lee_pairs.csv), MOPS and SIFT apart.
//   - time: PTAM: tracking_ms per frame (frames.csv: tracking, perception and, in --deterministic
//     runs, the inline mapping of keyframe frames; perception is not timed apart there); Lee: the
//     per-stage ms of lee_pairs.csv per pair.
//   - Lee oracle warnings (simulator only): `aeroptam lee` writes no warnings (no speed, no ids,
//     no TTC). With the known scale and the ground-truth horizontal speed v over each pair, the
//     warning rule is applied per pair: warn while some obstacle's centre is closer than
//     ttc_threshold_s * v to the view-1 camera centre (the rule's centre distance); a warned pair
//     keeps the warning until the next pair's decision (no hysteresis, no ids). Processing time
//     is not added to the decision time.
//   - Lee own warnings (simulator only): the same rule without any ground truth. In a pair's
//     units the camera moved 1 baseline in t1 - t0, so its speed is 1 / (t1 - t0) baselines/s and
//     the rule d < ttc_threshold_s * v reads d_c0 * (t1 - t0) < ttc_threshold_s, d_c0 being the
//     obstacle centre's distance from the view-0 camera in baseline units (distance_centre_mu of
//     `aeroptam lee`). The speed is the full 3D speed (not horizontal) and the distance is from
//     view 0; every pair is used (none skipped for a small true baseline).
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/core/lie.hpp"
#include "aeroptam/core/result.hpp"
#include "aeroptam/sim/geometry.hpp"
#include "aeroptam/eval/obstacle_eval.hpp"
#include "aeroptam/eval/trajectory_eval.hpp"
#include "aeroptam/io/groundtruth.hpp"

namespace aeroptam::eval {

// ----------------------------------------------------------------------------------------------
// Scene geometry (the simulator's obstacles.yaml), world frame, metres.

/// The simulator's shapes and their exact surface queries (sim/geometry.hpp), used as they are.
using SceneBox = sim::Box;
using SceneCylinder = sim::Cylinder;
using ScenePart = sim::Shape;
using sim::closest_surface_point;
using sim::distance_to_surface;

struct SceneObject {
  int id = -1;
  std::string name;
  std::string type;
  bool obstacle = true;  ///< counted by obstacle truth (floor and ceiling are not)
  Vec3 bounds_min = Vec3::Zero();  ///< world axis-aligned bounds of all parts
  Vec3 bounds_max = Vec3::Zero();
  std::vector<ScenePart> parts;
};

/// Reads obstacles.yaml (sim/sequence.hpp write_obstacles_yaml). Errors name the file and field.
Result<std::vector<SceneObject>> load_scene_objects(const std::filesystem::path& yaml);

/// Smallest distance to any part of the object.
double distance_to_object(const SceneObject& object, const Vec3& p_w);
/// Smallest distance to any object (obstacles_only: only objects with obstacle = true); +inf when
/// there is none.
double distance_to_scene(const std::vector<SceneObject>& objects, const Vec3& p_w, bool obstacles_only);
/// True when p_w lies inside the object's bounds grown by margin on every side.
bool inside_inflated_bounds(const SceneObject& object, const Vec3& p_w, double margin);

// ----------------------------------------------------------------------------------------------
// Poses and point sets.

/// Camera pose at time t: the pose itself when one lies within 1e-6 s, else the linear (position)
/// / slerp (rotation) interpolation of the two poses around t when both lie within max_dt_s of it,
/// else the nearest within max_dt_s; nullopt otherwise. gt sorted by time.
std::optional<SE3> pose_at(const std::vector<io::StampedPose>& gt, double t, double max_dt_s);

/// A Lee point (view-0 camera frame, baseline units) in the world: T_w_c0 * (baseline * p_c0).
Vec3 lee_point_to_world(const Vec3& p_c0, const SE3& T_w_c0, double baseline);

/// The local similarity p_gt = S * p_est at time t (see the header comment, "local"): rotation and
/// position from the ground-truth and estimated poses at t (T_w_c_est_t: the estimated pose to use
/// at t, e.g. a keyframe's final pose), scale from the chords of both trajectories between the
/// estimated poses nearest t - half_window_s and t + half_window_s (when both are the same pose,
/// it and its next, or at the end its previous, neighbour). nullopt when est has fewer than two
/// poses, a ground-truth pose is missing (max_dt_s), or the true chord is below min_chord. est and
/// gt sorted by time.
std::optional<Sim3> local_alignment(const std::vector<io::StampedPose>& est, const std::vector<io::StampedPose>& gt,
                                    double t, const SE3& T_w_c_est_t, double half_window_s, double max_dt_s,
                                    double min_chord);

/// Distance from p to the nearest point of cloud (+inf for an empty cloud). Brute force.
double distance_to_cloud(const std::vector<Vec3>& cloud, const Vec3& p);
/// Median over the cloud of each point's distance to its nearest other point (0 for < 2 points).
double median_spacing(const std::vector<Vec3>& cloud);

/// Error statistics plus the 90th percentile and the fraction at or below `within`.
struct PointErrorStats {
  ErrorStats stats;  ///< rmse, mean, median, max, count
  double p90 = 0.0;
  double within = 0.0;           ///< the threshold used
  double fraction_within = 0.0;  ///< of the points, error <= within (0 without points)
};
PointErrorStats point_error_stats(std::vector<double> errors, double within);

/// True obstacles the flight comes near and sees: for some pose of gt, the object's surface point
/// nearest to the camera centre is within relevant_distance and projects (camera, pose T_w_c)
/// into the image. Ids ascending.
std::vector<int> relevant_obstacles(const std::vector<SceneObject>& objects, const std::vector<io::StampedPose>& gt,
                                    const Camera& camera, double relevant_distance);
/// Of `relevant` (ids), those with some centre of `centres_w` inside their bounds inflated by
/// margin. Ids ascending.
std::vector<int> found_obstacles(const std::vector<SceneObject>& objects, const std::vector<int>& relevant,
                                 const std::vector<Vec3>& centres_w, double margin);

// ----------------------------------------------------------------------------------------------
// The methods' files.

/// One row of lee_pairs.csv (`aeroptam lee`).
struct LeePairRow {
  int64_t frame0 = 0, frame1 = 0;
  double t0 = 0.0, t1 = 0.0;
  bool geometry_ok = false;
  int mops_putative = 0, mops_triangulated = 0;
  int sift_putative = 0, sift_triangulated = 0;
  int points = 0, outlines = 0, obstacles = 0;
  /// The ms_* columns in file order, names without the "ms_" prefix ("total" last in the file).
  std::vector<std::pair<std::string, double>> stage_ms;
  std::string failure;
};
/// Reads lee_pairs.csv (columns by name; RFC 4180 quoting). Errors name the file and line.
Result<std::vector<LeePairRow>> load_lee_pairs(const std::filesystem::path& csv);

/// One obstacle of an obstacles.jsonl line: the file's frame and units (world map units for a
/// PTAM run, view-0 camera frame in baseline units for `aeroptam lee`).
struct ObstacleRecord {
  int id = -1;
  int points = 0;
  Vec3 centre = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  Vec3 nearest = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  double distance_centre = std::numeric_limits<double>::quiet_NaN();
  double distance_nearest = std::numeric_limits<double>::quiet_NaN();
};
struct ObstacleFrameRecord {
  double t = 0.0;
  int64_t frame = -1;
  std::string detector;
  std::vector<ObstacleRecord> obstacles;
};
/// Reads obstacles.jsonl (perception/json.hpp); null coordinates stay NaN.
Result<std::vector<ObstacleFrameRecord>> load_obstacle_frames(const std::filesystem::path& jsonl);

/// One row of a run's frames.csv: what the comparison needs.
struct TrackingRow {
  int64_t frame = 0;
  double t = 0.0;
  std::string status;
  double tracking_ms = 0.0;
  int attempted = 0;  ///< map points the tracker searched for, all levels
  int found = 0;      ///< of those, found
};
Result<std::vector<TrackingRow>> load_tracking_rows(const std::filesystem::path& csv);

/// Per-pair inputs of the Lee oracle warning rule, already in the world frame and metres.
struct LeeWarningPair {
  double t0 = 0.0, t1 = 0.0;
  double horizontal_speed = 0.0;  ///< oracle: ground truth |horizontal (C1 - C0)| / (t1 - t0)
  /// Oracle: smallest distance from the view-1 camera centre to an obstacle centre, m (+inf when
  /// none).
  double min_centre_distance = std::numeric_limits<double>::infinity();
};
/// Warning intervals of the per-pair rule (warn when min_centre_distance < ttc_threshold_s x
/// horizontal_speed; see the header comment), merged where consecutive warned pairs touch. Used
/// for the oracle rule (metres, m/s) and for Lee's own rule (baseline units, baselines/s). Pairs
/// in time order.
std::vector<WarningInterval> lee_oracle_warnings(const std::vector<LeeWarningPair>& pairs, double ttc_threshold_s);

// ----------------------------------------------------------------------------------------------
// The whole evaluation.

struct PointEvalOptions {
  double found_margin_m = 0.25;       ///< inflation of a true obstacle's bounds (found rule)
  double relevant_distance_m = 2.0;   ///< a true obstacle is relevant within this (and in view)
  double within_m = 0.10;             ///< report the fraction of points with error <= this
  double within_relative = 0.05;      ///< the same for relative errors (error / distance)
  double min_baseline_m = 0.02;       ///< Lee pairs with a shorter true baseline are skipped
  double max_dt_s = 0.02;             ///< pose association (ground truth to frame stamps)
  double ttc_threshold_s = 3.0;       ///< Lee oracle warnings and the close-approach truth
  double local_half_window_s = 0.5;   ///< PTAM "local" mapping: scale from a +-w chord
  Status validate() const;
};

enum class EvaluatedMethod { kPtam, kLee };
const char* to_string(EvaluatedMethod method);

/// Median, 95th percentile and mean of one timed stage, ms.
struct StageTime {
  std::string name;
  double median = 0.0, p95 = 0.0, mean = 0.0;
};

struct PointEvalReport {
  EvaluatedMethod method = EvaluatedMethod::kPtam;
  std::string detector;   ///< obstacles.jsonl "detector" ("kmeans", "lee", "lee_contours", ...)
  std::string reference;  ///< "scene" (obstacles.yaml), "reference_map" (a PTAM map), or "none"

  // Matching. PTAM: per frame over all frames; Lee: per pair.
  int units = 0;                ///< frames (PTAM) or pairs (Lee)
  int units_with_result = 0;    ///< tracked frames (a pose) / pairs with geometry
  double mean_attempted = 0.0;  ///< PTAM: points attempted; Lee: putative matches (MOPS + SIFT)
  double mean_found = 0.0;      ///< PTAM: points found; Lee: triangulated matches
  double inlier_ratio = 0.0;    ///< sum found / sum attempted
  double mops_inlier_ratio = 0.0, sift_inlier_ratio = 0.0;  ///< Lee only
  double mean_mops_putative = 0.0, mean_sift_putative = 0.0;

  /// PTAM: "tracking" (every frame) and "tracking_tracked" (frames whose status is good or dodgy);
  /// Lee: each ms_* stage, "total" last.
  std::vector<StageTime> times;

  // Geometry.
  bool aligned = false;          ///< points could be brought into the ground truth's frame
  std::string alignment_note;    ///< how, or why not
  double alignment_scale = 0.0;  ///< PTAM: S_gt_est scale
  double ate_rmse = 0.0;         ///< PTAM: trajectory ATE after the alignment
  int pairs_skipped_baseline = 0;  ///< Lee: pairs below min_baseline_m
  int pairs_without_pose = 0;      ///< Lee: pairs without a ground-truth pose
  std::optional<PointErrorStats> map_points;        ///< PTAM map.ply, nearest surface
  std::optional<PointErrorStats> map_points_obstacles;  ///< same, obstacle surfaces only
  std::optional<PointErrorStats> obstacle_nearest;  ///< obstacles' nearest points, nearest surface
  std::optional<PointErrorStats> obstacle_nearest_obstacles;  ///< same, obstacle surfaces only
  std::optional<PointErrorStats> obstacle_centre;   ///< obstacles' centres, nearest surface
  /// PTAM mapped locally with the true pose and scale (Lee's benefit; see the header comment).
  std::optional<PointErrorStats> map_points_local;
  std::optional<PointErrorStats> obstacle_nearest_local;
  /// The "true pose + scale" obstacle-point errors divided by each point's distance from the
  /// camera it was measured from (Lee: view 0; PTAM: the frame), as triangulation error grows
  /// with depth and the methods see different depths. Lee: obstacle_nearest_relative.
  std::optional<PointErrorStats> obstacle_nearest_local_relative;
  std::optional<PointErrorStats> obstacle_nearest_relative;
  int local_skipped = 0;  ///< PTAM points without a local alignment (hover, no pose)
  double reference_spacing = 0.0;  ///< real clips: median spacing of the reference cloud

  // Obstacles (simulator).
  int detections = 0;              ///< obstacles over all frames/pairs (aligned)
  int detections_on_obstacle = 0;  ///< of those, centre inside some obstacle's inflated bounds
  std::vector<int> relevant;       ///< true obstacle ids (see the header comment)
  std::vector<std::string> relevant_names;
  std::vector<int> found;
  /// PTAM: the same with the obstacle centres mapped locally (true pose + scale, as Lee's).
  int detections_local = 0;
  int detections_on_obstacle_local = 0;
  std::vector<int> found_local;

  // Lee warnings (simulator): the oracle rule and the rule on Lee's own output.
  std::optional<ObstacleEvalResult> oracle_warnings;
  std::optional<ObstacleEvalResult> own_warnings;
  std::string warnings_note;
};

/// Evaluates `run_dir` (a PTAM run or an `aeroptam lee` output folder, told apart by
/// lee_pairs.csv) against `seq_dir` (groundtruth.txt; obstacles.yaml, truth.csv and calib.yaml
/// when simulated). On a real clip, `reference_run` is a PTAM run on the same clip whose map,
/// aligned by its trajectory's Sim(3) to the ground truth, is the reference cloud (point errors
/// are left out when it is absent or is run_dir itself). Errors (one line) on missing or bad
/// files; a run that cannot be aligned is not an error (aligned = false, alignment_note says why).
Result<PointEvalReport> evaluate_points(const std::filesystem::path& run_dir, const std::filesystem::path& seq_dir,
                                        const PointEvalOptions& options,
                                        const std::optional<std::filesystem::path>& reference_run = std::nullopt);

}  // namespace aeroptam::eval
