#pragma once
// The K-means detector's neighbourhood noise filter: a map point with fewer than min_neighbours
// other points within a radius r is noise and is left out of the clustering.
//
// Responsible for: the verdict per point of a snapshot, kept up to date incrementally when the
// snapshot carries point ids: points that appear are counted against the others (and counted in
// theirs), points that disappear are taken out of their neighbours' counts, so that a keyframe's
// worth of new points costs a few radius queries instead of a k-d tree build and one count per
// point.
// Not responsible for: following refined positions. Each point is counted at its reference
// position, the one it had when it entered the filter; bundle adjustment moves points by far
// less than r. A full pass (new k-d tree over the snapshot, automatic r recomputed, every count
// from scratch) refreshes them when the points added and removed since the last full pass exceed
// rebuild_fraction of the points it counted.
// The full pass is staged so that no update pays for all of it (5000 points: tree build 0.5 ms,
// counts 0.9 ms): the update that finds it due builds the next generation's tree over that
// snapshot; each following update counts full_pass_chunk more of its points and applies the
// snapshot's changes to both generations; the update that counts the last chunk switches to the
// new generation (its r and reference positions). Until then the verdicts are the current
// generation's, exact for its own r and reference positions. A full pass in one update (the
// verdicts of this snapshot from scratch) comes on the first snapshot, on one without one id per
// point, on one where an id of the previous snapshot appears twice, when full_pass_chunk is 0,
// and on a snapshot that alone adds and removes more than twice rebuild_fraction of the points
// (a new map). The staged pass advances only on updates (snapshots whose points changed: a keyframe's
// worth, a culling), not on frames where the map is unchanged or only refined.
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
  /// Points of a due full pass counted per update (the pass is spread over the following
  /// updates; 5000 points: one build update and 4 counting ones); 0 = the whole pass in the
  /// update that finds it due.
  int full_pass_chunk = 1250;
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
  /// The radius of the verdicts of the last update (map units; 0 before the first update).
  double radius() const { return cur_.r; }
  /// True when the last update's verdicts did not need a full pass in that update (the points'
  /// changes were applied incrementally, possibly while counting a staged full pass or switching
  /// to it).
  bool last_was_incremental() const { return incremental_; }
  /// True while a staged full pass is being counted (its generation not yet in use).
  bool full_pass_pending() const { return next_.started; }

 private:
  // The full pass counts up to min_neighbours + kCountSlack neighbours.
  static constexpr int kCountSlack = 4;

  // One generation of counts: the reference positions of the points of its full pass in a k-d
  // tree (slots 0..n-1) and of the points added since in a list (slots n...).
  struct Generation {
    bool started = false;
    PointKdTree tree;
    std::vector<Vec3> added;
    std::vector<uint8_t> live;       // per slot
    std::vector<int> count;          // per slot: other live points within r (a lower bound when !exact)
    std::vector<uint8_t> exact;      // per slot: count is exact (else it saturated when counted)
    std::vector<uint64_t> prev_ids;  // the last snapshot's ids, in its order
    std::vector<uint32_t> prev_slot; // slot of each point of the last snapshot
    size_t counted_at_full = 0;      // points of the full pass
    size_t changes_since_full = 0;
    size_t counted = 0;              // tree slots counted so far (all of them once complete)
    double r = 0.0;
    bool complete() const { return counted == tree.size(); }
    const Vec3& reference(uint32_t slot) const;
  };

  // A snapshot's changes relative to the last one, in slots of one generation.
  struct Diff {
    std::vector<uint32_t> slot;     // per point of the snapshot: its slot, kNew when it is new
    std::vector<uint32_t> removed;  // live slots not in the snapshot
    size_t n_new = 0;
  };
  static constexpr uint32_t kNew = UINT32_MAX;

  void full(std::span<const Vec3> points, std::span<const uint64_t> ids);
  void begin(Generation& g, std::span<const Vec3> points, std::span<const uint64_t> ids) const;
  void count_some(Generation& g, size_t budget);
  // False when the snapshot repeats a slot (its ids are not what they claim).
  static bool diff(const Generation& g, const std::vector<int32_t>& old_index, Diff& d);
  void apply(Generation& g, std::span<const Vec3> points, std::span<const uint64_t> ids, Diff& d);
  void set_kept(const Generation& g, size_t n_points);
  // Live points other than `self` within r of q: the tree's and the added ones.
  template <typename F>
  void for_each_live_neighbour(const Generation& g, const Vec3& q, uint32_t self, F&& f);

  NoiseFilterConfig config_;
  Generation cur_;   // the verdicts' generation
  Generation next_;  // a staged full pass (started = false when none)
  bool incremental_ = false;
  std::vector<uint32_t> kept_;
  std::vector<Neighbour> scratch_;
};

}  // namespace aeroptam::perception
