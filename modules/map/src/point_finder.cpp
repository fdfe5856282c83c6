#include "aeroptam/map/point_finder.hpp"

#include <algorithm>
#include <cmath>

#include "aeroptam/image/pyramid.hpp"

namespace aeroptam::map {

std::optional<PredictedPoint> predict_point(const Camera& camera, const SE3& T_c_w, const MapPoint& point,
                                            int num_levels, double border) {
  PredictedPoint pred;
  pred.p_c = T_c_w * point.p_w;
  Mat23 J;
  const auto uv = camera.project(pred.p_c, &J);
  if (!uv || !camera.in_image(*uv, border)) return std::nullopt;
  pred.uv = *uv;
  const Mat3 R = T_c_w.rotation();
  pred.warp.col(0) = J * (R * point.axis_u_w);
  pred.warp.col(1) = J * (R * point.axis_v_w);
  const auto level = image::choose_search_level(pred.warp, point.source_level, num_levels);
  if (!level) return std::nullopt;
  pred.search_level = *level;
  return pred;
}

namespace {

// The search radius on level `level` and the score limit of a template: find_point's rules.
double level_radius(double radius_px, int level) { return std::max(2.0, radius_px / image::level_scale(level)); }

int score_limit(const image::Template8& t, const FindConfig& config) {
  int max_score = config.max_zmssd;
  if (config.max_zmssd_per_energy > 0) {
    max_score = static_cast<int>(std::min<double>(max_score, config.max_zmssd_per_energy * t.energy()));
  }
  return max_score;
}

// A match below the limit at integer position `pos` of `level`, with its refinement when
// config.subpixel (then never null).
std::optional<FoundPoint> accept(const image::PatchMatch& match, int level, const image::SubPixOutcome* refined,
                                 const FindConfig& config) {
  FoundPoint found;
  found.level = level;
  found.score = match.score;
  Vec2 pos(match.pos.x, match.pos.y);
  AEROPTAM_CHECK(!config.subpixel || refined, "find_point: a match without its refinement");
  if (config.subpixel) {
    found.subpix = refined->status;
    if (refined->status == image::SubPixStatus::kConverged) {
      pos = refined->result.pos;
    } else if (!config.keep_unrefined) {
      return std::nullopt;
    }
  }
  found.uv = image::level_to_zero(pos, level);
  return found;
}

}  // namespace

std::optional<FoundPoint> find_point(const PredictedPoint& pred, const MapPoint& point, const FrameFeatures& source,
                                     const FrameFeatures& target, double radius_px, const FindConfig& config) {
  PointSearchCache none;  // nothing kept: a fresh template and a full search
  return find_point(pred, point, source, target, radius_px, config, none, 0, 0.0);
}

std::optional<FoundPoint> find_point(const PredictedPoint& pred, const MapPoint& point, const FrameFeatures& source,
                                     const FrameFeatures& target, double radius_px, const FindConfig& config,
                                     PointSearchCache& cache, std::uint64_t target_key, double refresh_limit) {
  const auto chosen = image::choose_search_level(pred.warp, point.source_level, target.pyramid.num_levels());
  if (!chosen) return std::nullopt;
  const int level = *chosen;
  // The template: the cached one while its sampling matrix is within refresh_limit of this warp's.
  const bool same_source = cache.tmpl && cache.source == &source && cache.source_kf == point.source_kf &&
                           cache.source_level == point.source_level && cache.source_uv == point.source_uv &&
                           cache.tmpl->search_level == level;
  bool keep = same_source;
  if (keep) {
    const Mat2 m = std::ldexp(1.0, level - point.source_level) * pred.warp.inverse();
    const double limit2 = refresh_limit * refresh_limit;
    for (int c = 0; c < 2 && keep; ++c) keep = (m.col(c) - cache.tmpl->source_per_template.col(c)).squaredNorm() <= limit2;
  }
  if (!keep) {
    cache.tmpl = image::make_warped_template_at_level(source.pyramid, point.source_level,
                                                      image::zero_to_level(point.source_uv, point.source_level),
                                                      pred.warp, level);
    cache.source = &source;
    cache.source_kf = point.source_kf;
    cache.source_level = point.source_level;
    cache.source_uv = point.source_uv;
    cache.subpix.reset();
    cache.target_key = 0;
  }
  if (!cache.tmpl || level >= target.corners.num_levels) return std::nullopt;
  const image::Template8& patch = cache.tmpl->patch;
  const int limit = score_limit(patch, config);
  image::CircleSearchOptions how;
  how.bound = limit;
  const Vec2 centre = image::zero_to_level(pred.uv, level);
  const double radius = level_radius(radius_px, level);
  const auto& img = target.pyramid.level(level);
  const auto& corners = target.corners.levels[static_cast<size_t>(level)];
  // The search: the best of the last circle stands for every corner of it when it lies in this
  // one (a corner of the rest that ties it may still come first in row order).
  const bool again = target_key != 0 && cache.target_key == target_key && cache.limit == limit &&
                     cache.subpixel_on == config.subpixel && cache.subpix_config == config.subpix;
  std::optional<image::PatchMatch> best;
  if (again && (!cache.best || image::SearchCircle(centre, radius).contains(cache.best->pos))) {
    how.skip_centre = cache.centre;
    how.skip_radius = cache.radius;
    if (cache.best) how.bound = cache.best->score + 1;
    best = image::best_in_circle(patch, img, corners, centre, radius, how);
    if (cache.best && (!best || image::better_match(*cache.best, *best))) best = cache.best;
  } else {
    best = image::best_in_circle(patch, img, corners, centre, radius, how);
  }
  const bool same_corner = again && best && cache.best && cache.best->pos == best->pos;
  std::optional<image::SubPixOutcome> refined = same_corner ? cache.refined : std::nullopt;
  if (best && config.subpixel && !refined) {
    if (!cache.subpix) cache.subpix = image::prepare_subpixel(patch);
    refined = image::refine_subpixel_outcome(*cache.subpix, img, Vec2(best->pos.x, best->pos.y), config.subpix);
  }
  cache.target_key = target_key;
  cache.centre = centre;
  cache.radius = radius;
  cache.limit = limit;
  cache.subpixel_on = config.subpixel;
  cache.subpix_config = config.subpix;
  cache.best = best;
  cache.refined = refined;
  if (!best) return std::nullopt;
  return accept(*best, level, cache.refined ? &*cache.refined : nullptr, config);
}


void set_patch_axes(const Camera& camera, const SE3& T_c_w, const Vec2& uv, const Vec3& p_c, MapPoint& point) {
  // Plane through p_c perpendicular to the viewing ray; intersect the rays of uv + (1,0) and
  // uv + (0,1) with it.
  const Vec3 n = p_c.normalized();
  const double d = n.dot(p_c);
  auto on_plane = [&](const Vec2& q) {
    const Vec3 b = camera.unproject(q);
    return Vec3(b * (d / n.dot(b)));
  };
  const Mat3 R_w_c = T_c_w.rotation().transpose();
  point.axis_u_w = R_w_c * (on_plane(uv + Vec2(1, 0)) - p_c);
  point.axis_v_w = R_w_c * (on_plane(uv + Vec2(0, 1)) - p_c);
}

}  // namespace aeroptam::map
