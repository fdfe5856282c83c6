#pragma once
// The Relocaliser (PTAM's Relocaliser): when tracking is lost, proposes camera poses to try.
//
// Every keyframe keeps a small blurry image (SBI). The current frame's SBI is compared by SSD
// with every keyframe's; for the best few, an SE(2) image alignment (ESM) gives the in-plane
// rotation and shift, which is turned into a camera rotation relative to that keyframe by
// unprojecting a few thumbnail points through the camera model (image/sbi_rotation.hpp). The
// tracker then tries each pose with a doubled coarse search.
//
// Responsible for: candidate poses. Not responsible for: verifying them (the tracker does).
#include <vector>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/core/lie.hpp"
#include "aeroptam/map/map.hpp"

namespace aeroptam::relocalisation {

struct RelocaliserConfig {
  int max_candidates = 3;        ///< keyframes whose alignment is proposed, best SBI score first
  int align_iterations = 6;      ///< ESM iterations (PTAM: 6)
  /// Skip keyframes whose SBI SSD per pixel exceeds this multiple of the best one's.
  double max_score_ratio = 4.0;
  Status validate() const;
};

struct Candidate {
  SE3 T_c_w;
  map::KeyFrameId keyframe = -1;
  double score = 0;  ///< SBI SSD per pixel after alignment (lower is better)
};

class Relocaliser {
 public:
  Relocaliser(const Camera& camera, RelocaliserConfig config);
  /// Candidate poses for `frame`, best first. Empty when the map has no keyframes.
  std::vector<Candidate> candidates(const map::FrameFeatures& frame, const map::MapSnapshot& snap) const;

 private:
  Camera camera_;
  RelocaliserConfig config_;
};

}  // namespace aeroptam::relocalisation
