#include "aeroptam/map/map.hpp"

#include <cmath>

namespace aeroptam::map {

const MapSnapshot::KeyFrameView* MapSnapshot::keyframe(KeyFrameId id) const {
  // Keyframes are stored in id order with no gaps.
  if (id < 0 || static_cast<size_t>(id) >= keyframes.size()) return nullptr;
  const auto& kf = keyframes[static_cast<size_t>(id)];
  return kf.id == id ? &kf : nullptr;
}

Map::Map(const Camera& camera) : camera_(camera), snapshot_(std::make_shared<MapSnapshot>()) {}

KeyFrameId Map::add_keyframe(KeyFrame kf) {
  AEROPTAM_CHECK(kf.features != nullptr, "a keyframe needs its features");
  kf.id = static_cast<KeyFrameId>(keyframes_.size());
  keyframes_.push_back(std::move(kf));
  return keyframes_.back().id;
}

PointId Map::add_point(MapPoint p) {
  p.id = static_cast<PointId>(points_.size());
  points_.push_back(std::move(p));
  return points_.back().id;
}

KeyFrame& Map::keyframe(KeyFrameId id) {
  AEROPTAM_CHECK(id >= 0 && static_cast<size_t>(id) < keyframes_.size(), "keyframe id out of range");
  return keyframes_[static_cast<size_t>(id)];
}

MapPoint& Map::point(PointId id) {
  AEROPTAM_CHECK(id >= 0 && static_cast<size_t>(id) < points_.size(), "point id out of range");
  return points_[static_cast<size_t>(id)];
}

size_t Map::good_point_count() const {
  size_t n = 0;
  for (const auto& p : points_) n += p.bad ? 0 : 1;
  return n;
}

void Map::update_depth_stats(KeyFrame& kf) const {
  double sum = 0, sum2 = 0;
  int n = 0;
  for (const auto& m : kf.measurements) {
    const auto& p = points_[static_cast<size_t>(m.point)];
    if (m.outlier || p.bad) continue;
    const double z = (kf.T_c_w * p.p_w).z();
    if (!(z > 0)) continue;
    sum += z;
    sum2 += z * z;
    ++n;
  }
  if (n < 2) return;
  kf.depth_mean = sum / n;
  kf.depth_sigma = std::sqrt(std::max(0.0, sum2 / n - kf.depth_mean * kf.depth_mean));
}

void Map::clear() {
  keyframes_.clear();
  points_.clear();
  publish();
}

void Map::publish() {
  auto snap = std::make_shared<MapSnapshot>();
  snap->version = ++version_;
  snap->points.reserve(points_.size());
  for (const auto& p : points_) {
    if (!p.bad) snap->points.push_back(p);
  }
  snap->keyframes.reserve(keyframes_.size());
  for (const auto& kf : keyframes_) {
    snap->keyframes.push_back({kf.id, kf.T_c_w, kf.features, kf.depth_mean, kf.depth_sigma});
  }
  std::lock_guard lock(snapshot_mutex_);
  snapshot_ = std::move(snap);
}

std::shared_ptr<const MapSnapshot> Map::snapshot() const {
  std::lock_guard lock(snapshot_mutex_);
  return snapshot_;
}

}  // namespace aeroptam::map
