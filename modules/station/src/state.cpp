#include "aeroptam/station/state.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace aeroptam::station {
namespace {

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json vec3(const Vec3& v) { return nlohmann::json::array({num(v.x()), num(v.y()), num(v.z())}); }

nlohmann::json row_major(const SE3& T) {
  const Mat4 M = T.matrix();
  nlohmann::json a = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a.push_back(num(M(r, c)));
  return a;
}

template <class A>
nlohmann::json ints(const A& a) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto v : a) j.push_back(v);
  return j;
}

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

}  // namespace

std::optional<std::array<double, 4>> project_box(const Camera& camera, const SE3& T_c_w, const Vec3& box_min_w,
                                                 const Vec3& box_max_w) {
  if (!box_min_w.allFinite() || !box_max_w.allFinite()) return std::nullopt;
  double u0 = std::numeric_limits<double>::infinity(), v0 = u0, u1 = -u0, v1 = -u0;
  for (int i = 0; i < 8; ++i) {
    const Vec3 p_w((i & 1) ? box_max_w.x() : box_min_w.x(), (i & 2) ? box_max_w.y() : box_min_w.y(),
                   (i & 4) ? box_max_w.z() : box_min_w.z());
    const Vec3 p_c = T_c_w * p_w;
    if (p_c.z() <= 1e-6) return std::nullopt;
    const auto uv = camera.project(p_c);
    if (!uv) return std::nullopt;
    u0 = std::min(u0, uv->x());
    v0 = std::min(v0, uv->y());
    u1 = std::max(u1, uv->x());
    v1 = std::max(v1, uv->y());
  }
  const double w = camera.width() - 1.0, h = camera.height() - 1.0;
  if (u1 < 0 || v1 < 0 || u0 > w || v0 > h) return std::nullopt;
  return std::array<double, 4>{std::clamp(u0, 0.0, w), std::clamp(v0, 0.0, h), std::clamp(u1, 0.0, w),
                               std::clamp(v1, 0.0, h)};
}

void WarningLog::add(const perception::PerceptionFrame& frame) {
  for (const auto& ev : frame.events) {
    if (ev.kind == perception::WarningEvent::Kind::kStart) {
      WarningEpisode e;
      e.obstacle_id = ev.obstacle_id;
      e.t_start = ev.t_start;
      e.distance = e.min_distance = ev.distance;
      e.ttc = ev.ttc;
      e.metres_per_map_unit = ev.metres_per_map_unit;
      episodes_.push_back(e);
      continue;
    }
    // An end closes the active episode of its obstacle (one at most: the engine never starts a
    // second warning for an id that has one).
    const auto it = std::find_if(episodes_.begin(), episodes_.end(),
                                 [&](const WarningEpisode& e) { return !e.t_end && e.obstacle_id == ev.obstacle_id; });
    if (it == episodes_.end()) continue;  // started before the station was attached
    it->t_end = ev.t;
    it->end_reason = ev.reason;
    it->distance = ev.distance;
    it->min_distance = std::min(it->min_distance, ev.min_distance);
    it->ttc = ev.ttc;
  }
  if (frame.tracked) {
    for (auto& e : episodes_) {
      if (e.t_end) continue;
      const auto o = std::find_if(frame.obstacles.begin(), frame.obstacles.end(),
                                  [&](const perception::Obstacle& ob) { return ob.id == e.obstacle_id; });
      if (o == frame.obstacles.end()) continue;
      e.distance = perception::rule_distance(*o, mode_);
      e.min_distance = std::min(e.min_distance, e.distance);
      e.ttc = o->ttc;
      if (frame.metres_per_map_unit) e.metres_per_map_unit = *frame.metres_per_map_unit;
    }
  }
  std::erase_if(episodes_, [&](const WarningEpisode& e) { return e.t_end && frame.t - *e.t_end > hold_s_; });
}

std::vector<WarningEpisode> WarningLog::recent(double t) const {
  std::vector<WarningEpisode> out;
  for (const auto& e : episodes_)
    if (!e.t_end || t - *e.t_end <= hold_s_) out.push_back(e);
  std::stable_sort(out.begin(), out.end(), [](const WarningEpisode& a, const WarningEpisode& b) { return a.t_start < b.t_start; });
  return out;
}

nlohmann::json state_json(const FrameCapture& c, const Camera& camera, const PlaybackState& playback,
                          const StationTelemetry& telemetry) {
  const auto& r = c.result;
  nlohmann::json j;
  j["seq"] = telemetry.seq;
  j["frame"] = r.index;
  j["t"] = num(r.t);
  j["status"] = tracking::to_string(r.status);
  j["message"] = r.message;
  j["finished"] = telemetry.finished;
  j["live"] = playback.live;
  j["paused"] = playback.paused;
  j["speed"] = num(playback.speed);
  j["fps"] = num(telemetry.fps);
  j["latency_ms"] = num(telemetry.latency_ms);
  j["tracking_ms"] = num(c.tracking_ms);
  j["image"] = {{"width", camera.width()}, {"height", camera.height()}};
  j["corners"] = ints(r.corners);
  j["thresholds"] = ints(r.thresholds);
  j["attempted"] = ints(r.attempted);
  j["found"] = ints(r.found);
  nlohmann::json pts = nlohmann::json::array();
  for (const auto& m : r.measurements) {
    // Whole tenths of a pixel are plenty for a display and keep the document small.
    pts.push_back({std::round(m.uv.x() * 10) / 10, std::round(m.uv.y() * 10) / 10, m.level});
  }
  j["points"] = std::move(pts);
  j["pose"] = r.T_c_w ? nlohmann::json{{"T_w_c", row_major(r.T_c_w->inverse())}} : nlohmann::json(nullptr);
  j["keyframes"] = c.keyframes;
  j["map_points"] = c.map_points;
  j["map_version"] = c.map_version;

  nlohmann::json obstacles = nlohmann::json::array();
  nlohmann::json warnings = nlohmann::json::array();
  const char* units = "map units";  // not a std::string: GCC 12 -O3 reports a false -Wrestrict
  double scale = 1.0;
  if (c.perception) {
    const auto& pf = *c.perception;
    if (pf.metres_per_map_unit && *pf.metres_per_map_unit > 0) {
      units = "m";
      scale = *pf.metres_per_map_unit;
    }
    std::vector<const perception::Obstacle*> order;
    for (const auto& o : pf.obstacles) order.push_back(&o);
    // By TTC, the most urgent first; obstacles that are not closing last, nearest first.
    std::stable_sort(order.begin(), order.end(), [](const perception::Obstacle* a, const perception::Obstacle* b) {
      const bool fa = std::isfinite(a->ttc) && a->ttc >= 0, fb = std::isfinite(b->ttc) && b->ttc >= 0;
      if (fa != fb) return fa;
      if (fa && a->ttc != b->ttc) return a->ttc < b->ttc;
      return a->distance_nearest < b->distance_nearest;
    });
    for (const auto* o : order) {
      nlohmann::json box_uv = nullptr;
      if (r.T_c_w && !c.perception_stale) {
        if (const auto b = project_box(camera, *r.T_c_w, o->box_min_w, o->box_max_w)) box_uv = {(*b)[0], (*b)[1], (*b)[2], (*b)[3]};
      }
      obstacles.push_back({{"id", o->id},
                           {"points", o->point_count},
                           {"centre", vec3(o->centre_w)},
                           {"box_min", vec3(o->box_min_w)},
                           {"box_max", vec3(o->box_max_w)},
                           {"distance_centre", num(o->distance_centre * scale)},
                           {"distance_nearest", num(o->distance_nearest * scale)},
                           {"azimuth_deg", num(o->azimuth * kRadToDeg)},
                           {"elevation_deg", num(o->elevation * kRadToDeg)},
                           {"closing_speed", num(o->closing_speed * scale)},
                           {"ttc", num(o->ttc)},
                           {"in_corridor", o->in_corridor},
                           {"warning", o->warning},
                           {"box_uv", box_uv}});
    }
    for (const int id : pf.active_warnings) {
      const auto it = std::find_if(pf.obstacles.begin(), pf.obstacles.end(), [&](const auto& o) { return o.id == id; });
      nlohmann::json w = {{"obstacle_id", id}};
      if (it != pf.obstacles.end()) {
        w["distance"] = num(perception::rule_distance(*it, c.distance_mode) * scale);
        w["distance_centre"] = num(it->distance_centre * scale);
        w["distance_nearest"] = num(it->distance_nearest * scale);
        w["ttc"] = num(it->ttc);
      } else {
        w["distance"] = nullptr;
        w["ttc"] = nullptr;
      }
      warnings.push_back(std::move(w));
    }
    j["warning_thresh"] = num(pf.warning_thresh * scale);
    j["horizontal_speed"] = num(pf.horizontal_speed * scale);
  } else {
    j["warning_thresh"] = nullptr;
    j["horizontal_speed"] = nullptr;
  }
  j["units"] = units;
  j["perception_stale"] = c.perception_stale;
  j["obstacles"] = std::move(obstacles);
  j["warnings"] = std::move(warnings);
  nlohmann::json recent = nlohmann::json::array();
  for (const auto& e : c.recent_warnings) {
    // In metres when that warning's map had a known scale, else in its map's units.
    const double s = e.metres_per_map_unit > 0 ? e.metres_per_map_unit : 1.0;
    recent.push_back({{"obstacle_id", e.obstacle_id},
                      {"active", !e.t_end.has_value()},
                      {"t_start", num(e.t_start)},
                      {"t_end", e.t_end ? num(*e.t_end) : nlohmann::json(nullptr)},
                      {"reason", e.t_end ? nlohmann::json(e.end_reason) : nlohmann::json(nullptr)},
                      {"distance", num(e.distance * s)},
                      {"min_distance", num(e.min_distance * s)},
                      {"ttc", num(e.ttc)},
                      {"units", e.metres_per_map_unit > 0 ? "m" : "map units"}});
  }
  j["recent_warnings"] = std::move(recent);
  return j;
}

nlohmann::json map_json(const map::MapSnapshot& snapshot, const std::vector<std::pair<double, Vec3>>& trajectory) {
  nlohmann::json points = nlohmann::json::array();
  for (const auto& p : snapshot.points) {
    if (!p.p_w.allFinite()) continue;
    points.push_back({p.p_w.x(), p.p_w.y(), p.p_w.z(), p.source_level});
  }
  nlohmann::json keyframes = nlohmann::json::array();
  for (const auto& kf : snapshot.keyframes) keyframes.push_back({{"id", kf.id}, {"T_w_c", row_major(kf.T_c_w.inverse())}});
  nlohmann::json traj = nlohmann::json::array();
  for (const auto& [t, p] : trajectory) traj.push_back({num(t), num(p.x()), num(p.y()), num(p.z())});
  return {{"version", snapshot.version},
          {"units", "map units"},
          {"points", std::move(points)},
          {"keyframes", std::move(keyframes)},
          {"trajectory", std::move(traj)}};
}

}  // namespace aeroptam::station
