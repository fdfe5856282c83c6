// Flights: quadrotor-like trajectories with the properties the issue asks for.
#include <cmath>
#include <numbers>
#include <string>

#include <gtest/gtest.h>

#include "aeroptam/sim/flight.hpp"
#include "aeroptam/sim/truth.hpp"

namespace aeroptam::sim {
namespace {

constexpr double kDt = 1.0 / 30.0;

Scene builtin(const std::string& name) {
  auto s = load_builtin_scene(name);
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  return s.ok() ? std::move(s.value()) : Scene{};
}

bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }
bool ends_with(const std::string& s, const std::string& p) {
  return s.size() >= p.size() && s.compare(s.size() - p.size(), p.size(), p) == 0;
}

/// Seconds of continuous approach (distance strictly falling frame to frame at 30 Hz) before the
/// camera first comes within `within` metres of obstacle `id`; -1 when it never does.
double approach_before_within(const Scene& scene, const Flight& f, int id, double within) {
  const Object& o = scene.objects[static_cast<std::size_t>(id)];
  double prev = 1e300, approaching_since = 0;
  for (double t = 0; t <= f.duration(); t += kDt) {
    const double d = nearest_on_object(o, f.camera_pose(t).translation()).distance;
    if (d >= prev) approaching_since = t;
    prev = d;
    if (d < within) return t - approaching_since;
  }
  return -1;
}

TEST(Flight, EverySceneHasAFlightThatApproachesAnObstacleForMoreThanThreeSeconds) {
  for (const char* name : {"meeting-room", "hallway", "atrium"}) {
    const Scene scene = builtin(name);
    double best = -1;
    std::string which;
    for (const auto& spec : scene.flights) {
      auto f = make_flight(spec.name, scene, 1);
      ASSERT_TRUE(f.ok()) << f.error().message;
      for (std::size_t id = 0; id < scene.objects.size(); ++id) {
        if (!scene.objects[id].obstacle) continue;
        const double s = approach_before_within(scene, *f, static_cast<int>(id), 0.5);
        if (s > best) {
          best = s;
          which = spec.name + " -> " + scene.objects[id].name;
        }
      }
    }
    EXPECT_GT(best, 3.0) << name << ": best " << which;
  }
}

TEST(Flight, DefaultApproachStopsAboutFortyCentimetresFromTheChair) {
  const Scene scene = builtin("meeting-room");
  ASSERT_EQ(scene.default_flight, "approach-chairs");
  auto f = make_flight("approach-chairs", scene, 1);
  ASSERT_TRUE(f.ok()) << f.error().message;
  const int chair = scene.find_object("chair-end-west");
  ASSERT_GE(chair, 0);
  EXPECT_GT(approach_before_within(scene, *f, chair, 0.5), 4.0);
  double closest = 1e9;
  for (double t = 0; t <= f->duration(); t += kDt)
    closest = std::min(closest, nearest_on_object(scene.objects[static_cast<std::size_t>(chair)], f->camera_pose(t).translation()).distance);
  EXPECT_NEAR(closest, 0.4, 0.04);  // wobble is a couple of centimetres
  EXPECT_GT(f->duration(), 15.0);
  EXPECT_LT(f->duration(), 25.0);
}

TEST(Flight, CruiseSpeedsAreThoseOfAQuadrotorFlyingIndoors) {
  for (const char* name : {"meeting-room", "hallway", "atrium"}) {
    const Scene scene = builtin(name);
    for (const auto& spec : scene.flights) {
      auto f = make_flight(spec.name, scene, 2);
      ASSERT_TRUE(f.ok()) << f.error().message;
      int cruise = 0;
      double vmax = 0;
      for (double t = 0; t <= f->duration(); t += kDt) {
        const FlightState s = f->state(t);
        const std::string& phase = f->phases()[static_cast<std::size_t>(s.phase)];
        const double vh = std::hypot(s.v_w.x(), s.v_w.y());
        vmax = std::max(vmax, s.v_w.norm());
        if (!ends_with(phase, ":cruise")) continue;
        if (!(starts_with(phase, "approach") || starts_with(phase, "pass") || starts_with(phase, "forward"))) continue;
        ++cruise;
        EXPECT_GE(vh, 0.3) << name << "/" << spec.name << " t=" << t;
        EXPECT_LE(vh, 1.5) << name << "/" << spec.name << " t=" << t;
      }
      EXPECT_LE(vmax, 1.6) << name << "/" << spec.name;
      if (spec.name == scene.default_flight) {
        EXPECT_GT(cruise, 15) << name << "/" << spec.name;
      }
    }
  }
}

TEST(Flight, FrontCameraLooksAlongTheHeadingAndTheBodyTiltsWithAcceleration) {
  const Scene scene = builtin("meeting-room");
  auto f = make_flight("approach-chairs", scene, 1);
  ASSERT_TRUE(f.ok()) << f.error().message;
  // On the ground at the start (no wobble): level, heading +x.
  const SE3 T0 = f->camera_pose(0.0);
  EXPECT_NEAR(T0.rotation().col(2).dot(Vec3::UnitX()), 1.0, 1e-9);   // optical axis = forward
  EXPECT_NEAR(T0.rotation().col(0).dot(-Vec3::UnitY()), 1.0, 1e-9);  // image x = body right
  EXPECT_NEAR(T0.rotation().col(1).dot(-Vec3::UnitZ()), 1.0, 1e-9);  // image y = down
  EXPECT_NEAR(T0.translation().x() - f->state(0).T_w_b.translation().x(), 0.10, 1e-9);

  bool saw_accel = false, saw_brake = false;
  for (double t = 0; t <= f->duration(); t += kDt) {
    const FlightState s = f->state(t);
    const std::string& phase = f->phases()[static_cast<std::size_t>(s.phase)];
    const Vec3 zb = s.T_w_b.rotation().col(2);
    const Vec3 heading(std::cos(s.yaw), std::sin(s.yaw), 0);
    const double a_fwd = s.a_w.dot(heading);
    if (std::abs(a_fwd) < 0.25) continue;
    // Thrust axis leans into the acceleration plus linear drag: pitch ~ atan((a + k v) / g), give
    // or take the attitude wobble (a fraction of a degree).
    const double pitch = std::atan2(zb.dot(heading), zb.z());
    const double expected = std::atan2(a_fwd + f->drone().drag * s.v_w.dot(heading), s.a_w.z() + 9.81);
    EXPECT_NEAR(pitch, expected, 0.02) << phase << " t=" << t;
    saw_accel |= phase == "approach:accelerate" && pitch > 0.02;
    saw_brake |= phase == "approach:brake" && pitch < -0.02;
  }
  EXPECT_TRUE(saw_accel);
  EXPECT_TRUE(saw_brake);
}

TEST(Flight, SmoothStateWithConsistentDerivativesAndSeededWobble) {
  const Scene scene = builtin("meeting-room");
  auto a = make_flight("survey", scene, 7);
  auto b = make_flight("survey", scene, 7);
  auto c = make_flight("survey", scene, 8);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  double max_diff_seed = 0;
  for (double t = 0.05; t < a->duration() - 0.05; t += 0.1) {
    const FlightState s = a->state(t);
    const double h = 1e-4;
    const Vec3 v_num = (a->state(t + h).T_w_b.translation() - a->state(t - h).T_w_b.translation()) / (2 * h);
    const Vec3 a_num = (a->state(t + h).v_w - a->state(t - h).v_w) / (2 * h);
    EXPECT_LT((v_num - s.v_w).norm(), 1e-5) << t;
    EXPECT_LT((a_num - s.a_w).norm(), 1e-3) << t;
    EXPECT_EQ(s.T_w_b.translation(), b->state(t).T_w_b.translation());  // same seed, same flight
    max_diff_seed = std::max(max_diff_seed, (s.T_w_b.translation() - c->state(t).T_w_b.translation()).norm());
    // No jumps between frames: less than 1.6 m/s * 1/30 s of travel, a few degrees of turn.
    const SE3 d = a->camera_pose(t).inverse() * a->camera_pose(t + kDt);
    EXPECT_LT(d.translation().norm(), 1.6 * kDt);
    EXPECT_LT(d.so3().log().norm(), 4.0 * std::numbers::pi / 180.0);
  }
  EXPECT_GT(max_diff_seed, 0.002);  // the seed changes the wobble
  EXPECT_LT(max_diff_seed, 0.1);    // ... and only the wobble
}

TEST(Flight, BadFlightsAreRejectedWithTheStep) {
  Scene scene = builtin("meeting-room");
  auto unknown = make_flight("loop-the-loop", scene, 1);
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().message.find("approach-chairs"), std::string::npos);  // lists the flights

  FlightSpec away = *scene.find_flight("approach-chairs");
  away.name = "away";
  away.start_yaw = std::numbers::pi;  // turned round: the chair is behind, the approach never ends
  scene.flights.push_back(away);
  auto r = make_flight("away", scene, 1);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("flights.away.steps[2]"), std::string::npos) << r.error().message;

  FlightSpec crash = *scene.find_flight("approach-chairs");
  crash.name = "crash";
  crash.steps[2].stop_distance = 0.4;
  crash.steps.insert(crash.steps.begin() + 3, FlightStep{});
  crash.steps[3].kind = FlightStep::Kind::kMove;
  crash.steps[3].by = Vec3(1.0, 0, 0);  // straight into the chair
  scene.flights.push_back(crash);
  auto c = make_flight("crash", scene, 1);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.error().message.find("chair-end-west"), std::string::npos) << c.error().message;
}

TEST(Truth, ClosingSpeedIsTheRateOfDecreaseOfTheDistance) {
  const Scene scene = builtin("meeting-room");
  auto f = make_flight("approach-chairs", scene, 1);
  ASSERT_TRUE(f.ok());
  int checked = 0;
  for (double t = 1.0; t < f->duration() - 1.0; t += 0.25) {
    const FrameTruth a = compute_truth(scene, *f, t, 0);
    const double h = 1e-3;
    const FrameTruth p = compute_truth(scene, *f, t - h, 0), n = compute_truth(scene, *f, t + h, 0);
    if (p.nearest_id != a.nearest_id || n.nearest_id != a.nearest_id) continue;
    EXPECT_NEAR(a.closing_speed, -(n.distance - p.distance) / (2 * h), 2e-3) << t;
    ++checked;
    if (std::isfinite(a.ttc)) {
      // The obstacle ahead along the velocity is at least as far as the nearest surface.
      EXPECT_GE(a.ttc * a.speed, a.distance - 1e-9);
      EXPECT_GE(a.ttc_id, 0);
    }
  }
  EXPECT_GT(checked, 40);
  // Mid-cruise towards the chair: the velocity ray hits the chair and TTC = gap / speed.
  const int chair = scene.find_object("chair-end-west");
  bool saw = false;
  for (double t = 4.5; t < 7.0; t += 0.1) {
    const FrameTruth a = compute_truth(scene, *f, t, 0);
    if (a.ttc_id != chair) continue;
    const Vec3 c = f->camera_pose(t).translation();
    const Vec3 v = f->camera_velocity(t);
    const auto hit = ray_intersect(scene.objects[static_cast<std::size_t>(chair)].parts[1].shape, c, v.normalized());
    if (hit) {
      EXPECT_NEAR(a.ttc, *hit / v.norm(), 0.05);
    }
    saw = true;
  }
  EXPECT_TRUE(saw);
}

}  // namespace
}  // namespace aeroptam::sim
