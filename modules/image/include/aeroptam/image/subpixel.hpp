#pragma once
// Sub-pixel refinement of a patch match by inverse-compositional alignment (PTAM's PatchFinder::
// MakeSubPixTemplate / IterateSubPix / IterateSubPixToConvergence).
//
// Responsible for: refining an integer (or coarse) match position of an 8x8 template on one level
// image to sub-pixel accuracy, translation only, with an intensity bias. Not responsible for:
// finding the coarse match (patch.hpp) or converting to level 0 (pyramid.hpp level_to_zero).
//
// Model: I(x + p) = T(x) + b over the inner 6x6 template pixels (template pixel (c, r) at offset
// (c - 4, r - 4)), I sampled bilinearly. Inverse compositional Gauss-Newton (Baker & Matthews):
// J = [dT/dx, dT/dy, 1] from central differences of the template, H = J^T J fixed; each
// iteration with residual e = I(x + p) - T(x) - b solves [dp; db] = H^-1 J^T e and updates
// p <- p - dp (inverse composition of a translation), b <- b + db. Converged when |dp| <
// convergence_px (PTAM: 0.03 level pixels). PTAM starts with b = 0; so do we (the bias column
// makes dp independent of the starting bias anyway).
#include <array>
#include <optional>

#include <opencv2/core.hpp>

#include "aeroptam/core/result.hpp"
#include "aeroptam/core/types.hpp"
#include "aeroptam/image/patch.hpp"

namespace aeroptam::image {

/// Settings of the sub-pixel iteration.
struct SubPixConfig {
  /// Iteration cap (PTAM: 10 for the fine stage, 8 for the coarse stage). >= 1.
  int max_iterations = 10;
  /// Converged when the position update is below this, level pixels (PTAM: 0.03). > 0.
  double convergence_px = 0.03;
  /// Diverged when the position moves further than this from the start, level pixels. > 0.
  double max_shift_px = 3.0;

  /// Names the first bad field, or success.
  Status validate() const;
  friend bool operator==(const SubPixConfig&, const SubPixConfig&) = default;
};

struct SubPixResult {
  Vec2 pos = Vec2::Zero();  ///< refined position, level pixels
  double bias = 0.0;        ///< image minus template intensity offset, grey levels
  int iterations = 0;       ///< iterations done (the converging one included)
};

/// How a refinement ended.
enum class SubPixStatus {
  kConverged,     ///< the update fell below convergence_px
  kNotConverged,  ///< max_iterations used up while staying within max_shift_px
  kDiverged,      ///< moved further than max_shift_px from the start
  kFlat,          ///< the template has no usable gradient in both directions
  kLeftImage,     ///< the patch left the image
};

struct SubPixOutcome {
  SubPixStatus status = SubPixStatus::kFlat;
  /// The refined position when converged; the last iterate when not converged; the start otherwise.
  SubPixResult result;
};

/// What a refinement needs of its template, computed once per template: the 6x6 inner pixels,
/// their central-difference gradients and the inverse Gauss-Newton Hessian (position and
/// intensity offset). Value type (about 500 bytes).
struct SubPixTemplate {
  std::array<float, 36> gx{};
  std::array<float, 36> gy{};
  std::array<float, 36> value{};
  Mat3 h_inv = Mat3::Zero();
  bool flat = true;  ///< no usable gradient in both directions: every refinement is kFlat
};
SubPixTemplate prepare_subpixel(const Template8& t);

/// refine_subpixel with the reason of a failure and the last iterate (the tracker can tell matches
/// that ran away, mostly wrong ones, from those that merely did not converge).
SubPixOutcome refine_subpixel_outcome(const Template8& t, const cv::Mat& image, const Vec2& start,
                                      const SubPixConfig& config = {});
/// Same with the template prepared (the same result as with the template it was prepared from).
SubPixOutcome refine_subpixel_outcome(const SubPixTemplate& t, const cv::Mat& image, const Vec2& start,
                                      const SubPixConfig& config = {});

/// Refines `start` (level pixels) of template `t` on CV_8UC1 `image`. nullopt when the template
/// has no usable gradient (singular H), the patch leaves the image, the position moves more than
/// max_shift_px, or it does not converge within max_iterations (PTAM counts all of these as "not
/// found"). `config` must be valid (checked).
std::optional<SubPixResult> refine_subpixel(const Template8& t, const cv::Mat& image, const Vec2& start,
                                            const SubPixConfig& config = {});

}  // namespace aeroptam::image
