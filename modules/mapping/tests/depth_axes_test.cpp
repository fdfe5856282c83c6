// A map point's depth uncertainty from the geometry of its measurements (set_depth_axes).
#include <cmath>

#include <gtest/gtest.h>

#include "aeroptam/mapping/mapper.hpp"

namespace aeroptam::mapping {
namespace {

// The source keyframe's camera at the origin looking along z, a point 4 units ahead, and a second
// keyframe `baseline` units to the side (both measuring the point).
struct TwoViews {
  std::vector<map::MapPoint> points;
  std::vector<map::KeyFrame> keyframes;
  explicit TwoViews(double baseline, int source_level = 0) {
    map::MapPoint p;
    p.id = 0;
    p.p_w = Vec3(0, 0, 4);
    p.source_kf = 0;
    p.source_level = source_level;
    points.push_back(p);
    for (int k = 0; k < 2; ++k) {
      map::KeyFrame kf;
      kf.id = k;
      kf.T_c_w = SE3(SO3(), Vec3(-baseline * k, 0, 0));  // camera centre at (baseline k, 0, 0)
      kf.measurements.push_back({0, Vec2::Zero(), source_level, false});
      keyframes.push_back(kf);
    }
  }
  void add_view(const Vec3& centre) {
    map::KeyFrame kf;
    kf.id = static_cast<map::KeyFrameId>(keyframes.size());
    kf.T_c_w = SE3(SO3(), -centre);
    kf.measurements.push_back({0, Vec2::Zero(), 0, false});
    keyframes.push_back(kf);
  }
};

constexpr double kNoise = 1e-3;  // radians

TEST(DepthAxes, TheAxisFollowsTheSourceRayWithTheTriangulationsUncertainty) {
  TwoViews v(0.04);  // a 0.57-degree parallax: a turn on the spot's lever arm against 4 units
  set_depth_axes(v.points, v.keyframes, kNoise);
  const Vec3 a = v.points[0].depth_axis_w;
  const double sine = 0.04 / std::hypot(0.04, 4.0);
  EXPECT_NEAR(a.norm(), 4.0 * kNoise / sine, 1e-9);  // 0.4 units: 10 % of the depth
  EXPECT_NEAR(a.normalized().dot(Vec3(0, 0, 1)), 1.0, 1e-12);
  // A wide second baseline: a short axis.
  TwoViews wide(2.0);
  set_depth_axes(wide.points, wide.keyframes, kNoise);
  EXPECT_NEAR(wide.points[0].depth_axis_w.norm(), 4.0 * kNoise / (2.0 / std::hypot(2.0, 4.0)), 1e-9);
  // The widest of several views decides.
  v.add_view(Vec3(0, 1.0, 0));
  v.add_view(Vec3(0.01, 0, 0));
  set_depth_axes(v.points, v.keyframes, kNoise);
  EXPECT_NEAR(v.points[0].depth_axis_w.norm(), 4.0 * kNoise / (1.0 / std::hypot(1.0, 4.0)), 1e-9);
}

TEST(DepthAxes, CoarseSourcesOutliersAndLonePointsAreLessCertain) {
  TwoViews coarse(0.5, 2);
  set_depth_axes(coarse.points, coarse.keyframes, kNoise);
  TwoViews fine(0.5, 0);
  set_depth_axes(fine.points, fine.keyframes, kNoise);
  EXPECT_NEAR(coarse.points[0].depth_axis_w.norm(), 4.0 * fine.points[0].depth_axis_w.norm(), 1e-9);
  // The second view's measurement rejected by bundle adjustment: only the source is left.
  fine.keyframes[1].measurements[0].outlier = true;
  set_depth_axes(fine.points, fine.keyframes, kNoise);
  EXPECT_NEAR(fine.points[0].depth_axis_w.norm(), 4.0 * kNoise / 1e-3, 1e-9);
  // Bad points are left alone.
  TwoViews bad(0.5);
  bad.points[0].bad = true;
  set_depth_axes(bad.points, bad.keyframes, kNoise);
  EXPECT_TRUE(bad.points[0].depth_axis_w.isZero());
}

TEST(DepthAxes, TheNoiseSettingIsChecked) {
  MapperConfig c;
  EXPECT_TRUE(c.validate());
  c.point_depth_sigma_px = 0.0;  // off
  EXPECT_TRUE(c.validate());
  c.point_depth_sigma_px = -0.3;
  const auto s = c.validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("point_depth_sigma_px"), std::string::npos);
  c.point_depth_sigma_px = 0.3;
  c.uncertain_min_parallax_deg = -1;
  const auto p = c.validate();
  ASSERT_FALSE(p);
  EXPECT_NE(p.error().message.find("uncertain_min_parallax_deg"), std::string::npos);
}

}  // namespace
}  // namespace aeroptam::mapping
