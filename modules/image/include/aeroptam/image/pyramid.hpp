#pragma once
// Image pyramid of one grey frame (PTAM's KeyFrame::aLevels images).
//
// Responsible for: owning the grey pixels of every pyramid level of one frame, half-sampling each
// level from the one below by 2x2 box averaging (PTAM's halfSample) and the exact coordinate
// mapping between levels. Not responsible for: corners (fast_detector.hpp), colour conversion or
// undistortion (the caller hands in an 8-bit grey image), keyframe bookkeeping (map module).
//
// Pixel convention (docs/conventions.md): the centre of the top-left pixel is (0,0) on every
// level. Level L pixel i covers level-0 pixels [i*2^L, (i+1)*2^L - 1], whose centre is
// (i + 0.5) * 2^L - 0.5, hence
//   x_L = (x_0 + 0.5) / 2^L - 0.5        x_0 = (x_L + 0.5) * 2^L - 0.5.
#include <array>

#include <opencv2/core.hpp>

#include "aeroptam/core/result.hpp"
#include "aeroptam/core/types.hpp"

namespace aeroptam::image {

/// Largest number of pyramid levels any part of the system handles (PTAM: LEVELS = 4).
inline constexpr int kMaxLevels = 4;

/// Scale of level L relative to level 0: 1, 2, 4, 8.
constexpr int level_scale(int level) { return 1 << level; }

/// Maps a level-L pixel position to level 0 (both in the centre-of-pixel convention).
inline Vec2 level_to_zero(const Vec2& p_level, int level) {
  const double s = level_scale(level);
  return Vec2((p_level.x() + 0.5) * s - 0.5, (p_level.y() + 0.5) * s - 0.5);
}

/// Maps a level-0 pixel position to level L (inverse of level_to_zero).
inline Vec2 zero_to_level(const Vec2& p_zero, int level) {
  const double inv = 1.0 / level_scale(level);
  return Vec2((p_zero.x() + 0.5) * inv - 0.5, (p_zero.y() + 0.5) * inv - 0.5);
}

/// Pyramid settings.
struct PyramidConfig {
  /// Number of levels including level 0, in [1, kMaxLevels]. PTAM: 4.
  int num_levels = 4;
  /// Smallest allowed width and height of the coarsest level, pixels (>= 8 so that an 8x8 patch
  /// and the FAST circle fit). 640x480 with 4 levels gives 80x60.
  int min_top_level_size = 16;

  /// Names the first bad field, or success.
  Status validate() const;
};

/// Writes the 2x2 box average of `src` (CV_8UC1) into `dst`, of size floor(w/2) x floor(h/2):
/// dst(x,y) = (s(2x,2y) + s(2x+1,2y) + s(2x,2y+1) + s(2x+1,2y+1) + 2) / 4 (rounded to nearest).
/// An odd last column/row of `src` is dropped. `dst` is (re)allocated only if its size differs.
void half_sample(const cv::Mat& src, cv::Mat& dst);

/// The grey pyramid of one frame. Owns its pixels (level 0 is a copy of the input), so the
/// caller's frame buffer may be reused afterwards. Not thread-safe while being (re)built; const
/// access from many threads is fine.
class ImagePyramid {
 public:
  ImagePyramid() = default;

  /// Builds a pyramid from an 8-bit grey image. Errors (one line) if the image is empty, not
  /// CV_8UC1 or too small for the requested levels, or if `config` is invalid.
  static Result<ImagePyramid> build(const cv::Mat& grey, const PyramidConfig& config = {});

  /// Rebuilds this pyramid in place from a new frame, reusing the level buffers when the size is
  /// unchanged (no allocation in the per-frame steady state). Same errors as build(); on error
  /// the pyramid is left empty.
  Status assign(const cv::Mat& grey, const PyramidConfig& config = {});

  int num_levels() const { return num_levels_; }
  bool empty() const { return num_levels_ == 0; }

  /// The grey CV_8UC1 image of `level` (continuous memory). Checked: 0 <= level < num_levels().
  const cv::Mat& level(int level) const;

  /// Size of `level` in pixels.
  cv::Size size(int level) const { return this->level(level).size(); }

 private:
  std::array<cv::Mat, kMaxLevels> levels_{};
  int num_levels_ = 0;
};

}  // namespace aeroptam::image
