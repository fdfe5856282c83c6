#include "aeroptam/lee/outline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <set>

#include <opencv2/imgproc.hpp>

namespace aeroptam::lee {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(m), v.end());
  const double hi = v[m];
  if (v.size() % 2 == 1) return hi;
  const double lo = *std::max_element(v.begin(), v.begin() + static_cast<long>(m));
  return 0.5 * (lo + hi);
}

std::vector<cv::Point2f> to_cv(const std::vector<Vec2>& poly) {
  std::vector<cv::Point2f> out;
  out.reserve(poly.size());
  for (const Vec2& p : poly) out.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  return out;
}

bool inside(const std::vector<cv::Point2f>& poly, const Vec2& uv) {
  return cv::pointPolygonTest(poly, cv::Point2f(static_cast<float>(uv.x()), static_cast<float>(uv.y())), false) >= 0;
}

/// Fills polygon, area and centroid from the features' positions (hull of `hull_points`).
Outline make_outline(const std::vector<cv::Point2f>& hull_points, std::vector<int> members,
                     std::span<const LeePoint> points) {
  Outline o;
  std::vector<cv::Point2f> hull;
  cv::convexHull(hull_points, hull);
  for (const cv::Point2f& p : hull) o.polygon.emplace_back(p.x, p.y);
  o.area_px = hull.size() >= 3 ? cv::contourArea(hull) : 0.0;
  std::vector<double> d;
  Vec2 c = Vec2::Zero();
  for (int i : members) {
    d.push_back(points[static_cast<size_t>(i)].distance);
    c += points[static_cast<size_t>(i)].uv0;
  }
  o.distance = median(d);
  if (!members.empty()) o.centroid_px = c / static_cast<double>(members.size());
  o.points = std::move(members);
  return o;
}

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int i) {
    while (parent[static_cast<size_t>(i)] != i) {
      parent[static_cast<size_t>(i)] = parent[static_cast<size_t>(parent[static_cast<size_t>(i)])];
      i = parent[static_cast<size_t>(i)];
    }
    return i;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[static_cast<size_t>(std::max(a, b))] = std::min(a, b);
  }
};

}  // namespace

const char* to_string(FeatureKind kind) { return kind == FeatureKind::kMops ? "mops" : "sift"; }

const char* to_string(ObstacleType type) {
  switch (type) {
    case ObstacleType::kClosed: return "closed";
    case ObstacleType::kClosedConvex: return "closed_convex";
    case ObstacleType::kOpen: return "open";
    case ObstacleType::kUnknown: return "unknown";
  }
  return "unknown";
}

const char* to_string(OutlineVariant variant) { return variant == OutlineVariant::kMops ? "mops" : "contours"; }

Status OutlineConfig::validate() const {
  auto bad = [](const char* f, const char* w) { return make_error("", std::string("lee.outline.") + f, w); };
  if (!(link_radius_px > 0.0 && std::isfinite(link_radius_px))) return bad("link_radius_px", "expected a finite value > 0");
  if (!(group_depth_ratio >= 0.0 && std::isfinite(group_depth_ratio)))
    return bad("group_depth_ratio", "expected a finite value >= 0");
  if (!(link_min_angle_deg >= 0.0 && link_min_angle_deg < 90.0)) return bad("link_min_angle_deg", "expected in [0, 90)");
  if (min_outline_points < 3) return bad("min_outline_points", "expected >= 3 (a polygon)");
  if (!(min_outline_area_px >= 0.0 && std::isfinite(min_outline_area_px)))
    return bad("min_outline_area_px", "expected a finite value >= 0");
  if (!(canny_low >= 0.0 && std::isfinite(canny_low))) return bad("canny_low", "expected a finite value >= 0");
  if (!(canny_high >= canny_low && std::isfinite(canny_high))) return bad("canny_high", "expected >= canny_low");
  if (canny_aperture != 3 && canny_aperture != 5 && canny_aperture != 7) return bad("canny_aperture", "expected 3, 5 or 7");
  if (min_contour_length < 3) return bad("min_contour_length", "expected >= 3");
  if (contour_keypoint_distance_px < 0 || contour_keypoint_distance_px > 10)
    return bad("contour_keypoint_distance_px", "expected in [0, 10]");
  return {};
}

Status ClassificationConfig::validate() const {
  auto bad = [](const char* f, const char* w) { return make_error("", std::string("lee.classification.") + f, w); };
  if (!(t1 >= 0.0 && std::isfinite(t1))) return bad("t1", "expected a finite value >= 0");
  if (!(t2 > t1 && std::isfinite(t2))) return bad("t2", "expected a finite value > t1");
  if (min_interior_points < 1) return bad("min_interior_points", "expected >= 1");
  return {};
}

std::vector<Outline> mops_outlines(std::span<const LeePoint> points, const OutlineConfig& config) {
  std::vector<int> idx;
  for (size_t i = 0; i < points.size(); ++i)
    if (points[i].kind == FeatureKind::kMops && std::isfinite(points[i].distance) && points[i].distance > 0.0)
      idx.push_back(static_cast<int>(i));
  const size_t n = idx.size();
  UnionFind uf(n);
  const double r2 = config.link_radius_px * config.link_radius_px;
  const double cos_max = std::cos(config.link_min_angle_deg * kDegToRad);
  const bool use_orientation = config.link_min_angle_deg > 0.0;
  auto across = [&](const LeePoint& p, const Vec2& d, double len) {
    if (!use_orientation || !std::isfinite(p.orientation) || len <= 0.0) return false;
    const Vec2 u(std::cos(p.orientation), std::sin(p.orientation));
    return std::abs(d.dot(u)) / len > cos_max;
  };
  for (size_t a = 0; a < n; ++a) {
    const LeePoint& p = points[static_cast<size_t>(idx[a])];
    for (size_t b = a + 1; b < n; ++b) {
      const LeePoint& q = points[static_cast<size_t>(idx[b])];
      const Vec2 d = q.uv0 - p.uv0;
      const double l2 = d.squaredNorm();
      if (l2 > r2) continue;
      if (std::abs(p.distance - q.distance) > config.group_depth_ratio * std::min(p.distance, q.distance)) continue;
      const double len = std::sqrt(l2);
      if (across(p, d, len) || across(q, d, len)) continue;
      uf.unite(static_cast<int>(a), static_cast<int>(b));
    }
  }
  std::vector<std::vector<int>> groups;
  std::vector<int> group_of(n, -1);
  for (size_t a = 0; a < n; ++a) {
    const int root = uf.find(static_cast<int>(a));
    if (group_of[static_cast<size_t>(root)] < 0) {
      group_of[static_cast<size_t>(root)] = static_cast<int>(groups.size());
      groups.emplace_back();
    }
    groups[static_cast<size_t>(group_of[static_cast<size_t>(root)])].push_back(idx[a]);
  }
  std::vector<Outline> out;
  for (std::vector<int>& g : groups) {
    if (g.size() < static_cast<size_t>(config.min_outline_points)) continue;
    std::vector<cv::Point2f> pts;
    for (int i : g) pts.emplace_back(static_cast<float>(points[static_cast<size_t>(i)].uv0.x()),
                                     static_cast<float>(points[static_cast<size_t>(i)].uv0.y()));
    Outline o = make_outline(pts, std::move(g), points);
    if (o.polygon.size() < 3 || o.area_px < config.min_outline_area_px) continue;
    out.push_back(std::move(o));
  }
  return out;
}

std::vector<std::vector<cv::Point>> edge_contours(const cv::Mat& grey, const OutlineConfig& config) {
  AEROPTAM_CHECK(grey.type() == CV_8UC1, "edge_contours needs an 8-bit grey image");
  cv::Mat edges;
  cv::Canny(grey, edges, config.canny_low, config.canny_high, config.canny_aperture, config.canny_l2);
  std::vector<std::vector<cv::Point>> all;
  cv::findContours(edges, all, cv::RETR_LIST, cv::CHAIN_APPROX_NONE);
  std::vector<std::vector<cv::Point>> out;
  for (auto& c : all)
    if (c.size() >= static_cast<size_t>(config.min_contour_length)) out.push_back(std::move(c));
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return out;
}

std::vector<Outline> contour_outlines(const std::vector<std::vector<cv::Point>>& contours,
                                      std::span<const LeePoint> points, const OutlineConfig& config) {
  auto key = [](int x, int y) { return (static_cast<int64_t>(y) << 32) | static_cast<uint32_t>(x); };
  std::vector<std::pair<int64_t, int>> pixels;
  for (size_t c = 0; c < contours.size(); ++c)
    for (const cv::Point& p : contours[c]) pixels.emplace_back(key(p.x, p.y), static_cast<int>(c));
  std::sort(pixels.begin(), pixels.end());
  pixels.erase(std::unique(pixels.begin(), pixels.end()), pixels.end());

  std::vector<std::vector<int>> on(contours.size());
  const int r = config.contour_keypoint_distance_px;
  for (size_t i = 0; i < points.size(); ++i) {
    if (points[i].kind != FeatureKind::kSift) continue;
    const int x = static_cast<int>(std::lround(points[i].uv0.x()));
    const int y = static_cast<int>(std::lround(points[i].uv0.y()));
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        const int64_t k = key(x + dx, y + dy);
        auto it = std::lower_bound(pixels.begin(), pixels.end(), std::make_pair(k, -1));
        for (; it != pixels.end() && it->first == k; ++it) on[static_cast<size_t>(it->second)].push_back(static_cast<int>(i));
      }
    }
  }
  std::vector<Outline> out;
  std::set<std::vector<int>> seen;
  for (size_t c = 0; c < contours.size(); ++c) {
    std::vector<int>& f = on[c];
    std::sort(f.begin(), f.end());
    f.erase(std::unique(f.begin(), f.end()), f.end());
    if (f.size() < static_cast<size_t>(config.min_outline_points)) continue;
    if (!seen.insert(f).second) continue;  // the other trace of an edge already used
    std::vector<cv::Point2f> pts;
    for (const cv::Point& p : contours[c]) pts.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
    Outline o = make_outline(pts, f, points);
    o.contour = static_cast<int>(c);
    if (o.polygon.size() < 3 || o.area_px < config.min_outline_area_px) continue;
    out.push_back(std::move(o));
  }
  return out;
}

ObstacleType depth_case(double d_m, double d_s, const ClassificationConfig& config) {
  const double rel = std::abs(d_m - d_s) / d_m;
  if (rel <= config.t1) return ObstacleType::kClosed;
  if (rel <= config.t2) return ObstacleType::kClosedConvex;
  return ObstacleType::kOpen;
}

ObstacleType classify_interior(double d_m, std::span<const double> d_s, const ClassificationConfig& config,
                               double* median_relative) {
  std::vector<double> rel;
  rel.reserve(d_s.size());
  for (double d : d_s) rel.push_back(std::abs(d_m - d) / d_m);
  const double m = median(rel);
  if (median_relative) *median_relative = m;
  if (rel.size() < static_cast<size_t>(config.min_interior_points) || !std::isfinite(m)) return ObstacleType::kUnknown;
  if (m <= config.t1) return ObstacleType::kClosed;
  if (m <= config.t2) return ObstacleType::kClosedConvex;
  return ObstacleType::kOpen;
}

std::vector<LeeObstacle> build_obstacles(std::span<const Outline> outlines, std::span<const LeePoint> points,
                                         const ClassificationConfig& config) {
  std::vector<LeeObstacle> out;
  std::vector<std::vector<cv::Point2f>> polys;
  for (size_t k = 0; k < outlines.size(); ++k) {
    const Outline& ol = outlines[k];
    LeeObstacle o;
    o.outline = static_cast<int>(k);
    polys.push_back(to_cv(ol.polygon));
    const double dm = ol.distance;
    std::vector<double> ds;
    for (size_t i = 0; i < points.size(); ++i) {
      if (points[i].kind != FeatureKind::kSift) continue;
      if (std::binary_search(ol.points.begin(), ol.points.end(), static_cast<int>(i))) continue;
      if (!inside(polys.back(), points[i].uv0)) continue;
      o.interior.push_back(static_cast<int>(i));
      ds.push_back(points[i].distance);
      switch (depth_case(dm, points[i].distance, config)) {
        case ObstacleType::kClosed: ++o.case1; break;
        case ObstacleType::kClosedConvex: ++o.case2; break;
        default: ++o.case3; break;
      }
    }
    o.type = classify_interior(dm, ds, config, &o.median_relative_difference);
    std::vector<double> far;
    for (int i : o.interior) {
      const double d = points[static_cast<size_t>(i)].distance;
      if (d > dm * (1.0 + config.t2)) far.push_back(d);
    }
    if (o.type == ObstacleType::kOpen) o.behind_distance = median(far);
    o.members = ol.points;
    if (o.type == ObstacleType::kClosed || o.type == ObstacleType::kClosedConvex) {
      for (int i : o.interior)
        if (std::abs(points[static_cast<size_t>(i)].distance - dm) <= config.t2 * dm) o.members.push_back(i);
      std::sort(o.members.begin(), o.members.end());
    }
    // Geometry in the perception format (view-0 camera frame).
    perception::Obstacle& g = o.geometry;
    g.cluster = static_cast<int>(k);
    g.point_count = static_cast<int>(o.members.size());
    if (!o.members.empty()) {
      Vec3 sum = Vec3::Zero();
      Vec3 lo = points[static_cast<size_t>(o.members.front())].p_c0, hi = lo;
      double best = std::numeric_limits<double>::infinity();
      for (int i : o.members) {
        const Vec3& p = points[static_cast<size_t>(i)].p_c0;
        sum += p;
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
        if (p.norm() < best) {
          best = p.norm();
          g.nearest_w = p;
        }
      }
      g.centre_w = sum / static_cast<double>(o.members.size());
      g.box_min_w = lo;
      g.box_max_w = hi;
      g.distance_nearest = best;
      g.distance_centre = g.centre_w.norm();
    }
    out.push_back(std::move(o));
  }
  // Behind an opening: the farthest open outline in front of the obstacle that contains it.
  for (size_t j = 0; j < out.size(); ++j) {
    const Outline& oj = outlines[j];
    int best = -1;
    for (size_t i = 0; i < out.size(); ++i) {
      if (i == j || out[i].type != ObstacleType::kOpen) continue;
      const Outline& oi = outlines[i];
      if (!(oj.distance > oi.distance * (1.0 + config.t2))) continue;
      if (!inside(polys[i], oj.centroid_px)) continue;
      if (best < 0 || oi.distance > outlines[static_cast<size_t>(best)].distance) best = static_cast<int>(i);
    }
    out[j].parent = best;
  }
  for (LeeObstacle& o : out) {
    int level = 0;
    for (int p = o.parent; p >= 0; p = out[static_cast<size_t>(p)].parent) ++level;
    o.depth_level = level;
  }
  return out;
}

}  // namespace aeroptam::lee
