#include "aeroptam/system/map_junction.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "aeroptam/core/median.hpp"

namespace aeroptam::system {

OldMapEnd old_map_end(const std::deque<TrackedPose>& recent) {
  const TrackedPose& first = recent.front();
  const TrackedPose& last = recent.back();
  OldMapEnd end{last.T_w_c, last.t, last.depth, std::nullopt, std::nullopt, {}};
  auto velocity = [](const TrackedPose& a, const TrackedPose& b) -> std::optional<Vec3> {
    if (!(b.t > a.t)) return std::nullopt;
    return Vec3((b.T_w_c.translation() - a.T_w_c.translation()) / (b.t - a.t));
  };
  end.velocity_w = velocity(first, last);
  const double t_mid = 0.5 * (first.t + last.t);
  const auto mid = std::min_element(recent.begin(), recent.end(), [&](const TrackedPose& x, const TrackedPose& y) {
    return std::abs(x.t - t_mid) < std::abs(y.t - t_mid);
  });
  const auto v1 = velocity(first, *mid), v2 = velocity(*mid, last);
  if (v1 && v2) {
    end.velocity_w = v2;
    end.acceleration_w = (*v2 - *v1) / (0.5 * (last.t - first.t));
  }
  return end;
}

Vec3 coast(const Vec3& v, const std::optional<Vec3>& a, double dt) {
  const double speed = v.norm();
  if (dt <= 0 || speed <= 0) return Vec3::Zero();
  const double decel = a ? -a->dot(v) / speed : 0.0;  // along the motion, > 0 when slowing down
  if (decel <= 0) return v * dt;
  const double t = std::min(dt, speed / decel);
  return v / speed * (speed * t - 0.5 * decel * t * t);
}

Sim3 join_new_map(const OldMapEnd& o, const NewMapStart& n, const JunctionConfig& config) {
  const double gap = n.t0 - o.t;
  const Vec3 moved_w = o.velocity_w ? coast(*o.velocity_w, o.acceleration_w, gap) : Vec3::Zero();
  // Unit: depths, or speeds while speed over depth stayed about the same.
  double s = o.depth > 0 && n.depth0 > 0 ? o.depth / n.depth0 : 1.0;
  const double base = (n.T_c1_w.inverse().translation() - n.T_c0_w.inverse().translation()).norm();
  const double dt_new = n.t1 - n.t0;
  if (o.velocity_w && o.velocity_w->norm() > 0 && base > 0 && dt_new > 0 && dt_new <= config.max_baseline_s) {
    const double s_speed = o.velocity_w->norm() / (base / dt_new);
    const double change = o.depth > 0 && n.depth0 > 0 ? s_speed / s : 1.0;
    if (change <= config.max_relative_speed_change && change >= 1.0 / config.max_relative_speed_change) s = s_speed;
  }
  // Rotation: the chain over the untracked frames unless the translation's parallax dominated it.
  const bool rotation_seen = o.depth > 0 && moved_w.norm() < config.max_translation_depth_ratio * o.depth;
  const SO3 R_clast_c0 = rotation_seen ? n.R_c0_clast.inverse() : SO3();
  const Vec3 d_clast = o.T_w_c.so3().inverse() * moved_w;
  // Unit from the old scene in the new first view, where the old map has enough of it.
  if (config.view_min_points > 0 && n.depth0 > 0) {
    const SE3 T_c0_wold = (o.T_w_c * SE3(R_clast_c0, d_clast)).inverse();
    const double min_cos = std::cos(config.view_cone_deg * std::numbers::pi / 180.0);
    std::vector<double> depths;
    for (const Vec3& p : o.points_w) {
      const Vec3 p_c = T_c0_wold * p;
      if (p_c.z() > 0 && p_c.z() > min_cos * p_c.norm()) depths.push_back(p_c.z());
    }
    if (static_cast<int>(depths.size()) >= config.view_min_points) s = upper_median(depths) / n.depth0;
  }
  return Sim3(o.T_w_c) * Sim3(1.0, R_clast_c0, d_clast) * Sim3(s, SO3(), Vec3::Zero()) * Sim3(n.T_c0_w);
}

}  // namespace aeroptam::system
