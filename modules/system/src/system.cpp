#include "aeroptam/system/system.hpp"

#include "aeroptam/core/median.hpp"
#include "aeroptam/image/corner_rotation.hpp"
#include "aeroptam/image/sbi_rotation.hpp"

namespace aeroptam::system {

Status SystemConfig::validate() const {
  if (auto s = tracker.validate(); !s) return s;
  if (auto s = mapper.validate(); !s) return s;
  if (auto s = perception.validate(); !s) return s;
  return relocaliser.validate();
}

Result<std::unique_ptr<System>> System::create(const Camera& camera, const SystemConfig& config) {
  if (auto s = config.validate(); !s) return s.error();
  return std::unique_ptr<System>(new System(camera, config));
}

System::System(const Camera& camera, const SystemConfig& config)
    : camera_(camera), config_(config) {
  map_ = std::make_unique<map::Map>(camera_);
  mapper_ = std::make_unique<mapping::Mapper>(*map_, config_.mapper, config_.deterministic);
  relocaliser_ = std::make_unique<relocalisation::Relocaliser>(camera_, config_.relocaliser);
  tracker_ = std::make_unique<tracking::Tracker>(camera_, config_.tracker, *map_, *mapper_);
  if (config_.perception_enabled) perception_ = std::make_unique<perception::Perception>(config_.perception);
}

System::~System() {
  // The mapper's thread must stop before the map it writes goes away; members are destroyed in
  // reverse order (tracker, relocaliser, mapper, map), which guarantees it.
}

tracking::FrameResult System::process(const cv::Mat& grey, double t) {
  if (config_.pace_to_mapper) mapper_->wait_until_drained();
  auto features = tracker_->prepare(grey, t);
  std::vector<SE3> candidates;
  if (tracker_->lost() || tracker_->seeking_new_map()) {
    const auto snap = map_->snapshot();
    for (const auto& c : relocaliser_->candidates(*features, *snap)) candidates.push_back(c.T_c_w);
  }
  auto result = tracker_->track(features, candidates);
  if (result.relocalised) ++relocalisations_;
  chain_untracked_rotation(result, features);
  const std::vector<perception::WarningEvent> new_map_events = follow_maps(result);
  last_t_ = t;
  last_index_ = result.index;
  last_perception_.reset();
  if (perception_ && result.T_c_w) {
    const auto snap = map_->snapshot();
    if (snap->version != perception_version_) {
      perception_version_ = snap->version;
      perception_points_.clear();
      perception_ids_.clear();
      for (const auto& p : snap->points) {
        perception_points_.push_back(p.p_w);
        perception_ids_.push_back(static_cast<std::uint64_t>(p.id));
      }
    }
    perception::PerceptionInput in;
    in.t = t;
    in.frame_index = result.index;
    in.T_w_c = result.T_c_w->inverse();
    in.points_w = perception_points_;
    in.point_ids = perception_ids_;
    in.map_version = snap->version;
    in.precise_tracking = result.energy_gated;
    last_perception_ = perception_->process(in);
    last_perception_->events.insert(last_perception_->events.begin(), new_map_events.begin(), new_map_events.end());
    up_w0_ = S_w0_w_.so3() * last_perception_->up_w;
  } else if (perception_) {
    auto events = perception_->untracked(t, result.index);
    events.insert(events.begin(), new_map_events.begin(), new_map_events.end());
    if (!events.empty()) {
      perception::PerceptionFrame pf;
      pf.tracked = false;
      pf.t = t;
      pf.frame_index = result.index;
      pf.detector = std::string(perception_->detector().name());
      pf.events = std::move(events);
      last_perception_ = std::move(pf);
    }
  }
  for (auto* o : observers_) {
    if (last_perception_) o->on_perception(*last_perception_);
    o->on_frame(result, *features);
  }
  return result;
}

void System::chain_untracked_rotation(const tracking::FrameResult& result,
                                      std::shared_ptr<const map::FrameFeatures> features) {
  // Untracked frames, while a new map may need joining: the rotation since the last tracked one,
  // frame to frame (kept for the last 1000 frames: a new map's first keyframe is a recent frame).
  if (config_.tracker.new_map_after_lost_s > 0 && !result.T_c_w && (!recent_tracked_.empty() || junction_)) {
    SO3 R = R_since_tracked_.empty() ? SO3() : R_since_tracked_.back().second;
    if (previous_features_ && previous_features_->sbi.size() == features->sbi.size()) {
      const auto al = features->sbi.align_to(previous_features_->sbi, config_.tracker.rotation_iterations);
      SO3 R_step = image::rotation_from_alignment(camera_, al, features->sbi.size(), features->pyramid.size(0).width);
      const auto cr = config_.junction_corner_rotation
                          ? image::rotation_from_corners(camera_, previous_features_->pyramid, previous_features_->corners,
                                                         features->pyramid, features->corners, R_step)
                          : std::nullopt;
      R = (cr ? cr->R_cur_prev : R_step) * R;
    }
    R_since_tracked_.emplace_back(result.t, R);
    if (R_since_tracked_.size() > 1000) R_since_tracked_.pop_front();
  }
  previous_features_ = std::move(features);
}

std::vector<perception::WarningEvent> System::follow_maps(tracking::FrameResult& result) {
  std::vector<perception::WarningEvent> events;
  if (result.new_map) {
    // The tracker gave its map up: remember how the old one ended, to join the new one to it.
    if (!recent_tracked_.empty()) {
      OldMapEnd end = old_map_end(recent_tracked_);
      for (const auto& p : map_->snapshot()->points) end.points_w.push_back(p.p_w);
      junction_ = std::pair{S_w0_w_, std::move(end)};
    }
    recent_tracked_.clear();
  }
  if (result.relocalised) junction_.reset();  // back in the old map: no new one
  if (junction_ && (result.initialised_here || !result.backfilled.empty())) {
    const auto snap = map_->snapshot();
    if (snap->keyframes.size() >= 2) {
      const auto& kf0 = snap->keyframes[0];
      const auto& kf1 = snap->keyframes[1];
      NewMapStart start;
      start.T_c0_w = kf0.T_c_w;
      start.T_c1_w = kf1.T_c_w;
      start.t0 = kf0.features ? kf0.features->t : 0.0;
      start.t1 = kf1.features ? kf1.features->t : 0.0;
      std::vector<double> depths;
      for (const auto& p : snap->points)
        if (p.source_kf == kf0.id) depths.push_back((kf0.T_c_w * p.p_w).z());
      start.depth0 = depths.empty() ? 0.0 : upper_median(depths);
      for (const auto& [t_r, R] : R_since_tracked_)
        if (t_r == start.t0) start.R_c0_clast = R;
      S_w0_w_ = junction_->first * join_new_map(junction_->second, start);
      if (perception_) {
        events = perception_->new_map(result.t, result.index);
        if (up_w0_) perception_->set_first_up(S_w0_w_.so3().inverse() * *up_w0_);
      }
    }
    junction_.reset();
  }
  result.S_w0_w = S_w0_w_;
  if (result.T_c_w) {
    R_since_tracked_.clear();
    recent_tracked_.push_back({result.t, result.T_c_w->inverse(), result.median_depth});
    while (recent_tracked_.size() > 2 && result.t - recent_tracked_.front().t > 1.0) recent_tracked_.pop_front();
  }
  return events;
}

std::vector<perception::WarningEvent> System::finish() {
  if (finished_) return {};
  finished_ = true;
  mapper_->finish();
  if (!perception_) return {};
  return perception_->finish(last_t_, last_index_);
}

}  // namespace aeroptam::system
