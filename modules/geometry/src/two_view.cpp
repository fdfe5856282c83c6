#include "aeroptam/geometry/two_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <Eigen/LU>

#include <ceres/autodiff_cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <ceres/sphere_manifold.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "aeroptam/geometry/triangulate.hpp"
#include "common.hpp"

namespace aeroptam {
namespace {

/// Bearings closer than this to the image plane (z component of the unit bearing) cannot be
/// written as normalised coordinates with useful precision (about 84 degrees off axis).
constexpr double kMinBearingZ = 0.1;
/// Refine / re-select rounds of the chosen motion (stops earlier when the inlier set is stable).
constexpr int kRefineRounds = 3;

struct Match {
  Vec3 b0, b1;  // unit bearings
  Vec2 x0, x1;  // normalised coordinates
};

Mat3 to_eigen3(const cv::Mat& m) {
  Mat3 out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = m.at<double>(r, c);
  return out;
}

Vec3 hom(const Vec2& x) { return {x.x(), x.y(), 1.0}; }

/// Squared distance from x to the image of X (normalised plane); infinite when X.z ~ 0.
double transfer_error2(const Vec3& X, const Vec2& x) {
  if (!(std::abs(X.z()) > 1e-12)) return std::numeric_limits<double>::infinity();
  return (X.head<2>() / X.z() - x).squaredNorm();
}

/// ORB-SLAM's homography score: symmetric transfer error, each direction gated at
/// homography_chi2 and scored score_chi2 - chi2. `inlier` marks matches passing both gates.
double score_homography(const Mat3& H, const std::vector<Match>& m, double inv_sigma2, const TwoViewConfig& cfg,
                        std::vector<char>& inlier) {
  inlier.assign(m.size(), 0);
  const Eigen::FullPivLU<Mat3> lu(H);
  if (!lu.isInvertible()) return 0.0;
  const Mat3 H_inv = lu.inverse();
  double score = 0.0;
  for (size_t i = 0; i < m.size(); ++i) {
    bool in = true;
    const double chi1 = transfer_error2(H * hom(m[i].x0), m[i].x1) * inv_sigma2;
    if (chi1 > cfg.homography_chi2) in = false; else score += cfg.score_chi2 - chi1;
    const double chi0 = transfer_error2(H_inv * hom(m[i].x1), m[i].x0) * inv_sigma2;
    if (chi0 > cfg.homography_chi2) in = false; else score += cfg.score_chi2 - chi0;
    inlier[i] = in;
  }
  return score;
}

/// ORB-SLAM's fundamental-matrix score on the essential matrix: squared distance to the epipolar
/// line in each image, gated at epipolar_chi2 and scored score_chi2 - chi2.
double score_essential(const Mat3& E, const std::vector<Match>& m, double inv_sigma2, const TwoViewConfig& cfg,
                       std::vector<char>& inlier) {
  inlier.assign(m.size(), 0);
  double score = 0.0;
  for (size_t i = 0; i < m.size(); ++i) {
    const Vec3 X0 = hom(m[i].x0), X1 = hom(m[i].x1);
    const Vec3 l1 = E * X0;              // epipolar line of x0 in image 1
    const Vec3 l0 = E.transpose() * X1;  // epipolar line of x1 in image 0
    const double num = X1.dot(l1);
    const double n1 = l1.head<2>().squaredNorm(), n0 = l0.head<2>().squaredNorm();
    bool in = n1 > 0 && n0 > 0;
    if (in) {
      const double chi1 = num * num / n1 * inv_sigma2;
      if (chi1 > cfg.epipolar_chi2) in = false; else score += cfg.score_chi2 - chi1;
      const double chi0 = num * num / n0 * inv_sigma2;
      if (chi0 > cfg.epipolar_chi2) in = false; else score += cfg.score_chi2 - chi0;
    }
    inlier[i] = in;
  }
  return score;
}

/// Outcome of testing one candidate motion against the matches.
struct MotionCheck {
  SE3 T_1_0;
  int good = 0;          // consistent with the motion (see check_motion)
  int triangulated = 0;  // good and with parallax >= min_point_parallax_deg
  double median_parallax_deg = 0.0;
  std::vector<char> good_flag, tri_flag;
  std::vector<Vec3> points_0;
};

/// A match is good for T_1_0 when
///  - its parallax >= min_point_parallax_deg: the DLT point is in front of both cameras and
///    reprojects within homography_chi2 sigma^2 in both images (ORB-SLAM's CheckRT);
///  - its parallax is lower (the depth is noise): its distance to the epipolar lines is within
///    epipolar_chi2 in both images (no cheirality test).
/// Only matches with consider[i] are tested (all when consider is null).
MotionCheck check_motion(const SE3& T_1_0, const std::vector<Match>& m, const std::vector<char>* consider,
                         double sigma_n, const TwoViewConfig& cfg) {
  MotionCheck out;
  out.T_1_0 = T_1_0;
  out.good_flag.assign(m.size(), 0);
  out.tri_flag.assign(m.size(), 0);
  out.points_0.assign(m.size(), Vec3::Zero());
  const double inv_sigma2 = 1.0 / (sigma_n * sigma_n);
  const SO3 R_0_1 = T_1_0.so3().inverse();
  const Mat3 E = hat(T_1_0.translation()) * T_1_0.rotation();
  const SE3 identity;
  std::vector<double> parallax;
  parallax.reserve(m.size());
  for (size_t i = 0; i < m.size(); ++i) {
    if (consider && !(*consider)[i]) continue;
    const double angle = ray_angle_deg(m[i].b0, R_0_1 * m[i].b1);
    bool good = false;
    if (angle >= cfg.min_point_parallax_deg) {
      TriangulationInfo info;
      triangulate(identity, T_1_0, m[i].b0, m[i].b1, {}, &info);
      if (info.status == TriangulationStatus::kOk) {
        const Vec3& p0 = info.p_w;
        const Vec3 p1 = T_1_0 * p0;
        const double chi0 = transfer_error2(p0, m[i].x0) * inv_sigma2;
        const double chi1 = transfer_error2(p1, m[i].x1) * inv_sigma2;
        if (chi0 <= cfg.homography_chi2 && chi1 <= cfg.homography_chi2) {
          good = true;
          out.tri_flag[i] = 1;
          out.points_0[i] = p0;
          ++out.triangulated;
        }
      }
    } else {
      const Vec3 X0 = hom(m[i].x0), X1 = hom(m[i].x1);
      const Vec3 l1 = E * X0, l0 = E.transpose() * X1;
      const double num = X1.dot(l1);
      const double n1 = l1.head<2>().squaredNorm(), n0 = l0.head<2>().squaredNorm();
      // A (numerically) zero line means no translation: the rays agree by the rotation alone.
      const double chi1 = n1 > 1e-24 ? num * num / n1 * inv_sigma2 : 0.0;
      const double chi0 = n0 > 1e-24 ? num * num / n0 * inv_sigma2 : 0.0;
      good = chi0 <= cfg.epipolar_chi2 && chi1 <= cfg.epipolar_chi2;
    }
    if (good) {
      out.good_flag[i] = 1;
      ++out.good;
      parallax.push_back(angle);
    }
  }
  if (!parallax.empty()) {
    const auto mid = parallax.begin() + static_cast<std::ptrdiff_t>(parallax.size() / 2);
    std::nth_element(parallax.begin(), mid, parallax.end());
    out.median_parallax_deg = *mid;
  }
  return out;
}

/// Sampson error of x1^T [t]x R x0 = 0, whitened (first-order geometric error in both images,
/// Hartley & Zisserman eq. 11.9): r = x1^T E x0 / sqrt((E x0)_1^2 + (E x0)_2^2 + (E^T x1)_1^2 +
/// (E^T x1)_2^2) / sigma_n. Parameters: quaternion (x, y, z, w) of R_1_0 and the unit t_1_0.
struct SampsonError {
  Vec2 x0, x1;
  double inv_sigma;
  template <class T>
  bool operator()(const T* q, const T* t, T* r) const {
    const Eigen::Map<const Eigen::Quaternion<T>> Q(q);
    const Eigen::Matrix<T, 3, 3> R = Q.toRotationMatrix();
    Eigen::Matrix<T, 3, 3> tx;
    tx << T(0), -t[2], t[1], t[2], T(0), -t[0], -t[1], t[0], T(0);
    const Eigen::Matrix<T, 3, 3> E = tx * R;
    const Eigen::Matrix<T, 3, 1> X0(T(x0.x()), T(x0.y()), T(1.0));
    const Eigen::Matrix<T, 3, 1> X1(T(x1.x()), T(x1.y()), T(1.0));
    const Eigen::Matrix<T, 3, 1> l1 = E * X0;
    const Eigen::Matrix<T, 3, 1> l0 = E.transpose() * X1;
    const T e = X1.dot(l1);
    const T d = l1(0) * l1(0) + l1(1) * l1(1) + l0(0) * l0(0) + l0(1) * l0(1);
    if (!(d > T(0))) return false;
    r[0] = e / sqrt(d) * T(inv_sigma);
    return true;
  }
};

SE3 refine_sampson(const SE3& T_1_0, const std::vector<Match>& m, const std::vector<char>& use, double sigma_n,
                   const TwoViewConfig& cfg) {
  const Eigen::Quaterniond q0 = T_1_0.so3().quaternion();
  double q[4] = {q0.x(), q0.y(), q0.z(), q0.w()};
  const Vec3 t0 = T_1_0.translation().normalized();
  double t[3] = {t0.x(), t0.y(), t0.z()};
  ceres::Problem problem;
  int n = 0;
  for (size_t i = 0; i < m.size(); ++i) {
    if (!use[i]) continue;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<SampsonError, 1, 4, 3>(
                                 new SampsonError{m[i].x0, m[i].x1, 1.0 / sigma_n}),
                             new ceres::HuberLoss(std::sqrt(cfg.epipolar_chi2)), q, t);
    ++n;
  }
  if (n < 5) return T_1_0;
  problem.SetManifold(q, new ceres::EigenQuaternionManifold);
  problem.SetManifold(t, new ceres::SphereManifold<3>);
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = cfg.refine_iterations;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (!summary.IsSolutionUsable()) return T_1_0;
  const Vec3 t1 = Vec3(t[0], t[1], t[2]).normalized();
  if (!t1.allFinite()) return T_1_0;
  return SE3(SO3(Eigen::Quaterniond(q[3], q[0], q[1], q[2])), t1);
}

Error refuse(const std::string& what) { return make_error("", "initialise_two_view", what); }

std::string fmt_deg(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3g", v);
  return buf;
}

}  // namespace

const char* to_string(TwoViewModel model) {
  return model == TwoViewModel::kHomography ? "homography" : "essential";
}

Status TwoViewConfig::validate() const {
  const auto positive = [](double v) { return v > 0 && std::isfinite(v); };
  if (ransac_iterations < 1)
    return make_error("", "two_view.ransac_iterations", "expected >= 1, got " + std::to_string(ransac_iterations));
  if (!(ransac_confidence > 0 && ransac_confidence < 1))
    return make_error("", "two_view.ransac_confidence", "expected 0 < value < 1, got " + fmt_double(ransac_confidence));
  if (!positive(sigma_px)) return make_error("", "two_view.sigma_px", "expected a finite value > 0 pixels, got " + fmt_double(sigma_px));
  if (!positive(homography_chi2)) return make_error("", "two_view.homography_chi2", "expected a finite value > 0, got " + fmt_double(homography_chi2));
  if (!positive(epipolar_chi2)) return make_error("", "two_view.epipolar_chi2", "expected a finite value > 0, got " + fmt_double(epipolar_chi2));
  if (!positive(score_chi2)) return make_error("", "two_view.score_chi2", "expected a finite value > 0, got " + fmt_double(score_chi2));
  if (!(homography_ratio > 0 && homography_ratio < 1))
    return make_error("", "two_view.homography_ratio", "expected 0 < value < 1, got " + fmt_double(homography_ratio));
  if (!(min_parallax_deg >= 0 && min_parallax_deg < 90))
    return make_error("", "two_view.min_parallax_deg", "expected 0 <= value < 90 degrees, got " + fmt_double(min_parallax_deg));
  if (!(min_point_parallax_deg >= 0 && min_point_parallax_deg < 90))
    return make_error("", "two_view.min_point_parallax_deg", "expected 0 <= value < 90 degrees, got " + fmt_double(min_point_parallax_deg));
  if (min_inliers < 8) return make_error("", "two_view.min_inliers", "expected >= 8, got " + std::to_string(min_inliers));
  if (!(min_good_fraction >= 0 && min_good_fraction <= 1))
    return make_error("", "two_view.min_good_fraction", "expected 0..1, got " + fmt_double(min_good_fraction));
  if (!(ambiguity_ratio > 0 && ambiguity_ratio <= 1))
    return make_error("", "two_view.ambiguity_ratio", "expected 0 < value <= 1, got " + fmt_double(ambiguity_ratio));
  if (refine_iterations < 0)
    return make_error("", "two_view.refine_iterations", "expected >= 0, got " + std::to_string(refine_iterations));
  return {};
}

Result<TwoViewResult> initialise_two_view(const std::vector<Vec3>& bearings0, const std::vector<Vec3>& bearings1,
                                          double focal_px, const TwoViewConfig& config) {
  if (Status s = config.validate(); !s) return s.error();
  if (bearings0.size() != bearings1.size())
    return make_error("", "initialise_two_view.bearings1", "expected one bearing per match (" +
                                                               std::to_string(bearings0.size()) + "), got " +
                                                               std::to_string(bearings1.size()));
  if (!(focal_px > 0) || !std::isfinite(focal_px))
    return make_error("", "initialise_two_view.focal_px", "expected a finite focal length > 0 pixels, got " + fmt_double(focal_px));

  // Usable matches, as normalised coordinates.
  std::vector<Match> m;
  std::vector<int> index;  // match -> input index
  m.reserve(bearings0.size());
  for (size_t i = 0; i < bearings0.size(); ++i) {
    const Vec3& a = bearings0[i];
    const Vec3& b = bearings1[i];
    if (!a.allFinite() || !b.allFinite() || !(a.norm() > 0) || !(b.norm() > 0)) continue;
    const Vec3 ua = a.normalized(), ub = b.normalized();
    if (!(ua.z() > kMinBearingZ) || !(ub.z() > kMinBearingZ)) continue;
    m.push_back({ua, ub, ua.head<2>() / ua.z(), ub.head<2>() / ub.z()});
    index.push_back(static_cast<int>(i));
  }
  const int n = static_cast<int>(m.size());
  if (n < config.min_inliers)
    return refuse("too few matches: " + std::to_string(n) + " usable of " + std::to_string(bearings0.size()) +
                  " < two_view.min_inliers " + std::to_string(config.min_inliers));

  const double sigma_n = config.sigma_px / focal_px;
  const double inv_sigma2 = 1.0 / (sigma_n * sigma_n);
  std::vector<cv::Point2d> pts0(m.size()), pts1(m.size());
  for (size_t i = 0; i < m.size(); ++i) {
    pts0[i] = {m[i].x0.x(), m[i].x0.y()};
    pts1[i] = {m[i].x1.x(), m[i].x1.y()};
  }

  // Both models by RANSAC (OpenCV), then ORB-SLAM's scores on all matches.
  std::vector<char> inlier_h, inlier_e;
  double score_h = 0.0, score_e = 0.0;
  Mat3 H = Mat3::Zero(), E = Mat3::Zero();
  const cv::Mat H_cv = cv::findHomography(pts0, pts1, cv::RANSAC, std::sqrt(config.homography_chi2) * sigma_n,
                                          cv::noArray(), config.ransac_iterations, config.ransac_confidence);
  if (H_cv.rows == 3 && H_cv.cols == 3) {
    H = to_eigen3(H_cv);
    score_h = score_homography(H, m, inv_sigma2, config, inlier_h);
  }
  const cv::Mat E_cv = cv::findEssentialMat(pts0, pts1, cv::Mat::eye(3, 3, CV_64F), cv::RANSAC, config.ransac_confidence,
                                            std::sqrt(config.epipolar_chi2) * sigma_n, config.ransac_iterations);
  // Degenerate data can give several stacked 3x3 solutions: keep the best-scoring one.
  for (int k = 0; E_cv.cols == 3 && k + 3 <= E_cv.rows; k += 3) {
    std::vector<char> flags;
    const Mat3 Ek = to_eigen3(E_cv.rowRange(k, k + 3));
    const double s = score_essential(Ek, m, inv_sigma2, config, flags);
    if (s > score_e) {
      score_e = s;
      E = Ek;
      inlier_e = std::move(flags);
    }
  }
  if (!(score_h + score_e > 0)) return refuse("no homography or essential matrix fits the " + std::to_string(n) + " matches");

  TwoViewResult result;
  result.score_h = score_h;
  result.score_e = score_e;
  result.ratio_h = score_h / (score_h + score_e);
  result.model = result.ratio_h > config.homography_ratio ? TwoViewModel::kHomography : TwoViewModel::kEssential;
  const bool use_h = result.model == TwoViewModel::kHomography;
  const std::vector<char>& model_inliers = use_h ? inlier_h : inlier_e;
  const int n_model_inliers = static_cast<int>(std::count(model_inliers.begin(), model_inliers.end(), 1));
  const std::string model_name = to_string(result.model);
  if (n_model_inliers < config.min_inliers)
    return refuse("too few " + model_name + " inliers: " + std::to_string(n_model_inliers) + " of " + std::to_string(n) +
                  " < two_view.min_inliers " + std::to_string(config.min_inliers));

  // Candidate motions with |t| = 1.
  std::vector<SE3> candidates;
  const auto add_candidate = [&](const cv::Mat& R_cv, const cv::Mat& t_cv) {
    const Vec3 t(t_cv.at<double>(0), t_cv.at<double>(1), t_cv.at<double>(2));
    const double norm = t.norm();
    if (!(norm > 1e-12) || !std::isfinite(norm)) return;  // a pure rotation has no direction
    candidates.emplace_back(SO3::from_matrix(to_eigen3(R_cv)), t / norm);
  };
  if (use_h) {
    std::vector<cv::Mat> Rs, ts, normals;
    cv::Mat H_d(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) H_d.at<double>(r, c) = H(r, c);
    cv::decomposeHomographyMat(H_d, cv::Mat::eye(3, 3, CV_64F), Rs, ts, normals);
    for (size_t k = 0; k < Rs.size(); ++k) add_candidate(Rs[k], ts[k]);
  } else {
    cv::Mat E_d(3, 3, CV_64F), R1, R2, t;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) E_d.at<double>(r, c) = E(r, c);
    cv::decomposeEssentialMat(E_d, R1, R2, t);
    const cv::Mat minus_t = -t;
    add_candidate(R1, t);
    add_candidate(R1, minus_t);
    add_candidate(R2, t);
    add_candidate(R2, minus_t);
  }
  if (candidates.empty())
    return refuse("not enough parallax: the " + model_name + " has no translation (static camera or pure rotation)");

  // Cheirality: the motion whose triangulated points are in front of both cameras (then the
  // number of consistent matches) wins.
  std::vector<MotionCheck> checks;
  checks.reserve(candidates.size());
  for (const SE3& T : candidates) checks.push_back(check_motion(T, m, &model_inliers, sigma_n, config));
  std::sort(checks.begin(), checks.end(), [](const MotionCheck& a, const MotionCheck& b) {
    return a.triangulated != b.triangulated ? a.triangulated > b.triangulated : a.good > b.good;
  });
  const MotionCheck& best = checks.front();
  if (best.good < config.min_inliers)
    return refuse("too few matches consistent with the " + model_name + " motion: " + std::to_string(best.good) +
                  " < two_view.min_inliers " + std::to_string(config.min_inliers));
  if (best.median_parallax_deg < config.min_parallax_deg)
    return refuse("not enough parallax: median " + fmt_deg(best.median_parallax_deg) + " deg < two_view.min_parallax_deg " +
                  fmt_deg(config.min_parallax_deg) + " (static camera or pure rotation?)");
  if (checks.size() > 1 && checks[1].triangulated >= config.ambiguity_ratio * best.triangulated)
    return refuse("ambiguous " + model_name + " decomposition: two motions put " + std::to_string(best.triangulated) +
                  " and " + std::to_string(checks[1].triangulated) + " points in front of both cameras");
  if (best.good < config.min_good_fraction * n_model_inliers)
    return refuse("only " + std::to_string(best.good) + " of " + std::to_string(n_model_inliers) + " " + model_name +
                  " inliers are consistent with its best motion (< two_view.min_good_fraction " +
                  fmt_double(config.min_good_fraction) + ")");

  // Refinement on the consistent matches, re-selected among all usable matches after each round:
  // the RANSAC model (a minimal sample) is off by up to a degree, and refining only on the matches
  // it accepted would bias the result towards it.
  SE3 T_1_0 = best.T_1_0;
  MotionCheck final_check = check_motion(T_1_0, m, nullptr, sigma_n, config);
  if (config.refine && config.refine_iterations > 0) {
    std::vector<char> use = best.good_flag;
    for (int round = 0; round < kRefineRounds; ++round) {
      T_1_0 = refine_sampson(T_1_0, m, use, sigma_n, config);
      final_check = check_motion(T_1_0, m, nullptr, sigma_n, config);
      if (final_check.good_flag == use) break;
      use = final_check.good_flag;
    }
  }
  if (final_check.median_parallax_deg < config.min_parallax_deg)
    return refuse("not enough parallax after refinement: median " + fmt_deg(final_check.median_parallax_deg) +
                  " deg < two_view.min_parallax_deg " + fmt_deg(config.min_parallax_deg));
  if (final_check.triangulated < config.min_inliers)
    return refuse("too few triangulated points: " + std::to_string(final_check.triangulated) +
                  " < two_view.min_inliers " + std::to_string(config.min_inliers));

  result.T_1_0 = T_1_0;
  result.median_parallax_deg = final_check.median_parallax_deg;
  result.inliers.assign(bearings0.size(), false);
  result.triangulated.assign(bearings0.size(), false);
  result.points_0.assign(bearings0.size(), Vec3::Zero());
  for (size_t i = 0; i < m.size(); ++i) {
    const auto k = static_cast<size_t>(index[i]);
    result.inliers[k] = final_check.good_flag[i] != 0;
    result.triangulated[k] = final_check.tri_flag[i] != 0;
    result.points_0[k] = final_check.points_0[i];
  }
  result.num_inliers = final_check.good;
  result.num_triangulated = final_check.triangulated;
  return result;
}

}  // namespace aeroptam
