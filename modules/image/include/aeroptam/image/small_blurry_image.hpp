#pragma once
// PTAM's small blurry image (SmallBlurryImage.cc): a tiny, blurred, zero-mean thumbnail of a
// frame, compared by SSD for relocalisation and aligned by a 3-DoF image warp to estimate the
// in-plane rotation between frames.
//
// Responsible for: building the thumbnail from a pyramid, the SSD between two thumbnails and the
// ESM (efficient second-order minimisation, Benhimane & Malis) SE(2) alignment of one thumbnail
// to another. Not responsible for: turning the SE(2) into a camera rotation (relocaliser /
// tracker), choosing keyframes to compare (relocaliser).
//
// Construction: the pyramid's level 3 (1/8 size) half-sampled once more (1/16: 40x30 for
// 640x480; with fewer levels the top level is half-sampled as often as needed), converted to
// float, mean subtracted, Gaussian blurred (sigma 2.5 thumbnail pixels; OpenCV's
// BORDER_REFLECT_101) and the mean subtracted again so that it is exactly zero-mean. PTAM
// subtracts the mean before blurring only; the difference is the blur's border effect.
//
// Pixels: thumbnail pixels, centre of the top-left pixel (0,0); a thumbnail pixel covers 16x16
// level-0 pixels, so x_0 = 16 (x_s + 0.5) - 0.5 (pyramid.hpp level_to_zero with level 4).
#include <opencv2/core.hpp>

#include "aeroptam/core/result.hpp"
#include "aeroptam/core/types.hpp"
#include "aeroptam/image/pyramid.hpp"

namespace aeroptam::image {

/// Thumbnail settings.
struct SbiConfig {
  /// Gaussian blur sigma, thumbnail pixels (PTAM: 2.5). > 0.
  double blur_sigma = 2.5;

  /// Names the first bad field, or success.
  Status validate() const;
};

/// Result of SmallBlurryImage::align_to(): the warp W(x) = R(angle) (x - c) + c + translation,
/// c = ((w-1)/2, (h-1)/2) the thumbnail centre, such that this(W(x)) + offset ~ target(x): a
/// point at x in the target thumbnail is seen at W(x) in this one.
struct SbiAlignment {
  double angle = 0.0;                ///< radians, positive turns +x towards +y (image y down)
  Vec2 translation = Vec2::Zero();   ///< thumbnail pixels
  double offset = 0.0;               ///< intensity offset added to this image
  double score = 0.0;                ///< SSD at the final warp over the overlapping pixels
  int pixels = 0;                    ///< number of pixels in `score`
};

/// The thumbnail of one frame. Value type (about 15 KB for 40x30); immutable after construction,
/// so const access from any thread is fine.
class SmallBlurryImage {
 public:
  SmallBlurryImage() = default;

  /// Builds the thumbnail from `pyramid`. `config` must be valid (checked); the pyramid must not
  /// be empty and its level 0 must be at least 32x32 (checked; ImagePyramid's default minimum
  /// size guarantees it).
  static SmallBlurryImage from_pyramid(const ImagePyramid& pyramid, const SbiConfig& config = {});

  /// The zero-mean blurred thumbnail, CV_32FC1.
  const cv::Mat& image() const { return image_; }
  cv::Size size() const { return image_.size(); }
  bool empty() const { return image_.empty(); }

  /// Sum of squared differences to `other` (both zero-mean, so this is their ZMSSD), in
  /// blurred grey levels^2. Sizes must match (checked).
  double zmssd(const SmallBlurryImage& other) const;

  /// ESM Gauss-Newton alignment of this thumbnail to `target` over (angle, translation, offset),
  /// starting from the identity, `iterations` steps (no early stop, as PTAM; PTAM uses 6 in the
  /// relocaliser and for the tracker's rotation prediction). Sizes must match
  /// (checked). Pixels whose warped position or its 4-neighbourhood falls outside this image are
  /// left out.
  SbiAlignment align_to(const SmallBlurryImage& target, int iterations = 6) const;

 private:
  cv::Mat image_;   // CV_32FC1 zero-mean thumbnail
  cv::Mat grad_x_;  // central-difference gradients of image_ (0 on the border), used when this
  cv::Mat grad_y_;  // thumbnail is the alignment target
};

}  // namespace aeroptam::image
