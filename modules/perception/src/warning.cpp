#include "aeroptam/perception/warning.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

namespace aeroptam::perception {
namespace {
Error field_error(const std::string& field, const std::string& what) {
  return make_error("", "perception.warning." + field, what);
}
}  // namespace

Status WarningConfig::validate() const {
  if (!(warning_factor_s > 0.0)) return field_error("warning_factor_s", "expected > 0 seconds");
  if (!(hysteresis_s >= 0.0)) return field_error("hysteresis_s", "expected >= 0 seconds");
  if (start_frames < 1) return field_error("start_frames", "expected >= 1");
  if (clear_frames < 1) return field_error("clear_frames", "expected >= 1");
  if (!(tracking_lost_timeout_s >= 0.0)) return field_error("tracking_lost_timeout_s", "expected >= 0 seconds (0 = keep warnings while lost)");
  if (!(corridor_half_angle_deg > 0.0 && corridor_half_angle_deg <= 180.0))
    return field_error("corridor_half_angle_deg", "expected in (0, 180]");
  if (!(path_half_width_s >= 0.0)) return field_error("path_half_width_s", "expected >= 0 seconds (0 = off)");
  if (path_min_points < 1) return field_error("path_min_points", "expected at least 1");
  if (!(path_half_angle_deg >= 0.0 && path_half_angle_deg < 90.0))
    return field_error("path_half_angle_deg", "expected in [0, 90) degrees");
  return {};
}

double rule_distance(const Obstacle& o, DistanceMode mode) {
  return mode == DistanceMode::kNearest ? o.distance_nearest : o.distance_centre;
}

WarningEngine::WarningEngine(WarningConfig config) : config_(config) {
  const Status s = config_.validate();
  AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
}

void WarningEngine::reset() { states_.clear(); }

std::vector<int> WarningEngine::active_ids() const {
  std::vector<int> ids;
  for (const auto& [id, st] : states_)
    if (st.active) ids.push_back(id);
  return ids;
}

std::vector<WarningEvent> WarningEngine::update(double t, int64_t frame, double speed, std::vector<Obstacle>& obstacles,
                                                double metres_per_map_unit) {
  if (!std::isfinite(speed) || speed < 0.0) speed = 0.0;
  const double thresh = config_.warning_factor_s * speed;
  const double end_thresh = (config_.warning_factor_s + config_.hysteresis_s) * speed;
  std::vector<WarningEvent> ends, starts;
  std::set<int> seen;

  for (Obstacle& o : obstacles) {
    if (o.id < 0) continue;
    seen.insert(o.id);
    const double d = rule_distance(o, config_.distance);
    const bool distance_ok = std::isfinite(d);
    const bool corridor_ok = !config_.corridor || o.in_corridor;
    const bool closing_ok = !config_.require_closing || o.closing_speed > 0.0;

    WarningEvent ev;
    ev.obstacle_id = o.id;
    ev.t = t;
    ev.frame = frame;
    ev.distance = d;
    ev.distance_centre = o.distance_centre;
    ev.distance_nearest = o.distance_nearest;
    ev.ttc = o.ttc;
    ev.speed = speed;
    ev.warning_thresh = thresh;
    ev.metres_per_map_unit = metres_per_map_unit;

    State& st = states_[o.id];
    if (!st.active) {
      const bool start_ok = distance_ok && speed > 0.0 && d < thresh && corridor_ok && closing_ok;
      st.start_count = start_ok ? st.start_count + 1 : 0;
      if (st.start_count >= config_.start_frames) {
        st.active = true;
        st.clear_count = 0;
        st.min_distance = d;
        ev.kind = WarningEvent::Kind::kStart;
        ev.t_start = t;
        ev.frame_start = frame;
        ev.lead_time = o.ttc;
        ev.min_distance = d;
        ev.reason = "threshold";
        st.start = ev;
        starts.push_back(ev);
      }
    } else {
      const bool clear = !distance_ok || d > end_thresh || !corridor_ok || !closing_ok;
      st.clear_count = clear ? st.clear_count + 1 : 0;
      if (distance_ok) st.min_distance = std::min(st.min_distance, d);
      if (st.clear_count >= config_.clear_frames) {
        ev.kind = WarningEvent::Kind::kEnd;
        ev.t_start = st.start.t;
        ev.frame_start = st.start.frame;
        ev.lead_time = st.start.lead_time;
        ev.min_distance = st.min_distance;
        ev.reason = "clear";
        ends.push_back(ev);
        st.active = false;
        st.start_count = 0;
        st.clear_count = 0;
      }
    }
    st.last = ev;
    o.warning = st.active;
  }

  // Obstacles not seen this frame: a missing frame counts as clear.
  for (auto it = states_.begin(); it != states_.end();) {
    State& st = it->second;
    if (seen.count(it->first)) {
      ++it;
      continue;
    }
    if (st.active && ++st.clear_count >= config_.clear_frames) {
      ends.push_back(end_event(st, t, frame, "lost"));
      st.active = false;
    }
    if (!st.active) {
      it = states_.erase(it);
    } else {
      ++it;
    }
  }
  std::sort(ends.begin(), ends.end(), [](const auto& a, const auto& b) { return a.obstacle_id < b.obstacle_id; });
  std::sort(starts.begin(), starts.end(), [](const auto& a, const auto& b) { return a.obstacle_id < b.obstacle_id; });
  ends.insert(ends.end(), starts.begin(), starts.end());
  return ends;
}

WarningEvent WarningEngine::end_event(const State& st, double t, int64_t frame, const char* reason) {
  WarningEvent ev = st.last;
  ev.kind = WarningEvent::Kind::kEnd;
  ev.t = t;
  ev.frame = frame;
  ev.t_start = st.start.t;
  ev.frame_start = st.start.frame;
  ev.lead_time = st.start.lead_time;
  ev.min_distance = st.min_distance;
  ev.reason = reason;
  return ev;
}

std::vector<WarningEvent> WarningEngine::finish(double t, int64_t frame) { return end_all(t, frame, "finish"); }

std::vector<WarningEvent> WarningEngine::end_all(double t, int64_t frame, const char* reason) {
  std::vector<WarningEvent> out;
  for (auto& [id, st] : states_) {
    if (!st.active) continue;
    out.push_back(end_event(st, t, frame, reason));
  }
  states_.clear();
  return out;
}

}  // namespace aeroptam::perception
