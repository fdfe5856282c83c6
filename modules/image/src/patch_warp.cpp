#include "aeroptam/image/patch_warp.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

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
  // Source position of template pixel (c, r).
  auto sample = [&](int c, int r) {
    const double dr = r - kPatchCentre;
    const double dc = c - kPatchCentre;
    return std::pair{source_pos.x() + m(0, 0) * dc + m(0, 1) * dr, source_pos.y() + m(1, 0) * dc + m(1, 1) * dr};
  };
  // The sample positions are affine in (c, r): the extremes are at the patch's four corners, so
  // the patch is inside the image iff those four are (NaN fails the test too).
  for (const int r : {0, kPatchSize - 1}) {
    for (const int c : {0, kPatchSize - 1}) {
      const auto [sx, sy] = sample(c, r);
      if (!(sx >= 0.0 && sy >= 0.0 && sx <= max_x && sy <= max_y)) return std::nullopt;
    }
  }
  // Row by row in separate passes over the 8 columns (positions, cells, then the bilinear mix),
  // so that the compiler can vectorise all but the pixel loads; every value is computed by the
  // same operations in the same order as one pixel at a time.
  for (int r = 0; r < kPatchSize; ++r) {
    double fx[kPatchSize], fy[kPatchSize];
    int x0[kPatchSize], y0[kPatchSize];
    for (int c = 0; c < kPatchSize; ++c) {
      const auto [sx, sy] = sample(c, r);
      // Bilinear; at the last row/column the weight of the missing neighbour is zero.
      x0[c] = std::min(static_cast<int>(sx), im.cols - 2);
      y0[c] = std::min(static_cast<int>(sy), im.rows - 2);
      fx[c] = sx - x0[c];
      fy[c] = sy - y0[c];
    }
    double p00[kPatchSize], p10[kPatchSize], p01[kPatchSize], p11[kPatchSize];
    for (int c = 0; c < kPatchSize; ++c) {
      const std::uint8_t* p = data + static_cast<std::size_t>(y0[c]) * stride + x0[c];
      p00[c] = p[0];
      p10[c] = p[1];
      p01[c] = p[stride];
      p11[c] = p[stride + 1];
    }
    for (int c = 0; c < kPatchSize; ++c) {
      const double v = (1.0 - fy[c]) * ((1.0 - fx[c]) * p00[c] + fx[c] * p10[c]) +
                       fy[c] * ((1.0 - fx[c]) * p01[c] + fx[c] * p11[c]);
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
