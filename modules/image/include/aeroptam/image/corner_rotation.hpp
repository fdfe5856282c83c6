#pragma once
// The camera's rotation between two consecutive frames from matched FAST corners.
//
// Responsible for: matching corners of the previous frame into the current one around where a
// rotation guess puts them (8x8 ZMSSD at the current frame's corners, sub-pixel refinement) and
// fitting the rotation between the matched bearings robustly (Kabsch, iteratively reweighted with
// Tukey's weights). Used to chain the rotation over frames the tracker could not track (the
// junction of a new map, system/map_junction.hpp), where the thumbnail rotation (sbi_rotation.hpp)
// is the guess: on the simulated 90-degree turn of the meeting room it reads a 26-degree yaw as 36
// degrees with 8-14 degrees of roll and pitch. Not responsible for: deciding when the image motion
// is a rotation (translation shows as parallax; the fit follows the majority of the matches).
#include <optional>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/core/result.hpp"
#include "aeroptam/core/lie.hpp"
#include "aeroptam/image/fast_detector.hpp"
#include "aeroptam/image/pyramid.hpp"

namespace aeroptam::image {

struct CornerRotationConfig {
  int level = 1;             ///< pyramid level matched (clamped to the pyramid)
  int max_corners = 300;     ///< previous-frame corners tried, evenly spread over its list
  double radius_px = 8.0;    ///< search radius around the guess, level pixels
  int max_zmssd = 500 * 64;  ///< PTAM's patch acceptance
  int min_inliers = 20;      ///< fewer fitting matches: no estimate
  int iterations = 10;       ///< reweighting rounds
  double min_sigma_px = 0.5; ///< floor of the robust scale, level-0 pixels
  Status validate() const;
};

struct CornerRotation {
  SO3 R_cur_prev;   ///< b_cur = R_cur_prev b_prev
  int inliers = 0;  ///< matches within 3 robust sigmas of the fit
};

/// R_cur_prev from the corners of `prev` matched into `cur` around `R_guess`; nullopt when fewer
/// than min_inliers matches fit. `config` must be valid (checked).
std::optional<CornerRotation> rotation_from_corners(const Camera& camera, const ImagePyramid& prev,
                                                    const FrameCorners& prev_corners, const ImagePyramid& cur,
                                                    const FrameCorners& cur_corners, const SO3& R_guess,
                                                    const CornerRotationConfig& config = {});

}  // namespace aeroptam::image
