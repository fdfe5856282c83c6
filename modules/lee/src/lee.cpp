#include "aeroptam/lee/lee.hpp"

#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <thread>
#include <utility>

#include <fmt/format.h>

namespace aeroptam::lee {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

/// Normalised coordinates (x/z, y/z) of a pixel's bearing, or nullopt when the bearing is within
/// min_z of the image plane (or behind it).
std::optional<Vec2> normalised(const Camera& camera, const Vec2& uv, double min_z) {
  const Vec3 b = camera.unproject(uv);
  if (!(b.z() >= min_z) || !b.allFinite()) return std::nullopt;
  return Vec2(b.x() / b.z(), b.y() / b.z());
}

Status check_image(const cv::Mat& img, const Camera& camera, const char* name) {
  if (img.empty()) return make_error("", name, "expected a non-empty image");
  if (img.type() != CV_8UC1) return make_error("", name, fmt::format("expected an 8-bit grey image (CV_8UC1), got type {}", img.type()));
  if (img.cols != camera.width() || img.rows != camera.height())
    return make_error("", name, fmt::format("expected the camera's size {}x{}, got {}x{}", camera.width(),
                                            camera.height(), img.cols, img.rows));
  return {};
}

}  // namespace

Status LeeConfig::validate() const {
  for (const Status& s : {mops.validate(), mops_match.validate(), sift.validate(), geometry.validate(),
                          outline.validate(), classification.validate()})
    if (!s) return s;
  return {};
}

Status LeeObstacleDetectorConfig::validate() const {
  if (const Status s = lee.validate(); !s) return s;
  if (frame_gap < 1) return make_error("", "lee.frame_gap", "expected >= 1");
  if (!(min_baseline > 0.0 && std::isfinite(min_baseline))) return make_error("", "lee.min_baseline", "expected a finite value > 0");
  return {};
}

std::vector<perception::Obstacle> LeeResult::perception_obstacles() const {
  std::vector<perception::Obstacle> out;
  out.reserve(obstacles.size());
  for (const LeeObstacle& o : obstacles) out.push_back(o.geometry);
  return out;
}

LeeDetector::LeeDetector(LeeConfig config) : config_(std::move(config)), mops_(config_.mops) {
  const Status s = config_.validate();
  AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
}

Result<LeeResult> LeeDetector::process_pair(const cv::Mat& grey0, const cv::Mat& grey1, const Camera& camera, double t0,
                                            double t1, std::optional<double> baseline) const {
  const Clock::time_point start = Clock::now();
  if (camera.width() <= 0 || camera.height() <= 0) return make_error("", "camera", "expected a calibrated camera");
  if (const Status s = check_image(grey0, camera, "grey0"); !s) return s.error();
  if (const Status s = check_image(grey1, camera, "grey1"); !s) return s.error();
  if (baseline && !(*baseline > 0.0 && std::isfinite(*baseline)))
    return make_error("", "baseline", fmt::format("expected a finite value > 0, got {}", *baseline));

  const LeeConfig& c = config_;
  const bool contours_variant = c.outline.variant == OutlineVariant::kContours;
  LeeResult r;
  r.t0 = t0;
  r.t1 = t1;
  r.variant = c.outline.variant;
  r.baseline = baseline.value_or(1.0);

  // --- The two independent tasks: MOPS (or contours) and SIFT, joined before matching. ---
  MopsFeatures m0, m1;
  SiftFeatures s0, s1;
  auto outline_task = [&] {
    if (contours_variant) {
      const Clock::time_point t = Clock::now();
      r.contours = edge_contours(grey0, c.outline);
      r.timings.contours = ms_since(t);
      return;
    }
    Clock::time_point t = Clock::now();
    const MopsDetection d0 = mops_.detect(grey0);
    const MopsDetection d1 = mops_.detect(grey1);
    r.timings.mops_detect = ms_since(t);
    t = Clock::now();
    m0 = mops_.describe(d0);
    m1 = mops_.describe(d1);
    r.timings.mops_describe = ms_since(t);
  };
  std::exception_ptr sift_error;
  auto sift_task = [&] {
    try {
      const Clock::time_point t = Clock::now();
      s0 = detect_sift(grey0, c.sift);
      s1 = detect_sift(grey1, c.sift);
      r.timings.sift = ms_since(t);
    } catch (...) {
      sift_error = std::current_exception();
    }
  };
  if (c.parallel) {
    std::jthread sift_thread(sift_task);
    outline_task();
  } else {
    outline_task();
    sift_task();
  }
  if (sift_error) std::rethrow_exception(sift_error);

  r.mops_features0 = m0.features;
  r.mops_features1 = m1.features;
  r.sift_keypoints0 = s0.keypoints;
  r.sift_keypoints1 = s1.keypoints;
  r.mops.features0 = static_cast<int>(m0.features.size());
  r.mops.features1 = static_cast<int>(m1.features.size());
  r.sift.features0 = static_cast<int>(s0.keypoints.size());
  r.sift.features1 = static_cast<int>(s1.keypoints.size());

  // --- Matching. ---
  Clock::time_point t = Clock::now();
  if (!contours_variant) r.mops_matches = match_mops(m0, m1, c.mops_match);
  r.timings.matching_mops = ms_since(t);
  t = Clock::now();
  r.sift_matches = match_sift(s0, s1, c.sift);
  r.timings.matching_sift = ms_since(t);
  r.mops.putative = static_cast<int>(r.mops_matches.size());
  r.sift.putative = static_cast<int>(r.sift_matches.size());

  // --- Normalised coordinates of every usable match (MOPS first, then SIFT). ---
  struct Usable {
    FeatureKind kind;
    int match;
    Vec2 uv0, uv1;
  };
  std::vector<Usable> usable;
  std::vector<Vec2> n0, n1;
  auto add = [&](FeatureKind kind, int match, const Vec2& uv0, const Vec2& uv1) {
    const auto a = normalised(camera, uv0, c.geometry.min_bearing_z);
    const auto b = normalised(camera, uv1, c.geometry.min_bearing_z);
    if (!a || !b) return;
    usable.push_back({kind, match, uv0, uv1});
    n0.push_back(*a);
    n1.push_back(*b);
  };
  for (size_t i = 0; i < r.mops_matches.size(); ++i) {
    const cv::DMatch& m = r.mops_matches[i];
    add(FeatureKind::kMops, static_cast<int>(i), m0.features[static_cast<size_t>(m.queryIdx)].uv,
        m1.features[static_cast<size_t>(m.trainIdx)].uv);
  }
  for (size_t i = 0; i < r.sift_matches.size(); ++i) {
    const cv::DMatch& m = r.sift_matches[i];
    const cv::Point2f& a = s0.keypoints[static_cast<size_t>(m.queryIdx)].pt;
    const cv::Point2f& b = s1.keypoints[static_cast<size_t>(m.trainIdx)].pt;
    add(FeatureKind::kSift, static_cast<int>(i), Vec2(a.x, a.y), Vec2(b.x, b.y));
  }
  for (const Usable& u : usable) (u.kind == FeatureKind::kMops ? r.mops : r.sift).usable++;

  // --- Homography, decomposition, choice of solution. ---
  const double focal = 0.5 * (camera.fx() + camera.fy());
  t = Clock::now();
  auto geometry = estimate_two_view(n0, n1, focal, c.geometry, r.baseline);
  r.timings.homography = ms_since(t);
  auto finish_stats = [&r] {
    for (MatchStats* s : {&r.mops, &r.sift}) {
      s->inlier_ratio = s->putative > 0 ? static_cast<double>(s->triangulated) / s->putative : 0.0;
      s->homography_inlier_ratio = s->usable > 0 ? static_cast<double>(s->homography_inliers) / s->usable : 0.0;
    }
  };
  if (!geometry) {
    r.geometry_ok = false;
    r.failure = geometry.error().message;
    finish_stats();
    r.timings.total = ms_since(start);
    return r;
  }
  const TwoViewGeometry& g = *geometry;
  r.geometry_ok = true;
  r.H_1_0 = g.H_1_0;
  r.R_1_0 = g.R_1_0;
  r.t_1_0 = g.t_1_0;
  r.plane_normal_0 = g.normal_0;
  r.plane_distance = g.plane_distance;
  r.P0 = g.P0;
  r.P1 = g.P1;
  const Mat3 K = camera.K();
  r.P0_px = K * g.P0;
  r.P1_px = K * g.P1;
  r.solutions = static_cast<int>(g.solutions.size());
  r.visible_solutions = static_cast<int>(g.visible.size());
  r.ambiguous = g.ambiguous;
  for (size_t i = 0; i < usable.size(); ++i)
    if (g.homography_inliers[i]) (usable[i].kind == FeatureKind::kMops ? r.mops : r.sift).homography_inliers++;

  // --- Triangulation of every usable match. ---
  t = Clock::now();
  const std::vector<TriangulatedMatch> tri = triangulate_matches(g.P0, g.P1, n0, n1, focal, c.geometry);
  for (size_t i = 0; i < usable.size(); ++i) {
    if (!tri[i].valid) continue;
    const Usable& u = usable[i];
    LeePoint p;
    p.kind = u.kind;
    p.match = u.match;
    p.uv0 = u.uv0;
    p.uv1 = u.uv1;
    p.p_c0 = tri[i].p_0;
    p.distance = tri[i].p_0.norm();
    p.reprojection_px = tri[i].reprojection_px;
    p.parallax_deg = tri[i].parallax_deg;
    if (u.kind == FeatureKind::kMops) {
      const cv::DMatch& m = r.mops_matches[static_cast<size_t>(u.match)];
      p.feature0 = m.queryIdx;
      p.feature1 = m.trainIdx;
      p.orientation = m0.features[static_cast<size_t>(m.queryIdx)].orientation;
      r.mops.triangulated++;
    } else {
      const cv::DMatch& m = r.sift_matches[static_cast<size_t>(u.match)];
      p.feature0 = m.queryIdx;
      p.feature1 = m.trainIdx;
      const float angle = s0.keypoints[static_cast<size_t>(m.queryIdx)].angle;
      p.orientation = angle >= 0.0f ? angle * kDegToRad : kNaN;
      r.sift.triangulated++;
    }
    r.points.push_back(p);
  }
  r.timings.triangulation = ms_since(t);
  finish_stats();

  // --- Outlines and obstacle types. ---
  t = Clock::now();
  r.outlines = contours_variant ? contour_outlines(r.contours, r.points, c.outline) : mops_outlines(r.points, c.outline);
  r.timings.outlines = ms_since(t);
  t = Clock::now();
  r.obstacles = build_obstacles(r.outlines, r.points, c.classification);
  r.timings.classification = ms_since(t);
  r.timings.total = ms_since(start);
  return r;
}

// -------------------------------------------------------------------------------------------
LeeObstacleDetector::LeeObstacleDetector(Camera camera, LeeObstacleDetectorConfig config)
    : camera_(std::move(camera)), config_(std::move(config)), detector_(config_.lee) {
  const Status s = config_.validate();
  AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
}

std::string_view LeeObstacleDetector::name() const {
  return config_.lee.outline.variant == OutlineVariant::kContours ? "lee_contours" : "lee";
}

void LeeObstacleDetector::reset() {
  history_.clear();
  last_.reset();
  last_error_.clear();
}

std::vector<perception::Obstacle> LeeObstacleDetector::detect(const perception::PerceptionInput& input) {
  std::vector<perception::Obstacle> out;
  last_.reset();
  last_error_.clear();
  if (!input.image || input.image->data == nullptr || input.image->width <= 0 || input.image->height <= 0) {
    last_error_ = "lee: the frame has no image";
    return out;
  }
  const perception::ImageView& v = *input.image;
  const cv::Mat view(v.height, v.width, CV_8UC1, const_cast<uint8_t*>(v.data), v.stride_bytes);
  Frame current{view.clone(), input.T_w_c, input.t};

  if (history_.size() < static_cast<size_t>(config_.frame_gap)) {
    last_error_ = "lee: no earlier frame to pair with yet";
  } else {
    const Frame& earlier = history_.front();
    const Vec3 camera_w = current.T_w_c.translation();
    const double b = (camera_w - earlier.T_w_c.translation()).norm();
    if (b < config_.min_baseline) {
      last_error_ = fmt::format("lee: baseline {:.3g} below min_baseline {:.3g} (map units)", b, config_.min_baseline);
    } else {
      auto r = detector_.process_pair(earlier.grey, current.grey, camera_, earlier.t, current.t, b);
      if (!r) {
        last_error_ = r.error().message;
      } else if (!r->geometry_ok) {
        last_error_ = "lee: " + r->failure;
      } else {
        for (const LeeObstacle& o : r->obstacles) {
          perception::Obstacle w;
          w.cluster = o.geometry.cluster;
          w.point_count = o.geometry.point_count;
          if (o.members.empty()) continue;
          Vec3 sum = Vec3::Zero();
          double best = std::numeric_limits<double>::infinity();
          bool first = true;
          for (int i : o.members) {
            const Vec3 p_w = earlier.T_w_c * r->points[static_cast<size_t>(i)].p_c0;
            sum += p_w;
            if (first) {
              w.box_min_w = w.box_max_w = p_w;
              first = false;
            }
            w.box_min_w = w.box_min_w.cwiseMin(p_w);
            w.box_max_w = w.box_max_w.cwiseMax(p_w);
            const double d = (p_w - camera_w).norm();
            if (d < best) {
              best = d;
              w.nearest_w = p_w;
            }
          }
          w.centre_w = sum / static_cast<double>(o.members.size());
          w.distance_nearest = best;
          w.distance_centre = (w.centre_w - camera_w).norm();
          out.push_back(std::move(w));
        }
      }
      if (r) last_ = std::move(*r);
    }
  }
  history_.push_back(std::move(current));
  while (history_.size() > static_cast<size_t>(config_.frame_gap)) history_.pop_front();
  return out;
}

}  // namespace aeroptam::lee
