#pragma once
// MOPS: Multi-Scale Oriented Patches (Brown, Szeliski and Winder, CVPR 2005), written from the
// paper for the Lee et al. (2011) baseline.
//
// Responsible for: the smoothed pyramid, multi-scale Harris corners (harmonic-mean strength,
// 3x3 local maxima over a threshold, sub-pixel quadratic fit), orientation from the blurred
// gradient, adaptive non-maximal suppression (ANMS), the 8x8 bias/gain-normalised descriptor
// sampled from a 40x40 window two pyramid levels coarser, the first three Haar coefficients for
// the optional 3D hash index, and matching with the outlier distance constraint.
// Not responsible for: geometry (two_view.hpp), SIFT (sift.hpp), anything about obstacles.
//
// Paper equations, with P_l the level-l image (intensities 0..255, float):
//   P_0 = I, P_{l+1}(x, y) = (P_l * g_sigma_p)(s x, s y)                     (pyramid, s = 2)
//   H_l(x, y) = grad_sigma_d P_l grad_sigma_d P_l^T * g_sigma_i              (Harris matrix)
//   f_HM = det H / tr H = l1 l2 / (l1 + l2)                                  (corner strength)
//   x_m = x - (d2f/dx2)^-1 df/dx                                             (sub-pixel maximum)
//   [cos t, sin t] = u / |u|, u = grad_sigma_o P_l                           (orientation)
//   r_i = min_j |x_i - x_j| over j with f(x_i) < c_robust f(x_j)             (ANMS radius)
//   d = (d' - mean(d')) / std(d')                                            (bias/gain normalisation)
// Coordinates: a level-l point x_l is x_0 = s^l x_l in level-0 pixels (centre of the top-left
// pixel at (0, 0), OpenCV's convention); with the decimation above this is exact.
//
// Our readings of what the paper leaves open (documented here and in MopsConfig):
//   - ANMS runs per pyramid level; the point budget is split across levels in proportion to
//     each level's usable area (a geometric 1, 1/4, 1/16, ... for s = 2), a level's unused share
//     going to the others. One joint ANMS would keep one scale per image location and lose the
//     scale overlap that matching across a forward motion needs.
//   - A corner is kept only where its descriptor window, rotated to any angle, fits in the
//     coarser sampling level (so about 29 level pixels from the border at the defaults).
//   - The match error e is the squared Euclidean distance (SSE) between normalised descriptors;
//     the outlier distance e_outlier is the mean 2-NN error over all query features of the pair.
//   - Haar index: c1..c3 = left-right, top-bottom and diagonal mean differences of the
//     normalised 8x8 patch (the first three non-zero Haar coefficients up to a constant); bins
//     of haar_bin_width overlapping by half; a query is compared only with the train features
//     that share its most central bin in all three dimensions.
//
// Thread: everything here is a pure function of its inputs (const methods, no shared state);
// safe to call from any thread. Deterministic: no random numbers, ties broken by index.
#include <array>
#include <span>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "aeroptam/core/result.hpp"
#include "aeroptam/core/types.hpp"

namespace aeroptam::lee {

/// MOPS detector and descriptor settings; defaults are the paper's values.
struct MopsConfig {
  /// Detection levels (the pyramid holds levels + descriptor_level_offset levels). Levels whose
  /// usable area (inside the descriptor border) is empty are skipped.
  int levels = 4;
  /// Pyramid subsampling ratio s (paper: 2).
  double pyramid_ratio = 2.0;
  /// Pyramid smoothing before subsampling, level pixels (paper: 1.0).
  double sigma_p = 1.0;
  /// Derivative scale of the Harris matrix, level pixels (paper: 1.0).
  double sigma_d = 1.0;
  /// Integration scale of the Harris matrix, level pixels (paper: 1.5).
  double sigma_i = 1.5;
  /// Minimum corner strength f_HM, (grey levels / pixel)^2 with 0..255 intensities (paper: 10).
  double threshold = 10.0;
  /// Fit a 2D quadratic to f_HM around each maximum (paper: yes).
  bool subpixel = true;
  /// Scale of the blurred gradient giving the orientation, level pixels (paper: 4.5).
  double sigma_o = 4.5;
  /// Points kept by ANMS per image, all levels together (paper: 500).
  int num_points = 500;
  /// ANMS robustness: a point is suppressed by a neighbour with f_i < c_robust f_j (paper: 0.9).
  double c_robust = 0.9;
  /// The strongest candidates of a level that enter ANMS (bounds its O(n^2) cost; not in the
  /// paper, which states no candidate count).
  int max_candidates_per_level = 4000;
  /// Descriptor window side, level pixels (paper: 40), and samples per side (paper: 8): the
  /// sample spacing is window / samples = 5 level pixels.
  double descriptor_window = 40.0;
  /// Fixed at 8 (the descriptor has 64 values); a field so that the meaning is explicit.
  int descriptor_samples = 8;
  /// The descriptor is sampled from level l + this (paper: 2, i.e. prefiltered: at s = 2 the
  /// 5-pixel spacing becomes 1.25 pixels of the sampling level, about once per pixel).
  int descriptor_level_offset = 2;
  /// Patches whose standard deviation is below this (grey levels) cannot be gain-normalised and
  /// are dropped.
  double min_patch_stddev = 1e-3;

  /// Error naming the first bad field ("lee.mops.<field>: expected ..."), or success.
  Status validate() const;
};

/// MOPS matching settings.
struct MopsMatchConfig {
  /// Outlier distance constraint: accept the 1-NN when e_1NN < outlier_ratio x e_outlier, with
  /// e_outlier the mean 2-NN error of all queries (paper: 0.65).
  double outlier_ratio = 0.65;
  /// Restrict each query's candidates with the Haar wavelet hash (paper: optional).
  bool haar_index = false;
  /// Bin width of the Haar hash, in units of the normalised patch (unit variance). Bins overlap
  /// by half. 0.25 gives about 10 bins over the typical range of c1..c3 (the paper uses 10).
  double haar_bin_width = 0.25;
  Status validate() const;
};

/// A float pyramid, level 0 the input (0..255). levels[l] is s^l times smaller.
struct MopsPyramid {
  std::vector<cv::Mat> levels;  ///< CV_32FC1
  double ratio = 2.0;
};

/// One MOPS feature.
struct MopsFeature {
  Vec2 uv = Vec2::Zero();        ///< level-0 pixels (sub-pixel)
  Vec2 uv_level = Vec2::Zero();  ///< pixels of its own level
  int level = 0;
  double strength = 0.0;         ///< f_HM at the (integer) maximum, (grey levels / px)^2
  double orientation = 0.0;      ///< atan2(u_y, u_x) of the blurred gradient, radians (image frame, y down)
  double anms_radius = 0.0;      ///< suppression radius, level pixels (+inf for a level's strongest)
  std::array<float, 3> haar{};   ///< c1, c2, c3 of the normalised patch (set by describe)
};

/// What detect() gives: the pyramid (needed by describe) and the features after ANMS, ordered by
/// level, then by decreasing suppression radius.
struct MopsDetection {
  MopsPyramid pyramid;
  std::vector<MopsFeature> features;
  /// Harris maxima above threshold inside the border, per level, before ANMS (for reports).
  std::vector<int> candidates_per_level;
};

/// Features that got a descriptor (row i of descriptors belongs to features[i]).
struct MopsFeatures {
  std::vector<MopsFeature> features;
  cv::Mat descriptors;  ///< N x 64, CV_32FC1, each row zero mean and unit variance
};

/// Harris candidate of one level: position (level pixels) and strength.
struct HarrisCorner {
  Vec2 uv = Vec2::Zero();
  double strength = 0.0;
};

/// Builds levels (count) of the pyramid of an 8-bit or float grey image (P_{l+1} = decimated
/// P_l * g_sigma_p). Stops early when a level would be smaller than 8 pixels.
MopsPyramid build_mops_pyramid(const cv::Mat& grey, double ratio, double sigma_p, int count);

/// The harmonic-mean corner strength f_HM of one level (CV_32FC1, same size; 0 where tr H = 0).
cv::Mat harris_strength(const cv::Mat& level, double sigma_d, double sigma_i);

/// 3x3 local maxima of f_HM above threshold, at least `border` pixels from the edges (and at
/// least 1), sub-pixel when asked; raster order. Plateaus keep their first pixel in raster order.
std::vector<HarrisCorner> harris_maxima(const cv::Mat& strength, double threshold, double border, bool subpixel);

/// Adaptive non-maximal suppression: indices of the `count` points (all when fewer) with the
/// largest suppression radius r_i = min |x_i - x_j| over j with strength_i < c_robust strength_j
/// (+inf when there is none), in order of decreasing radius (ties: stronger first, then lower
/// index). radius, when given, receives every point's radius (input order). O(n^2 / 2).
std::vector<int> anms(std::span<const Vec2> uv, std::span<const double> strength, int count, double c_robust,
                      std::vector<double>* radius = nullptr);

/// Haar index coefficients (c1, c2, c3) of a normalised 8x8 patch (row-major, 64 values).
std::array<float, 3> haar_coefficients(const float* patch64);

/// The MOPS detector/descriptor with a fixed, valid config.
class Mops {
 public:
  /// config must be valid (validate() first; an invalid config here is a bug).
  explicit Mops(MopsConfig config = {});
  const MopsConfig& config() const { return config_; }

  /// Pyramid, Harris maxima, orientation and ANMS for one 8-bit (or float 0..255) grey image.
  MopsDetection detect(const cv::Mat& grey) const;
  /// Descriptors of detected features (features whose patch is flat are dropped).
  MopsFeatures describe(const MopsDetection& detection) const;
  /// One descriptor at a level-`level` position and orientation (radians): 64 floats into out,
  /// and the Haar coefficients. False when the window leaves the sampling level or the patch is
  /// flat (out is then unspecified).
  bool describe_at(const MopsPyramid& pyramid, int level, const Vec2& uv_level, double orientation, float* out,
                   std::array<float, 3>* haar = nullptr) const;
  /// Orientation (radians) of the sigma_o-blurred gradient at a level-`level` position.
  double orientation_at(const cv::Mat& blurred_level, const Vec2& uv_level) const;
  /// Distance from the border (level pixels) below which a level-`level` corner cannot be
  /// described: the rotated window's half-diagonal plus the bilinear margin.
  double descriptor_border() const;

 private:
  MopsConfig config_;
};

/// Matches query features to train features: 1-NN by squared error (brute force, or within the
/// Haar hash bins), kept when e_1NN < outlier_ratio x mean 2-NN error of the queries. DMatch
/// queryIdx/trainIdx index the features; distance is the SSE. Ordered by query index.
std::vector<cv::DMatch> match_mops(const MopsFeatures& query, const MopsFeatures& train,
                                   const MopsMatchConfig& config = {});

}  // namespace aeroptam::lee
