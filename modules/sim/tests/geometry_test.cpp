// Exact point/ray queries on boxes and cylinders, checked against brute force.
#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "aeroptam/sim/geometry.hpp"

namespace aeroptam::sim {
namespace {

/// Brute force: the nearest of many points sampled on the shape's surface (a fine grid).
double sampled_distance(const Shape& shape, const Vec3& p) {
  double best = 1e300;
  if (const auto* b = std::get_if<Box>(&shape)) {
    const Mat3 R = yaw_rotation(b->yaw);
    const int n = 60;
    for (int f = 0; f < 6; ++f) {
      const int k = f / 2;
      const double s = (f % 2) ? -0.5 : 0.5;
      for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) {
          Vec3 q;
          q[k] = s;
          q[(k + 1) % 3] = -0.5 + static_cast<double>(i) / n;
          q[(k + 2) % 3] = -0.5 + static_cast<double>(j) / n;
          best = std::min(best, (b->centre + R * q.cwiseProduct(b->size) - p).norm());
        }
    }
    return best;
  }
  const auto& c = std::get<Cylinder>(shape);
  const int n = 400, m = 60;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * i / n;
    for (int j = 0; j <= m; ++j) {
      const double z = c.height * j / m;
      best = std::min(best, (c.base + Vec3(c.radius * std::cos(a), c.radius * std::sin(a), z) - p).norm());
      for (double cap : {0.0, c.height}) {  // caps: rings at radius fraction j/m
        const double r = c.radius * j / m;
        best = std::min(best, (c.base + Vec3(r * std::cos(a), r * std::sin(a), cap) - p).norm());
      }
    }
  }
  return best;
}

TEST(Geometry, BoxDistanceMatchesBruteForce) {
  const Shape box = Box{Vec3(1.0, -0.5, 0.4), Vec3(0.8, 0.3, 0.6), 0.7};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int i = 0; i < 60; ++i) {
    const Vec3 p(1.0 + u(rng), -0.5 + u(rng), 0.4 + u(rng));
    const double d = distance_to_surface(box, p);
    EXPECT_NEAR(d, sampled_distance(box, p), 0.01) << p.transpose();
    EXPECT_NEAR((closest_surface_point(box, p) - p).norm(), d, 1e-12);
  }
}

TEST(Geometry, CylinderDistanceMatchesBruteForce) {
  const Shape cyl = Cylinder{Vec3(-0.3, 0.2, 0.1), 0.35, 1.2, 16};
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  for (int i = 0; i < 60; ++i) {
    const Vec3 p(-0.3 + u(rng), 0.2 + u(rng), 0.7 + u(rng));
    EXPECT_NEAR(distance_to_surface(cyl, p), sampled_distance(cyl, p), 0.01) << p.transpose();
  }
}

TEST(Geometry, InsidePointsMeasureToTheNearestFace) {
  const Shape box = Box{Vec3(0, 0, 0), Vec3(2, 4, 6), 0.0};
  EXPECT_TRUE(contains(box, Vec3(0.5, 0, 0)));
  EXPECT_NEAR(distance_to_surface(box, Vec3(0.5, 0, 0)), 0.5, 1e-12);
  const Shape cyl = Cylinder{Vec3(0, 0, 0), 1.0, 4.0, 16};
  EXPECT_TRUE(contains(cyl, Vec3(0.2, 0, 3.9)));
  EXPECT_NEAR(distance_to_surface(cyl, Vec3(0.2, 0, 3.9)), 0.1, 1e-12);
  EXPECT_FALSE(contains(cyl, Vec3(1.01, 0, 1)));
}

TEST(Geometry, RaysEnterWhereTheDistanceVanishes) {
  const std::vector<Shape> shapes = {Box{Vec3(2, 0.3, 0.5), Vec3(0.5, 0.7, 1.0), 0.4}, Cylinder{Vec3(2, -0.2, 0), 0.4, 1.5, 16}};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  int hits = 0;
  for (const Shape& s : shapes)
    for (int i = 0; i < 100; ++i) {
      const Vec3 o(0, 0, 0.6);
      const Vec3 dir = Vec3(1.0, u(rng), u(rng)).normalized();
      const auto l = ray_intersect(s, o, dir);
      if (!l) {
        // A miss: no point along the ray is inside.
        for (double t = 0; t < 4; t += 0.01) EXPECT_FALSE(contains(s, o + t * dir));
        continue;
      }
      ++hits;
      EXPECT_NEAR(distance_to_surface(s, o + *l * dir), 0.0, 1e-9);
      EXPECT_FALSE(contains(s, o + (*l - 1e-6) * dir));
      EXPECT_TRUE(ray_hits_aabb(bounds(s), o, dir.cwiseInverse(), 1e9));
    }
  EXPECT_GT(hits, 50);
  const Shape box = shapes[0];
  EXPECT_EQ(ray_intersect(box, Vec3(2, 0.3, 0.5), Vec3(1, 0, 0)).value(), 0.0);  // from inside
  EXPECT_FALSE(ray_intersect(box, Vec3(0, 0, 0.5), Vec3(-1, 0, 0)).has_value());  // behind
}

}  // namespace
}  // namespace aeroptam::sim
