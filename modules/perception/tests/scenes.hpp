#pragma once
// Synthetic scenes for the perception tests: boxes of points, straight-line flights.
#include <random>
#include <vector>

#include "aeroptam/core/lie.hpp"

namespace aeroptam::perception::testing_scenes {

/// n points uniformly inside the box centre +- half (seeded), appended to out.
inline void box_points(const Vec3& centre, const Vec3& half, int n, uint32_t seed, std::vector<Vec3>& out) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < n; ++i) out.push_back(centre + Vec3(u(rng) * half.x(), u(rng) * half.y(), u(rng) * half.z()));
}

/// A camera looking along world +x with world z up: camera z = world x, camera x = world -y,
/// camera y = world -z (so the first-camera up (0,-1,0) maps to world +z).
inline SE3 camera_looking_along_x(const Vec3& position_w) {
  Mat3 R_w_c;
  R_w_c.col(0) = Vec3(0, -1, 0);
  R_w_c.col(1) = Vec3(0, 0, -1);
  R_w_c.col(2) = Vec3(1, 0, 0);
  return SE3(SO3::from_matrix(R_w_c), position_w);
}

}  // namespace aeroptam::perception::testing_scenes
