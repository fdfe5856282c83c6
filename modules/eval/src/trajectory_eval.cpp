#include "aeroptam/eval/trajectory_eval.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace aeroptam::eval {
namespace {
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

double rotation_angle_deg(const SO3& R) { return R.log().norm() * kRadToDeg; }
}  // namespace

Result<Alignment> parse_alignment(const std::string& name) {
  if (name == "sim3") return Alignment::kSim3;
  if (name == "se3") return Alignment::kSE3;
  if (name == "none") return Alignment::kNone;
  return make_error("", "--align", "expected sim3, se3 or none, got '" + name + "'");
}

Status EvalOptions::validate() const {
  if (!(max_dt_s > 0) || !std::isfinite(max_dt_s))
    return make_error("", "max_dt_s", fmt::format("expected a positive tolerance in seconds, got {}", max_dt_s));
  if (!(rpe_delta_s > 0) || !std::isfinite(rpe_delta_s))
    return make_error("", "rpe_delta_s", fmt::format("expected a positive time span in seconds, got {}", rpe_delta_s));
  return {};
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<size_t>(pos);
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

ErrorStats compute_stats(std::vector<double> values) {
  ErrorStats s;
  s.count = values.size();
  if (values.empty()) return s;
  double sq = 0, sum = 0;
  for (double v : values) {
    sq += v * v;
    sum += v;
    s.max = std::max(s.max, v);
  }
  s.rmse = std::sqrt(sq / static_cast<double>(values.size()));
  s.mean = sum / static_cast<double>(values.size());
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  s.median = values[mid];
  if (values.size() % 2 == 0) {
    const double lower = *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid));
    s.median = 0.5 * (s.median + lower);
  }
  return s;
}

std::vector<std::pair<size_t, size_t>> associate(const std::vector<io::StampedPose>& est,
                                                 const std::vector<io::StampedPose>& gt, double max_dt_s) {
  // Two-pointer nearest-neighbour in time; since both lists are sorted, taking for every estimate
  // the nearest ground truth and keeping matches strictly increasing gives a one-to-one, ordered
  // association.
  std::vector<std::pair<size_t, size_t>> pairs;
  size_t j = 0;
  for (size_t i = 0; i < est.size(); ++i) {
    const double t = est[i].t;
    while (j + 1 < gt.size() && std::abs(gt[j + 1].t - t) <= std::abs(gt[j].t - t)) ++j;
    if (gt.empty() || std::abs(gt[j].t - t) > max_dt_s) continue;
    if (!pairs.empty() && pairs.back().second == j) {
      // Keep the closer of the two estimates for this ground-truth pose.
      if (std::abs(est[pairs.back().first].t - gt[j].t) > std::abs(t - gt[j].t)) pairs.back().first = i;
      continue;
    }
    pairs.emplace_back(i, j);
  }
  return pairs;
}

Result<TrajectoryErrors> evaluate(const std::vector<io::StampedPose>& est, const std::vector<io::StampedPose>& gt,
                                  const EvalOptions& options) {
  if (auto st = options.validate(); !st) return st.error();
  TrajectoryErrors r;
  r.estimated = est.size();
  r.ground_truth = gt.size();
  const auto pairs = associate(est, gt, options.max_dt_s);
  r.matched = pairs.size();
  if (pairs.size() < 3) {
    return make_error("", "", fmt::format("only {} of {} estimated poses match a ground-truth pose within {} s; "
                                          "expected at least 3 (check the timestamps or --max-dt)",
                                          pairs.size(), est.size(), options.max_dt_s));
  }
  std::vector<Vec3> src, dst;
  for (const auto& [i, j] : pairs) {
    src.push_back(est[i].T_w_c.translation());
    dst.push_back(gt[j].T_w_c.translation());
  }
  if (options.alignment != Alignment::kNone) {
    const auto S = align_umeyama(src, dst, options.alignment == Alignment::kSim3);
    if (!S) {
      return make_error("", "", "the alignment is degenerate: the matched positions are (nearly) collinear or "
                                "static, so rotation/scale are unobservable; try --align none");
    }
    r.S_gt_est = *S;
  }
  r.scale = r.S_gt_est.scale();
  std::vector<SE3> est_aligned;
  for (size_t k = 0; k < pairs.size(); ++k) {
    const SE3 T = r.S_gt_est.transform_pose(est[pairs[k].first].T_w_c);
    est_aligned.push_back(T);
    r.t.push_back(gt[pairs[k].second].t);
    r.p_gt.push_back(dst[k]);
    r.p_est_aligned.push_back(T.translation());
    r.ate_per_pose.push_back((T.translation() - dst[k]).norm());
    if (k > 0) r.gt_path_length += (dst[k] - dst[k - 1]).norm();
  }
  r.ate = compute_stats(r.ate_per_pose);

  // Relative pose error: E = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j), P aligned estimate, Q ground truth.
  auto rel_error = [&](size_t a, size_t b, std::vector<double>& trans, std::vector<double>& rot) {
    const SE3 dq = gt[pairs[a].second].T_w_c.inverse() * gt[pairs[b].second].T_w_c;
    const SE3 dp = est_aligned[a].inverse() * est_aligned[b];
    const SE3 e = dq.inverse() * dp;
    trans.push_back(e.translation().norm());
    rot.push_back(rotation_angle_deg(e.so3()));
  };
  std::vector<double> tr, rot, ftr, frot;
  // For each pose, the first later pose at least rpe_delta_s away (at most half a span further).
  size_t b = 0;
  for (size_t a = 0; a < pairs.size(); ++a) {
    if (a + 1 < pairs.size()) rel_error(a, a + 1, ftr, frot);
    const double target = r.t[a] + options.rpe_delta_s;
    b = std::max(b, a + 1);
    while (b < pairs.size() && r.t[b] < target) ++b;
    if (b < pairs.size() && r.t[b] - target <= 0.5 * options.rpe_delta_s) rel_error(a, b, tr, rot);
  }
  r.rpe_trans = compute_stats(tr);
  r.rpe_rot_deg = compute_stats(rot);
  r.rpe_frame_trans = compute_stats(ftr);
  r.rpe_frame_rot_deg = compute_stats(frot);
  return r;
}

namespace {
// Two plot axes: the principal directions of largest spread of the ground truth (a top view for a
// flight whatever the ground truth's "up" axis is). Returns rows = axes.
Eigen::Matrix<double, 2, 3> plot_axes(const std::vector<Vec3>& p) {
  Vec3 mean = Vec3::Zero();
  for (const auto& x : p) mean += x;
  mean /= static_cast<double>(p.size());
  Mat3 C = Mat3::Zero();
  for (const auto& x : p) C += (x - mean) * (x - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Mat3> es(C);
  Eigen::Matrix<double, 2, 3> A;
  A.row(0) = es.eigenvectors().col(2).transpose();
  A.row(1) = es.eigenvectors().col(1).transpose();
  if (!A.allFinite() || C.trace() < 1e-18) A << 1, 0, 0, 0, 1, 0;
  return A;
}
}  // namespace

Status write_top_view(const std::filesystem::path& path, const TrajectoryErrors& errors, const std::string& title) {
  if (errors.p_gt.empty()) return make_error(path.string(), "", "nothing to plot");
  const auto A = plot_axes(errors.p_gt);
  std::vector<Vec2> gt, es;
  Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
  for (size_t k = 0; k < errors.p_gt.size(); ++k) {
    gt.push_back(A * errors.p_gt[k]);
    es.push_back(A * errors.p_est_aligned[k]);
    for (const auto& q : {gt.back(), es.back()}) {
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
  }
  const int W = 800, H = 640, margin = 60;
  const double span = std::max({hi.x() - lo.x(), hi.y() - lo.y(), 1e-9});
  const double s = std::min(W - 2.0 * margin, H - 2.0 * margin - 40.0) / span;
  auto to_px = [&](const Vec2& q) {
    return Vec2(margin + (q.x() - lo.x()) * s, H - margin - (q.y() - lo.y()) * s);
  };
  const std::string subtitle = fmt::format("matched {}  ATE rmse {:.4f}  median {:.4f}  max {:.4f}  scale {:.4f}",
                                           errors.matched, errors.ate.rmse, errors.ate.median, errors.ate.max,
                                           errors.scale);
  const std::string ext = path.extension().string();
  if (ext == ".svg") {
    std::ofstream f(path);
    if (!f) return make_error(path.string(), "", "cannot open for writing");
    f << fmt::format("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\">\n",
                     W, H, W, H);
    f << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    auto polyline = [&](const std::vector<Vec2>& pts, const char* colour, const char* dash) {
      f << "<polyline fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"2\" stroke-dasharray=\"" << dash
        << "\" points=\"";
      for (const auto& q : pts) {
        const Vec2 p = to_px(q);
        f << fmt::format("{:.1f},{:.1f} ", p.x(), p.y());
      }
      f << "\"/>\n";
    };
    polyline(gt, "#222222", "none");
    polyline(es, "#d62728", "6,3");
    f << fmt::format("<text x=\"{}\" y=\"24\" font-family=\"sans-serif\" font-size=\"16\">{}</text>\n", margin, title);
    f << fmt::format("<text x=\"{}\" y=\"44\" font-family=\"sans-serif\" font-size=\"12\">{}</text>\n", margin,
                     subtitle);
    f << fmt::format("<text x=\"{}\" y=\"{}\" font-family=\"sans-serif\" font-size=\"12\" fill=\"#222222\">ground "
                     "truth</text>\n", margin, H - 20);
    f << fmt::format("<text x=\"{}\" y=\"{}\" font-family=\"sans-serif\" font-size=\"12\" fill=\"#d62728\">estimate "
                     "(aligned)</text>\n", margin + 120, H - 20);
    f << fmt::format("<text x=\"{}\" y=\"{}\" font-family=\"sans-serif\" font-size=\"12\">scale bar {:.3g}</text>\n",
                     W - margin - 150, H - 20, span / 4);
    const Vec2 a = to_px(lo), bpt = to_px(lo + Vec2(span / 4, 0));
    f << fmt::format("<line x1=\"{:.1f}\" y1=\"{}\" x2=\"{:.1f}\" y2=\"{}\" stroke=\"black\"/>\n", a.x(), H - 35,
                     bpt.x(), H - 35);
    f << "</svg>\n";
    if (!f) return make_error(path.string(), "", "write failed");
    return {};
  }
  if (ext != ".png") return make_error(path.string(), "", "expected a .svg or .png plot file name");
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  auto draw = [&](const std::vector<Vec2>& pts, const cv::Scalar& c) {
    for (size_t k = 1; k < pts.size(); ++k) {
      const Vec2 p0 = to_px(pts[k - 1]), p1 = to_px(pts[k]);
      cv::line(img, cv::Point2d(p0.x(), p0.y()), cv::Point2d(p1.x(), p1.y()), c, 2, cv::LINE_AA);
    }
  };
  draw(gt, cv::Scalar(34, 34, 34));
  draw(es, cv::Scalar(40, 39, 214));
  cv::putText(img, title, {margin, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {0, 0, 0}, 1, cv::LINE_AA);
  cv::putText(img, subtitle, {margin, 44}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
  cv::putText(img, "ground truth", {margin, H - 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {34, 34, 34}, 1, cv::LINE_AA);
  cv::putText(img, "estimate (aligned)", {margin + 130, H - 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {40, 39, 214}, 1,
              cv::LINE_AA);
  if (!cv::imwrite(path.string(), img)) return make_error(path.string(), "", "cannot write PNG");
  return {};
}

}  // namespace aeroptam::eval
