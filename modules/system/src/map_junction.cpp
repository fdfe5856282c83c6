#include "aeroptam/system/map_junction.hpp"

#include <cmath>

namespace aeroptam::system {

Sim3 join_new_map(const OldMapEnd& o, const NewMapStart& n, const JunctionConfig& config) {
  // The unit: speeds when the camera was moving, else scene depths.
  double s = 1.0;
  const Vec3 c0 = n.T_c0_w.inverse().translation();
  const Vec3 c1 = n.T_c1_w.inverse().translation();
  const double dt_new = n.t1 - n.t0;
  const double v_old = o.velocity_w ? o.velocity_w->norm() : 0.0;
  const bool moving = o.velocity_w && o.depth > 0 && v_old >= config.min_motion_depth_fraction * o.depth &&
                      dt_new > 0 && dt_new <= config.max_baseline_s && (c1 - c0).norm() > 0;
  if (moving) {
    s = v_old / ((c1 - c0).norm() / dt_new);
  } else if (o.depth > 0 && n.depth0 > 0) {
    s = o.depth / n.depth0;
  }
  // Where the first keyframe's camera is in the last tracked camera's frame: moved on at the last
  // velocity (old units), rotated as the thumbnails say.
  const Vec3 moved_w = o.velocity_w ? Vec3(*o.velocity_w * (n.t0 - o.t)) : Vec3::Zero();
  const Vec3 d_clast = o.T_w_c.so3().inverse() * moved_w;
  return Sim3(o.T_w_c) * Sim3(1.0, n.R_c0_clast.inverse(), d_clast) * Sim3(s, SO3(), Vec3::Zero()) * Sim3(n.T_c0_w);
}

}  // namespace aeroptam::system
