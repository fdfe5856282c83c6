#pragma once
// Obstacle detectors: from a map point snapshot to this frame's suspicious obstacles.
//
// Responsible for: grouping map points into clusters and describing each cluster that has at least
// clu_thresh points (the paper's "suspicious obstacle"): centre, box, point count, nearest point
// and distances to the camera. Two detectors behind one interface, so the evaluation compares them
// on the same frames:
//   - KMeansDetector (the paper, section III.B): map points in a k-d tree, K-means in Euclidean
//     distance, clusters with >= clu_thresh points are obstacles;
//   - EuclideanClusterDetector (PCL-style region growing with a radius), for comparison.
// Not responsible for: stable ids, bearings, speed, TTC or warnings (Perception does those), nor
// reading the map (the caller passes a snapshot).
//
// Image-based detectors (the Lee et al. MOPS/SIFT baseline, to come) implement the same interface:
// PerceptionInput carries an optional ImageView, and such a detector fills the Obstacle fields it
// measures (bearing, TTC) and leaves the others NaN. We chose one interface with an optional image
// over a second interface so that the pipeline (tracking of ids, warnings, outputs, evaluation)
// is shared by every detector.
//
// How k is chosen (the paper leaves it open), KMeansDetectorConfig::k_choice:
//   kPointsPerCluster (default): k = clamp(round(N / points_per_cluster), k_min, k_max) with N the
//     number of points left after the noise filter; points_per_cluster = 50, k in [1, 100]. A
//     cluster then averages 50 points, a bit over 3 x clu_thresh, so that a real object (a chair
//     gives PTAM some 30..200 points) forms one or a few clusters that pass clu_thresh, while
//     sparse regions and stray points form small clusters that do not. The rule is O(N k) per
//     iteration (no elbow or silhouette sweeps, which cost several K-means runs or O(N^2) per
//     frame).
//     With a warm start, k keeps its previous value while the rule's k is within a dead band of
//     k_dead_band = 5 % (at least 1) of it, so a map that grows by a keyframe's worth of points
//     does not re-partition (and renumber) every cluster each time k would tick by one.
//   kFixed: k as configured.
// clu_thresh = 15 (default): the paper gives no value. 15 points is about a third of an average
// cluster: below it a "cluster" is a few stray triangulations or a far, barely-seen surface, for
// which a centre and a box are not meaningful; above it a box and a nearest point are stable
// from frame to frame.
// Noise filter (KMeansDetector, on by default): a point with fewer than min_neighbours = 3 other
// points within r is noise and is left out of the clustering (PTAM keeps some outliers; K-means
// would otherwise pull centres towards them, stretch boxes, and an outlier near the camera would
// become a cluster's "nearest point"). r = 4 x the median nearest-neighbour distance of the
// snapshot (estimated on at most 256 points), so the rule needs no metric scale. A full pass costs
// a k-d tree build and one radius count per point (~1.4 ms for 5000 points); with point ids the
// filter applies added and removed points incrementally (noise_filter.hpp) and makes a full pass
// only after a quarter of the points changed (noise.rebuild_fraction), spread over the following
// frames (noise.full_pass_chunk points counted per frame); noise.enabled = false saves it all.
// Warm start (default on): the map changes little from frame to frame, so Lloyd starts from last
// frame's centres (k-means++ D^2 sampling adds centres when k grows, D^2 taken to each point's
// assigned centre; the least populated centres are dropped when k shrinks), and every point that
// was clustered last frame (matched by point id, or by index when the snapshot has the same size
// and no ids) carries its Hamerly bounds, widened by how far it moved, so that most points need no
// distance computation. This keeps clusters, hence ids, stable. A warm start runs at most
// warm_max_iterations Lloyd steps per frame (1; 0 = until the centres stop moving or
// kmeans.max_iterations; 3 until session 9, same warnings on the 14 simulated flights, 5000-point
// stress frames 1.13 -> 0.87 ms mean): when the map
// keeps changing, full convergence is out of date one frame later, so Lloyd continues on the
// next frames instead (each frame starts where the last one stopped); a snapshot identical to
// the last one is clustered again while a warm start was stopped by that cap, so an unchanging
// map reaches the result of Lloyd from those centres (a run stopped by kmeans.max_iterations is
// final and cached as before).
// Snapshots: identical to the previous one (same map_version when given, and same points), unless
// the last warm start was stopped by the per-frame cap: the previous clustering is reused outright, only the pose-dependent fields are recomputed. Same
// structure (same ids, or same size without ids) with refined positions (after bundle
// adjustment): the noise verdicts are kept (refinement moves points by far less than r) and only
// K-means runs (warm). Changed structure (points added or removed): noise filter and warm K-means.
//
// Thread: a detector is used by one thread (it keeps state between frames); detect() allocates
// and returns by value, never blocks.
#include <cstdint>
#include <memory>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "aeroptam/core/result.hpp"
#include "aeroptam/perception/kdtree.hpp"
#include "aeroptam/perception/kmeans.hpp"
#include "aeroptam/perception/noise_filter.hpp"
#include "aeroptam/perception/types.hpp"

namespace aeroptam::perception {

class ObstacleDetector {
 public:
  virtual ~ObstacleDetector() = default;
  /// This frame's suspicious obstacles with their geometry (id = -1; see Obstacle). Obstacles are
  /// ordered by cluster index, which is deterministic for a given input sequence.
  virtual std::vector<Obstacle> detect(const PerceptionInput& input) = 0;
  /// Short name for outputs and tables ("kmeans", "euclidean", ...).
  virtual std::string_view name() const = 0;
  /// Forgets what was carried across frames (warm start, cache), e.g. after a map reset.
  virtual void reset() {}
};

enum class KChoice {
  kPointsPerCluster,  ///< k = clamp(round(N / points_per_cluster), k_min, k_max)
  kFixed,             ///< k = k_fixed (clamped to N)
};

struct KMeansDetectorConfig {
  /// The paper's clu_thresh: least number of points for a cluster to be a suspicious obstacle.
  int clu_thresh = 15;
  KChoice k_choice = KChoice::kPointsPerCluster;
  int points_per_cluster = 50;
  int k_min = 1;
  int k_max = 100;
  int k_fixed = 8;
  /// Warm starts keep the previous k while |rule k - previous k| <= max(1, k_dead_band x previous k).
  double k_dead_band = 0.05;
  /// Seeding (k-means++ or the paper's random start), seed, iteration cap, tolerance.
  KMeansOptions kmeans{};
  /// Start from last frame's centres (see the header comment); false = seed every frame.
  bool warm_start = true;
  /// Lloyd steps per frame after a warm start (Lloyd continues on the next frame); 0 = until
  /// converged or kmeans.max_iterations.
  int warm_max_iterations = 1;
  NoiseFilterConfig noise{};
  Status validate() const;
};

struct EuclideanClusterDetectorConfig {
  /// Least number of points of an obstacle (PCL's min cluster size); same meaning as clu_thresh.
  int clu_thresh = 15;
  /// Largest cluster kept; 0 = no limit.
  int max_cluster_size = 0;
  /// Region-growing radius in map units; 0 = automatic: tolerance_factor x median
  /// nearest-neighbour distance of the snapshot.
  double tolerance = 0.0;
  double tolerance_factor = 3.0;
  Status validate() const;
};

enum class DetectorKind { kKMeans, kEuclidean };

struct DetectorConfig {
  DetectorKind kind = DetectorKind::kKMeans;
  KMeansDetectorConfig kmeans{};
  EuclideanClusterDetectorConfig euclidean{};
  Status validate() const;
};

/// The number of clusters KMeansDetector uses for n points (after noise filtering); with
/// previous_k > 0 (a warm start) the dead band applies.
int choose_k(const KMeansDetectorConfig& config, size_t n, int previous_k = 0);

/// Median distance from a point to its nearest other point, over at most max_samples points taken
/// at an even stride (deterministic). 0 for fewer than 2 points. 256 samples give the median
/// within a few percent, which is all a "4 x typical spacing" radius needs.
double median_nn_distance(const PointKdTree& tree, size_t max_samples = 256);

/// Centre (mean, summed in member order), box and point count of a cluster; also sets members.
void set_cluster_geometry(std::span<const Vec3> points_w, std::vector<uint32_t> members, Obstacle& obstacle);
/// The nearest member to the camera centre and both distances (map units).
void set_camera_distances(std::span<const Vec3> points_w, const Vec3& camera_w, Obstacle& obstacle);

/// The paper's detector (see the header comment).
class KMeansDetector final : public ObstacleDetector {
 public:
  /// config must be valid (validate() first; an invalid config is a bug here).
  explicit KMeansDetector(KMeansDetectorConfig config = {});
  std::vector<Obstacle> detect(const PerceptionInput& input) override;
  std::string_view name() const override { return "kmeans"; }
  void reset() override;

  /// The last clustering (over the points kept by the noise filter), for tests and the UI.
  const KMeansResult& last_clustering() const { return last_; }
  /// Indices (into the last input) of the points that took part in the clustering.
  const std::vector<uint32_t>& last_kept() const { return noise_.kept(); }
  /// True when the last detect() reused the previous clustering (identical snapshot).
  bool last_was_cached() const { return cached_; }

 private:
  KMeansDetectorConfig config_;
  std::mt19937 rng_;
  NoiseFilter noise_;
  KMeansResult last_;
  std::vector<Vec3> kept_points_;   // their positions, as clustered
  std::vector<Obstacle> clusters_;  // geometry of the last clusters passing clu_thresh
  std::vector<Vec3> prev_points_;
  std::vector<uint64_t> prev_ids_;
  uint64_t prev_version_ = 0;
  bool cached_ = false;
  bool lloyd_unfinished_ = false;  // the last warm start stopped at warm_max_iterations
};

/// Region growing: a cluster is a connected component of the graph joining points closer than
/// the tolerance (inclusive), found by breadth-first search from the lowest unvisited index.
/// One radius query per point on every changed snapshot (~5 ms for 5000 points; an unchanged
/// snapshot is reused): a comparison baseline, not tuned for per-frame use.
class EuclideanClusterDetector final : public ObstacleDetector {
 public:
  explicit EuclideanClusterDetector(EuclideanClusterDetectorConfig config = {});
  std::vector<Obstacle> detect(const PerceptionInput& input) override;
  std::string_view name() const override { return "euclidean"; }
  void reset() override;

 private:
  EuclideanClusterDetectorConfig config_;
  std::vector<Obstacle> clusters_;
  std::vector<Vec3> prev_points_;
  std::vector<uint64_t> prev_ids_;
  uint64_t prev_version_ = 0;
};

/// Connected components of the "closer than radius (inclusive)" graph, each sorted ascending, in
/// order of their lowest index. Every point belongs to exactly one component.
std::vector<std::vector<uint32_t>> euclidean_components(const PointKdTree& tree, double radius);

/// A detector as configured (config must be valid).
std::unique_ptr<ObstacleDetector> make_detector(const DetectorConfig& config);

}  // namespace aeroptam::perception
