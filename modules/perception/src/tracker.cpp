#include "aeroptam/perception/tracker.hpp"

#include <algorithm>
#include <tuple>

namespace aeroptam::perception {
namespace {
double half_diagonal(const Obstacle& o) {
  const Vec3 d = o.box_max_w - o.box_min_w;
  return d.allFinite() ? 0.5 * d.norm() : 0.0;
}
}  // namespace

Status TrackerConfig::validate() const {
  if (!(gate_factor > 0.0)) return make_error("", "perception.tracker.gate_factor", "expected > 0");
  if (max_missed_frames < 0) return make_error("", "perception.tracker.max_missed_frames", "expected >= 0");
  return {};
}

ObstacleTracker::ObstacleTracker(TrackerConfig config) : config_(config) {
  const Status s = config_.validate();
  AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
}

void ObstacleTracker::reset() {
  tracks_.clear();
  next_id_ = 0;
}

void ObstacleTracker::update(std::vector<Obstacle>& obstacles) {
  struct Pair {
    double dist;
    size_t track;
    size_t obstacle;
  };
  std::vector<Pair> pairs;
  for (size_t t = 0; t < tracks_.size(); ++t) {
    for (size_t o = 0; o < obstacles.size(); ++o) {
      if (!obstacles[o].centre_w.allFinite()) continue;
      const double d = (tracks_[t].centre - obstacles[o].centre_w).norm();
      const double gate = config_.gate_factor * std::max(tracks_[t].radius, half_diagonal(obstacles[o]));
      if (d <= gate) pairs.push_back({d, t, o});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [&](const Pair& a, const Pair& b) {
    return std::tie(a.dist, tracks_[a.track].id, a.obstacle) < std::tie(b.dist, tracks_[b.track].id, b.obstacle);
  });
  std::vector<char> track_used(tracks_.size(), 0);
  std::vector<char> obstacle_used(obstacles.size(), 0);
  for (const Pair& p : pairs) {
    if (track_used[p.track] || obstacle_used[p.obstacle]) continue;
    track_used[p.track] = obstacle_used[p.obstacle] = 1;
    Track& tr = tracks_[p.track];
    obstacles[p.obstacle].id = tr.id;
    tr.centre = obstacles[p.obstacle].centre_w;
    tr.radius = half_diagonal(obstacles[p.obstacle]);
    tr.missed = 0;
  }
  for (size_t t = 0; t < tracks_.size(); ++t)
    if (!track_used[t]) ++tracks_[t].missed;
  std::erase_if(tracks_, [&](const Track& tr) { return tr.missed > config_.max_missed_frames; });
  for (size_t o = 0; o < obstacles.size(); ++o) {
    if (obstacle_used[o]) continue;
    obstacles[o].id = next_id_++;
    if (obstacles[o].centre_w.allFinite())
      tracks_.push_back({obstacles[o].id, obstacles[o].centre_w, half_diagonal(obstacles[o]), 0});
  }
}

}  // namespace aeroptam::perception
