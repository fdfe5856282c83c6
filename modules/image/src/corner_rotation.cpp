#include "aeroptam/image/corner_rotation.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "aeroptam/core/median.hpp"
#include "aeroptam/image/patch.hpp"
#include "aeroptam/image/subpixel.hpp"

namespace aeroptam::image {
namespace {

// The rotation maximising sum w_i cur_i . R prev_i (weighted Kabsch): M's nearest rotation.
SO3 fit_rotation(const std::vector<Vec3>& prev, const std::vector<Vec3>& cur, const std::vector<double>& w) {
  Mat3 M = Mat3::Zero();
  for (size_t i = 0; i < prev.size(); ++i) M += w[i] * cur[i] * prev[i].transpose();
  return SO3::from_matrix(M);
}

}  // namespace

Status CornerRotationConfig::validate() const {
  if (level < 0) return make_error("", "corner_rotation.level", "expected >= 0");
  if (max_corners < 3) return make_error("", "corner_rotation.max_corners", "expected >= 3");
  if (!(radius_px > 0)) return make_error("", "corner_rotation.radius_px", "expected > 0");
  if (max_zmssd <= 0) return make_error("", "corner_rotation.max_zmssd", "expected > 0");
  if (min_inliers < 3) return make_error("", "corner_rotation.min_inliers", "expected >= 3");
  if (iterations < 1) return make_error("", "corner_rotation.iterations", "expected >= 1");
  if (!(min_sigma_px > 0)) return make_error("", "corner_rotation.min_sigma_px", "expected > 0");
  return Status::success();
}

std::optional<CornerRotation> rotation_from_corners(const Camera& camera, const ImagePyramid& prev,
                                                    const FrameCorners& prev_corners, const ImagePyramid& cur,
                                                    const FrameCorners& cur_corners, const SO3& R_guess,
                                                    const CornerRotationConfig& config) {
  AEROPTAM_CHECK(config.validate().ok(), "rotation_from_corners: invalid config");
  const int level = std::min({config.level, prev.num_levels() - 1, cur.num_levels() - 1,
                              prev_corners.num_levels - 1, cur_corners.num_levels - 1});
  if (level < 0) return std::nullopt;
  const cv::Mat& prev_img = prev.level(level);
  const cv::Mat& cur_img = cur.level(level);
  const auto corners = prev_corners.levels[static_cast<size_t>(level)].corners();
  const size_t stride = std::max<size_t>(1, corners.size() / static_cast<size_t>(config.max_corners));

  std::vector<Vec3> b_prev, b_cur;
  std::vector<Corner> near;
  for (size_t k = 0; k < corners.size(); k += stride) {
    const Corner c = corners[k];
    const auto tmpl = make_template_no_warp(prev_img, c);
    if (!tmpl) continue;
    const Vec3 bp = camera.unproject(level_to_zero(Vec2(c.x, c.y), level)).normalized();
    const auto q = camera.project(R_guess * bp);
    if (!q) continue;
    cur_corners.corners_in_circle(level, zero_to_level(*q, level), config.radius_px, near);
    const auto best = search_positions(*tmpl, cur_img, near, config.max_zmssd);
    if (!best) continue;
    const auto refined = refine_subpixel(*tmpl, cur_img, Vec2(best->pos.x, best->pos.y));
    if (!refined) continue;
    b_prev.push_back(bp);
    b_cur.push_back(camera.unproject(level_to_zero(refined->pos, level)).normalized());
  }
  const int n = static_cast<int>(b_prev.size());
  if (n < config.min_inliers) return std::nullopt;

  // Angles in radians; a level-0 pixel is about 1 / fx radians near the centre.
  const double min_sigma = config.min_sigma_px / camera.fx();
  SO3 R = R_guess;
  std::vector<double> w(static_cast<size_t>(n), 1.0), e(static_cast<size_t>(n)), sq;
  double sigma = min_sigma;
  for (int it = 0; it < config.iterations; ++it) {
    sq.clear();
    for (int i = 0; i < n; ++i) {
      e[static_cast<size_t>(i)] = (b_cur[static_cast<size_t>(i)] - R * b_prev[static_cast<size_t>(i)]).norm();
      sq.push_back(e[static_cast<size_t>(i)]);
    }
    sigma = std::max(1.4826 * upper_median(sq), min_sigma);
    const double c = 4.6851 * sigma;
    for (int i = 0; i < n; ++i) {
      const double r = e[static_cast<size_t>(i)] / c;
      w[static_cast<size_t>(i)] = r < 1.0 ? (1 - r * r) * (1 - r * r) : 0.0;
    }
    R = fit_rotation(b_prev, b_cur, w);
  }
  CornerRotation out{R, 0};
  for (int i = 0; i < n; ++i)
    if ((b_cur[static_cast<size_t>(i)] - R * b_prev[static_cast<size_t>(i)]).norm() < 3.0 * sigma) ++out.inliers;
  if (out.inliers < config.min_inliers) return std::nullopt;
  return out;
}

}  // namespace aeroptam::image
