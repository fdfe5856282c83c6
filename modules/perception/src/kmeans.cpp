#include "aeroptam/perception/kmeans.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "aeroptam/core/result.hpp"
#include "aeroptam/perception/kdtree.hpp"

namespace aeroptam::perception {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Relative safety margin on Hamerly's bound tests: a point is skipped only when its bounds prove,
// with room for accumulated rounding, that its centre cannot change. Anything closer is checked
// exactly, so the result equals plain Lloyd.
constexpr double kMargin = 1e-9;

// Continues D^2 sampling: d2[i] holds the squared distance of point i to its nearest chosen centre.
void sample_d2(std::span<const Vec3> points, int extra, std::mt19937& rng, std::vector<double>& d2,
               std::vector<Vec3>& centres) {
  const size_t n = points.size();
  for (int c = 0; c < extra; ++c) {
    double sum = 0.0;
    for (size_t i = 0; i < n; ++i) sum += d2[i];
    if (!(sum > 0.0)) return;  // every point coincides with a centre: no more distinct centres
    std::uniform_real_distribution<double> uni(0.0, sum);
    const double u = uni(rng);
    double running = 0.0;
    size_t pick = n;
    size_t last_positive = n;
    for (size_t i = 0; i < n; ++i) {
      if (d2[i] > 0.0) last_positive = i;
      running += d2[i];
      if (running > u) {
        pick = i;
        break;
      }
    }
    if (pick == n) pick = last_positive;  // u within rounding of sum
    const Vec3 chosen = points[pick];
    centres.push_back(chosen);
    for (size_t i = 0; i < n; ++i) d2[i] = std::min(d2[i], squared_distance(points[i], chosen));
  }
}

}  // namespace

std::vector<Vec3> seed_kmeans_plus_plus(std::span<const Vec3> points, int k, std::mt19937& rng) {
  std::vector<Vec3> centres;
  const size_t n = points.size();
  if (n == 0 || k <= 0) return centres;
  k = static_cast<int>(std::min<size_t>(static_cast<size_t>(k), n));
  centres.reserve(static_cast<size_t>(k));
  std::uniform_int_distribution<size_t> first(0, n - 1);
  const Vec3 c0 = points[first(rng)];
  centres.push_back(c0);
  std::vector<double> d2(n);
  for (size_t i = 0; i < n; ++i) d2[i] = squared_distance(points[i], c0);
  sample_d2(points, k - 1, rng, d2, centres);
  return centres;
}

void extend_kmeans_plus_plus(std::span<const Vec3> points, int extra, std::mt19937& rng, std::vector<Vec3>& centres) {
  if (extra <= 0 || points.empty()) return;
  if (centres.empty()) {
    centres = seed_kmeans_plus_plus(points, extra, rng);
    return;
  }
  const PointKdTree tree(centres);
  std::vector<double> d2(points.size());
  for (size_t i = 0; i < points.size(); ++i) d2[i] = tree.nearest(points[i]).dist_sq;
  sample_d2(points, extra, rng, d2, centres);
}

void extend_kmeans_plus_plus(std::span<const Vec3> points, int extra, std::mt19937& rng, std::vector<Vec3>& centres,
                             std::vector<double> d2) {
  AEROPTAM_CHECK(d2.size() == points.size(), "extend_kmeans_plus_plus: one D^2 per point");
  if (extra <= 0 || points.empty()) return;
  sample_d2(points, extra, rng, d2, centres);
}

std::vector<Vec3> seed_random(std::span<const Vec3> points, int k, std::mt19937& rng) {
  std::vector<Vec3> centres;
  const size_t n = points.size();
  if (n == 0 || k <= 0) return centres;
  const size_t kk = std::min<size_t>(static_cast<size_t>(k), n);
  std::vector<size_t> idx(n);
  std::iota(idx.begin(), idx.end(), size_t{0});
  centres.reserve(kk);
  for (size_t j = 0; j < kk; ++j) {
    std::uniform_int_distribution<size_t> pick(j, n - 1);
    std::swap(idx[j], idx[pick(rng)]);
    centres.push_back(points[idx[j]]);
  }
  return centres;
}

KMeansResult kmeans(std::span<const Vec3> points, int k, const KMeansOptions& options) {
  AEROPTAM_CHECK(k >= 1, "kmeans: k must be >= 1");
  if (points.empty()) return {};
  std::mt19937 rng(options.seed);
  std::vector<Vec3> seeds =
      options.init == KMeansInit::kPlusPlus ? seed_kmeans_plus_plus(points, k, rng) : seed_random(points, k, rng);
  return kmeans_from(points, std::move(seeds), options);
}

KMeansResult kmeans_from(std::span<const Vec3> points, std::vector<Vec3> initial_centres, const KMeansOptions& options,
                         const KMeansWarmState* warm) {
  AEROPTAM_CHECK(!initial_centres.empty(), "kmeans_from: no initial centres");
  AEROPTAM_CHECK(options.max_iterations >= 1, "kmeans: max_iterations must be >= 1");
  KMeansResult r;
  const size_t n = points.size();
  const size_t k = initial_centres.size();
  r.centres = std::move(initial_centres);
  r.counts.assign(k, 0);
  if (n == 0) return r;
  r.assignment.assign(n, -1);

  std::vector<double>& upper = r.upper;  // >= distance to the assigned centre
  std::vector<double>& lower = r.lower;  // <= distance to every other centre
  upper.assign(n, kInf);
  lower.assign(n, 0.0);
  // Points with a carried state are bound-checked in the first iteration; the others are queried.
  std::vector<char> known(n, 0);
  if (warm) {
    AEROPTAM_CHECK(warm->assignment.size() == n && warm->upper.size() == n && warm->lower.size() == n,
                   "kmeans_from: warm state size differs from the point count");
    for (size_t i = 0; i < n; ++i) {
      const int a = warm->assignment[i];
      if (a < 0) continue;
      AEROPTAM_CHECK(static_cast<size_t>(a) < k, "kmeans_from: warm assignment out of range");
      r.assignment[i] = a;
      upper[i] = warm->upper[i];
      lower[i] = warm->lower[i];
      known[i] = 1;
    }
  }
  std::vector<double> half_sep(k, kInf);
  std::vector<double> moved(k, 0.0);
  std::vector<double> sum(3 * k);
  std::vector<Neighbour> nn;
  PointKdTree centre_tree;
  bool first = true;

  for (int it = 1; it <= options.max_iterations; ++it) {
    r.iterations = it;
    centre_tree.rebuild(r.centres);
    // s(j): half the distance from centre j to its nearest other centre.
    if (k > 1) {
      for (size_t j = 0; j < k; ++j) {
        centre_tree.knn(r.centres[j], 2, nn);
        const Neighbour& other = nn[0].index != j ? nn[0] : nn[1];
        half_sep[j] = 0.5 * std::sqrt(other.dist_sq);
      }
    }
    // Assignment step.
    for (size_t i = 0; i < n; ++i) {
      if (!first || known[i]) {
        const auto a = static_cast<size_t>(r.assignment[i]);
        const double bound = std::max(half_sep[a], lower[i]) * (1.0 - kMargin);
        if (upper[i] * (1.0 + kMargin) < bound) continue;
        upper[i] = std::sqrt(squared_distance(points[i], r.centres[a]));
        if (upper[i] * (1.0 + kMargin) < bound) continue;
      }
      centre_tree.knn(points[i], 2, nn);
      ++r.queries;
      r.assignment[i] = static_cast<int>(nn[0].index);
      upper[i] = std::sqrt(nn[0].dist_sq);
      lower[i] = nn.size() > 1 ? std::sqrt(nn[1].dist_sq) : kInf;
    }
    first = false;
    // Update step: means summed in point-index order.
    std::fill(sum.begin(), sum.end(), 0.0);
    std::fill(r.counts.begin(), r.counts.end(), 0);
    for (size_t i = 0; i < n; ++i) {
      const auto a = static_cast<size_t>(r.assignment[i]);
      sum[3 * a] += points[i].x();
      sum[3 * a + 1] += points[i].y();
      sum[3 * a + 2] += points[i].z();
      ++r.counts[a];
    }
    double max_move = 0.0;
    for (size_t j = 0; j < k; ++j) {
      moved[j] = 0.0;
      if (r.counts[j] == 0) continue;  // empty cluster keeps its centre
      const double c = static_cast<double>(r.counts[j]);
      const Vec3 updated(sum[3 * j] / c, sum[3 * j + 1] / c, sum[3 * j + 2] / c);
      moved[j] = std::sqrt(squared_distance(updated, r.centres[j]));
      r.centres[j] = updated;
      max_move = std::max(max_move, moved[j]);
    }
    // Bound maintenance (Hamerly): the assigned centre moved by moved[a]; any other by at most the
    // largest move among the others. Done before the stop test so that the final bounds hold for
    // the final centres (a warm start of the next frame uses them).
    size_t far1 = 0;
    for (size_t j = 1; j < k; ++j)
      if (moved[j] > moved[far1]) far1 = j;
    double far2_move = 0.0;
    for (size_t j = 0; j < k; ++j)
      if (j != far1) far2_move = std::max(far2_move, moved[j]);
    for (size_t i = 0; i < n; ++i) {
      const auto a = static_cast<size_t>(r.assignment[i]);
      upper[i] += moved[a];
      lower[i] -= (a == far1 ? far2_move : moved[far1]);
    }
    if (max_move <= options.tolerance) {
      r.converged = true;
      break;
    }
  }
  r.inertia = 0.0;
  for (size_t i = 0; i < n; ++i)
    r.inertia += squared_distance(points[i], r.centres[static_cast<size_t>(r.assignment[i])]);
  return r;
}

}  // namespace aeroptam::perception
