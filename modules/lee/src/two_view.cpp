#include "aeroptam/lee/two_view.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <opencv2/calib3d.hpp>

namespace aeroptam::lee {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

Error field_error(const char* field, const char* what) {
  return make_error("", std::string("lee.geometry.") + field, what);
}

Mat3 to_eigen3(const cv::Mat& m) {
  Mat3 out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = m.at<double>(r, c);
  return out;
}

cv::Mat to_cv(const Mat34& m) {
  cv::Mat out(3, 4, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) out.at<double>(r, c) = m(r, c);
  return out;
}

double angle_deg(const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)) * kRadToDeg; }

}  // namespace

Status GeometryConfig::validate() const {
  if (!(homography_threshold_px > 0.0 && std::isfinite(homography_threshold_px)))
    return field_error("homography_threshold_px", "expected a finite value > 0");
  if (ransac_iterations < 1) return field_error("ransac_iterations", "expected >= 1");
  if (!(ransac_confidence > 0.0 && ransac_confidence < 1.0)) return field_error("ransac_confidence", "expected in (0, 1)");
  if (min_matches < 4) return field_error("min_matches", "expected >= 4 (a homography needs 4 points)");
  if (min_homography_inliers < 4) return field_error("min_homography_inliers", "expected >= 4");
  if (!(max_reprojection_px > 0.0 && std::isfinite(max_reprojection_px)))
    return field_error("max_reprojection_px", "expected a finite value > 0");
  if (!(min_parallax_deg >= 0.0 && min_parallax_deg < 90.0)) return field_error("min_parallax_deg", "expected in [0, 90)");
  if (!(min_bearing_z > 0.0 && min_bearing_z < 1.0)) return field_error("min_bearing_z", "expected in (0, 1)");
  if (!(min_translation >= 0.0 && std::isfinite(min_translation)))
    return field_error("min_translation", "expected a finite value >= 0");
  return {};
}

Result<Mat3> estimate_homography(const std::vector<Vec2>& n0, const std::vector<Vec2>& n1, double threshold,
                                 const GeometryConfig& config, std::vector<uint8_t>& inliers) {
  inliers.assign(n0.size(), 0);
  if (n0.size() != n1.size()) return make_error("", "homography", "expected as many view-1 points as view-0 points");
  if (n0.size() < 4) return make_error("", "homography", fmt::format("expected at least 4 matches, got {}", n0.size()));
  std::vector<cv::Point2d> a(n0.size()), b(n1.size());
  for (size_t i = 0; i < n0.size(); ++i) {
    a[i] = {n0[i].x(), n0[i].y()};
    b[i] = {n1[i].x(), n1[i].y()};
  }
  cv::Mat mask;
  const cv::Mat H = cv::findHomography(a, b, cv::RANSAC, threshold, mask, config.ransac_iterations,
                                       config.ransac_confidence);
  if (H.empty()) return make_error("", "homography", "RANSAC found no homography");
  for (size_t i = 0; i < n0.size(); ++i) inliers[i] = mask.at<uint8_t>(static_cast<int>(i)) ? 1 : 0;
  return to_eigen3(H);
}

std::vector<HomographySolution> decompose_homography(const Mat3& H) {
  cv::Mat Hcv(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Hcv.at<double>(r, c) = H(r, c);
  std::vector<cv::Mat> Rs, ts, ns;
  const int n = cv::decomposeHomographyMat(Hcv, cv::Mat::eye(3, 3, CV_64F), Rs, ts, ns);
  std::vector<HomographySolution> out;
  for (int i = 0; i < n; ++i) {
    HomographySolution s;
    s.R_1_0 = to_eigen3(Rs[static_cast<size_t>(i)]);
    for (int k = 0; k < 3; ++k) {
      s.t_over_d(k) = ts[static_cast<size_t>(i)].at<double>(k);
      s.normal_0(k) = ns[static_cast<size_t>(i)].at<double>(k);
    }
    out.push_back(s);
  }
  return out;
}

std::vector<int> visible_solutions(const std::vector<HomographySolution>& solutions, const std::vector<Vec2>& n0,
                                   const std::vector<Vec2>& n1, const std::vector<uint8_t>& mask) {
  std::vector<int> out;
  if (solutions.empty() || n0.empty()) return out;
  AEROPTAM_CHECK(n0.size() == n1.size() && (mask.empty() || mask.size() == n0.size()), "sizes differ");
  std::vector<cv::Mat> Rs, ns;
  for (const HomographySolution& s : solutions) {
    cv::Mat R(3, 3, CV_64F), n(3, 1, CV_64F);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R.at<double>(r, c) = s.R_1_0(r, c);
      n.at<double>(r) = s.normal_0(r);
    }
    Rs.push_back(R);
    ns.push_back(n);
  }
  std::vector<cv::Point2f> a(n0.size()), b(n1.size());
  for (size_t i = 0; i < n0.size(); ++i) {
    a[i] = cv::Point2f(static_cast<float>(n0[i].x()), static_cast<float>(n0[i].y()));
    b[i] = cv::Point2f(static_cast<float>(n1[i].x()), static_cast<float>(n1[i].y()));
  }
  cv::Mat m;
  if (!mask.empty()) {
    m = cv::Mat(static_cast<int>(mask.size()), 1, CV_8U);
    for (size_t i = 0; i < mask.size(); ++i) m.at<uint8_t>(static_cast<int>(i)) = mask[i] ? 1 : 0;
  }
  cv::Mat possible;
  cv::filterHomographyDecompByVisibleRefpoints(Rs, ns, a, b, possible, m);
  for (int i = 0; i < static_cast<int>(possible.total()); ++i) out.push_back(possible.at<int>(i));
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<TriangulatedMatch> triangulate_matches(const Mat34& P0, const Mat34& P1, const std::vector<Vec2>& n0,
                                                   const std::vector<Vec2>& n1, double focal_px,
                                                   const GeometryConfig& config) {
  AEROPTAM_CHECK(n0.size() == n1.size(), "sizes differ");
  std::vector<TriangulatedMatch> out(n0.size());
  if (n0.empty()) return out;
  const int n = static_cast<int>(n0.size());
  cv::Mat a(2, n, CV_64F), b(2, n, CV_64F);
  for (int i = 0; i < n; ++i) {
    a.at<double>(0, i) = n0[static_cast<size_t>(i)].x();
    a.at<double>(1, i) = n0[static_cast<size_t>(i)].y();
    b.at<double>(0, i) = n1[static_cast<size_t>(i)].x();
    b.at<double>(1, i) = n1[static_cast<size_t>(i)].y();
  }
  cv::Mat X;
  cv::triangulatePoints(to_cv(P0), to_cv(P1), a, b, X);
  X.convertTo(X, CV_64F);
  const Mat3 R1 = P1.leftCols<3>();
  const Vec3 c1 = -R1.transpose() * P1.col(3);  // view-1 centre in view 0 (P1 = [R | t])
  const Mat3 R0 = P0.leftCols<3>();
  const Vec3 c0 = -R0.transpose() * P0.col(3);
  for (int i = 0; i < n; ++i) {
    TriangulatedMatch& t = out[static_cast<size_t>(i)];
    const double w = X.at<double>(3, i);
    if (!(std::abs(w) > 1e-15)) continue;  // at infinity
    t.p_0 = Vec3(X.at<double>(0, i), X.at<double>(1, i), X.at<double>(2, i)) / w;
    if (!t.p_0.allFinite()) continue;
    const Vec3 q0 = P0 * t.p_0.homogeneous();
    const Vec3 q1 = P1 * t.p_0.homogeneous();
    t.depth0 = q0.z();
    t.depth1 = q1.z();
    t.in_front = t.depth0 > 0.0 && t.depth1 > 0.0;
    if (!t.in_front) {
      t.reprojection_px = std::numeric_limits<double>::infinity();
      continue;
    }
    const double e0 = (q0.head<2>() / q0.z() - n0[static_cast<size_t>(i)]).norm() * focal_px;
    const double e1 = (q1.head<2>() / q1.z() - n1[static_cast<size_t>(i)]).norm() * focal_px;
    t.reprojection_px = std::max(e0, e1);
    t.parallax_deg = angle_deg(t.p_0 - c0, t.p_0 - c1);
    t.valid = t.reprojection_px <= config.max_reprojection_px && t.parallax_deg >= config.min_parallax_deg;
  }
  return out;
}

Result<TwoViewGeometry> estimate_two_view(const std::vector<Vec2>& n0, const std::vector<Vec2>& n1, double focal_px,
                                          const GeometryConfig& config, double baseline) {
  if (const Status s = config.validate(); !s) return s.error();
  if (n0.size() != n1.size()) return make_error("", "two_view", "expected as many view-1 points as view-0 points");
  if (!(focal_px > 0.0 && std::isfinite(focal_px))) return make_error("", "focal_px", "expected a finite value > 0");
  if (!(baseline > 0.0 && std::isfinite(baseline))) return make_error("", "baseline", "expected a finite value > 0");
  const size_t need = static_cast<size_t>(config.min_matches);
  if (n0.size() < need)
    return make_error("", "two_view", fmt::format("too few matches: {} < min_matches {}", n0.size(), need));

  TwoViewGeometry g;
  auto H = estimate_homography(n0, n1, config.homography_threshold_px / focal_px, config, g.homography_inliers);
  if (!H) return H.error();
  g.H_1_0 = *H;
  for (uint8_t f : g.homography_inliers) g.num_homography_inliers += f ? 1 : 0;
  if (g.num_homography_inliers < config.min_homography_inliers)
    return make_error("", "two_view", fmt::format("too few homography inliers: {} < min_homography_inliers {}",
                                                  g.num_homography_inliers, config.min_homography_inliers));
  g.solutions = decompose_homography(g.H_1_0);
  if (g.solutions.empty()) return make_error("", "two_view", "the homography has no decomposition");
  g.visible = visible_solutions(g.solutions, n0, n1, g.homography_inliers);
  std::vector<int> considered = g.visible;
  if (considered.empty())
    for (int i = 0; i < static_cast<int>(g.solutions.size()); ++i) considered.push_back(i);

  g.support.assign(g.solutions.size(), 0);
  std::vector<double> error(g.solutions.size(), std::numeric_limits<double>::infinity());
  Mat34 P0 = Mat34::Zero();
  P0.leftCols<3>().setIdentity();
  bool any = false;
  for (int k : considered) {
    const HomographySolution& s = g.solutions[static_cast<size_t>(k)];
    const double tn = s.t_over_d.norm();
    if (!(tn > config.min_translation)) continue;
    Mat34 P1;
    P1.leftCols<3>() = s.R_1_0;
    P1.col(3) = s.t_over_d / tn;
    const auto tri = triangulate_matches(P0, P1, n0, n1, focal_px, config);
    int support = 0;
    double err = 0.0;
    for (const TriangulatedMatch& t : tri) {
      if (t.in_front && t.reprojection_px <= config.max_reprojection_px) {
        ++support;
        err += t.reprojection_px * t.reprojection_px;
      }
    }
    g.support[static_cast<size_t>(k)] = support;
    error[static_cast<size_t>(k)] = err;
    any = true;
    if (g.chosen < 0 || support > g.support[static_cast<size_t>(g.chosen)] ||
        (support == g.support[static_cast<size_t>(g.chosen)] && err < error[static_cast<size_t>(g.chosen)]))
      g.chosen = k;
  }
  if (!any) return make_error("", "two_view", "no translation between the views (a pure rotation or a static camera)");
  const int best = g.support[static_cast<size_t>(g.chosen)];
  for (int k : considered) {
    const double tn = g.solutions[static_cast<size_t>(k)].t_over_d.norm();
    if (k != g.chosen && tn > config.min_translation && g.support[static_cast<size_t>(k)] >= 0.9 * best)
      g.ambiguous = true;
  }
  const HomographySolution& s = g.solutions[static_cast<size_t>(g.chosen)];
  const double tn = s.t_over_d.norm();
  g.R_1_0 = s.R_1_0;
  g.t_1_0 = s.t_over_d / tn * baseline;
  g.normal_0 = s.normal_0;
  g.plane_distance = baseline / tn;
  g.P0 = P0;
  g.P1.leftCols<3>() = g.R_1_0;
  g.P1.col(3) = g.t_1_0;
  return g;
}

}  // namespace aeroptam::lee
