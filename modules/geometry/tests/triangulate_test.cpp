#include "aeroptam/geometry/triangulate.hpp"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "synthetic.hpp"

namespace aeroptam {
namespace {

/// Two cameras 0.4 m apart looking at a region about 3 m away, in a non-trivial world frame.
struct Rig {
  SE3 T_c0_w = test::look_at(Vec3(1.0, -0.5, 0.2), Vec3(1.3, 0.1, 3.5));
  SE3 T_c1_w = test::look_at(Vec3(1.4, -0.45, 0.25), Vec3(1.3, 0.1, 3.5));
};

Vec3 random_point(std::mt19937& rng) {
  std::uniform_real_distribution<double> xy(-0.8, 0.8), z(2.0, 4.5);
  return Vec3(1.3 + xy(rng), 0.1 + xy(rng), z(rng));
}

TEST(Triangulate, ExactOnNoiseFreeBearings) {
  Rig rig;
  std::mt19937 rng(1);
  for (int k = 0; k < 200; ++k) {
    const Vec3 p_w = random_point(rng);
    TriangulationInfo info;
    const auto p = triangulate(rig.T_c0_w, rig.T_c1_w, (rig.T_c0_w * p_w).normalized(), (rig.T_c1_w * p_w).normalized(),
                               {}, &info);
    ASSERT_TRUE(p.has_value()) << to_string(info.status);
    EXPECT_LT((*p - p_w).norm(), 1e-9);
    EXPECT_EQ(info.status, TriangulationStatus::kOk);
    EXPECT_GT(info.parallax_deg, 4.0);
    EXPECT_LT(info.max_residual_rad, 1e-9);
  }
}

TEST(Triangulate, BoundedErrorWithNoise) {
  // 0.5 px at f = 500 on both bearings: the depth error is about depth^2 * noise / (f * baseline).
  Rig rig;
  const Camera cam = test::pinhole_camera();
  std::mt19937 rng(2);
  double sum2 = 0.0;
  int n = 0;
  for (int k = 0; k < 500; ++k) {
    const Vec3 p_w = random_point(rng);
    const auto uv0 = test::observe(cam, rig.T_c0_w * p_w, 0.5, rng);
    const auto uv1 = test::observe(cam, rig.T_c1_w * p_w, 0.5, rng);
    if (!uv0 || !uv1) continue;
    const auto p = triangulate(rig.T_c0_w, rig.T_c1_w, cam.unproject(*uv0), cam.unproject(*uv1));
    ASSERT_TRUE(p.has_value());
    const double depth = (rig.T_c0_w * p_w).z();
    const double expected_sigma = depth * depth * (0.5 * std::sqrt(2.0) / 500.0) / 0.4;
    EXPECT_LT((*p - p_w).norm(), 6.0 * expected_sigma + 1e-3);
    sum2 += ((*p - p_w).norm() / expected_sigma) * ((*p - p_w).norm() / expected_sigma);
    ++n;
  }
  ASSERT_GT(n, 400);
  EXPECT_LT(std::sqrt(sum2 / n), 2.0);  // normalised RMS error of order 1
}

TEST(Triangulate, ReportsCheiralityAndParallax) {
  Rig rig;
  const Vec3 p_w(1.3, 0.1, 3.5);
  const Vec3 b0 = (rig.T_c0_w * p_w).normalized();
  const Vec3 b1 = (rig.T_c1_w * p_w).normalized();
  TriangulationInfo info;
  // Flipped bearings: the intersection is behind both cameras.
  EXPECT_FALSE(triangulate(rig.T_c0_w, rig.T_c1_w, -b0, -b1, {}, &info).has_value());
  EXPECT_EQ(info.status, TriangulationStatus::kBehindCamera);
  // Demanding more parallax than the rig gives.
  TriangulationOptions strict;
  strict.min_parallax_deg = 30.0;
  EXPECT_FALSE(triangulate(rig.T_c0_w, rig.T_c1_w, b0, b1, strict, &info).has_value());
  EXPECT_EQ(info.status, TriangulationStatus::kLowParallax);
  EXPECT_NEAR(info.parallax_deg, test::direction_error_deg(p_w - rig.T_c0_w.inverse().translation(),
                                                           p_w - rig.T_c1_w.inverse().translation()),
              1e-9);
  // Identical cameras: the rays are parallel and nothing can be triangulated.
  EXPECT_FALSE(triangulate(rig.T_c0_w, rig.T_c0_w, b0, b0, {}, &info).has_value());
  // Non-finite input.
  EXPECT_FALSE(triangulate(rig.T_c0_w, rig.T_c1_w, Vec3(NAN, 0, 1), b1, {}, &info).has_value());
  EXPECT_EQ(info.status, TriangulationStatus::kDegenerate);
  // A residual gate rejects inconsistent rays.
  TriangulationOptions gated;
  gated.max_residual_rad = 1e-3;
  const Vec3 off = (b1 + Vec3(0.02, 0.0, 0.0)).normalized();
  EXPECT_FALSE(triangulate(rig.T_c0_w, rig.T_c1_w, b0, off, gated, &info).has_value());
  EXPECT_EQ(info.status, TriangulationStatus::kLargeResidual);
}

TEST(Triangulate, WorksForBearingsWiderThanAHemisphere) {
  // Bearings with z < 0 (a fisheye looking sideways): the DLT on bearings does not need z > 0.
  const SE3 T_c0_w;
  const SE3 T_c1_w(SO3(), Vec3(-0.5, 0.0, 0.0));
  const Vec3 p_w(2.0, 0.3, -1.0);
  const auto p = triangulate(T_c0_w, T_c1_w, (T_c0_w * p_w).normalized(), (T_c1_w * p_w).normalized());
  ASSERT_TRUE(p.has_value());
  EXPECT_LT((*p - p_w).norm(), 1e-9);
}

TEST(TriangulateMultiview, BeatsTwoViewWithMoreObservations) {
  const Camera cam = test::pinhole_camera();
  std::mt19937 rng(3);
  std::vector<SE3> poses;
  for (int k = 0; k < 8; ++k) poses.push_back(test::look_at(Vec3(-0.6 + 0.15 * k, 0.05 * k, 0.0), Vec3(0, 0, 3.0)));
  double err2_multi = 0.0, err2_two = 0.0;
  int n = 0;
  for (int j = 0; j < 300; ++j) {
    std::uniform_real_distribution<double> xy(-0.7, 0.7), z(2.0, 4.0);
    const Vec3 p_w(xy(rng), xy(rng), z(rng));
    std::vector<SE3> T;
    std::vector<Vec3> b;
    for (const SE3& pose : poses) {
      const auto uv = test::observe(cam, pose * p_w, 0.5, rng);
      if (!uv) continue;
      T.push_back(pose);
      b.push_back(cam.unproject(*uv));
    }
    if (T.size() < 6) continue;
    TriangulationInfo info;
    const auto p = triangulate_multiview(T, b, {}, &info);
    ASSERT_TRUE(p.has_value()) << to_string(info.status);
    const auto p2 = triangulate(T.front(), T.back(), b.front(), b.back());
    ASSERT_TRUE(p2.has_value());
    err2_multi += (*p - p_w).squaredNorm();
    err2_two += (*p2 - p_w).squaredNorm();
    ++n;
  }
  ASSERT_GT(n, 200);
  EXPECT_LT(err2_multi, 0.7 * err2_two);
}

TEST(TriangulateMultiview, ExactOnNoiseFreeAndRejectsBadInput) {
  std::vector<SE3> T;
  std::vector<Vec3> b;
  const Vec3 p_w(0.2, -0.1, 3.0);
  for (int k = 0; k < 4; ++k) {
    T.push_back(test::look_at(Vec3(0.2 * k, 0.0, 0.0), Vec3(0, 0, 3)));
    b.push_back((T.back() * p_w).normalized());
  }
  const auto p = triangulate_multiview(T, b);
  ASSERT_TRUE(p.has_value());
  EXPECT_LT((*p - p_w).norm(), 1e-9);
  TriangulationInfo info;
  EXPECT_FALSE(triangulate_multiview({T[0]}, {b[0]}, {}, &info).has_value());
  EXPECT_EQ(info.status, TriangulationStatus::kDegenerate);
  EXPECT_FALSE(triangulate_multiview(T, {b[0], b[1]}, {}, &info).has_value());
  EXPECT_EQ(info.status, TriangulationStatus::kDegenerate);
  TriangulationOptions bad;
  bad.min_parallax_deg = -1;
  EXPECT_FALSE(bad.validate().ok());
  EXPECT_NE(bad.validate().error().message.find("triangulation.min_parallax_deg"), std::string::npos);
}

}  // namespace
}  // namespace aeroptam
