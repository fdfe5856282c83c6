#pragma once
// System: owns the Map, Tracker, Mapper and Relocaliser and runs one frame at a time on the
// caller's thread (STYLE.md "The shape of the system"). Two Systems in one process are
// independent (no globals).
//
// Responsible for: wiring the parts, the per-frame sequence (prepare -> relocalisation
// candidates when lost -> track), end of stream, and notifying observers. Not responsible for:
// reading frames, writing files, serving the UI (observers and apps do that).
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <vector>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/core/result.hpp"
#include "aeroptam/image/small_blurry_image.hpp"
#include "aeroptam/map/map.hpp"
#include "aeroptam/mapping/mapper.hpp"
#include "aeroptam/perception/perception.hpp"
#include "aeroptam/relocalisation/relocaliser.hpp"
#include "aeroptam/system/map_junction.hpp"
#include "aeroptam/tracking/tracker.hpp"

namespace aeroptam::system {

struct SystemConfig {
  tracking::TrackerConfig tracker;
  mapping::MapperConfig mapper;
  relocalisation::RelocaliserConfig relocaliser;
  /// Obstacle perception and warnings (000_c343fcac66caaa4b.txt III.B), run after tracking on
  /// every tracked frame.
  perception::PerceptionConfig perception;
  bool perception_enabled = true;
  /// Mapping inline on the caller's thread, in order: bit-identical results run to run.
  bool deterministic = false;
  /// Threaded mode on recorded input: before each frame is tracked, wait until the mapper has
  /// taken in every queued keyframe and is idle again (their bundle adjustment done). The run then
  /// does not depend on how fast this machine is against the frame rate, and the map grows as it
  /// would on a machine that keeps up. Off for live cameras, where frames cannot wait.
  bool pace_to_mapper = false;
  /// The rotation over untracked frames (a new map's junction) from consecutive frames' matched
  /// corners (image/corner_rotation.hpp), the thumbnail rotation its guess; off: the thumbnails'.
  bool junction_corner_rotation = true;
  Status validate() const;
};

/// Receives what the system produced; called on the caller's thread, after each frame:
/// on_perception first (tracked frames, perception on), then on_frame.
class SystemObserver {
 public:
  virtual ~SystemObserver() = default;
  virtual void on_frame(const tracking::FrameResult& result, const map::FrameFeatures& features) = 0;
  /// Obstacles and warning events of a tracked frame (perception enabled).
  virtual void on_perception(const perception::PerceptionFrame& /*frame*/) {}
};

class System {
 public:
  /// Validates `config` (the error names the field) and builds the parts.
  static Result<std::unique_ptr<System>> create(const Camera& camera, const SystemConfig& config);
  ~System();

  /// Threaded mode: blocks until the mapper has taken in every queued keyframe and is idle (what
  /// pace_to_mapper does before each frame). No-op in deterministic mode.
  void wait_for_mapper() { mapper_->wait_until_drained(); }
  /// Tracks one 8-bit grey frame (the camera's size) with timestamp t (s).
  tracking::FrameResult process(const cv::Mat& grey, double t);
  /// End of stream: lets the mapper finish (final bundle adjustment) and ends active warnings
  /// (returned, reason "finish"). Idempotent.
  std::vector<perception::WarningEvent> finish();
  /// Perception of the last processed frame (nullopt when it was not tracked or perception is off).
  const std::optional<perception::PerceptionFrame>& last_perception() const { return last_perception_; }

  std::shared_ptr<const map::MapSnapshot> map_snapshot() const { return map_->snapshot(); }
  mapping::MapperStats mapper_stats() const { return mapper_->stats(); }
  void add_observer(SystemObserver* observer) { observers_.push_back(observer); }
  const Camera& camera() const { return camera_; }
  const SystemConfig& config() const { return config_; }
  int relocalisations() const { return relocalisations_; }
  /// Maps started so far (1 + the times the tracker gave its map up, tracker.new_map_after_lost_s).
  int maps() const { return tracker_->map_epoch() + 1; }
  /// The current map's frame in the first map's frame (identity while the first map lasts).
  const Sim3& S_w0_w() const { return S_w0_w_; }

 private:
  System(const Camera& camera, const SystemConfig& config);
  Camera camera_;
  SystemConfig config_;
  std::unique_ptr<map::Map> map_;
  std::unique_ptr<mapping::Mapper> mapper_;
  std::unique_ptr<relocalisation::Relocaliser> relocaliser_;
  std::unique_ptr<tracking::Tracker> tracker_;
  std::unique_ptr<perception::Perception> perception_;
  // The map points as perception reads them, refilled only when the snapshot version changes
  // (keyframes and bundle adjustment), not on every tracked frame.
  std::uint64_t perception_version_ = 0;
  std::vector<Vec3> perception_points_;
  std::vector<std::uint64_t> perception_ids_;
  std::optional<perception::PerceptionFrame> last_perception_;
  std::vector<SystemObserver*> observers_;
  int relocalisations_ = 0;
  // Joining a new map to the one before (map_junction.hpp): the tracked frames of the last
  // second (current map), the old map's end while the new one is being built, the current map's
  // frame in the first map's, and perception's vertical in the first map's frame.
  std::deque<TrackedPose> recent_tracked_;
  std::optional<std::pair<Sim3, OldMapEnd>> junction_;  // (S_w0_wold, end of the old map)
  Sim3 S_w0_w_;
  std::optional<Vec3> up_w0_;
  // Camera rotation since the last tracked frame (R_c_clast), chained over consecutive frames
  // while untracked, per frame time: the new map's first keyframe's rotation.
  std::deque<std::pair<double, SO3>> R_since_tracked_;
  std::shared_ptr<const map::FrameFeatures> previous_features_;
  // The steps of process() that follow the maps: the rotation of an untracked frame,
  // and the new-map request, its cancellation and the join (returns perception's new-map events).
  void chain_untracked_rotation(const tracking::FrameResult& result, std::shared_ptr<const map::FrameFeatures> features);
  std::vector<perception::WarningEvent> follow_maps(tracking::FrameResult& result);
  bool finished_ = false;
  double last_t_ = 0;
  std::int64_t last_index_ = -1;
};

}  // namespace aeroptam::system
