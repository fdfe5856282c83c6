#pragma once
// Turning a thumbnail alignment into a camera rotation (PTAM's SmallBlurryImage::SE3fromSE2).
//
// Responsible for: the rotation R (p_cur = R p_ref) that best explains the SE(2) warp between two
// small blurry images, by unprojecting a ring of thumbnail points through the camera model and
// fitting a rotation between the bearings (Kabsch; PTAM uses two points and a few Gauss-Newton
// steps). Used by the relocaliser (current frame against a keyframe) and by the tracker's
// rotation prediction (current frame against the previous one). Not responsible for: the
// alignment itself (small_blurry_image.hpp).
#include "aeroptam/core/camera.hpp"
#include "aeroptam/core/lie.hpp"
#include "aeroptam/image/small_blurry_image.hpp"

namespace aeroptam::image {

/// The rotation R (p_cur = R p_ref) that best explains an SE(2) thumbnail warp between a reference
/// image and the current one: W maps reference thumbnail points x to current thumbnail points
/// R(angle)(x - c) + c + translation, with c the thumbnail centre; `thumb_scale` is the number of
/// level-0 pixels per thumbnail pixel.
SO3 rotation_from_se2(const Camera& camera, double angle, const Vec2& translation, const Vec2& thumb_centre,
                      double thumb_scale);

/// rotation_from_se2 for `current.align_to(reference)`: R_cur_ref. `level0_width` is the width of
/// the images the thumbnails were made from.
SO3 rotation_from_alignment(const Camera& camera, const SbiAlignment& alignment, cv::Size thumb_size, int level0_width);

}  // namespace aeroptam::image
