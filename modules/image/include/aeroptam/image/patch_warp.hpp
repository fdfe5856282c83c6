#pragma once
// Affine-warped 8x8 templates from a source keyframe's pyramid (PTAM's PatchFinder::
// CalcSearchLevelAndWarpMatrix and MakeTemplateCoarseCont).
//
// Responsible for: choosing the target pyramid level from the warp determinant and resampling
// the source image (bilinear) into an 8x8 template that should look like the target image at that
// level. Not responsible for: computing the warp from a map point's patch plane and the camera
// poses (tracker / map point code), or caching templates between frames (PTAM regenerates a
// template only when a column of its sampling matrix moved by more than 0.07:
// map::PointSearchCache).
//
// The warp A (2x2) is d(target level-0 pixel) / d(source level-0 pixel) at the point: a small
// source offset ds maps to the target offset A ds.
//
// Level choice: a source patch lives on source level S; one source level-S pixel covers
// det(A) * 4^S target level-0 pixels^2 (the area PTAM's mm2WarpInverse determinant measures).
// Starting at target level 0, PTAM moves up a level (det /= 4) while det > 3 and a higher level
// exists; the warp is rejected when the remaining det is > 3 (too close: patch larger than the
// top level can absorb) or < 0.25 (too far, reflected or degenerate). The kept det lies in
// [0.25, 3], i.e. det / 4^L near 1.
//
// Template sampling: template pixel (c, r) lies at target level-L offset dt = (c - 4, r - 4);
// the source level-S sample position is  p_S + M dt,  M = 2^(L - S) A^-1  (source level-S pixels
// per target level-L pixel). Bilinear interpolation, rounded to the nearest grey level.
#include <optional>

#include "aeroptam/core/types.hpp"
#include "aeroptam/image/patch.hpp"
#include "aeroptam/image/pyramid.hpp"

namespace aeroptam::image {

/// PTAM's determinant bounds for the level choice.
inline constexpr double kMaxWarpDet = 3.0;
inline constexpr double kMinWarpDet = 0.25;

/// The target level to search for a patch of source level `source_level` under warp `warp` (A),
/// for a target pyramid of `target_levels` levels; nullopt when PTAM would skip the point.
std::optional<int> choose_search_level(const Mat2& warp, int source_level = 0, int target_levels = kMaxLevels);

/// A template ready for ZMSSD search on target level `search_level`.
struct WarpedTemplate {
  Template8 patch;
  int search_level = 0;
  /// M: source level-S pixels per target level-L pixel (the sampling matrix used).
  Mat2 source_per_template = Mat2::Identity();
};

/// Builds the warped template of the point at `source_pos` (source level-S pixels) of
/// `source.level(source_level)`. The search level comes from choose_search_level(warp,
/// source_level, target_levels). nullopt if the level choice rejects the warp, A is singular, or
/// any bilinear sample falls outside the source image (PTAM: template bad).
std::optional<WarpedTemplate> make_warped_template(const ImagePyramid& source, int source_level,
                                                   const Vec2& source_pos, const Mat2& warp,
                                                   int target_levels = kMaxLevels);

/// Same with an explicitly chosen target level (no level choice, no determinant bounds).
std::optional<WarpedTemplate> make_warped_template_at_level(const ImagePyramid& source, int source_level,
                                                            const Vec2& source_pos, const Mat2& warp,
                                                            int search_level);

}  // namespace aeroptam::image
