#pragma once
// K-means clustering of a 3-D point snapshot in Euclidean distance (the paper's Minkowski distance,
// eq. 5, with lambda = 2), with k-d tree nearest-centre queries.
//
// Responsible for: seeding (k-means++ by default, the paper's "k different points chosen randomly"
// as an option), Lloyd iterations "until the cluster centres of two consecutive iterations stay the
// same" (or move less than a tolerance, or an iteration cap), warm starts from given centres.
// Not responsible for: choosing k (KMeansDetector does, see detector.hpp), noise removal, deciding
// which clusters are obstacles.
//
// The algorithm, exactly (a brute-force re-implementation in the tests must match it bit for bit):
//   seeds:  k-means++ (Arthur & Vassilvitskii 2007): first centre = points[U{0..N-1}]; then, with
//           D2[i] the squared distance of point i to its nearest chosen centre, draw
//           u = uniform_real(0, sum D2) and take the first i (in index order) whose running sum of
//           D2 exceeds u; repeat until k centres. All draws from one std::mt19937 in that order.
//           Random: k distinct indices by a partial Fisher-Yates shuffle (std::uniform_int_distribution).
//   assign: every point to its nearest centre; among equal distances the lowest centre index wins.
//   update: each centre = mean of its points, summed in point-index order; a centre with no points
//           keeps its position.
//   stop:   when every centre moved by <= tolerance (tolerance 0 = "stay the same", which for Lloyd
//           also means no assignment changed), or after max_iterations assignment steps.
// The implementation accelerates the assignment with Hamerly's bounds (2010) and a k-d tree over
// the centres (two nearest centres per query); both are exact, so the result equals plain Lloyd.
// Bounds can be carried into the next frame (KMeansWarmState): a point that moved by delta keeps
// a valid upper bound u + delta and lower bound l - delta, so a warm start over a refined map
// skips most distance computations and still equals Lloyd from the same centres.
//
// Thread: pure functions; call from any thread.
#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include "aeroptam/core/types.hpp"

namespace aeroptam::perception {

enum class KMeansInit {
  kPlusPlus,  ///< k-means++ D^2 seeding (default: better and more repeatable clusters)
  kRandom,    ///< the paper's start: k distinct points chosen at random
};

struct KMeansOptions {
  KMeansInit init = KMeansInit::kPlusPlus;
  /// Seed of the std::mt19937 used for seeding (fixed: runs are repeatable).
  uint32_t seed = 20240601u;
  /// Cap on assignment steps. Lloyd converges in finitely many steps; 100 is never reached on
  /// map-sized clouds (typically 5..30 cold, 1..3 warm).
  int max_iterations = 100;
  /// Stop when no centre moved more than this (map units). 0 = the paper's rule: stop when the
  /// centres of two consecutive iterations are the same.
  double tolerance = 0.0;
};

struct KMeansResult {
  std::vector<Vec3> centres;    ///< k centres, same units and frame as the points
  std::vector<int> assignment;  ///< per input point: index of its centre (0..k-1)
  std::vector<int> counts;      ///< points per centre
  int iterations = 0;           ///< assignment steps run
  bool converged = false;       ///< stopped by the tolerance rule (not by max_iterations)
  double inertia = 0.0;         ///< sum of squared distances of points to their centres
  size_t queries = 0;           ///< nearest-centre k-d tree queries (points the bounds could not settle)
  /// Hamerly bounds w.r.t. the final centres (for warm starts): upper[i] >= distance of point i
  /// to its centre, lower[i] <= its distance to every other centre.
  std::vector<double> upper, lower;
};

/// Per-point state carried into kmeans_from (all vectors the size of the point set):
/// assignment[i] = index into the initial centres, or -1 when unknown (the point is queried);
/// upper/lower = valid bounds w.r.t. the initial centres (see KMeansResult).
struct KMeansWarmState {
  std::vector<int> assignment;
  std::vector<double> upper, lower;
};

/// k-means++ seeds (see the header comment for the exact draw order). k is clamped to N.
std::vector<Vec3> seed_kmeans_plus_plus(std::span<const Vec3> points, int k, std::mt19937& rng);
/// k distinct random points (the paper's start). k is clamped to N.
std::vector<Vec3> seed_random(std::span<const Vec3> points, int k, std::mt19937& rng);
/// Adds `extra` centres to `centres` by continuing k-means++ D^2 sampling relative to the existing
/// centres (used when a warm start needs more clusters than last frame).
void extend_kmeans_plus_plus(std::span<const Vec3> points, int extra, std::mt19937& rng, std::vector<Vec3>& centres);
/// The same with the D^2 weights given: d2[i] = squared distance of point i to its nearest centre
/// in `centres` (a warm start passes the distance to each point's assigned centre).
void extend_kmeans_plus_plus(std::span<const Vec3> points, int extra, std::mt19937& rng, std::vector<Vec3>& centres,
                             std::vector<double> d2);

/// Seeds with options.init / options.seed and runs Lloyd. k must be >= 1; an empty point set gives
/// an empty result. k > N is clamped to N.
KMeansResult kmeans(std::span<const Vec3> points, int k, const KMeansOptions& options);

/// Lloyd from the given centres (a warm start). initial_centres must not be empty. `warm`, when
/// given, must hold valid bounds (a wrong bound is a wrong result, not a crash).
KMeansResult kmeans_from(std::span<const Vec3> points, std::vector<Vec3> initial_centres, const KMeansOptions& options,
                         const KMeansWarmState* warm = nullptr);

}  // namespace aeroptam::perception
