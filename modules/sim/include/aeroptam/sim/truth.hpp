#pragma once
// Obstacle ground truth of a simulated flight: per frame, the nearest obstacle, the distance from
// the camera centre to its surface, speeds and the time to collision.
//
// Responsible for: exact distances from a point to scene objects (via geometry.hpp), the first
// obstacle hit along a ray, and the per-frame truth rows written to truth.csv.
// Not responsible for: estimating anything from images (that is perception's job; this is what it
// is scored against).
//
// Obstacles are the scene objects with `obstacle` set: furniture, pillars, display cases and walls
// (type "wall"), but not floor and ceiling. Distances are from the camera centre (metres).
#include <limits>
#include <vector>

#include "aeroptam/sim/flight.hpp"
#include "aeroptam/sim/scene.hpp"

namespace aeroptam::sim {

/// The point of an object's surface closest to p, and its distance.
struct SurfacePoint {
  double distance = std::numeric_limits<double>::infinity();
  Vec3 point = Vec3::Zero();
};
SurfacePoint nearest_on_object(const Object& object, const Vec3& p);

/// Nearest obstacle to p; id -1 when the scene has none.
struct NearestObstacle {
  int id = -1;  // index into Scene::objects
  SurfacePoint surface;
};
NearestObstacle nearest_obstacle(const Scene& scene, const Vec3& p);

/// First obstacle along origin + lambda * dir (dir unit), lambda >= 0; id -1 when none.
struct RayHit {
  int id = -1;
  double distance = std::numeric_limits<double>::infinity();
};
RayHit cast_ray(const Scene& scene, const Vec3& origin, const Vec3& dir);

/// One row of truth.csv.
struct FrameTruth {
  int frame = 0;
  double t = 0.0;
  int nearest_id = -1;
  double distance = std::numeric_limits<double>::infinity();  // camera centre to nearest surface (m)
  double horizontal_speed = 0.0;  // |camera velocity in the x-y plane| (m/s)
  double speed = 0.0;             // |camera velocity| (m/s)
  /// Rate of decrease of `distance` (m/s, positive when closing): -grad(distance) . v.
  double closing_speed = 0.0;
  /// Time to collision along the current velocity: distance to the first obstacle hit by the ray
  /// from the camera centre along v, divided by |v| (s). Infinite when nothing is hit or the
  /// camera moves slower than kMinSpeed.
  double ttc = std::numeric_limits<double>::infinity();
  int ttc_id = -1;                // obstacle hit by that ray, -1 when none
  static constexpr double kMinSpeed = 0.02;  // m/s
};

/// Truth of the camera at time t of the flight.
FrameTruth compute_truth(const Scene& scene, const Flight& flight, double t, int frame);

}  // namespace aeroptam::sim
