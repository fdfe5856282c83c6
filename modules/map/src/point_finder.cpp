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

std::optional<FoundPoint> find_point(const PredictedPoint& pred, const MapPoint& point, const FrameFeatures& source,
                                     const FrameFeatures& target, double radius_px, const FindConfig& config,
                                     int search_level_override) {
  const Vec2 src_pos = image::zero_to_level(point.source_uv, point.source_level);
  std::optional<image::WarpedTemplate> tmpl;
  if (search_level_override >= 0) {
    tmpl = image::make_warped_template_at_level(source.pyramid, point.source_level, src_pos, pred.warp,
                                                search_level_override);
  } else {
    tmpl = image::make_warped_template(source.pyramid, point.source_level, src_pos, pred.warp,
                                       target.pyramid.num_levels());
  }
  if (!tmpl) return std::nullopt;
  const int level = tmpl->search_level;
  if (level >= target.corners.num_levels) return std::nullopt;
  const Vec2 centre = image::zero_to_level(pred.uv, level);
  const double radius = std::max(2.0, radius_px / image::level_scale(level));
  const auto& img = target.pyramid.level(level);
  int max_score = config.max_zmssd;
  if (config.max_zmssd_per_energy > 0) {
    max_score = static_cast<int>(std::min<double>(max_score, config.max_zmssd_per_energy * tmpl->patch.energy()));
  }
  const auto match = image::search_in_circle(tmpl->patch, img, target.corners.levels[static_cast<size_t>(level)],
                                             centre, radius, max_score);
  if (!match) return std::nullopt;
  FoundPoint found;
  found.level = level;
  found.score = match->score;
  Vec2 pos(match->pos.x, match->pos.y);
  if (config.subpixel) {
    const auto o = image::refine_subpixel_outcome(tmpl->patch, img, pos, config.subpix);
    found.subpix = o.status;
    if (o.status == image::SubPixStatus::kConverged) {
      pos = o.result.pos;
    } else if (!config.keep_unrefined) {
      return std::nullopt;
    }
  }
  found.uv = image::level_to_zero(pos, level);
  return found;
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
