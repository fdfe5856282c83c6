#pragma once
// 8x8 patch templates and zero-mean SSD matching at FAST corners (PTAM's PatchFinder::
// MakeTemplateCoarseNoWarp, ZMSSDAtPoint and FindPatchCoarse).
//
// Responsible for: the 8x8 template type, its zero-mean SSD (ZMSSD) against an image at integer
// positions, and the best-corner search inside a circle or over a list of positions. Not
// responsible for: warping templates (patch_warp.hpp), sub-pixel refinement (subpixel.hpp),
// predicting where to search (tracker) or epipolar geometry (mapper).
//
// Template geometry (PTAM): template pixel (c, r), c, r in 0..7, lies at offset (c - 4, r - 4)
// from the feature position, so the patch "at" integer position (x, y) covers image pixels
// x-4..x+3, y-4..y+3.
//
// Score units: ZMSSD = sum over the 64 pixels of ((a - mean a) - (b - mean b))^2, grey levels^2,
// computed exactly in integers (then floored). Invariant to an intensity offset of either patch.
// PTAM accepts a match when the score is below 500 per pixel, i.e. 32000.
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>

#include <opencv2/core.hpp>

#include "aeroptam/image/corners.hpp"

namespace aeroptam::image {

inline constexpr int kPatchSize = 8;
/// Template pixel (kPatchCentre, kPatchCentre) sits on the feature position.
inline constexpr int kPatchCentre = 4;
inline constexpr int kPatchPixels = kPatchSize * kPatchSize;
/// PTAM's maximum accepted ZMSSD for the 8x8 map-point search: 500 per pixel.
inline constexpr int kDefaultMaxZmssd = 500 * kPatchPixels;

/// An 8x8 grey template with its pixel sums. Value type (80 bytes).
struct Template8 {
  /// Row-major: pixels[r * 8 + c] is template pixel (c, r).
  alignas(16) std::array<std::uint8_t, kPatchPixels> pixels{};
  int sum = 0;     ///< sum of pixels
  int sum_sq = 0;  ///< sum of squared pixels

  /// Mean grey level.
  double mean() const { return sum / static_cast<double>(kPatchPixels); }
  /// Sum of squared deviations from the mean (64 x the variance): what a ZMSSD is measured against.
  double energy() const { return sum_sq - static_cast<double>(sum) * sum / kPatchPixels; }
  /// Recomputes sum and sum_sq from pixels (call after editing pixels).
  void update_sums();
  /// Template pixel (c, r).
  std::uint8_t at(int c, int r) const { return pixels[static_cast<std::size_t>(r * kPatchSize + c)]; }
};

/// True if the 8x8 patch at integer position (x, y) lies inside an image of size `size`.
inline bool patch_fits(cv::Size size, int x, int y) {
  return x >= kPatchCentre && y >= kPatchCentre && x + (kPatchSize - kPatchCentre) <= size.width &&
         y + (kPatchSize - kPatchCentre) <= size.height;
}

/// Copies the 8x8 patch at integer position `pos` of a CV_8UC1 level image (PTAM's
/// MakeTemplateCoarseNoWarp). nullopt if the patch does not fit in the image.
std::optional<Template8> make_template_no_warp(const cv::Mat& image, Corner pos);

/// ZMSSD between `t` and the patch of CV_8UC1 `image` at integer position (x, y). The patch must
/// fit (checked).
int zmssd_at(const Template8& t, const cv::Mat& image, int x, int y);

/// A patch match on one level.
struct PatchMatch {
  Corner pos;     ///< level pixels
  int score = 0;  ///< ZMSSD
};

/// Best-scoring position among `positions` (positions whose patch does not fit are skipped).
/// nullopt unless the best score is strictly below `max_score`. No allocation.
std::optional<PatchMatch> search_positions(const Template8& t, const cv::Mat& image, std::span<const Corner> positions,
                                           int max_score = kDefaultMaxZmssd);

/// PTAM's FindPatchCoarse: the best corner of `corners` within `radius` level pixels of `centre`
/// (level pixels), scored by ZMSSD; nullopt unless the best score is strictly below `max_score`.
/// Only the rows of the circle are visited; no allocation.
std::optional<PatchMatch> search_in_circle(const Template8& t, const cv::Mat& image, const LevelCorners& corners,
                                           const Vec2& centre, double radius, int max_score = kDefaultMaxZmssd);

/// The order of search_in_circle's choice: the lower score, on a tie the corner first in (y, x)
/// order (the one a search visits first).
inline bool better_match(const PatchMatch& a, const PatchMatch& b) {
  if (a.score != b.score) return a.score < b.score;
  return a.pos.y != b.pos.y ? a.pos.y < b.pos.y : a.pos.x < b.pos.x;
}

/// Options of best_in_circle.
struct CircleSearchOptions {
  /// Corners within skip_radius of skip_centre are not scored (a circle already searched with the
  /// same template); skip_radius < 0 skips none.
  Vec2 skip_centre = Vec2::Zero();
  double skip_radius = -1.0;
  /// Only scores strictly below this are of interest.
  int bound = std::numeric_limits<int>::max();
};

/// The best corner within `radius` of `centre` scoring below `how.bound` (nullopt: none), ties to
/// the corner first in (y, x) order. search_in_circle is this with no skip and bound max_score.
std::optional<PatchMatch> best_in_circle(const Template8& t, const cv::Mat& image, const LevelCorners& corners,
                                         const Vec2& centre, double radius, const CircleSearchOptions& how = {});

}  // namespace aeroptam::image
