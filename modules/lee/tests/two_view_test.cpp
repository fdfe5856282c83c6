#include "aeroptam/lee/two_view.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "aeroptam/core/lie.hpp"
#include "synthetic.hpp"

namespace aeroptam::lee {
namespace {

using test::deg;

double rotation_error_deg(const Mat3& a, const Mat3& b) {
  return deg(SO3::from_matrix(a * b.transpose()).log().norm());
}
double direction_error_deg(const Vec3& a, const Vec3& b) { return deg(std::atan2(a.cross(b).norm(), a.dot(b))); }

/// Points in view 0: `on_plane` on the plane z = 5 (normal (0, 0, 1), d = 5), `off` at depths
/// 2..8, all inside a 640x480 f = 500 view from both cameras; exact normalised coordinates.
struct Synthetic {
  SE3 T_1_0;
  std::vector<Vec3> p0;
  std::vector<Vec2> n0, n1;
};

Synthetic make(int on_plane, int off, double noise_px, uint32_t seed) {
  Synthetic s;
  s.T_1_0 = SE3(SO3::exp(Vec3(0.03, -0.05, 0.02)), Vec3(0.4, -0.1, 0.2));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.55, 0.55), v(-0.4, 0.4), depth(2.0, 8.0);
  std::normal_distribution<double> noise(0.0, noise_px / 500.0);
  while (static_cast<int>(s.p0.size()) < on_plane + off) {
    const double z = static_cast<int>(s.p0.size()) < on_plane ? 5.0 : depth(rng);
    const Vec3 p(u(rng) * z, v(rng) * z, z);
    const Vec3 q = s.T_1_0 * p;
    if (q.z() <= 0.5 || std::abs(q.x() / q.z()) > 0.6 || std::abs(q.y() / q.z()) > 0.46) continue;
    s.p0.push_back(p);
    s.n0.push_back(p.head<2>() / p.z() + Vec2(noise(rng), noise(rng)));
    s.n1.push_back(q.head<2>() / q.z() + Vec2(noise(rng), noise(rng)));
  }
  return s;
}

TEST(GeometryConfig, ValidateNamesTheField) {
  EXPECT_TRUE(GeometryConfig{}.validate().ok());
  GeometryConfig c;
  c.min_matches = 3;
  EXPECT_NE(c.validate().error().message.find("lee.geometry.min_matches"), std::string::npos);
  c = {};
  c.max_reprojection_px = 0;
  EXPECT_NE(c.validate().error().message.find("lee.geometry.max_reprojection_px"), std::string::npos);
}

TEST(HomographyDecomposition, ExactHomographyGivesTheTrueSolutionAmongFour) {
  const SE3 T(SO3::exp(Vec3(0.03, -0.05, 0.02)), Vec3(0.4, -0.1, 0.2));
  const Vec3 n(0, 0, 1);
  const double d = 5.0;
  const Mat3 H = T.rotation() + T.translation() * n.transpose() / d;
  const auto sols = decompose_homography(H);
  ASSERT_EQ(sols.size(), 4u);
  int found = 0;
  for (const auto& s : sols)
    found += rotation_error_deg(s.R_1_0, T.rotation()) < 1e-6 && (s.t_over_d - T.translation() / d).norm() < 1e-9 &&
             (s.normal_0 - n).norm() < 1e-9;
  EXPECT_EQ(found, 1);
}

/// Noise-free data: a tight RANSAC gate, so that no off-plane point near the plane joins the
/// homography's inliers (they would bias its least-squares refinement).
GeometryConfig exact() {
  GeometryConfig c;
  c.homography_threshold_px = 1e-3;
  return c;
}

TEST(TwoView, RecoversAKnownRotationAndTranslation) {
  const Synthetic s = make(70, 40, 0.0, 1);
  const double baseline = s.T_1_0.translation().norm();
  auto g = estimate_two_view(s.n0, s.n1, 500.0, exact(), baseline);
  ASSERT_TRUE(g.ok()) << g.error().message;
  EXPECT_EQ(g->solutions.size(), 4u);
  // Two "opposites" always fail the visibility test; the false twin may fail it too.
  EXPECT_GE(g->visible.size(), 1u);
  EXPECT_LE(g->visible.size(), 2u);
  EXPECT_NE(std::find(g->visible.begin(), g->visible.end(), g->chosen), g->visible.end());
  EXPECT_FALSE(g->ambiguous);        // the off-plane points separate them
  EXPECT_LT(rotation_error_deg(g->R_1_0, s.T_1_0.rotation()), 1e-5);
  EXPECT_LT((g->t_1_0 - s.T_1_0.translation()).norm(), 1e-6);
  EXPECT_LT((g->normal_0 - Vec3::UnitZ()).norm(), 1e-6);
  EXPECT_NEAR(g->plane_distance, 5.0, 1e-5);
  EXPECT_EQ(g->num_homography_inliers, 70);  // off-plane points are not plane inliers
  // Projection matrices.
  EXPECT_LT((g->P0.leftCols<3>() - Mat3::Identity()).norm(), 1e-15);
  EXPECT_LT((g->P1.col(3) - g->t_1_0).norm(), 1e-15);
}

TEST(TwoView, TriangulationOfNoiseFreeMatchesIsExact) {
  const Synthetic s = make(70, 40, 0.0, 2);
  auto g = estimate_two_view(s.n0, s.n1, 500.0, exact(), s.T_1_0.translation().norm());
  ASSERT_TRUE(g.ok()) << g.error().message;
  const auto tri = triangulate_matches(g->P0, g->P1, s.n0, s.n1, 500.0, {});
  ASSERT_EQ(tri.size(), s.p0.size());
  double worst = 0.0;
  for (size_t i = 0; i < tri.size(); ++i) {
    EXPECT_TRUE(tri[i].valid) << i;
    worst = std::max(worst, (tri[i].p_0 - s.p0[i]).norm() / s.p0[i].norm());
    EXPECT_LT(tri[i].reprojection_px, 1e-4);  // findHomography works in float
  }
  EXPECT_LT(worst, 1e-5);
}

TEST(TwoView, UnitBaselineByDefault) {
  const Synthetic s = make(60, 30, 0.0, 3);
  auto g = estimate_two_view(s.n0, s.n1, 500.0, exact());
  ASSERT_TRUE(g.ok()) << g.error().message;
  EXPECT_NEAR(g->t_1_0.norm(), 1.0, 1e-12);
  const auto tri = triangulate_matches(g->P0, g->P1, s.n0, s.n1, 500.0, {});
  const double scale = 1.0 / s.T_1_0.translation().norm();
  for (size_t i = 0; i < tri.size(); ++i) EXPECT_LT((tri[i].p_0 - scale * s.p0[i]).norm(), 1e-6 * scale * s.p0[i].norm());
}

TEST(TwoView, NoisyMatchesGiveACloseMotion) {
  const Synthetic s = make(150, 80, 0.5, 4);
  auto g = estimate_two_view(s.n0, s.n1, 500.0);
  ASSERT_TRUE(g.ok()) << g.error().message;
  EXPECT_LT(rotation_error_deg(g->R_1_0, s.T_1_0.rotation()), 0.5);
  EXPECT_LT(direction_error_deg(g->t_1_0, s.T_1_0.translation()), 5.0);
  const auto tri = triangulate_matches(g->P0, g->P1, s.n0, s.n1, 500.0, {});
  int valid = 0;
  for (const auto& t : tri) valid += t.valid;
  EXPECT_GT(valid, 0.9 * tri.size());
}

TEST(TwoView, PlanarSceneKeepsTheTrueSolutionAndFlagsTheAmbiguity) {
  const Synthetic s = make(80, 0, 0.0, 5);
  auto g = estimate_two_view(s.n0, s.n1, 500.0);
  ASSERT_TRUE(g.ok()) << g.error().message;
  EXPECT_TRUE(g->ambiguous);
  int true_visible = 0;
  for (int k : g->visible)
    true_visible += rotation_error_deg(g->solutions[static_cast<size_t>(k)].R_1_0, s.T_1_0.rotation()) < 1e-5;
  EXPECT_EQ(true_visible, 1);
}

TEST(TwoView, PointsBehindACameraAreNotValid) {
  Mat34 P0 = Mat34::Zero(), P1 = Mat34::Zero();
  P0.leftCols<3>().setIdentity();
  P1.leftCols<3>().setIdentity();
  P1(0, 3) = -1.0;
  const Vec3 in_front(0.2, 0.1, 4.0), behind(0.2, 0.1, -4.0);
  std::vector<Vec2> n0, n1;
  for (const Vec3& p : {in_front, behind}) {
    n0.push_back(p.head<2>() / p.z());
    const Vec3 q = p + Vec3(-1, 0, 0);
    n1.push_back(q.head<2>() / q.z());
  }
  const auto tri = triangulate_matches(P0, P1, n0, n1, 500.0, {});
  EXPECT_TRUE(tri[0].valid);
  EXPECT_NEAR((tri[0].p_0 - in_front).norm(), 0.0, 1e-9);
  EXPECT_FALSE(tri[1].in_front);
  EXPECT_FALSE(tri[1].valid);
}

TEST(TwoView, ParallaxGateRejectsFarPoints) {
  Mat34 P0 = Mat34::Zero(), P1 = Mat34::Zero();
  P0.leftCols<3>().setIdentity();
  P1.leftCols<3>().setIdentity();
  P1(0, 3) = -0.1;
  const Vec3 far(0.0, 0.0, 100.0);  // 0.06 degrees of parallax
  const Vec3 q = far + Vec3(-0.1, 0, 0);
  const auto tri = triangulate_matches(P0, P1, {far.head<2>() / far.z()}, {q.head<2>() / q.z()}, 500.0, {});
  EXPECT_TRUE(tri[0].in_front);
  EXPECT_LT(tri[0].parallax_deg, 0.1);
  EXPECT_FALSE(tri[0].valid);
}

TEST(TwoView, FailuresAreOneLineErrors) {
  const Synthetic s = make(10, 0, 0.0, 6);
  auto few = estimate_two_view(s.n0, s.n1, 500.0);
  ASSERT_FALSE(few.ok());
  EXPECT_NE(few.error().message.find("too few matches"), std::string::npos);
  // A pure rotation: the homography is R and has no translation.
  Synthetic r = make(60, 30, 0.0, 7);
  const SO3 R = SO3::exp(Vec3(0.02, 0.03, -0.01));
  for (size_t i = 0; i < r.p0.size(); ++i) {
    const Vec3 q = R * r.p0[i];
    r.n1[i] = q.head<2>() / q.z();
  }
  auto rot = estimate_two_view(r.n0, r.n1, 500.0);
  ASSERT_FALSE(rot.ok());
  EXPECT_NE(rot.error().message.find("pure rotation"), std::string::npos) << rot.error().message;
  auto bad = estimate_two_view(s.n0, s.n1, -1.0);
  EXPECT_NE(bad.error().message.find("focal_px"), std::string::npos);
  std::vector<Vec2> shorter(s.n1.begin(), s.n1.end() - 1);
  EXPECT_FALSE(estimate_two_view(s.n0, shorter, 500.0).ok());
}

}  // namespace
}  // namespace aeroptam::lee
