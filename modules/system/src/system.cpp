#include "aeroptam/system/system.hpp"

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
  if (tracker_->lost()) {
    const auto snap = map_->snapshot();
    for (const auto& c : relocaliser_->candidates(*features, *snap)) candidates.push_back(c.T_c_w);
  }
  auto result = tracker_->track(features, candidates);
  if (result.relocalised) ++relocalisations_;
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
    last_perception_ = perception_->process(in);
  } else if (perception_) {
    auto events = perception_->untracked(t, result.index);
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

std::vector<perception::WarningEvent> System::finish() {
  if (finished_) return {};
  finished_ = true;
  mapper_->finish();
  if (!perception_) return {};
  return perception_->finish(last_t_, last_index_);
}

}  // namespace aeroptam::system
