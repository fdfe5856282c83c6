#pragma once
// Quadrotor-like flights through a scene: scripted steps (scene.hpp FlightStep) turned into a
// smooth continuous-time trajectory of the body and the front camera.
//
// Responsible for: position and heading profiles (C2-smooth "smootherstep" velocity ramps,
// constant-speed cruise, rest-to-rest moves), body attitude from acceleration (a quadrotor tilts
// its thrust axis along a + g + drag * v), seeded hover wobble, the camera mounting, and checking
// that a flight keeps clear of obstacles.
// Not responsible for: images (renderer.hpp) or obstacle truth (truth.hpp).
//
// Frames: world z up (metres). Body frame FLU: x forward, y left, z up, origin at the drone's
// centre. Heading (yaw) 0 looks along world +x, counter-clockwise positive. The front camera
// looks along body x: camera z = body x, camera x (right) = body -y, camera y (down) = body -z,
// mounted kCameraOffset ahead of the centre. T_w_c = T_w_b * T_b_c.
#include <cstdint>
#include <string>
#include <vector>

#include "aeroptam/core/lie.hpp"
#include "aeroptam/core/result.hpp"
#include "aeroptam/sim/scene.hpp"

namespace aeroptam::sim {

/// Physical constants of the simulated drone (defaults: an AR.Drone 2.0-sized quadrotor).
struct DroneModel {
  Vec3 camera_offset{0.10, 0.0, 0.0};  // camera centre in the body frame (m)
  double camera_pitch = 0.0;           // downward tilt of the camera about body y (rad)
  double drag = 0.35;                  // linear drag (1/s): the body tilts forward at cruise
  double gravity = 9.81;               // m/s^2
  double min_clearance = 0.05;         // make_flight rejects a camera closer to an obstacle (m)
  /// Camera pose in the body frame.
  SE3 T_b_c() const;
};

/// State of the drone at one instant.
struct FlightState {
  double t = 0.0;        // s since the flight started
  SE3 T_w_b;             // body pose (FLU) in the world
  Vec3 v_w = Vec3::Zero();  // velocity of the body centre (world, m/s)
  Vec3 a_w = Vec3::Zero();  // acceleration of the body centre (world, m/s^2)
  double yaw = 0.0;      // heading (rad)
  double yaw_rate = 0.0; // rad/s
  int phase = 0;         // index into Flight::phases()
};

/// A continuous-time trajectory. Cheap to copy; all methods const and thread-safe.
class Flight {
 public:
  const std::string& name() const { return name_; }
  double duration() const { return duration_; }
  /// State at time t (clamped to [0, duration]).
  FlightState state(double t) const;
  /// Camera pose T_w_c at time t.
  SE3 camera_pose(double t) const;
  /// Velocity of the camera centre in the world (m/s), by a central difference of camera_pose.
  Vec3 camera_velocity(double t) const;
  /// Phase labels: "takeoff", "hover", "<phase>:accelerate", "<phase>:cruise", "<phase>:brake",
  /// "<phase>" (rest-to-rest moves and yaws), "land".
  const std::vector<std::string>& phases() const { return phases_; }
  const DroneModel& drone() const { return drone_; }

 private:
  friend Result<Flight> make_flight(const std::string&, const Scene&, std::uint64_t, const DroneModel&);
  struct Segment {  // translation along a straight line
    enum class Profile { kHold, kRestToRest, kAccelerate, kCruise, kBrake };
    double t0 = 0, T = 0;
    Vec3 p0 = Vec3::Zero(), dir = Vec3::UnitX();
    double length = 0, speed = 0;
    Profile profile = Profile::kHold;
    int phase = 0;
  };
  struct YawSegment {
    double t0 = 0, T = 0, yaw0 = 0, yaw1 = 0;
  };
  struct Wave {  // one sinusoid of the hover wobble
    double amplitude = 0, omega = 0, phase = 0;
  };
  std::string name_;
  double duration_ = 0;
  double ground_z_ = 0;
  double wobble_ = 0;
  DroneModel drone_;
  std::vector<Segment> segments_;
  std::vector<YawSegment> yaw_segments_;
  std::vector<std::string> phases_;
  std::vector<Wave> position_waves_[3];
  std::vector<Wave> attitude_waves_[3];
};

/// Builds the scene's flight `name`. The seed drives the hover wobble only. Errors name the scene
/// file and the flight step: an unknown flight, an approach whose target is never reached along the
/// heading, or a path that brings the camera within drone.min_clearance of an obstacle.
Result<Flight> make_flight(const std::string& name, const Scene& scene, std::uint64_t seed,
                           const DroneModel& drone = {});

}  // namespace aeroptam::sim
