#include "aeroptam/geometry/two_view.hpp"

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "synthetic.hpp"

namespace aeroptam {
namespace {

using test::direction_error_deg;
using test::rotation_error_deg;

enum class SceneKind { kPlanar, kDepth };

struct TwoViewScene {
  SE3 T_1_0;
  std::vector<Vec3> p_0;  // ground truth, view-0 frame
  std::vector<Vec3> bearings0, bearings1;
};

/// Up to n points seen by both cameras: on a tilted plane 2-3 m away (kPlanar) or at random
/// depths 1-5 m (kDepth); observed through `camera` with noise_px per axis, unprojected.
TwoViewScene make_scene(SceneKind kind, const SE3& T_1_0, const Camera& camera, int n, double noise_px,
                        unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, camera.width() - 1.0), v(0.0, camera.height() - 1.0);
  std::uniform_real_distribution<double> depth(1.0, 5.0);
  // Plane n.X = d through (0, 0, 2.5) m, tilted about 17 degrees.
  const Vec3 normal = Vec3(0.25, -0.15, -1.0).normalized();
  const double d = normal.dot(Vec3(0, 0, 2.5));
  TwoViewScene s;
  s.T_1_0 = T_1_0;
  for (int tries = 0; static_cast<int>(s.p_0.size()) < n && tries < 100 * n; ++tries) {
    const Vec3 ray = camera.unproject(Vec2(u(rng), v(rng)));
    Vec3 p0;
    if (kind == SceneKind::kPlanar) {
      p0 = ray * (d / normal.dot(ray));
      if (p0.z() < 2.0 || p0.z() > 3.0) continue;
    } else {
      p0 = ray * (depth(rng) / ray.z());
    }
    const auto uv0 = test::observe(camera, p0, noise_px, rng);
    const auto uv1 = test::observe(camera, T_1_0 * p0, noise_px, rng);
    if (!uv0 || !uv1) continue;
    s.p_0.push_back(p0);
    s.bearings0.push_back(camera.unproject(*uv0));
    s.bearings1.push_back(camera.unproject(*uv1));
  }
  EXPECT_EQ(static_cast<int>(s.p_0.size()), n);
  return s;
}

SE3 default_motion() {
  // Sideways and a little forward, with a 4-degree rotation: about 7 degrees of parallax at 2.5 m.
  return SE3(SO3::exp(test::rad(4.0) * Vec3(0.3, 1.0, -0.2).normalized()), Vec3(-0.30, 0.04, 0.08));
}

/// Median relative error of the triangulated points after scaling by the true baseline.
double median_point_error(const TwoViewResult& r, const TwoViewScene& s) {
  const double scale = s.T_1_0.translation().norm();
  std::vector<double> e;
  for (size_t i = 0; i < s.p_0.size(); ++i)
    if (r.triangulated[i]) e.push_back((r.points_0[i] * scale - s.p_0[i]).norm() / s.p_0[i].norm());
  if (e.empty()) return 1e9;
  std::nth_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2), e.end());
  return e[e.size() / 2];
}

void expect_recovers(const TwoViewResult& r, const TwoViewScene& s) {
  EXPECT_LT(rotation_error_deg(r.T_1_0.so3(), s.T_1_0.so3()), 0.1);
  EXPECT_LT(direction_error_deg(r.T_1_0.translation(), s.T_1_0.translation()), 1.0);
  EXPECT_NEAR(r.T_1_0.translation().norm(), 1.0, 1e-9);
  EXPECT_GT(r.num_inliers, static_cast<int>(0.9 * s.p_0.size()));
  EXPECT_GT(r.num_triangulated, static_cast<int>(0.9 * s.p_0.size()));
  EXPECT_LT(median_point_error(r, s), 0.02);
  EXPECT_GT(r.median_parallax_deg, 3.0);
  EXPECT_LT(r.median_parallax_deg, 12.0);
}

TEST(TwoView, PlanarScenePicksHomographyAndRecoversMotion) {
  const Camera cam = test::pinhole_camera();
  const TwoViewScene s = make_scene(SceneKind::kPlanar, default_motion(), cam, 1000, 0.5, 1);
  const auto r = initialise_two_view(s.bearings0, s.bearings1, cam.fx());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->model, TwoViewModel::kHomography) << "R_H = " << r->ratio_h;
  EXPECT_GT(r->ratio_h, 0.45);
  expect_recovers(*r, s);
}

TEST(TwoView, NonPlanarScenePicksEssentialAndRecoversMotion) {
  const Camera cam = test::pinhole_camera();
  const TwoViewScene s = make_scene(SceneKind::kDepth, default_motion(), cam, 1000, 0.5, 2);
  const auto r = initialise_two_view(s.bearings0, s.bearings1, cam.fx());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->model, TwoViewModel::kEssential) << "R_H = " << r->ratio_h;
  EXPECT_LT(r->ratio_h, 0.45);
  expect_recovers(*r, s);
}

TEST(TwoView, WorksThroughADistortedCamera) {
  const Camera cam = test::radtan_camera();
  for (SceneKind kind : {SceneKind::kPlanar, SceneKind::kDepth}) {
    const TwoViewScene s = make_scene(kind, default_motion(), cam, 1000, 0.5, 3);
    const auto r = initialise_two_view(s.bearings0, s.bearings1, 0.5 * (cam.fx() + cam.fy()));
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->model, kind == SceneKind::kPlanar ? TwoViewModel::kHomography : TwoViewModel::kEssential);
    expect_recovers(*r, s);
  }
}

TEST(TwoView, ToleratesOutlierMatchesAndFlagsThem) {
  const Camera cam = test::pinhole_camera();
  TwoViewScene s = make_scene(SceneKind::kDepth, default_motion(), cam, 1000, 0.5, 4);
  // Replace 25% of the matches in view 1 by random bearings.
  std::mt19937 rng(44);
  std::uniform_real_distribution<double> u(0.0, 639.0), v(0.0, 479.0);
  std::vector<bool> is_outlier(s.p_0.size(), false);
  for (size_t i = 0; i < s.p_0.size(); i += 4) {
    s.bearings1[i] = cam.unproject(Vec2(u(rng), v(rng)));
    is_outlier[i] = true;
  }
  const auto r = initialise_two_view(s.bearings0, s.bearings1, cam.fx());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LT(rotation_error_deg(r->T_1_0.so3(), s.T_1_0.so3()), 0.1);
  EXPECT_LT(direction_error_deg(r->T_1_0.translation(), s.T_1_0.translation()), 1.0);
  int outliers_accepted = 0, inliers_accepted = 0;
  for (size_t i = 0; i < s.p_0.size(); ++i) (is_outlier[i] ? outliers_accepted : inliers_accepted) += r->inliers[i];
  EXPECT_LT(outliers_accepted, 25);  // a random match lands near its epipolar line now and then
  EXPECT_GT(inliers_accepted, 700);
}

TEST(TwoView, RefusesAStaticCamera) {
  const Camera cam = test::pinhole_camera();
  const TwoViewScene s = make_scene(SceneKind::kDepth, SE3(), cam, 1000, 0.5, 5);
  const auto r = initialise_two_view(s.bearings0, s.bearings1, cam.fx());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("parallax"), std::string::npos) << r.error().message;
}

TEST(TwoView, RefusesAPureRotation) {
  const Camera cam = test::pinhole_camera();
  for (SceneKind kind : {SceneKind::kPlanar, SceneKind::kDepth}) {
    const SE3 rotation(SO3::exp(test::rad(6.0) * Vec3(0.2, 1.0, 0.1).normalized()), Vec3::Zero());
    const TwoViewScene s = make_scene(kind, rotation, cam, 1000, 0.5, 6);
    const auto r = initialise_two_view(s.bearings0, s.bearings1, cam.fx());
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("parallax"), std::string::npos) << r.error().message;
  }
}

TEST(TwoView, RefusesTooSmallABaseline) {
  // 1 cm at 2-3 m: well under a degree of parallax.
  const Camera cam = test::pinhole_camera();
  const SE3 tiny(SO3::exp(test::rad(2.0) * Vec3::UnitY()), Vec3(-0.01, 0.0, 0.0));
  const TwoViewScene s = make_scene(SceneKind::kPlanar, tiny, cam, 1000, 0.5, 7);
  const auto r = initialise_two_view(s.bearings0, s.bearings1, cam.fx());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("parallax"), std::string::npos) << r.error().message;
}

TEST(TwoView, RefusesTooFewMatches) {
  const Camera cam = test::pinhole_camera();
  const TwoViewScene s = make_scene(SceneKind::kDepth, default_motion(), cam, 30, 0.5, 8);
  const auto r = initialise_two_view(s.bearings0, s.bearings1, cam.fx());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("too few matches"), std::string::npos) << r.error().message;
}

TEST(TwoView, RejectsBadInput) {
  const std::vector<Vec3> a(60, Vec3::UnitZ()), b(59, Vec3::UnitZ());
  const auto sizes = initialise_two_view(a, b, 500.0);
  ASSERT_FALSE(sizes.ok());
  EXPECT_NE(sizes.error().message.find("bearings1"), std::string::npos) << sizes.error().message;
  const auto focal = initialise_two_view(a, a, -1.0);
  ASSERT_FALSE(focal.ok());
  EXPECT_NE(focal.error().message.find("focal_px"), std::string::npos) << focal.error().message;
  TwoViewConfig config;
  config.homography_ratio = 1.5;
  const auto bad = initialise_two_view(a, a, 500.0, config);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("two_view.homography_ratio"), std::string::npos) << bad.error().message;
}

TEST(TwoView, IsDeterministic) {
  const Camera cam = test::pinhole_camera();
  const TwoViewScene s = make_scene(SceneKind::kDepth, default_motion(), cam, 500, 0.5, 9);
  const auto a = initialise_two_view(s.bearings0, s.bearings1, cam.fx());
  const auto b = initialise_two_view(s.bearings0, s.bearings1, cam.fx());
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->T_1_0.matrix(), b->T_1_0.matrix());
  EXPECT_EQ(a->inliers, b->inliers);
}

}  // namespace
}  // namespace aeroptam
