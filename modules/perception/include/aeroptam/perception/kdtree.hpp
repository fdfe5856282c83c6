#pragma once
// A 3-D k-d tree over a point snapshot (nanoflann underneath, hidden behind this header so that
// nanoflann stays a private dependency of the perception module).
//
// Responsible for: exact nearest-neighbour, k-nearest and fixed-radius queries in Euclidean
// distance (the paper's Minkowski distance with lambda = 2), with deterministic tie-breaking.
// Not responsible for: incremental insertion (rebuild it: building 5000 points takes 0.5 ms, see
// bench/perception_bench.cpp), other metrics, approximate search.
//
// Thread: a built tree is immutable; concurrent const queries are safe. Building is not.
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "aeroptam/core/types.hpp"

namespace aeroptam::perception {

/// One query result: index into the points the tree was built from and the squared distance.
struct Neighbour {
  uint32_t index = 0;
  double dist_sq = 0.0;
};

/// Squared Euclidean distance, evaluated as ((dx*dx + dy*dy) + dz*dz), the same order as the
/// tree's metric, so that brute-force checks compare bit-identical numbers.
inline double squared_distance(const Vec3& a, const Vec3& b) {
  const double dx = a.x() - b.x();
  const double dy = a.y() - b.y();
  const double dz = a.z() - b.z();
  return dx * dx + dy * dy + dz * dz;
}

class PointKdTree {
 public:
  /// An empty tree (size() == 0); queries on it return nothing.
  PointKdTree();
  /// Builds over a copy of `points` (the tree owns its data, so the caller's vector may change or
  /// go away). leaf_size: nanoflann's maximum leaf size (10 is its default and a good choice for
  /// 3-D; must be >= 1).
  explicit PointKdTree(std::span<const Vec3> points, int leaf_size = 10);
  ~PointKdTree();
  PointKdTree(PointKdTree&&) noexcept;
  PointKdTree& operator=(PointKdTree&&) noexcept;
  PointKdTree(const PointKdTree&) = delete;
  PointKdTree& operator=(const PointKdTree&) = delete;

  /// Rebuilds over new points (reuses the allocation where it can).
  void rebuild(std::span<const Vec3> points);

  size_t size() const;
  const std::vector<Vec3>& points() const;

  /// The nearest point to q. Among points at exactly the same distance the lowest index wins
  /// (so results equal a brute-force scan that keeps the first minimum). Empty tree is a bug.
  Neighbour nearest(const Vec3& q) const;

  /// The k nearest points, sorted by ascending distance (ties by ascending index); fewer when the
  /// tree holds fewer than k points. Replaces the contents of `out`.
  void knn(const Vec3& q, size_t k, std::vector<Neighbour>& out) const;

  /// Every point with |p - q| <= radius (inclusive), sorted by ascending distance then index
  /// (sorted = false: the same points in the tree's traversal order, which is deterministic for a
  /// given tree, without the sort). Replaces the contents of `out`. radius in the points' units
  /// (map units).
  void radius(const Vec3& q, double radius, std::vector<Neighbour>& out, bool sorted = true) const;

  /// Number of points with |p - q| <= radius, counting stops (and returns) at max_count: a cheap
  /// "has at least m neighbours" test. The query point itself is counted if it is in the tree
  /// (and not masked out). With a mask (one entry per point), only points whose entry is
  /// non-zero are counted.
  size_t radius_count(const Vec3& q, double radius, size_t max_count, std::span<const uint8_t> mask = {}) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int leaf_size_ = 10;
};

}  // namespace aeroptam::perception
