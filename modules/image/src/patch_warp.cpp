#include "aeroptam/image/patch_warp.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <Eigen/LU>

#include "aeroptam/core/result.hpp"

namespace aeroptam::image {

std::optional<int> choose_search_level(const Mat2& warp, int source_level, int target_levels) {
  AEROPTAM_CHECK(source_level >= 0 && source_level < kMaxLevels, "choose_search_level: bad source level");
  AEROPTAM_CHECK(target_levels >= 1 && target_levels <= kMaxLevels, "choose_search_level: bad target level count");
  double det = warp.determinant() * static_cast<double>(level_scale(source_level) * level_scale(source_level));
  if (!std::isfinite(det)) return std::nullopt;
  int level = 0;
  while (det > kMaxWarpDet && level < target_levels - 1) {
    ++level;
    det *= 0.25;
  }
  if (det > kMaxWarpDet || det < kMinWarpDet) return std::nullopt;
  return level;
}

std::optional<WarpedTemplate> make_warped_template_at_level(const ImagePyramid& source, int source_level,
                                                            const Vec2& source_pos, const Mat2& warp,
                                                            int search_level) {
  AEROPTAM_CHECK(search_level >= 0 && search_level < kMaxLevels, "make_warped_template: bad search level");
  const cv::Mat& im = source.level(source_level);
  const double det = warp.determinant();
  if (!std::isfinite(det) || std::abs(det) < 1e-12) return std::nullopt;
  WarpedTemplate out;
  out.search_level = search_level;
  out.source_per_template = std::ldexp(1.0, search_level - source_level) * warp.inverse();
  const Mat2& m = out.source_per_template;
  const double max_x = im.cols - 1;
  const double max_y = im.rows - 1;
  const std::size_t stride = im.step[0];
  const std::uint8_t* data = im.ptr<std::uint8_t>(0);
  // The sample positions are affine in (c, r): the extremes are at the patch's four corners, so
  // the patch is inside the image iff those four are (NaN fails the test too).
  for (const int r : {0, kPatchSize - 1}) {
    for (const int c : {0, kPatchSize - 1}) {
      const double dr = r - kPatchCentre;
      const double dc = c - kPatchCentre;
      const double sx = source_pos.x() + m(0, 0) * dc + m(0, 1) * dr;
      const double sy = source_pos.y() + m(1, 0) * dc + m(1, 1) * dr;
      if (!(sx >= 0.0 && sy >= 0.0 && sx <= max_x && sy <= max_y)) return std::nullopt;
    }
  }
  for (int r = 0; r < kPatchSize; ++r) {
    const double dr = r - kPatchCentre;
    for (int c = 0; c < kPatchSize; ++c) {
      const double dc = c - kPatchCentre;
      const double sx = source_pos.x() + m(0, 0) * dc + m(0, 1) * dr;
      const double sy = source_pos.y() + m(1, 0) * dc + m(1, 1) * dr;
      // Bilinear; at the last row/column the weight of the missing neighbour is zero.
      const int x0 = std::min(static_cast<int>(sx), im.cols - 2);
      const int y0 = std::min(static_cast<int>(sy), im.rows - 2);
      const double fx = sx - x0;
      const double fy = sy - y0;
      const std::uint8_t* p = data + static_cast<std::size_t>(y0) * stride + x0;
      const double v = (1.0 - fy) * ((1.0 - fx) * p[0] + fx * p[1]) + fy * ((1.0 - fx) * p[stride] + fx * p[stride + 1]);
      // Round half up, exactly what lround gives for v >= 0 (after the clamp), without the libm
      // call: truncation is floor here and v - floor(v) is exact, so no sum can round up a value
      // just below one half (v + 0.5 would, for v = 0.5 - 2^-54).
      const double cv = std::clamp(v, 0.0, 255.0);
      const int whole = static_cast<int>(cv);
      out.patch.pixels[static_cast<std::size_t>(r * kPatchSize + c)] =
          static_cast<std::uint8_t>(whole + (cv - whole >= 0.5 ? 1 : 0));
    }
  }
  out.patch.update_sums();
  return out;
}

std::optional<WarpedTemplate> make_warped_template(const ImagePyramid& source, int source_level,
                                                   const Vec2& source_pos, const Mat2& warp, int target_levels) {
  const std::optional<int> level = choose_search_level(warp, source_level, target_levels);
  if (!level) return std::nullopt;
  return make_warped_template_at_level(source, source_level, source_pos, warp, *level);
}

}  // namespace aeroptam::image
