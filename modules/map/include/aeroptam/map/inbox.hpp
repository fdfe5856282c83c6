#pragma once
// What the tracker hands to the mapper, and the inbox interface the Mapper implements. Lives in
// the map module so that tracking and mapping do not depend on each other (STYLE.md: the tracker
// proposes, the mapper decides; System wires the two together).
#include <memory>
#include <string>
#include <vector>

#include "aeroptam/core/lie.hpp"
#include "aeroptam/map/map.hpp"

namespace aeroptam::map {

/// What the tracker's initialiser found between two frames.
struct InitialMapProposal {
  std::shared_ptr<const FrameFeatures> first;   ///< becomes keyframe 0 (world frame); with candidates
  std::shared_ptr<const FrameFeatures> second;  ///< becomes keyframe 1; with candidates
  SE3 T_c1_c0;                  ///< relative pose, any scale (the mapper rescales it)
  std::vector<Vec2> uv0, uv1;   ///< level-0 pixels of the inlier correspondences
  std::vector<Vec3> p_c0;       ///< their triangulation in the first camera, same scale as T_c1_c0
};

/// A new keyframe with what the tracker measured in it.
struct KeyFrameProposal {
  std::shared_ptr<const FrameFeatures> features;  ///< must include candidates
  SE3 T_c_w;
  std::vector<Measurement> measurements;
  /// Of normal contrast: the tracker weighs the points' depth uncertainty in such frames, so the
  /// mapper may give the keyframe points of lower parallax (MapperConfig::uncertain_min_parallax_deg).
  bool normal_contrast = true;
};

/// State of initialisation as the tracker sees it.
enum class InitState { kNone, kPending, kDone, kFailed };

/// The mapper's inbox as the tracker's thread uses it. Every method is safe to call from the
/// tracker's thread while the mapper works.
class MapperInbox {
 public:
  virtual ~MapperInbox() = default;
  /// Asks for the initial map (replaces a pending request).
  virtual void submit_initialisation(InitialMapProposal proposal) = 0;
  /// Proposes a keyframe; false (nothing queued) when the inbox is full or there is no map yet.
  virtual bool submit_keyframe(KeyFrameProposal proposal) = 0;
  /// As many keyframes wait as the mapper queues (MapperConfig::max_queue): a proposal now would be
  /// refused, the mapper is not keeping up with the input.
  virtual bool queue_full() const = 0;
  virtual InitState init_state() const = 0;
  /// Reason of the last refused initialisation.
  virtual std::string init_failure() const = 0;
  /// Re-arms initialisation after a failure (the tracker starts over).
  virtual void acknowledge_init_failure() = 0;
  /// The tracker gave up on the current map (lost for too long, far from every keyframe): drops
  /// the queued keyframes and re-arms initialisation. The map stays as it is until the next
  /// initial map replaces it.
  virtual void request_new_map() = 0;
  /// Takes request_new_map() back (the view returned to the old map): true when no new initial
  /// map was proposed since, and the old map is current again.
  virtual bool cancel_new_map() = 0;
};

}  // namespace aeroptam::map
