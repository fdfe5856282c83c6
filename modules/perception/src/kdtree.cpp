#include "aeroptam/perception/kdtree.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>

#include "aeroptam/core/result.hpp"

namespace aeroptam::perception {
namespace {

// nanoflann renamed its search-parameter struct in 1.5; Debian 12 ships 1.4.
#if defined(NANOFLANN_VERSION) && NANOFLANN_VERSION >= 0x150
using SearchParams = nanoflann::SearchParameters;
#else
using SearchParams = nanoflann::SearchParams;
#endif

struct Dataset {
  std::vector<Vec3> pts;
  size_t kdtree_get_point_count() const { return pts.size(); }
  double kdtree_get_pt(size_t i, size_t dim) const { return pts[i][static_cast<Eigen::Index>(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box& /*bb*/) const {
    return false;
  }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Dataset>, Dataset, 3, uint32_t>;

// nanoflann's leaf test is `dist < worstDist()` and its cell bounds are accumulated incrementally
// (a few ulps of rounding). Reporting a bound slightly above the true one lets every candidate at
// (or within rounding of) the bound reach addPoint(), which then decides exactly; this gives
// brute-force-identical results, ties included, for a negligible number of extra distance checks.
double above(double d) { return d * (1.0 + 1e-12) + std::numeric_limits<double>::min(); }

// Nearest neighbour with "lowest index wins among equal distances".
class NearestSet {
 public:
  void init() {}
  void clear() {}
  size_t size() const { return found_ ? 1 : 0; }
  bool full() const { return found_; }
  bool addPoint(double dist, uint32_t index) {  // NOLINT(readability-identifier-naming): nanoflann API
    if (!found_ || dist < best_ || (dist == best_ && index < index_)) {
      best_ = dist;
      index_ = index;
      found_ = true;
    }
    return true;
  }
  double worstDist() const { return found_ ? above(best_) : std::numeric_limits<double>::max(); }
  Neighbour result() const { return {index_, best_}; }

 private:
  double best_ = std::numeric_limits<double>::max();
  uint32_t index_ = 0;
  bool found_ = false;
};

// k nearest, ties by index: keeps a sorted list of at most k (dist, index) pairs.
class KnnSet {
 public:
  KnnSet(size_t k, std::vector<Neighbour>& out) : k_(k), out_(out) { out_.clear(); }
  void init() {}
  void clear() { out_.clear(); }
  size_t size() const { return out_.size(); }
  bool full() const { return out_.size() == k_; }
  bool addPoint(double dist, uint32_t index) {  // NOLINT(readability-identifier-naming)
    Neighbour n{index, dist};
    auto less = [](const Neighbour& a, const Neighbour& b) {
      return a.dist_sq < b.dist_sq || (a.dist_sq == b.dist_sq && a.index < b.index);
    };
    if (out_.size() == k_) {
      if (!less(n, out_.back())) return true;
      out_.pop_back();
    }
    out_.insert(std::upper_bound(out_.begin(), out_.end(), n, less), n);
    return true;
  }
  double worstDist() const {
    return out_.size() == k_ ? above(out_.back().dist_sq) : std::numeric_limits<double>::max();
  }

 private:
  size_t k_;
  std::vector<Neighbour>& out_;
};

class RadiusSet {
 public:
  RadiusSet(double r_sq, std::vector<Neighbour>& out) : r_sq_(r_sq), out_(out) { out_.clear(); }
  void init() {}
  void clear() { out_.clear(); }
  size_t size() const { return out_.size(); }
  bool full() const { return true; }
  bool addPoint(double dist, uint32_t index) {  // NOLINT(readability-identifier-naming)
    if (dist <= r_sq_) out_.push_back({index, dist});
    return true;
  }
  double worstDist() const { return above(r_sq_); }

 private:
  double r_sq_;
  std::vector<Neighbour>& out_;
};

class CountSet {
 public:
  CountSet(double r_sq, size_t max_count, std::span<const uint8_t> mask) : r_sq_(r_sq), max_(max_count), mask_(mask) {}
  void init() {}
  void clear() { n_ = 0; }
  size_t size() const { return n_; }
  bool full() const { return true; }
  bool addPoint(double dist, uint32_t index) {  // NOLINT(readability-identifier-naming)
    if (dist <= r_sq_ && (mask_.empty() || mask_[index])) ++n_;
    return n_ < max_;  // false stops the search
  }
  double worstDist() const { return above(r_sq_); }

 private:
  double r_sq_;
  size_t max_;
  std::span<const uint8_t> mask_;
  size_t n_ = 0;
};

}  // namespace

struct PointKdTree::Impl {
  Dataset data;
  std::unique_ptr<Tree> tree;
};

PointKdTree::PointKdTree() : impl_(std::make_unique<Impl>()) {}

PointKdTree::PointKdTree(std::span<const Vec3> points, int leaf_size)
    : impl_(std::make_unique<Impl>()), leaf_size_(leaf_size) {
  AEROPTAM_CHECK(leaf_size >= 1, "PointKdTree leaf_size must be >= 1");
  rebuild(points);
}

PointKdTree::~PointKdTree() = default;
PointKdTree::PointKdTree(PointKdTree&&) noexcept = default;
PointKdTree& PointKdTree::operator=(PointKdTree&&) noexcept = default;

void PointKdTree::rebuild(std::span<const Vec3> points) {
  AEROPTAM_CHECK(points.size() < std::numeric_limits<uint32_t>::max(), "too many points for a PointKdTree");
  impl_->data.pts.assign(points.begin(), points.end());
  if (!impl_->tree) {
    impl_->tree = std::make_unique<Tree>(3, impl_->data,
                                         nanoflann::KDTreeSingleIndexAdaptorParams(static_cast<size_t>(leaf_size_)));
  } else {
    impl_->tree->buildIndex();
  }
}

size_t PointKdTree::size() const { return impl_->data.pts.size(); }
const std::vector<Vec3>& PointKdTree::points() const { return impl_->data.pts; }

Neighbour PointKdTree::nearest(const Vec3& q) const {
  AEROPTAM_CHECK(size() > 0, "PointKdTree::nearest on an empty tree");
  NearestSet set;
  impl_->tree->findNeighbors(set, q.data(), SearchParams());
  return set.result();
}

void PointKdTree::knn(const Vec3& q, size_t k, std::vector<Neighbour>& out) const {
  out.clear();
  if (k == 0 || size() == 0) return;
  out.reserve(std::min(k, size()));
  KnnSet set(k, out);
  impl_->tree->findNeighbors(set, q.data(), SearchParams());
}

void PointKdTree::radius(const Vec3& q, double radius, std::vector<Neighbour>& out, bool sorted) const {
  out.clear();
  if (size() == 0 || !(radius >= 0.0)) return;
  RadiusSet set(radius * radius, out);
  impl_->tree->findNeighbors(set, q.data(), SearchParams());
  if (!sorted) return;
  std::sort(out.begin(), out.end(), [](const Neighbour& a, const Neighbour& b) {
    return a.dist_sq < b.dist_sq || (a.dist_sq == b.dist_sq && a.index < b.index);
  });
}

size_t PointKdTree::radius_count(const Vec3& q, double radius, size_t max_count, std::span<const uint8_t> mask) const {
  AEROPTAM_CHECK(mask.empty() || mask.size() == size(), "PointKdTree::radius_count: the mask needs one entry per point");
  if (size() == 0 || max_count == 0 || !(radius >= 0.0)) return 0;
  CountSet set(radius * radius, max_count, mask);
  impl_->tree->findNeighbors(set, q.data(), SearchParams());
  return set.size();
}

}  // namespace aeroptam::perception
