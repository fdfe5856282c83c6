// Flights: scripted steps -> smooth quadrotor trajectory.
//
// Speed profiles use the quintic "smootherstep" S(u) = 10u^3 - 15u^4 + 6u^5, whose first and
// second derivatives vanish at both ends: a velocity ramp v = V S(u) starts and ends with zero
// acceleration and zero jerk, so attitude (which follows acceleration) is continuous. A
// rest-to-rest move of length D in time T is p = D S(u) (the minimum-jerk profile; peak speed
// 1.875 D / T). A move at cruise speed V with ramp time Ta is accelerate (V Ta / 2), cruise, brake
// (V Ta / 2).
//
// Attitude (differential flatness of a quadrotor): the thrust axis (body z) is along
// a + g e_z + drag v; body x is the heading direction projected perpendicular to it. Hover wobble
// is a seeded sum of slow sinusoids added to the position (so the attitude follows it) plus small
// independent roll/pitch/yaw sinusoids; it fades in with height after take-off.
#include "aeroptam/sim/flight.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include <fmt/format.h>

#include "aeroptam/sim/truth.hpp"

namespace aeroptam::sim {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

double S(double u) { return u * u * u * (10.0 + u * (-15.0 + 6.0 * u)); }
double dS(double u) { return 30.0 * u * u * (1.0 - u) * (1.0 - u); }
double ddS(double u) { return 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u); }
/// Integral of S from 0 to u.
double IS(double u) { return u * u * u * u * (2.5 + u * (-3.0 + u)); }

std::string flight_error_prefix(const Scene& scene) { return scene.source_file.empty() ? scene.name : scene.source_file; }

}  // namespace

SE3 DroneModel::T_b_c() const {
  // Camera axes in the body frame: z_c = x_b, x_c = -y_b, y_c = -z_b, then pitched down.
  Mat3 R;
  R.col(0) = Vec3(0, -1, 0);
  R.col(1) = Vec3(0, 0, -1);
  R.col(2) = Vec3(1, 0, 0);
  const Mat3 pitch = Eigen::AngleAxisd(camera_pitch, Vec3::UnitY()).toRotationMatrix();
  return SE3(SO3::from_matrix(pitch * R), camera_offset);
}

FlightState Flight::state(double t_in) const {
  const double t = std::clamp(t_in, 0.0, duration_);
  FlightState st;
  st.t = t;
  // Translation.
  Vec3 p = segments_.empty() ? Vec3::Zero() : segments_.front().p0;
  Vec3 v = Vec3::Zero(), a = Vec3::Zero();
  for (const auto& s : segments_) {
    if (t < s.t0) break;
    if (t > s.t0 + s.T && &s != &segments_.back()) continue;
    const double u = s.T > 0 ? std::clamp((t - s.t0) / s.T, 0.0, 1.0) : 1.0;
    double d = 0, dv = 0, da = 0;
    switch (s.profile) {
      case Segment::Profile::kHold: break;
      case Segment::Profile::kRestToRest:
        d = s.length * S(u); dv = s.length / s.T * dS(u); da = s.length / (s.T * s.T) * ddS(u);
        break;
      case Segment::Profile::kAccelerate:
        d = s.speed * s.T * IS(u); dv = s.speed * S(u); da = s.speed / s.T * dS(u);
        break;
      case Segment::Profile::kCruise:
        d = s.speed * s.T * u; dv = s.speed;
        break;
      case Segment::Profile::kBrake:
        d = s.speed * s.T * (u - IS(u)); dv = s.speed * (1.0 - S(u)); da = -s.speed / s.T * dS(u);
        break;
    }
    p = s.p0 + d * s.dir;
    v = dv * s.dir;
    a = da * s.dir;
    st.phase = s.phase;
    break;
  }
  // Heading.
  double yaw = yaw_segments_.empty() ? 0.0 : yaw_segments_.front().yaw0;
  double yaw_rate = 0;
  for (const auto& y : yaw_segments_) {
    if (t < y.t0) break;
    if (t >= y.t0 + y.T) {
      yaw = y.yaw1;
      continue;
    }
    const double u = (t - y.t0) / y.T;
    yaw = y.yaw0 + (y.yaw1 - y.yaw0) * S(u);
    yaw_rate = (y.yaw1 - y.yaw0) / y.T * dS(u);
    break;
  }
  // Wobble w(t), faded in over the first 0.3 m above the ground: p += f w with f = S(u),
  // u = (z - ground) / 0.3, so v += f' w + f w' and a += f'' w + 2 f' w' + f w''.
  const double u_fade = (p.z() - ground_z_) / 0.3;
  double f0 = 1, f1 = 0, f2 = 0;
  if (u_fade <= 0) {
    f0 = 0;
  } else if (u_fade < 1) {
    const double du = v.z() / 0.3, ddu = a.z() / 0.3;
    f0 = S(u_fade);
    f1 = dS(u_fade) * du;
    f2 = ddS(u_fade) * du * du + dS(u_fade) * ddu;
  }
  Vec3 att = Vec3::Zero();
  double att_rate_z = 0;
  for (int k = 0; k < 3; ++k) {
    for (const auto& w : position_waves_[k]) {
      const double arg = w.omega * t + w.phase;
      const double w0 = w.amplitude * std::sin(arg), w1 = w.amplitude * w.omega * std::cos(arg),
                   w2 = -w.amplitude * w.omega * w.omega * std::sin(arg);
      p[k] += f0 * w0;
      v[k] += f1 * w0 + f0 * w1;
      a[k] += f2 * w0 + 2 * f1 * w1 + f0 * w2;
    }
    for (const auto& w : attitude_waves_[k]) {
      att[k] += f0 * w.amplitude * std::sin(w.omega * t + w.phase);
      if (k == 2) att_rate_z += f1 * w.amplitude * std::sin(w.omega * t + w.phase) + f0 * w.amplitude * w.omega * std::cos(w.omega * t + w.phase);
    }
  }
  // Attitude from the thrust direction.
  Vec3 zb = a + Vec3(0, 0, drone_.gravity) + drone_.drag * v;
  zb.normalize();
  const Vec3 heading(std::cos(yaw + att.z()), std::sin(yaw + att.z()), 0.0);
  const Vec3 yb = zb.cross(heading).normalized();
  const Vec3 xb = yb.cross(zb);
  Mat3 R;
  R.col(0) = xb;
  R.col(1) = yb;
  R.col(2) = zb;
  R = R * Eigen::AngleAxisd(att.x(), Vec3::UnitX()).toRotationMatrix() *
      Eigen::AngleAxisd(att.y(), Vec3::UnitY()).toRotationMatrix();
  st.T_w_b = SE3(SO3::from_matrix(R), p);
  st.v_w = v;
  st.a_w = a;
  st.yaw = yaw;
  st.yaw_rate = yaw_rate + att_rate_z;
  return st;
}

SE3 Flight::camera_pose(double t) const { return state(t).T_w_b * drone_.T_b_c(); }

Vec3 Flight::camera_velocity(double t) const {
  constexpr double h = 1e-4;
  const double t0 = std::max(0.0, t - h), t1 = std::min(duration_, t + h);
  if (t1 <= t0) return Vec3::Zero();
  return (camera_pose(t1).translation() - camera_pose(t0).translation()) / (t1 - t0);
}

Result<Flight> make_flight(const std::string& name, const Scene& scene, std::uint64_t seed,
                           const DroneModel& drone) {
  const std::string file = flight_error_prefix(scene);
  const FlightSpec* spec = scene.find_flight(name);
  if (!spec) {
    std::string list;
    for (const auto& f : scene.flights) list += (list.empty() ? "" : ", ") + f.name;
    return make_error(file, "flight", "no flight '" + name + "' in scene '" + scene.name + "' (available: " + list + ")");
  }
  Flight f;
  f.name_ = name;
  f.drone_ = drone;
  f.ground_z_ = spec->start.z();
  f.wobble_ = spec->wobble;
  auto phase_index = [&](const std::string& label) {
    for (std::size_t i = 0; i < f.phases_.size(); ++i)
      if (f.phases_[i] == label) return static_cast<int>(i);
    f.phases_.push_back(label);
    return static_cast<int>(f.phases_.size() - 1);
  };
  Vec3 pos = spec->start;
  double yaw = spec->start_yaw;
  double t = 0;
  auto add = [&](Flight::Segment::Profile profile, double T, const Vec3& dir, double length, double speed,
                 const std::string& label) {
    Flight::Segment s;
    s.t0 = t;
    s.T = T;
    s.p0 = pos;
    s.dir = dir;
    s.length = length;
    s.speed = speed;
    s.profile = profile;
    s.phase = phase_index(label);
    f.segments_.push_back(s);
    switch (profile) {
      case Flight::Segment::Profile::kHold: break;
      case Flight::Segment::Profile::kRestToRest: pos += length * dir; break;
      case Flight::Segment::Profile::kAccelerate:
      case Flight::Segment::Profile::kBrake: pos += 0.5 * speed * T * dir; break;
      case Flight::Segment::Profile::kCruise: pos += speed * T * dir; break;
    }
    t += T;
  };
  auto add_yaw = [&](double t0, double T, double y1) {
    if (T <= 0 || std::abs(y1 - yaw) < 1e-12) {
      yaw = y1;
      return;
    }
    f.yaw_segments_.push_back(Flight::YawSegment{t0, T, yaw, y1});
    yaw = y1;
  };
  // A straight move of the body to `target` at cruise speed V with ramps of Ta.
  auto straight = [&](const Vec3& target, double V, double Ta, const std::string& phase) {
    const Vec3 delta = target - pos;
    const double D = delta.norm();
    if (D < 1e-9) return;
    const Vec3 dir = delta / D;
    if (D >= V * Ta) {
      add(Flight::Segment::Profile::kAccelerate, Ta, dir, 0, V, phase + ":accelerate");
      const double cruise = (D - V * Ta) / V;
      if (cruise > 1e-9) add(Flight::Segment::Profile::kCruise, cruise, dir, 0, V, phase + ":cruise");
      add(Flight::Segment::Profile::kBrake, Ta, dir, 0, V, phase + ":brake");
      pos = target;  // remove rounding drift
    } else {
      add(Flight::Segment::Profile::kRestToRest, std::max(1.875 * D / V, 0.5), dir, D, 0, phase);
    }
  };
  const SE3 T_b_c = drone.T_b_c();
  auto level_camera = [&](const Vec3& body, double heading) {
    return Vec3(body + yaw_rotation(heading) * T_b_c.translation());
  };

  yaw = spec->start_yaw;
  f.yaw_segments_.push_back(Flight::YawSegment{0.0, 0.0, yaw, yaw});
  for (std::size_t i = 0; i < spec->steps.size(); ++i) {
    const FlightStep& s = spec->steps[i];
    const std::string where = fmt::format("flights.{}.steps[{}]", name, i);
    switch (s.kind) {
      case FlightStep::Kind::kHover:
        add(Flight::Segment::Profile::kHold, s.duration, Vec3::UnitX(), 0, 0, s.phase);
        break;
      case FlightStep::Kind::kTakeoff:
      case FlightStep::Kind::kLand: {
        const double z1 = s.kind == FlightStep::Kind::kTakeoff ? s.height : f.ground_z_;
        const double D = z1 - pos.z();
        add(Flight::Segment::Profile::kRestToRest, s.duration, Vec3(0, 0, D >= 0 ? 1.0 : -1.0), std::abs(D), 0, s.phase);
        break;
      }
      case FlightStep::Kind::kYaw: {
        const double y1 = s.yaw_to ? *s.yaw_to : yaw + *s.yaw_by;
        add_yaw(t, s.duration, y1);
        add(Flight::Segment::Profile::kHold, s.duration, Vec3::UnitX(), 0, 0, s.phase);
        break;
      }
      case FlightStep::Kind::kMove: {
        Vec3 target;
        if (s.to) {
          target = *s.to;
        } else {
          const Vec3& b = *s.by;
          target = pos + Vec3(std::cos(yaw) * b.x() - std::sin(yaw) * b.y(),
                              std::sin(yaw) * b.x() + std::cos(yaw) * b.y(), b.z());
        }
        const double t0 = t;
        const double yaw_start = yaw;
        straight(target, s.speed, s.accel_time, s.phase);
        if (s.yaw_to || s.yaw_by) {
          yaw = yaw_start;
          double T = t - t0;
          const double y1 = s.yaw_to ? *s.yaw_to : yaw + *s.yaw_by;
          if (T < 1e-9) {  // a pure turn given as a move: take a second per 45 degrees
            T = std::max(1.0, std::abs(y1 - yaw) / (std::numbers::pi / 4));
            add(Flight::Segment::Profile::kHold, T, Vec3::UnitX(), 0, 0, s.phase);
          }
          add_yaw(t0, T, y1);
        }
        break;
      }
      case FlightStep::Kind::kApproach: {
        const int id = scene.find_object(s.target);
        if (id < 0) return make_error(file, where, "approach target '" + s.target + "' is not an object");
        const Object& target = scene.objects[static_cast<std::size_t>(id)];
        const Vec3 dir(std::cos(yaw), std::sin(yaw), 0.0);
        auto dist_at = [&](double L) { return nearest_on_object(target, level_camera(pos + L * dir, yaw)).distance; };
        // March forward until within stop_distance, then bisect.
        double lo = 0, hi = -1;
        if (dist_at(0) <= s.stop_distance)
          return make_error(file, where, fmt::format("already within stop_distance {} m of '{}'", s.stop_distance, s.target));
        for (double L = 0.01; L < 50.0; L += 0.01) {
          if (dist_at(L) <= s.stop_distance) {
            hi = L;
            break;
          }
          lo = L;
        }
        if (hi < 0)
          return make_error(file, where, fmt::format("flying along heading {:.1f} deg never comes within {} m of '{}'",
                                                     yaw * 180.0 / std::numbers::pi, s.stop_distance, s.target));
        for (int k = 0; k < 60; ++k) {
          const double mid = 0.5 * (lo + hi);
          (dist_at(mid) <= s.stop_distance ? hi : lo) = mid;
        }
        straight(pos + lo * dir, s.speed, s.accel_time, s.phase);
        break;
      }
    }
  }
  f.duration_ = t;
  if (f.duration_ <= 0) return make_error(file, "flights." + name, "the flight has zero duration");
  // The clearance check below walks the whole flight (50 Hz): a day-long hover or a crawling move
  // would run for hours before the first frame.
  constexpr double kMaxDurationS = 3600.0;
  if (!(f.duration_ <= kMaxDurationS))
    return make_error(file, "flights." + name,
                      fmt::format("the flight lasts {:.0f} s, expected at most {:.0f} s (a step's duration or speed?)",
                                  f.duration_, kMaxDurationS));

  // Seeded wobble: three slow sinusoids per axis, RMS about `wobble` metres horizontally, half
  // vertically; attitude wobble about 0.4 deg roll/pitch and 0.25 deg yaw per 15 mm of wobble.
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ULL + 0x5151);
  auto uniform = [&](double a, double b) {
    return a + (b - a) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
  };
  const double scale = spec->wobble / 0.015;
  for (int k = 0; k < 3; ++k) {
    const double amp = spec->wobble * (k == 2 ? 0.5 : 1.0) / std::sqrt(1.5);
    for (int j = 0; j < 3; ++j)
      f.position_waves_[k].push_back({amp * uniform(0.6, 1.0), kTwoPi * uniform(0.08, 0.45), uniform(0, kTwoPi)});
    const double att = scale * (k == 2 ? 0.25 : 0.4) * std::numbers::pi / 180.0 / std::sqrt(1.5);
    for (int j = 0; j < 3; ++j)
      f.attitude_waves_[k].push_back({att * uniform(0.6, 1.0), kTwoPi * uniform(0.3, 1.6), uniform(0, kTwoPi)});
  }

  // Clearance check along the whole flight: never inside any solid, never too near an obstacle.
  for (double tc = 0; tc <= f.duration_; tc += 0.02) {
    const Vec3 c = f.camera_pose(tc).translation();
    const std::string phase = f.phases_[static_cast<std::size_t>(f.state(tc).phase)];
    for (const Object& o : scene.objects)
      for (const Part& part : o.parts)
        if (contains(part.shape, c))
          return make_error(file, "flights." + name,
                            fmt::format("the camera is inside '{}' at t = {:.2f} s (phase {})", o.name, tc, phase));
    const NearestObstacle n = nearest_obstacle(scene, c);
    if (n.id >= 0 && n.surface.distance < drone.min_clearance)
      return make_error(file, "flights." + name,
                        fmt::format("the camera comes within {:.3f} m of '{}' at t = {:.2f} s (phase {}); keep at least {} m",
                                    n.surface.distance, scene.objects[static_cast<std::size_t>(n.id)].name, tc, phase,
                                    drone.min_clearance));
  }
  return f;
}

}  // namespace aeroptam::sim
