#include "aeroptam/sim/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace aeroptam::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Entry/exit ray parameters of a slab lo <= o + l d <= hi; false when the ray misses it.
bool clip_slab(double o, double d, double lo, double hi, double& enter, double& leave) {
  if (std::abs(d) < 1e-300) return o >= lo && o <= hi;
  double a = (lo - o) / d;
  double b = (hi - o) / d;
  if (a > b) std::swap(a, b);
  enter = std::max(enter, a);
  leave = std::min(leave, b);
  return enter <= leave;
}

struct Visitor {
  const Vec3& p;
  Vec3 operator()(const Box& b) const {
    const Mat3 R = yaw_rotation(b.yaw);
    const Vec3 q = R.transpose() * (p - b.centre);
    const Vec3 h = 0.5 * b.size;
    Vec3 c = q.cwiseMax(-h).cwiseMin(h);
    if (c == q) {  // inside (or on the surface): move along the axis with the smallest gap
      int best = 0;
      double gap = kInf;
      for (int i = 0; i < 3; ++i) {
        const double g = h[i] - std::abs(q[i]);
        if (g < gap) {
          gap = g;
          best = i;
        }
      }
      c[best] = q[best] >= 0 ? h[best] : -h[best];
    }
    return b.centre + R * c;
  }
  Vec3 operator()(const Cylinder& cy) const {
    const Vec2 d(p.x() - cy.base.x(), p.y() - cy.base.y());
    const double r = d.norm();
    const double z = p.z() - cy.base.z();
    const bool inside = r < cy.radius && z > 0 && z < cy.height;
    if (!inside) {
      const Vec2 xy = r > cy.radius ? Vec2(d * (cy.radius / r)) : d;
      const double zc = std::clamp(z, 0.0, cy.height);
      return Vec3(cy.base.x() + xy.x(), cy.base.y() + xy.y(), cy.base.z() + zc);
    }
    const double to_side = cy.radius - r;
    const double to_bottom = z;
    const double to_top = cy.height - z;
    if (to_side <= to_bottom && to_side <= to_top) {
      const Vec2 xy = r > 1e-12 ? Vec2(d * (cy.radius / r)) : Vec2(cy.radius, 0.0);
      return Vec3(cy.base.x() + xy.x(), cy.base.y() + xy.y(), p.z());
    }
    return Vec3(p.x(), p.y(), cy.base.z() + (to_bottom < to_top ? 0.0 : cy.height));
  }
};

}  // namespace

Mat3 yaw_rotation(double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  Mat3 R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  return R;
}

void Aabb::extend(const Aabb& o) {
  min = min.cwiseMin(o.min);
  max = max.cwiseMax(o.max);
}

void Aabb::extend(const Vec3& p) {
  min = min.cwiseMin(p);
  max = max.cwiseMax(p);
}

Vec3 closest_surface_point(const Shape& shape, const Vec3& p) { return std::visit(Visitor{p}, shape); }

double distance_to_surface(const Shape& shape, const Vec3& p) {
  return (closest_surface_point(shape, p) - p).norm();
}

bool contains(const Shape& shape, const Vec3& p) {
  if (const auto* b = std::get_if<Box>(&shape)) {
    const Vec3 q = yaw_rotation(b->yaw).transpose() * (p - b->centre);
    return (q.cwiseAbs().array() < 0.5 * b->size.array()).all();
  }
  const auto& cy = std::get<Cylinder>(shape);
  const double z = p.z() - cy.base.z();
  const Vec2 d(p.x() - cy.base.x(), p.y() - cy.base.y());
  return z > 0 && z < cy.height && d.squaredNorm() < cy.radius * cy.radius;
}

std::optional<double> ray_intersect(const Shape& shape, const Vec3& origin, const Vec3& dir) {
  double enter = 0.0, leave = kInf;
  if (const auto* b = std::get_if<Box>(&shape)) {
    const Mat3 Rt = yaw_rotation(b->yaw).transpose();
    const Vec3 o = Rt * (origin - b->centre);
    const Vec3 d = Rt * dir;
    const Vec3 h = 0.5 * b->size;
    for (int i = 0; i < 3; ++i)
      if (!clip_slab(o[i], d[i], -h[i], h[i], enter, leave)) return std::nullopt;
    return enter;
  }
  const auto& cy = std::get<Cylinder>(shape);
  if (!clip_slab(origin.z(), dir.z(), cy.base.z(), cy.base.z() + cy.height, enter, leave))
    return std::nullopt;
  const Vec2 o(origin.x() - cy.base.x(), origin.y() - cy.base.y());
  const Vec2 d(dir.x(), dir.y());
  const double a = d.squaredNorm();
  const double c = o.squaredNorm() - cy.radius * cy.radius;
  if (a < 1e-300) {
    if (c > 0) return std::nullopt;
    return enter;
  }
  const double bh = o.dot(d);
  const double disc = bh * bh - a * c;
  if (disc < 0) return std::nullopt;
  const double sq = std::sqrt(disc);
  enter = std::max(enter, (-bh - sq) / a);
  leave = std::min(leave, (-bh + sq) / a);
  if (enter > leave) return std::nullopt;
  return enter;
}

bool ray_hits_aabb(const Aabb& box, const Vec3& origin, const Vec3& inv_dir, double max_lambda) {
  double enter = 0.0, leave = max_lambda;
  for (int i = 0; i < 3; ++i) {
    double a = (box.min[i] - origin[i]) * inv_dir[i];
    double b = (box.max[i] - origin[i]) * inv_dir[i];
    if (std::isnan(a) || std::isnan(b)) {  // ray parallel to the slab and on its boundary plane
      if (origin[i] < box.min[i] || origin[i] > box.max[i]) return false;
      continue;
    }
    if (a > b) std::swap(a, b);
    enter = std::max(enter, a);
    leave = std::min(leave, b);
    if (enter > leave) return false;
  }
  return true;
}

Aabb bounds(const Shape& shape) {
  Aabb box;
  if (const auto* b = std::get_if<Box>(&shape)) {
    const Mat3 R = yaw_rotation(b->yaw);
    for (int i = 0; i < 8; ++i) {
      const Vec3 corner(((i & 1) ? 0.5 : -0.5) * b->size.x(), ((i & 2) ? 0.5 : -0.5) * b->size.y(),
                        ((i & 4) ? 0.5 : -0.5) * b->size.z());
      box.extend(b->centre + R * corner);
    }
    return box;
  }
  const auto& cy = std::get<Cylinder>(shape);
  box.extend(cy.base - Vec3(cy.radius, cy.radius, 0));
  box.extend(cy.base + Vec3(cy.radius, cy.radius, cy.height));
  return box;
}

}  // namespace aeroptam::sim
