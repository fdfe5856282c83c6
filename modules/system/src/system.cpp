#include "aeroptam/system/system.hpp"

namespace aeroptam::system {

Status SystemConfig::validate() const {
  if (auto s = tracker.validate(); !s) return s;
  if (auto s = mapper.validate(); !s) return s;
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
}

System::~System() {
  // The mapper's thread must stop before the map it writes goes away; members are destroyed in
  // reverse order (tracker, relocaliser, mapper, map), which guarantees it.
}

tracking::FrameResult System::process(const cv::Mat& grey, double t) {
  auto features = tracker_->prepare(grey, t);
  std::vector<SE3> candidates;
  if (tracker_->lost()) {
    const auto snap = map_->snapshot();
    for (const auto& c : relocaliser_->candidates(*features, *snap)) candidates.push_back(c.T_c_w);
  }
  auto result = tracker_->track(features, candidates);
  if (result.relocalised) ++relocalisations_;
  for (auto* o : observers_) o->on_frame(result, *features);
  return result;
}

void System::finish() { mapper_->finish(); }

}  // namespace aeroptam::system
