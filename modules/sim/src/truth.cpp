#include "aeroptam/sim/truth.hpp"

#include <cmath>

namespace aeroptam::sim {

SurfacePoint nearest_on_object(const Object& object, const Vec3& p) {
  SurfacePoint best;
  for (const auto& part : object.parts) {
    const Vec3 c = closest_surface_point(part.shape, p);
    const double d = (c - p).norm();
    if (d < best.distance) best = SurfacePoint{d, c};
  }
  return best;
}

NearestObstacle nearest_obstacle(const Scene& scene, const Vec3& p) {
  NearestObstacle best;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const Object& o = scene.objects[i];
    if (!o.obstacle) continue;
    // Lower bound from the bounding box: skip objects that cannot beat the current best.
    const Vec3 q = p.cwiseMax(o.bounds.min).cwiseMin(o.bounds.max);
    if ((q - p).norm() >= best.surface.distance) continue;
    const SurfacePoint s = nearest_on_object(o, p);
    if (s.distance < best.surface.distance) best = NearestObstacle{static_cast<int>(i), s};
  }
  return best;
}

RayHit cast_ray(const Scene& scene, const Vec3& origin, const Vec3& dir) {
  RayHit hit;
  const Vec3 inv = dir.cwiseInverse();
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const Object& o = scene.objects[i];
    if (!o.obstacle) continue;
    if (!ray_hits_aabb(o.bounds, origin, inv, hit.distance)) continue;
    for (const auto& part : o.parts) {
      const auto l = ray_intersect(part.shape, origin, dir);
      if (l && *l < hit.distance) hit = RayHit{static_cast<int>(i), *l};
    }
  }
  return hit;
}

FrameTruth compute_truth(const Scene& scene, const Flight& flight, double t, int frame) {
  FrameTruth r;
  r.frame = frame;
  r.t = t;
  const Vec3 c = flight.camera_pose(t).translation();
  const Vec3 v = flight.camera_velocity(t);
  r.speed = v.norm();
  r.horizontal_speed = std::hypot(v.x(), v.y());
  const NearestObstacle n = nearest_obstacle(scene, c);
  r.nearest_id = n.id;
  r.distance = n.surface.distance;
  if (n.id >= 0 && n.surface.distance > 1e-12) {
    const Vec3 grad = (c - n.surface.point) / n.surface.distance;
    r.closing_speed = -grad.dot(v);
  }
  if (r.speed >= FrameTruth::kMinSpeed) {
    const RayHit h = cast_ray(scene, c, v / r.speed);
    if (h.id >= 0) {
      r.ttc_id = h.id;
      r.ttc = h.distance / r.speed;
    }
  }
  return r;
}

}  // namespace aeroptam::sim
