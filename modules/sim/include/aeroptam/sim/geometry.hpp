#pragma once
// Solid primitives of the simulated scenes and the exact geometry queries on them.
//
// Responsible for: the two primitive shapes (a box turned about the vertical axis, a vertical
// cylinder), exact point-to-surface distances, closest points, ray intersections and bounding
// boxes. These are the ground truth of obstacle distances and times to collision (truth.hpp) and of
// the shadows baked by the renderer.
// Not responsible for: materials, rendering, or anything about cameras.
//
// World frame: z up, metres, floor at z = 0. A box may be turned only about z ("yaw"), a cylinder
// always stands upright: furniture, walls and pillars need nothing else, and both keep the distance
// functions exact and cheap.
#include <optional>
#include <variant>

#include "aeroptam/core/types.hpp"

namespace aeroptam::sim {

/// A box: centre (world, metres), full edge lengths along its own x, y, z, and a rotation of
/// `yaw` radians about the world z axis (counter-clockwise seen from above).
struct Box {
  Vec3 centre = Vec3::Zero();
  Vec3 size = Vec3::Ones();
  double yaw = 0.0;
};

/// An upright cylinder: centre of its bottom cap (world, metres), radius and height (metres).
/// `sides` is only for rendering (the prism drawn); the geometry queries use the true circle.
struct Cylinder {
  Vec3 base = Vec3::Zero();
  double radius = 0.5;
  double height = 1.0;
  int sides = 16;
};

using Shape = std::variant<Box, Cylinder>;

/// Axis-aligned bounding box (world).
struct Aabb {
  Vec3 min = Vec3::Constant(1e300);
  Vec3 max = Vec3::Constant(-1e300);
  void extend(const Aabb& o);
  void extend(const Vec3& p);
  bool empty() const { return min.x() > max.x(); }
};

/// The point of the shape's surface closest to p (when p is inside, the nearest surface point).
Vec3 closest_surface_point(const Shape& shape, const Vec3& p);
/// Euclidean distance from p to the shape's surface (>= 0; also for p inside the solid).
double distance_to_surface(const Shape& shape, const Vec3& p);
/// True when p lies strictly inside the solid.
bool contains(const Shape& shape, const Vec3& p);
/// Smallest ray parameter lambda >= 0 at which origin + lambda * dir enters the solid (dir need
/// not be unit; lambda is in units of |dir|). An origin inside the solid gives 0.
std::optional<double> ray_intersect(const Shape& shape, const Vec3& origin, const Vec3& dir);
/// Ray against an axis-aligned box: true when the ray meets it for some lambda in [0, max_lambda].
bool ray_hits_aabb(const Aabb& box, const Vec3& origin, const Vec3& inv_dir, double max_lambda);
Aabb bounds(const Shape& shape);

/// Rotation about z by yaw (radians).
Mat3 yaw_rotation(double yaw);

}  // namespace aeroptam::sim
