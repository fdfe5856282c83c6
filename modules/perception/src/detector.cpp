#include "aeroptam/perception/detector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "aeroptam/perception/id_match.hpp"

namespace aeroptam::perception {
namespace {

Error field_error(const std::string& field, const std::string& what) {
  return make_error("", "perception." + field, what);
}

bool same_snapshot(const PerceptionInput& in, const std::vector<Vec3>& prev_points,
                   const std::vector<uint64_t>& prev_ids, uint64_t prev_version) {
  if (in.map_version != 0 && in.map_version != prev_version) return false;
  if (in.points_w.size() != prev_points.size() || in.point_ids.size() != prev_ids.size()) return false;
  if (in.points_w.empty()) return false;
  if (!std::equal(in.point_ids.begin(), in.point_ids.end(), prev_ids.begin())) return false;
  for (size_t i = 0; i < prev_points.size(); ++i)
    if (in.points_w[i] != prev_points[i]) return false;
  return true;
}

void remember(const PerceptionInput& in, std::vector<Vec3>& prev_points, std::vector<uint64_t>& prev_ids,
              uint64_t& prev_version) {
  prev_points.assign(in.points_w.begin(), in.points_w.end());
  prev_ids.assign(in.point_ids.begin(), in.point_ids.end());
  prev_version = in.map_version;
}

std::vector<Obstacle> with_distances(std::vector<Obstacle> obstacles, std::span<const Vec3> points,
                                     const Vec3& camera_w) {
  for (Obstacle& o : obstacles) set_camera_distances(points, camera_w, o);
  return obstacles;
}

}  // namespace

Status KMeansDetectorConfig::validate() const {
  if (clu_thresh < 1) return field_error("kmeans.clu_thresh", "expected >= 1");
  if (points_per_cluster < 1) return field_error("kmeans.points_per_cluster", "expected >= 1");
  if (k_min < 1) return field_error("kmeans.k_min", "expected >= 1");
  if (k_max < k_min) return field_error("kmeans.k_max", "expected >= k_min");
  if (k_fixed < 1) return field_error("kmeans.k_fixed", "expected >= 1");
  if (!(k_dead_band >= 0.0 && k_dead_band < 1.0)) return field_error("kmeans.k_dead_band", "expected in [0, 1)");
  if (kmeans.max_iterations < 1) return field_error("kmeans.max_iterations", "expected >= 1");
  if (warm_max_iterations < 0) return field_error("kmeans.warm_max_iterations", "expected >= 0 (0 = until converged)");
  if (!(kmeans.tolerance >= 0.0)) return field_error("kmeans.tolerance", "expected >= 0");
  return noise.validate();
}

Status EuclideanClusterDetectorConfig::validate() const {
  if (clu_thresh < 1) return field_error("euclidean.clu_thresh", "expected >= 1");
  if (max_cluster_size < 0) return field_error("euclidean.max_cluster_size", "expected >= 0 (0 = no limit)");
  if (max_cluster_size > 0 && max_cluster_size < clu_thresh)
    return field_error("euclidean.max_cluster_size", "expected 0 or >= clu_thresh");
  if (!(tolerance >= 0.0)) return field_error("euclidean.tolerance", "expected >= 0 (0 = automatic)");
  if (!(tolerance_factor > 0.0)) return field_error("euclidean.tolerance_factor", "expected > 0");
  return {};
}

Status DetectorConfig::validate() const {
  if (Status s = kmeans.validate(); !s) return s;
  return euclidean.validate();
}

int choose_k(const KMeansDetectorConfig& config, size_t n, int previous_k) {
  if (n == 0) return 0;
  int k = config.k_fixed;
  if (config.k_choice == KChoice::kPointsPerCluster) {
    const double raw = std::round(static_cast<double>(n) / config.points_per_cluster);
    k = static_cast<int>(std::clamp(raw, static_cast<double>(config.k_min), static_cast<double>(config.k_max)));
    if (previous_k > 0) {
      const double band = std::max(1.0, config.k_dead_band * previous_k);
      if (std::abs(k - previous_k) <= band) k = previous_k;
    }
  }
  return static_cast<int>(std::min<size_t>(static_cast<size_t>(std::max(k, 1)), n));
}

double median_nn_distance(const PointKdTree& tree, size_t max_samples) {
  const size_t n = tree.size();
  if (n < 2 || max_samples == 0) return 0.0;
  const size_t stride = std::max<size_t>(1, n / max_samples);
  std::vector<double> d;
  d.reserve(n / stride + 1);
  std::vector<Neighbour> nn;
  for (size_t i = 0; i < n; i += stride) {
    tree.knn(tree.points()[i], 2, nn);
    // nn[0] is the point itself (distance 0) unless a duplicate has a lower index; either way the
    // second entry is the nearest other point.
    d.push_back(std::sqrt(nn[1].dist_sq));
  }
  auto mid = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
  std::nth_element(d.begin(), mid, d.end());
  return *mid;
}

void set_cluster_geometry(std::span<const Vec3> points_w, std::vector<uint32_t> members, Obstacle& o) {
  AEROPTAM_CHECK(!members.empty(), "a cluster without points");
  double sx = 0.0, sy = 0.0, sz = 0.0;
  Vec3 lo = points_w[members.front()];
  Vec3 hi = lo;
  for (uint32_t i : members) {
    const Vec3& p = points_w[i];
    sx += p.x();
    sy += p.y();
    sz += p.z();
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double c = static_cast<double>(members.size());
  o.centre_w = Vec3(sx / c, sy / c, sz / c);
  o.box_min_w = lo;
  o.box_max_w = hi;
  o.point_count = static_cast<int>(members.size());
  o.members = std::move(members);
}

void set_camera_distances(std::span<const Vec3> points_w, const Vec3& camera_w, Obstacle& o) {
  if (o.members.empty()) return;
  double best = std::numeric_limits<double>::infinity();
  uint32_t best_i = o.members.front();
  for (uint32_t i : o.members) {
    const double d2 = squared_distance(points_w[i], camera_w);
    if (d2 < best) {
      best = d2;
      best_i = i;
    }
  }
  o.nearest_w = points_w[best_i];
  o.distance_nearest = std::sqrt(best);
  o.distance_centre = (o.centre_w - camera_w).norm();
}

// ---------------------------------------------------------------------------------------------
KMeansDetector::KMeansDetector(KMeansDetectorConfig config)
    : config_(std::move(config)), rng_(config_.kmeans.seed), noise_(config_.noise) {
  const Status s = config_.validate();
  AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
}

void KMeansDetector::reset() {
  rng_.seed(config_.kmeans.seed);
  noise_.reset();
  last_ = {};
  kept_points_.clear();
  clusters_.clear();
  prev_points_.clear();
  prev_ids_.clear();
  prev_version_ = 0;
  cached_ = false;
  lloyd_unfinished_ = false;
}

std::vector<Obstacle> KMeansDetector::detect(const PerceptionInput& in) {
  const Vec3 camera_w = in.T_w_c.translation();
  const std::span<const Vec3> pts = in.points_w;
  // An identical snapshot reuses the clustering, unless the last warm start was stopped by the
  // per-frame step cap: then Lloyd continues on it until it converges.
  cached_ = !lloyd_unfinished_ && same_snapshot(in, prev_points_, prev_ids_, prev_version_);
  if (cached_) return with_distances(clusters_, pts, camera_w);

  // The noise filter's verdicts: last frame's until it is updated below.
  const std::vector<uint32_t>& kept = noise_.kept();
  const bool have_prev = !last_.centres.empty() && !kept.empty();
  // Same structure: same points (same count and ids, or no ids either time), only refined positions.
  const bool same_structure = have_prev && pts.size() == prev_points_.size() &&
                              in.point_ids.size() == prev_ids_.size() &&
                              std::equal(in.point_ids.begin(), in.point_ids.end(), prev_ids_.begin());
  // Where each point of this snapshot was among last frame's clustered points (-1: new or noise).
  std::vector<int32_t> prev_slot;
  if (config_.warm_start && have_prev) {
    prev_slot.assign(pts.size(), -1);
    if (same_structure) {
      for (size_t j = 0; j < kept.size(); ++j) prev_slot[kept[j]] = static_cast<int32_t>(j);
    } else if (!in.point_ids.empty() && prev_ids_.size() == prev_points_.size()) {
      // prev_slot[new index] = slot among last frame's kept points, matched by id.
      std::vector<int32_t> prev_kept_slot(prev_ids_.size(), -1);
      for (size_t j = 0; j < kept.size(); ++j) prev_kept_slot[kept[j]] = static_cast<int32_t>(j);
      const std::vector<int32_t> old_index = index_in_old(prev_ids_, in.point_ids);
      for (size_t b = 0; b < old_index.size(); ++b)
        if (old_index[b] >= 0) prev_slot[b] = prev_kept_slot[static_cast<size_t>(old_index[b])];
    }
  }
  remember(in, prev_points_, prev_ids_, prev_version_);
  clusters_.clear();
  lloyd_unfinished_ = false;
  const std::vector<Vec3> prev_kept_points = std::move(kept_points_);
  KMeansResult prev = std::move(last_);
  last_ = {};
  if (pts.empty()) {
    noise_.reset();
    kept_points_.clear();
    return {};
  }

  // Noise filter (incremental when the snapshot has ids). A snapshot with the same structure
  // (positions refined only) keeps last frame's verdicts.
  if (!(same_structure && config_.noise.enabled)) noise_.update(pts, in.point_ids);
  kept_points_.clear();
  kept_points_.reserve(kept.size());
  for (uint32_t i : kept) kept_points_.push_back(pts[i]);
  if (kept_points_.empty()) return {};

  const bool warm_start = config_.warm_start && !prev.centres.empty();
  const int k = choose_k(config_, kept_points_.size(), warm_start ? static_cast<int>(prev.centres.size()) : 0);
  if (warm_start) {
    // Start from last frame's centres; remap[old centre] = new centre index or -1 when dropped.
    const size_t k_old = prev.centres.size();
    std::vector<int> remap(k_old, -1);
    std::vector<Vec3> centres;
    if (static_cast<int>(k_old) > k) {
      // Drop the least populated centres (ties: the higher index goes first).
      std::vector<int> order(k_old);
      for (size_t j = 0; j < k_old; ++j) order[j] = static_cast<int>(j);
      std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
        return prev.counts[static_cast<size_t>(a)] > prev.counts[static_cast<size_t>(b)];
      });
      order.resize(static_cast<size_t>(k));
      std::sort(order.begin(), order.end());
      for (int j : order) {
        remap[static_cast<size_t>(j)] = static_cast<int>(centres.size());
        centres.push_back(prev.centres[static_cast<size_t>(j)]);
      }
    } else {
      centres = prev.centres;
      for (size_t j = 0; j < k_old; ++j) remap[j] = static_cast<int>(j);
    }
    // Carry each point's bounds: it moved by delta since last frame.
    KMeansWarmState warm;
    const size_t n = kept_points_.size();
    warm.assignment.assign(n, -1);
    warm.upper.assign(n, 0.0);
    warm.lower.assign(n, 0.0);
    if (!prev_slot.empty() && prev.upper.size() == prev_kept_points.size()) {
      for (size_t i = 0; i < n; ++i) {
        const int32_t j = prev_slot[kept[i]];
        if (j < 0) continue;
        const int a = remap[static_cast<size_t>(prev.assignment[static_cast<size_t>(j)])];
        if (a < 0) continue;
        const double delta = std::sqrt(squared_distance(kept_points_[i], prev_kept_points[static_cast<size_t>(j)]));
        warm.assignment[i] = a;
        warm.upper[i] = prev.upper[static_cast<size_t>(j)] + delta;
        warm.lower[i] = prev.lower[static_cast<size_t>(j)] - delta;
      }
    }
    if (static_cast<int>(centres.size()) < k) {
      // More clusters: continue k-means++ sampling. D^2 of a point with a carried state is its
      // squared distance to its assigned centre; the others ask the centre tree.
      const size_t before = centres.size();
      const PointKdTree centre_tree(centres);
      std::vector<double> d2(n);
      for (size_t i = 0; i < n; ++i)
        d2[i] = warm.assignment[i] >= 0
                    ? squared_distance(kept_points_[i], centres[static_cast<size_t>(warm.assignment[i])])
                    : centre_tree.nearest(kept_points_[i]).dist_sq;
      extend_kmeans_plus_plus(kept_points_, k - static_cast<int>(before), rng_, centres, std::move(d2));
      // The lower bounds must also hold for the new centres.
      for (size_t i = 0; i < n; ++i) {
        if (warm.assignment[i] < 0) continue;
        for (size_t c = before; c < centres.size(); ++c)
          warm.lower[i] = std::min(warm.lower[i], std::sqrt(squared_distance(kept_points_[i], centres[c])));
      }
    }
    KMeansOptions options = config_.kmeans;
    const bool capped = config_.warm_max_iterations > 0 && config_.warm_max_iterations < options.max_iterations;
    if (capped) options.max_iterations = config_.warm_max_iterations;
    last_ = kmeans_from(kept_points_, std::move(centres), options, &warm);
    lloyd_unfinished_ = capped && !last_.converged;
  } else {
    last_ = kmeans(kept_points_, k, config_.kmeans);
  }

  // Members per cluster (ascending input indices), then the clusters that pass clu_thresh.
  std::vector<std::vector<uint32_t>> members(last_.centres.size());
  for (size_t j = 0; j < members.size(); ++j) members[j].reserve(static_cast<size_t>(last_.counts[j]));
  for (size_t i = 0; i < kept.size(); ++i) members[static_cast<size_t>(last_.assignment[i])].push_back(kept[i]);
  for (size_t j = 0; j < members.size(); ++j) {
    if (static_cast<int>(members[j].size()) < config_.clu_thresh) continue;
    Obstacle o;
    o.cluster = static_cast<int>(j);
    set_cluster_geometry(pts, std::move(members[j]), o);
    clusters_.push_back(std::move(o));
  }
  return with_distances(clusters_, pts, camera_w);
}

// ---------------------------------------------------------------------------------------------
std::vector<std::vector<uint32_t>> euclidean_components(const PointKdTree& tree, double radius) {
  const size_t n = tree.size();
  std::vector<std::vector<uint32_t>> out;
  std::vector<char> seen(n, 0);
  std::vector<Neighbour> nn;
  std::vector<uint32_t> queue;
  for (size_t s = 0; s < n; ++s) {
    if (seen[s]) continue;
    queue.clear();
    queue.push_back(static_cast<uint32_t>(s));
    seen[s] = 1;
    for (size_t head = 0; head < queue.size(); ++head) {
      tree.radius(tree.points()[queue[head]], radius, nn);
      for (const Neighbour& q : nn) {
        if (!seen[q.index]) {
          seen[q.index] = 1;
          queue.push_back(q.index);
        }
      }
    }
    std::sort(queue.begin(), queue.end());
    out.push_back(queue);
  }
  return out;
}

EuclideanClusterDetector::EuclideanClusterDetector(EuclideanClusterDetectorConfig config) : config_(std::move(config)) {
  const Status s = config_.validate();
  AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
}

void EuclideanClusterDetector::reset() {
  clusters_.clear();
  prev_points_.clear();
  prev_ids_.clear();
  prev_version_ = 0;
}

std::vector<Obstacle> EuclideanClusterDetector::detect(const PerceptionInput& in) {
  const Vec3 camera_w = in.T_w_c.translation();
  const std::span<const Vec3> pts = in.points_w;
  if (same_snapshot(in, prev_points_, prev_ids_, prev_version_)) return with_distances(clusters_, pts, camera_w);
  remember(in, prev_points_, prev_ids_, prev_version_);
  clusters_.clear();
  if (pts.empty()) return {};
  const PointKdTree tree(pts);
  const double r = config_.tolerance > 0.0 ? config_.tolerance : config_.tolerance_factor * median_nn_distance(tree);
  int index = 0;
  for (std::vector<uint32_t>& c : euclidean_components(tree, r)) {
    const int size = static_cast<int>(c.size());
    if (size < config_.clu_thresh || (config_.max_cluster_size > 0 && size > config_.max_cluster_size)) continue;
    Obstacle o;
    o.cluster = index++;
    set_cluster_geometry(pts, std::move(c), o);
    clusters_.push_back(std::move(o));
  }
  return with_distances(clusters_, pts, camera_w);
}

std::unique_ptr<ObstacleDetector> make_detector(const DetectorConfig& config) {
  if (config.kind == DetectorKind::kEuclidean) return std::make_unique<EuclideanClusterDetector>(config.euclidean);
  return std::make_unique<KMeansDetector>(config.kmeans);
}

}  // namespace aeroptam::perception
