#include "aeroptam/lee/outline.hpp"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "synthetic.hpp"

namespace aeroptam::lee {
namespace {

/// A point at view-0 pixel uv and distance d along the pinhole ray (f = 500, centre 319.5, 239.5).
LeePoint point(FeatureKind kind, Vec2 uv, double d, double orientation = kNaN) {
  LeePoint p;
  p.kind = kind;
  p.uv0 = uv;
  const Vec3 ray = Vec3((uv.x() - 319.5) / 500.0, (uv.y() - 239.5) / 500.0, 1.0).normalized();
  p.p_c0 = d * ray;
  p.distance = d;
  p.orientation = orientation;
  return p;
}

/// Four MOPS corners of an axis-aligned square with gradients pointing out along the diagonals
/// (a dark object on a bright ground), plus SIFT points on a grid inside at distance d_inside.
void add_object(std::vector<LeePoint>& pts, Vec2 lo, Vec2 hi, double d_corner, double d_inside, int grid = 3) {
  const double q = test::kPi / 4;
  pts.push_back(point(FeatureKind::kMops, lo, d_corner, -3 * q));
  pts.push_back(point(FeatureKind::kMops, {hi.x(), lo.y()}, d_corner, -q));
  pts.push_back(point(FeatureKind::kMops, hi, d_corner, q));
  pts.push_back(point(FeatureKind::kMops, {lo.x(), hi.y()}, d_corner, 3 * q));
  for (int i = 1; i <= grid; ++i)
    for (int j = 1; j <= grid; ++j) {
      const Vec2 uv = lo + Vec2((hi - lo).x() * i / (grid + 1.0), (hi - lo).y() * j / (grid + 1.0));
      pts.push_back(point(FeatureKind::kSift, uv, d_inside));
    }
}

TEST(OutlineConfig, ValidateNamesTheField) {
  EXPECT_TRUE(OutlineConfig{}.validate().ok());
  OutlineConfig c;
  c.min_outline_points = 2;
  EXPECT_NE(c.validate().error().message.find("lee.outline.min_outline_points"), std::string::npos);
  c = {};
  c.canny_high = 10;
  EXPECT_NE(c.validate().error().message.find("lee.outline.canny_high"), std::string::npos);
  ClassificationConfig k;
  k.t2 = 0.05;
  EXPECT_NE(k.validate().error().message.find("lee.classification.t2"), std::string::npos);
}

TEST(Classification, DepthCasesFollowTheThreeEquations) {
  const ClassificationConfig c;  // T1 = 0.1, T2 = 0.3 of D_M
  EXPECT_EQ(depth_case(10.0, 10.0, c), ObstacleType::kClosed);
  EXPECT_EQ(depth_case(10.0, 10.9, c), ObstacleType::kClosed);
  EXPECT_EQ(depth_case(10.0, 9.1, c), ObstacleType::kClosed);
  EXPECT_EQ(depth_case(10.0, 11.5, c), ObstacleType::kClosedConvex);
  EXPECT_EQ(depth_case(10.0, 8.0, c), ObstacleType::kClosedConvex);  // |D_M - D_S|: the interior bulges out
  EXPECT_EQ(depth_case(10.0, 13.5, c), ObstacleType::kOpen);
  EXPECT_EQ(depth_case(10.0, 6.0, c), ObstacleType::kOpen);
  // Relative: the same ratios at another scale give the same cases.
  EXPECT_EQ(depth_case(0.1, 0.115, c), ObstacleType::kClosedConvex);
  EXPECT_EQ(depth_case(0.1, 0.2, c), ObstacleType::kOpen);
}

TEST(Classification, InteriorTypeIsTheMedianCase) {
  const ClassificationConfig c;
  double m = 0;
  const std::vector<double> closed = {5.0, 5.1, 4.9, 7.0};  // one stray far point
  EXPECT_EQ(classify_interior(5.0, closed, c, &m), ObstacleType::kClosed);
  EXPECT_NEAR(m, 0.02, 1e-12);  // median of {0, 0.02, 0.02, 0.4}
  const std::vector<double> convex = {4.0, 4.1, 4.2, 5.0};
  EXPECT_EQ(classify_interior(5.0, convex, c), ObstacleType::kClosedConvex);
  const std::vector<double> open = {9.0, 9.5, 10.0, 5.0, 5.1};
  EXPECT_EQ(classify_interior(5.0, open, c), ObstacleType::kOpen);
  EXPECT_EQ(classify_interior(5.0, {}, c, &m), ObstacleType::kUnknown);
  EXPECT_TRUE(std::isnan(m));
  ClassificationConfig three = c;
  three.min_interior_points = 3;
  EXPECT_EQ(classify_interior(5.0, std::vector<double>{5.0, 5.0}, three), ObstacleType::kUnknown);
}

TEST(Obstacles, SyntheticDepthConfigurations) {
  std::vector<LeePoint> pts;
  add_object(pts, {40, 60}, {140, 160}, 3.0, 3.05);    // box: flat interior -> closed
  add_object(pts, {200, 60}, {260, 200}, 4.0, 3.3);    // pillar: interior 17 % nearer -> closed, convex
  add_object(pts, {330, 40}, {600, 400}, 2.0, 6.0);    // window frame: the wall behind shows -> open
  add_object(pts, {420, 150}, {500, 260}, 6.0, 6.1);   // an object behind the window -> closed, behind
  add_object(pts, {60, 300}, {160, 420}, 5.0, 5.0, 0);  // no interior SIFT point -> unknown
  OutlineConfig oc;
  oc.link_radius_px = 400;  // the window's edges are 270 and 360 px long
  const std::vector<Outline> outlines = mops_outlines(pts, oc);
  ASSERT_EQ(outlines.size(), 5u);
  for (const Outline& o : outlines) {
    EXPECT_EQ(o.points.size(), 4u);
    EXPECT_EQ(o.polygon.size(), 4u);
  }
  EXPECT_NEAR(outlines[0].area_px, 100.0 * 100.0, 1e-6);
  EXPECT_NEAR(outlines[2].distance, 2.0, 1e-12);
  EXPECT_NEAR(outlines[0].centroid_px.x(), 90.0, 1e-9);

  const std::vector<LeeObstacle> obs = build_obstacles(outlines, pts, {});
  ASSERT_EQ(obs.size(), 5u);
  EXPECT_EQ(obs[0].type, ObstacleType::kClosed);
  EXPECT_EQ(obs[0].case1, 9);
  EXPECT_EQ(obs[1].type, ObstacleType::kClosedConvex);
  EXPECT_EQ(obs[1].case2, 9);
  EXPECT_EQ(obs[2].type, ObstacleType::kOpen);
  EXPECT_EQ(obs[3].type, ObstacleType::kClosed);
  EXPECT_EQ(obs[4].type, ObstacleType::kUnknown);
  // The window's interior holds its own 9 grid points and the behind object's 9 (all at ~6).
  EXPECT_EQ(obs[2].interior.size(), 18u);
  EXPECT_NEAR(obs[2].behind_distance, 6.0, 0.1);
  // Repeat behind the opening: the object at 6 is the window's child.
  EXPECT_EQ(obs[3].parent, 2);
  EXPECT_EQ(obs[3].depth_level, 1);
  for (int k : {0, 1, 2, 4}) EXPECT_EQ(obs[static_cast<size_t>(k)].parent, -1);
  // Geometry: a closed object uses its corners and interior; an open one only its frame.
  EXPECT_EQ(obs[0].geometry.point_count, 13);
  EXPECT_EQ(obs[2].geometry.point_count, 4);
  EXPECT_EQ(obs[4].geometry.point_count, 4);
  EXPECT_NEAR(obs[2].geometry.distance_nearest, 2.0, 1e-9);
  EXPECT_NEAR(obs[2].geometry.nearest_w.norm(), 2.0, 1e-9);
  EXPECT_GT(obs[0].geometry.distance_centre, 2.9);
  EXPECT_LT(obs[0].geometry.distance_centre, 3.05);
  EXPECT_LT(obs[0].geometry.centre_w.x(), 0.0);  // left of the image centre
  EXPECT_TRUE((obs[0].geometry.box_min_w.array() <= obs[0].geometry.centre_w.array()).all());
  EXPECT_TRUE((obs[0].geometry.box_max_w.array() >= obs[0].geometry.centre_w.array()).all());
  EXPECT_EQ(obs[3].geometry.cluster, 3);
  EXPECT_STREQ(to_string(obs[1].type), "closed_convex");
}

TEST(Outlines, DepthSeparatesTouchingObjects) {
  // Two squares side by side in the image, one at 3, one at 5: two outlines, not one.
  std::vector<LeePoint> pts;
  add_object(pts, {100, 100}, {160, 160}, 3.0, 3.0, 0);
  add_object(pts, {170, 100}, {230, 160}, 5.0, 5.0, 0);
  EXPECT_EQ(mops_outlines(pts, {}).size(), 2u);
  OutlineConfig loose;
  loose.group_depth_ratio = 1.0;  // anything within 100 % links
  EXPECT_EQ(mops_outlines(pts, loose).size(), 1u);
}

TEST(Outlines, OrientationGateCutsLinksAlongTheGradient) {
  // A triangle of corners whose gradients all point along +x: the horizontal link AB runs along
  // the gradient (0 deg), AC and BC make 58 deg with it.
  std::vector<LeePoint> pts = {point(FeatureKind::kMops, {100, 100}, 3.0, 0.0),
                               point(FeatureKind::kMops, {150, 100}, 3.0, 0.0),
                               point(FeatureKind::kMops, {125, 140}, 3.0, 0.0)};
  OutlineConfig c;
  EXPECT_EQ(mops_outlines(pts, c).size(), 1u);  // AC and BC still connect all three
  c.link_min_angle_deg = 70.0;                   // now every link is "across" the boundary
  EXPECT_EQ(mops_outlines(pts, c).size(), 0u);
  c.link_min_angle_deg = 0.0;  // gate off
  EXPECT_EQ(mops_outlines(pts, c).size(), 1u);
  // Only the orientation line matters, not its sign.
  for (LeePoint& p : pts) p.orientation = test::kPi;
  c.link_min_angle_deg = 70.0;
  EXPECT_EQ(mops_outlines(pts, c).size(), 0u);
}

TEST(Outlines, SmallOrDegenerateGroupsAreDropped) {
  std::vector<LeePoint> pts = {point(FeatureKind::kMops, {100, 100}, 3.0), point(FeatureKind::kMops, {120, 100}, 3.0)};
  EXPECT_TRUE(mops_outlines(pts, {}).empty());  // two points
  pts.push_back(point(FeatureKind::kMops, {140, 100}, 3.0));
  EXPECT_TRUE(mops_outlines(pts, {}).empty());  // collinear: zero area
  pts.push_back(point(FeatureKind::kMops, {120, 104}, 3.0));
  EXPECT_TRUE(mops_outlines(pts, {}).empty());  // 80 px^2 < 100
  pts.push_back(point(FeatureKind::kMops, {120, 120}, 3.0));
  EXPECT_EQ(mops_outlines(pts, {}).size(), 1u);
  // SIFT points never make MOPS outlines.
  std::vector<LeePoint> sift;
  add_object(sift, {100, 100}, {200, 200}, 3.0, 3.0);
  for (LeePoint& p : sift) p.kind = FeatureKind::kSift;
  EXPECT_TRUE(mops_outlines(sift, {}).empty());
}

TEST(Contours, KeypointsOnACannyContourMakeOneOutline) {
  cv::Mat img(240, 320, CV_8U, cv::Scalar(30));
  cv::rectangle(img, cv::Rect(80, 60, 120, 100), cv::Scalar(220), cv::FILLED);
  const OutlineConfig c;
  const auto contours = edge_contours(img, c);
  ASSERT_FALSE(contours.empty());
  for (size_t k = 1; k < contours.size(); ++k) EXPECT_GE(contours[k - 1].size(), contours[k].size());
  // SIFT points: on the rectangle's border (corners, mid-edges), inside (on the object), and off.
  std::vector<LeePoint> pts;
  for (const Vec2& uv : {Vec2(80, 60), Vec2(199, 60), Vec2(199, 159), Vec2(80, 159), Vec2(140, 60), Vec2(80, 110)})
    pts.push_back(point(FeatureKind::kSift, uv, 3.0));
  pts.push_back(point(FeatureKind::kSift, {140, 110}, 3.1));
  pts.push_back(point(FeatureKind::kSift, {130, 100}, 3.0));
  pts.push_back(point(FeatureKind::kSift, {20, 20}, 6.0));
  pts.push_back(point(FeatureKind::kMops, {80, 60}, 3.0));  // MOPS points are not used here
  const std::vector<Outline> outlines = contour_outlines(contours, pts, c);
  ASSERT_EQ(outlines.size(), 1u);  // the inner and outer trace of the edge give one outline
  const Outline& o = outlines[0];
  EXPECT_EQ(o.points, (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_GE(o.contour, 0);
  EXPECT_NEAR(o.area_px, 120.0 * 100.0, 0.06 * 120 * 100);
  EXPECT_NEAR(o.distance, 3.0, 1e-12);
  const auto obs = build_obstacles(outlines, pts, {});
  ASSERT_EQ(obs.size(), 1u);
  EXPECT_EQ(obs[0].interior, (std::vector<int>{6, 7}));
  EXPECT_EQ(obs[0].type, ObstacleType::kClosed);
}

}  // namespace
}  // namespace aeroptam::lee
