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
  return {};
}

NoiseFilter::NoiseFilter(NoiseFilterConfig config) : config_(config) {
  const Status s = config_.validate();
  AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
}

void NoiseFilter::reset() {
  tree_.rebuild({});
  added_.clear();
  live_.clear();
  count_.clear();
  exact_.clear();
  prev_ids_.clear();
  prev_slot_.clear();
  counted_at_full_ = 0;
  changes_since_full_ = 0;
  r_ = 0.0;
  incremental_ = false;
  kept_.clear();
}

const Vec3& NoiseFilter::reference(uint32_t slot) const {
  const size_t n_tree = tree_.size();
  return slot < n_tree ? tree_.points()[slot] : added_[slot - n_tree];
}

template <typename F>
void NoiseFilter::for_each_live_neighbour(const Vec3& q, uint32_t self, F&& f) {
  tree_.radius(q, r_, scratch_);
  for (const Neighbour& nb : scratch_)
    if (nb.index != self && live_[nb.index]) f(nb.index);
  const double r_sq = r_ * r_;
  const auto n_tree = static_cast<uint32_t>(tree_.size());
  for (size_t j = 0; j < added_.size(); ++j) {
    const auto slot = n_tree + static_cast<uint32_t>(j);
    if (slot != self && live_[slot] && squared_distance(q, added_[j]) <= r_sq) f(slot);
  }
}

const std::vector<uint32_t>& NoiseFilter::update(std::span<const Vec3> points, std::span<const uint64_t> ids) {
  incremental_ = false;
  if (!config_.enabled) {
    kept_.resize(points.size());
    for (size_t i = 0; i < points.size(); ++i) kept_[i] = static_cast<uint32_t>(i);
    return kept_;
  }
  if (!incremental(points, ids)) full(points, ids);
  return kept_;
}

void NoiseFilter::full(std::span<const Vec3> points, std::span<const uint64_t> ids) {
  tree_.rebuild(points);
  added_.clear();
  const size_t n = points.size();
  r_ = config_.radius > 0.0 ? config_.radius : config_.radius_factor * median_nn_distance(tree_);
  // Counted up to min_neighbours + kCountSlack: a saturated count is a lower bound, which
  // removals can take kCountSlack times before the point must be counted again.
  const auto cap = static_cast<size_t>(config_.min_neighbours + kCountSlack);
  live_.assign(n, 1);
  count_.resize(n);
  exact_.resize(n);
  kept_.clear();
  kept_.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    // radius_count includes the point itself (it is in the tree).
    const size_t c = tree_.radius_count(points[i], r_, cap + 1);
    count_[i] = static_cast<int>(c > 0 ? c - 1 : 0);
    exact_[i] = static_cast<size_t>(count_[i]) < cap;
    if (count_[i] >= config_.min_neighbours) kept_.push_back(static_cast<uint32_t>(i));
  }
  // Ids are remembered only when there is one per point (else the next update is a full pass).
  if (ids.size() == n) {
    prev_ids_.assign(ids.begin(), ids.end());
  } else {
    prev_ids_.clear();
  }
  prev_slot_.resize(prev_ids_.size());
  for (size_t i = 0; i < prev_slot_.size(); ++i) prev_slot_[i] = static_cast<uint32_t>(i);
  counted_at_full_ = n;
  changes_since_full_ = 0;
}

bool NoiseFilter::incremental(std::span<const Vec3> points, std::span<const uint64_t> ids) {
  if (config_.rebuild_fraction <= 0.0 || ids.empty() || ids.size() != points.size() || prev_ids_.empty() ||
      tree_.size() == 0)
    return false;
  // Slot of every point of this snapshot (kNew when it was not in the last one).
  constexpr uint32_t kNew = UINT32_MAX;
  std::vector<uint32_t> slot(ids.size(), kNew);
  const std::vector<int32_t> old_index = index_in_old(prev_ids_, ids);
  for (size_t b = 0; b < ids.size(); ++b)
    if (old_index[b] >= 0) slot[b] = prev_slot_[static_cast<size_t>(old_index[b])];
  // Which live slots are still there; a repeated id (or slot) means the snapshot is not what the
  // ids say: count it from scratch.
  std::vector<uint8_t> seen(live_.size(), 0);
  size_t n_new = 0;
  for (uint32_t s : slot) {
    if (s == kNew) {
      ++n_new;
      continue;
    }
    if (seen[s]) return false;
    seen[s] = 1;
  }
  std::vector<uint32_t> removed;
  for (uint32_t s = 0; s < live_.size(); ++s)
    if (live_[s] && !seen[s]) removed.push_back(s);
  const size_t changes = changes_since_full_ + n_new + removed.size();
  if (static_cast<double>(changes) > config_.rebuild_fraction * static_cast<double>(counted_at_full_)) return false;

  const int m = config_.min_neighbours;
  // Removals: one less for every live neighbour of a removed point. A saturated count (a lower
  // bound) that falls below min_neighbours is counted again exactly.
  for (uint32_t s : removed) live_[s] = 0;
  std::vector<uint32_t> recount;
  for (uint32_t s : removed)
    for_each_live_neighbour(reference(s), s, [&](uint32_t o) {
      --count_[o];
      if (!exact_[o] && count_[o] < m) recount.push_back(o);
    });
  std::sort(recount.begin(), recount.end());
  recount.erase(std::unique(recount.begin(), recount.end()), recount.end());
  for (uint32_t o : recount) {
    int c = 0;
    for_each_live_neighbour(reference(o), o, [&](uint32_t) { ++c; });
    count_[o] = c;
    exact_[o] = 1;
  }
  // Additions: each new point counts the live points near it, and is counted in theirs.
  for (size_t b = 0; b < ids.size(); ++b) {
    if (slot[b] != kNew) continue;
    const auto s = static_cast<uint32_t>(live_.size());
    added_.push_back(points[b]);
    live_.push_back(1);
    count_.push_back(0);
    exact_.push_back(1);
    for_each_live_neighbour(points[b], s, [&](uint32_t o) {
      ++count_[o];
      ++count_[s];
    });
    slot[b] = s;
  }
  kept_.clear();
  kept_.reserve(points.size());
  for (size_t b = 0; b < slot.size(); ++b)
    if (count_[slot[b]] >= m) kept_.push_back(static_cast<uint32_t>(b));
  prev_ids_.assign(ids.begin(), ids.end());
  prev_slot_ = std::move(slot);
  changes_since_full_ = changes;
  incremental_ = true;
  return true;
}

}  // namespace aeroptam::perception
