#include "aeroptam/perception/noise_filter.hpp"

#include <algorithm>
#include <string>

#include "aeroptam/perception/detector.hpp"
#include "aeroptam/perception/id_match.hpp"

namespace aeroptam::perception {

Status NoiseFilterConfig::validate() const {
  auto bad = [](const std::string& field, const std::string& what) {
    return make_error("", "perception.kmeans.noise." + field, what);
  };
  if (min_neighbours < 1 || min_neighbours > 100000) return bad("min_neighbours", "expected in [1, 100000]");
  if (!(radius >= 0.0)) return bad("radius", "expected >= 0 (0 = automatic)");
  if (!(radius_factor > 0.0)) return bad("radius_factor", "expected > 0");
  if (!(rebuild_fraction >= 0.0)) return bad("rebuild_fraction", "expected >= 0 (0 = full pass on every change)");
  if (full_pass_chunk < 0) return bad("full_pass_chunk", "expected >= 0 (0 = the whole full pass in one update)");
  return {};
}

NoiseFilter::NoiseFilter(NoiseFilterConfig config) : config_(config) {
  const Status s = config_.validate();
  AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
}

void NoiseFilter::reset() {
  cur_ = Generation{};
  next_ = Generation{};
  incremental_ = false;
  kept_.clear();
}

const Vec3& NoiseFilter::Generation::reference(uint32_t slot) const {
  const size_t n_tree = tree.size();
  return slot < n_tree ? tree.points()[slot] : added[slot - n_tree];
}

template <typename F>
void NoiseFilter::for_each_live_neighbour(const Generation& g, const Vec3& q, uint32_t self, F&& f) {
  g.tree.radius(q, g.r, scratch_, /*sorted=*/false);
  for (const Neighbour& nb : scratch_)
    if (nb.index != self && g.live[nb.index]) f(nb.index);
  const double r_sq = g.r * g.r;
  const auto n_tree = static_cast<uint32_t>(g.tree.size());
  for (size_t j = 0; j < g.added.size(); ++j) {
    const auto slot = n_tree + static_cast<uint32_t>(j);
    if (slot != self && g.live[slot] && squared_distance(q, g.added[j]) <= r_sq) f(slot);
  }
}

const std::vector<uint32_t>& NoiseFilter::update(std::span<const Vec3> points, std::span<const uint64_t> ids) {
  incremental_ = false;
  if (!config_.enabled) {
    kept_.resize(points.size());
    for (size_t i = 0; i < points.size(); ++i) kept_[i] = static_cast<uint32_t>(i);
    return kept_;
  }
  const bool have_ids = !ids.empty() && ids.size() == points.size();
  if (config_.rebuild_fraction <= 0.0 || !have_ids || cur_.prev_ids.empty() || cur_.tree.size() == 0) {
    full(points, ids);
    return kept_;
  }
  // Both generations were last brought up to the same snapshot: one id match serves both.
  const std::vector<int32_t> old_index = index_in_old(cur_.prev_ids, ids);
  Diff d;
  if (!diff(cur_, old_index, d)) {
    full(points, ids);
    return kept_;
  }
  const size_t own_changes = d.n_new + d.removed.size();
  const auto n_changes = static_cast<double>(cur_.changes_since_full + own_changes);
  const double limit = config_.rebuild_fraction * static_cast<double>(cur_.counted_at_full);
  // At once: an unstaged pass that is due, or a snapshot that alone changed more than twice
  // rebuild_fraction of the points (a new map: its verdicts should not wait for the staging).
  if ((config_.full_pass_chunk == 0 && n_changes > limit) || static_cast<double>(own_changes) > 2.0 * limit) {
    full(points, ids);
    return kept_;
  }
  if (next_.started) {
    // next_ took the same snapshots as cur_ since it began, and its slots are one to one with
    // them: a snapshot cur_ can follow, it can follow too.
    Diff dn;
    AEROPTAM_CHECK(diff(next_, old_index, dn), "noise filter: the staged generation lost track of the point ids");
    apply(next_, points, ids, dn);
    count_some(next_, static_cast<size_t>(config_.full_pass_chunk));
  }
  if (next_.started && next_.complete()) {
    cur_ = std::move(next_);
    next_ = Generation{};
  } else {
    apply(cur_, points, ids, d);
    if (!next_.started && n_changes > limit) begin(next_, points, ids);
  }
  set_kept(cur_, points.size());
  incremental_ = true;
  return kept_;
}

void NoiseFilter::begin(Generation& g, std::span<const Vec3> points, std::span<const uint64_t> ids) const {
  g = Generation{};
  g.started = true;
  g.tree.rebuild(points);
  const size_t n = points.size();
  g.r = config_.radius > 0.0 ? config_.radius : config_.radius_factor * median_nn_distance(g.tree);
  g.live.assign(n, 1);
  g.count.assign(n, 0);
  g.exact.assign(n, 0);
  // Ids are remembered only when there is one per point (else the next update is a full pass).
  if (ids.size() == n) g.prev_ids.assign(ids.begin(), ids.end());
  g.prev_slot.resize(g.prev_ids.size());
  for (size_t i = 0; i < g.prev_slot.size(); ++i) g.prev_slot[i] = static_cast<uint32_t>(i);
  g.counted_at_full = n;
}

void NoiseFilter::count_some(Generation& g, size_t budget) {
  // Counted up to min_neighbours + kCountSlack: a saturated count is a lower bound, which
  // removals can take kCountSlack times before the point must be counted again.
  const auto cap = static_cast<size_t>(config_.min_neighbours + kCountSlack);
  const size_t n_tree = g.tree.size();
  const size_t end = std::min(n_tree, g.counted + budget);
  // Untouched since begin(): every tree slot live and nothing added, the tree answers alone.
  const bool pristine = g.changes_since_full == 0;
  const std::span<const uint8_t> mask =
      pristine ? std::span<const uint8_t>() : std::span<const uint8_t>(g.live.data(), n_tree);
  const double r_sq = g.r * g.r;
  for (size_t i = g.counted; i < end; ++i) {
    if (!g.live[i]) continue;
    const Vec3& p = g.tree.points()[i];
    // radius_count includes the point itself (it is in the tree and live).
    size_t c = g.tree.radius_count(p, g.r, cap + 1, mask);
    c = c > 0 ? c - 1 : 0;
    for (size_t j = 0; j < g.added.size() && c < cap; ++j)
      if (g.live[n_tree + j] && squared_distance(p, g.added[j]) <= r_sq) ++c;
    g.count[i] = static_cast<int>(c);
    g.exact[i] = c < cap;
  }
  g.counted = end;
}

void NoiseFilter::full(std::span<const Vec3> points, std::span<const uint64_t> ids) {
  next_ = Generation{};
  begin(cur_, points, ids);
  count_some(cur_, cur_.tree.size());
  set_kept(cur_, points.size());
}

bool NoiseFilter::diff(const Generation& g, const std::vector<int32_t>& old_index, Diff& d) {
  d.slot.assign(old_index.size(), kNew);
  for (size_t b = 0; b < old_index.size(); ++b)
    if (old_index[b] >= 0) d.slot[b] = g.prev_slot[static_cast<size_t>(old_index[b])];
  // Which live slots are still there; a repeated id (or slot) means the snapshot is not what the
  // ids say: count it from scratch.
  std::vector<uint8_t> seen(g.live.size(), 0);
  d.n_new = 0;
  for (uint32_t s : d.slot) {
    if (s == kNew) {
      ++d.n_new;
      continue;
    }
    if (seen[s]) return false;
    seen[s] = 1;
  }
  d.removed.clear();
  for (uint32_t s = 0; s < g.live.size(); ++s)
    if (g.live[s] && !seen[s]) d.removed.push_back(s);
  return true;
}

void NoiseFilter::apply(Generation& g, std::span<const Vec3> points, std::span<const uint64_t> ids, Diff& d) {
  const int m = config_.min_neighbours;
  const size_t n_tree = g.tree.size();
  // Tree slots not yet counted by a staged pass get their count when their chunk comes.
  auto counted = [&](uint32_t s) { return s >= n_tree || s < g.counted; };
  // Removals: one less for every counted live neighbour of a removed point. A saturated count
  // (a lower bound) that falls below min_neighbours is counted again exactly.
  for (uint32_t s : d.removed) g.live[s] = 0;
  std::vector<uint32_t> recount;
  for (uint32_t s : d.removed)
    for_each_live_neighbour(g, g.reference(s), s, [&](uint32_t o) {
      if (!counted(o)) return;
      --g.count[o];
      if (!g.exact[o] && g.count[o] < m) recount.push_back(o);
    });
  std::sort(recount.begin(), recount.end());
  recount.erase(std::unique(recount.begin(), recount.end()), recount.end());
  for (uint32_t o : recount) {
    int c = 0;
    for_each_live_neighbour(g, g.reference(o), o, [&](uint32_t) { ++c; });
    g.count[o] = c;
    g.exact[o] = 1;
  }
  // Additions: each new point counts the live points near it, and is counted in theirs.
  for (size_t b = 0; b < d.slot.size(); ++b) {
    if (d.slot[b] != kNew) continue;
    const auto s = static_cast<uint32_t>(g.live.size());
    g.added.push_back(points[b]);
    g.live.push_back(1);
    g.count.push_back(0);
    g.exact.push_back(1);
    for_each_live_neighbour(g, points[b], s, [&](uint32_t o) {
      if (counted(o)) ++g.count[o];
      ++g.count[s];
    });
    d.slot[b] = s;
  }
  g.prev_ids.assign(ids.begin(), ids.end());
  g.prev_slot = std::move(d.slot);
  g.changes_since_full += d.n_new + d.removed.size();
}

void NoiseFilter::set_kept(const Generation& g, size_t n_points) {
  kept_.clear();
  kept_.reserve(n_points);
  const int m = config_.min_neighbours;
  if (g.prev_slot.size() == n_points) {
    for (size_t b = 0; b < n_points; ++b)
      if (g.count[g.prev_slot[b]] >= m) kept_.push_back(static_cast<uint32_t>(b));
  } else {
    // No ids: the snapshot's points are the tree's slots in order.
    for (size_t b = 0; b < n_points; ++b)
      if (g.count[b] >= m) kept_.push_back(static_cast<uint32_t>(b));
  }
}

}  // namespace aeroptam::perception
