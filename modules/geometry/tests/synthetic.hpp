#pragma once
// Deterministic synthetic scenes for the geometry tests: cameras, points with known ground
// truth, noisy observations through a Camera model.
#include <cmath>
#include <optional>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/core/lie.hpp"

namespace aeroptam::test {

inline constexpr double kPi = 3.14159265358979323846;
inline double deg(double rad) { return rad * 180.0 / kPi; }
inline double rad(double deg) { return deg * kPi / 180.0; }

inline Camera pinhole_camera() {
  auto cam = Camera::create(640, 480, PinholeParams{500.0, 500.0, 319.5, 239.5});
  EXPECT_TRUE(cam.ok());
  return cam.value();
}

/// A noticeably distorted camera (barrel, with some tangential distortion).
inline Camera radtan_camera() {
  RadTanParams p;
  p.fx = 430.0;
  p.fy = 427.5;
  p.cx = 314.0;
  p.cy = 246.0;
  p.k1 = -0.21;
  p.k2 = 0.045;
  p.p1 = 2e-4;
  p.p2 = -1.5e-4;
  auto cam = Camera::create(640, 480, p);
  EXPECT_TRUE(cam.ok());
  return cam.value();
}

/// Angle of R_a R_b^T, degrees.
inline double rotation_error_deg(const SO3& a, const SO3& b) { return deg((a * b.inverse()).log().norm()); }

/// Angle between two vectors, degrees.
inline double direction_error_deg(const Vec3& a, const Vec3& b) {
  return deg(std::atan2(a.cross(b).norm(), a.dot(b)));
}

/// Pixel of p_c in `camera` with isotropic Gaussian noise of `noise_px` per axis; nullopt when
/// not visible (behind, outside the image with a 2 px margin).
inline std::optional<Vec2> observe(const Camera& camera, const Vec3& p_c, double noise_px, std::mt19937& rng) {
  const auto uv = camera.project(p_c);
  if (!uv || !camera.in_image(*uv, 2.0)) return std::nullopt;
  std::normal_distribution<double> n(0.0, 1.0);
  return Vec2(*uv + noise_px * Vec2(n(rng), n(rng)));
}

/// Camera pose T_c_w at centre C_w looking at target_w (z forward, y down, world up = -y).
inline SE3 look_at(const Vec3& C_w, const Vec3& target_w) {
  const Vec3 z = (target_w - C_w).normalized();
  Vec3 x = Vec3(0, 1, 0).cross(z);  // camera x right for world y pointing "down"
  if (x.norm() < 1e-6) x = Vec3(1, 0, 0);
  x.normalize();
  const Vec3 y = z.cross(x);
  Mat3 R_w_c;
  R_w_c << x, y, z;
  const SE3 T_w_c(SO3::from_matrix(R_w_c), C_w);
  return T_w_c.inverse();
}

inline Vec3 random_unit(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Vec3(n(rng), n(rng), n(rng)).normalized();
}

}  // namespace aeroptam::test
