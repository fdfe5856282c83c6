#pragma once
// The K-means detector's neighbourhood noise filter: a map point with fewer than min_neighbours
// other points within a radius r is noise and is left out of the clustering.
//
// Responsible for: the verdict per point of a snapshot, kept up to date incrementally when the
// snapshot carries point ids: points that appear are counted against the others (and counted in
// theirs), points that disappear are taken out of their neighbours' counts, so that a keyframe's
// worth of new points costs a few radius queries instead of a k-d tree build and one count per
// point (5000 points: ~1.1 ms full, see bench/perception_bench.cpp).
// Not responsible for: following refined positions. Each point is counted at its reference
// position, the one it had when it entered the filter; bundle adjustment moves points by far
// less than r. A full pass (new k-d tree, automatic r recomputed, every count from scratch)
// refreshes them when the points added and removed since the last full pass exceed
// rebuild_fraction of the points it counted, on the first snapshot, on a snapshot without one id
// per point, or on one where an id of the previous snapshot appears twice.
// Invariant: after every update, a point is kept iff at least min_neighbours other live points lie
// within r of its reference position, exactly what a full pass over the reference positions with
// the same r gives (tested against brute force). Counts: one radius query per added or removed
// point updates its neighbours' counts; the full pass counts up to min_neighbours + 4, so a
// saturated count is a lower bound that is counted again only if removals take it below
// min_neighbours.
//
// Thread: one user (it keeps state between snapshots).
#include <cstdint>
#include <span>
#include <vector>

#include "aeroptam/core/result.hpp"
#include "aeroptam/core/types.hpp"
#include "aeroptam/perception/kdtree.hpp"

namespace aeroptam::perception {

struct NoiseFilterConfig {
  bool enabled = true;
  /// A point with fewer than this many other points within the radius is noise.
  int min_neighbours = 3;
  /// Radius in map units; 0 = automatic: radius_factor x median nearest-neighbour distance of
  /// the snapshot of the last full pass.
  double radius = 0.0;
  double radius_factor = 4.0;
  /// A full pass when the points added plus removed since the last one exceed this fraction of
  /// the points it counted; 0 = a full pass on every change of structure (no incremental update).
  double rebuild_fraction = 0.25;
  Status validate() const;
};

class NoiseFilter {
 public:
  /// config must be valid (validate() first; an invalid config is a bug here).
  explicit NoiseFilter(NoiseFilterConfig config = {});

  /// Indices into `points` of the points that are not noise, ascending. `ids`: empty, or one
  /// stable id per point (then changes are applied incrementally). With the filter disabled every
  /// point is kept.
  const std::vector<uint32_t>& update(std::span<const Vec3> points, std::span<const uint64_t> ids);

  /// Forgets every point (the next update is a full pass).
  void reset();

  /// The last update's result (what update() returned; empty after reset()).
  const std::vector<uint32_t>& kept() const { return kept_; }
  /// The radius of the last update (map units; 0 before the first update).
  double radius() const { return r_; }
  /// True when the last update was applied incrementally (no full pass).
  bool last_was_incremental() const { return incremental_; }

 private:
  // The full pass counts up to min_neighbours + kCountSlack neighbours.
  static constexpr int kCountSlack = 4;

  bool incremental(std::span<const Vec3> points, std::span<const uint64_t> ids);
  void full(std::span<const Vec3> points, std::span<const uint64_t> ids);
  const Vec3& reference(uint32_t slot) const;
  // Live points other than `self` within r of q: the tree's and the added ones.
  template <typename F>
  void for_each_live_neighbour(const Vec3& q, uint32_t self, F&& f);

  NoiseFilterConfig config_;
  PointKdTree tree_;                // reference positions of the points of the last full pass
  std::vector<Vec3> added_;         // reference positions of the points added since (slots after the tree's)
  std::vector<uint8_t> live_;       // per slot
  std::vector<int> count_;          // per slot: other live points within r (a lower bound when !exact_)
  std::vector<uint8_t> exact_;      // per slot: count_ is exact (else it saturated in the full pass)
  std::vector<uint64_t> prev_ids_;  // last snapshot's ids, in its order
  std::vector<uint32_t> prev_slot_; // slot of each point of the last snapshot
  size_t counted_at_full_ = 0;
  size_t changes_since_full_ = 0;
  double r_ = 0.0;
  bool incremental_ = false;
  std::vector<uint32_t> kept_;
  std::vector<Neighbour> scratch_;
};

}  // namespace aeroptam::perception
