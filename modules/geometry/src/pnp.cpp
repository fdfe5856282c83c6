#include "aeroptam/geometry/pnp.hpp"

#include <cmath>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/geometry/bundle_adjustment.hpp"
#include "common.hpp"

namespace aeroptam {
namespace {

constexpr double kMinBearingZ = 0.1;

}  // namespace

Status PnPConfig::validate() const {
  if (ransac_iterations < 1)
    return make_error("", "pnp.ransac_iterations", "expected >= 1, got " + std::to_string(ransac_iterations));
  if (!(confidence > 0 && confidence < 1))
    return make_error("", "pnp.confidence", "expected 0 < value < 1, got " + fmt_double(confidence));
  if (!(threshold_px > 0) || !std::isfinite(threshold_px))
    return make_error("", "pnp.threshold_px", "expected a finite value > 0 pixels, got " + fmt_double(threshold_px));
  if (min_inliers < 4) return make_error("", "pnp.min_inliers", "expected >= 4, got " + std::to_string(min_inliers));
  if (refine_iterations < 0)
    return make_error("", "pnp.refine_iterations", "expected >= 0, got " + std::to_string(refine_iterations));
  return {};
}

Result<PnPResult> solve_pnp_ransac(const std::vector<Vec3>& p_w, const std::vector<Vec3>& bearings,
                                   double focal_px, const PnPConfig& config) {
  if (Status s = config.validate(); !s) return s.error();
  if (p_w.size() != bearings.size())
    return make_error("", "solve_pnp_ransac.bearings", "expected one bearing per point (" + std::to_string(p_w.size()) +
                                                           "), got " + std::to_string(bearings.size()));
  if (!(focal_px > 0) || !std::isfinite(focal_px))
    return make_error("", "solve_pnp_ransac.focal_px", "expected a finite focal length > 0 pixels, got " + fmt_double(focal_px));

  // Usable matches as normalised coordinates (identity K).
  std::vector<int> index;
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  std::vector<Vec2> normalised(p_w.size(), Vec2::Zero());
  for (size_t i = 0; i < p_w.size(); ++i) {
    const Vec3& b = bearings[i];
    if (!p_w[i].allFinite() || !b.allFinite() || !(b.norm() > 0)) continue;
    const Vec3 u = b.normalized();
    if (!(u.z() > kMinBearingZ)) continue;
    normalised[i] = u.head<2>() / u.z();
    index.push_back(static_cast<int>(i));
    object.emplace_back(p_w[i].x(), p_w[i].y(), p_w[i].z());
    image.emplace_back(normalised[i].x(), normalised[i].y());
  }
  const int needed = std::max(config.min_inliers, 5);
  if (static_cast<int>(index.size()) < needed)
    return make_error("", "solve_pnp_ransac", "too few usable matches: " + std::to_string(index.size()) + " of " +
                                                  std::to_string(p_w.size()) + " (need " + std::to_string(needed) + ")");

  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat rvec, tvec;
  std::vector<int> ransac_inliers;
  const double threshold_n = config.threshold_px / focal_px;
  const bool found = cv::solvePnPRansac(object, image, K, cv::noArray(), rvec, tvec, false, config.ransac_iterations,
                                        static_cast<float>(threshold_n), config.confidence, ransac_inliers,
                                        cv::SOLVEPNP_ITERATIVE);
  if (!found || rvec.empty() || tvec.empty())
    return make_error("", "solve_pnp_ransac", "RANSAC found no pose consistent with " + std::to_string(needed) +
                                                  " matches at " + fmt_double(config.threshold_px) + " px");
  cv::Mat R_cv;
  cv::Rodrigues(rvec, R_cv);
  Mat3 R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = R_cv.at<double>(r, c);
  SE3 T_c_w(SO3::from_matrix(R), Vec3(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));

  // A virtual pinhole camera with focal_px turns normalised errors into pixels.
  const auto virtual_camera = Camera::create(2, 2, PinholeParams{focal_px, focal_px, 0.0, 0.0});
  AEROPTAM_CHECK(virtual_camera.ok(), "virtual pinhole camera must be valid for a positive focal length");
  const auto gate = [&](const SE3& T, std::vector<bool>& inl, double& sum2) {
    inl.assign(p_w.size(), false);
    sum2 = 0.0;
    int n = 0;
    for (int i : index) {
      const Vec3 p_c = T * p_w[static_cast<size_t>(i)];
      if (!(p_c.z() > Camera::kMinDepth)) continue;
      const double e = focal_px * (p_c.head<2>() / p_c.z() - normalised[static_cast<size_t>(i)]).norm();
      if (e <= config.threshold_px) {
        inl[static_cast<size_t>(i)] = true;
        sum2 += e * e;
        ++n;
      }
    }
    return n;
  };

  PnPResult result;
  double sum2 = 0.0;
  result.num_inliers = gate(T_c_w, result.inliers, sum2);
  if (config.refine && result.num_inliers >= 4) {
    std::vector<Vec3> pts;
    std::vector<Vec2> uv;
    for (size_t i = 0; i < p_w.size(); ++i) {
      if (!result.inliers[i]) continue;
      pts.push_back(p_w[i]);
      uv.push_back(focal_px * normalised[i]);
    }
    BAConfig ba;
    ba.max_iterations = config.refine_iterations;
    ba.loss = RobustLoss::kTukey;
    const auto refined = refine_pose(*virtual_camera, T_c_w, pts, uv, {}, ba);
    if (refined.ok() && refined->report.usable) {
      std::vector<bool> inl;
      double s2 = 0.0;
      const int n = gate(refined->T_c_w, inl, s2);
      if (n >= result.num_inliers) {  // keep the refinement only if it does not lose support
        T_c_w = refined->T_c_w;
        result.inliers = std::move(inl);
        result.num_inliers = n;
        sum2 = s2;
      }
    }
  }
  if (result.num_inliers < config.min_inliers)
    return make_error("", "solve_pnp_ransac", "too few inliers: " + std::to_string(result.num_inliers) + " < min_inliers " +
                                                  std::to_string(config.min_inliers));
  result.T_c_w = T_c_w;
  result.rms_px = std::sqrt(sum2 / result.num_inliers);
  return result;
}

}  // namespace aeroptam
