#include "aeroptam/lee/lee.hpp"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "aeroptam/perception/perception.hpp"
#include "synthetic.hpp"

namespace aeroptam::lee {
namespace {

using test::deg;

double rotation_error_deg(const Mat3& a, const Mat3& b) {
  return deg(SO3::from_matrix(a * b.transpose()).log().norm());
}
double direction_error_deg(const Vec3& a, const Vec3& b) { return deg(std::atan2(a.cross(b).norm(), a.dot(b))); }

/// The rendered pair, shared by the tests (rendering is deterministic).
class LeePair : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    camera_ = new Camera(test::pinhole());
    scene_ = new test::Scene(test::make_scene());
    view0_ = new test::Rendered(test::render(scene_->panels, *camera_, SE3()));
    view1_ = new test::Rendered(test::render(scene_->panels, *camera_, test::view1_pose()));
  }
  static void TearDownTestSuite() {
    delete camera_;
    delete scene_;
    delete view0_;
    delete view1_;
  }
  static double baseline() { return test::view1_pose().translation().norm(); }
  static double true_depth(const Vec2& uv) {
    return view0_->depth.at<double>(static_cast<int>(std::lround(uv.y())), static_cast<int>(std::lround(uv.x())));
  }
  static Camera* camera_;
  static test::Scene* scene_;
  static test::Rendered* view0_;
  static test::Rendered* view1_;
};
Camera* LeePair::camera_ = nullptr;
test::Scene* LeePair::scene_ = nullptr;
test::Rendered* LeePair::view0_ = nullptr;
test::Rendered* LeePair::view1_ = nullptr;

TEST(LeeConfig, ValidateNamesTheNestedField) {
  EXPECT_TRUE(LeeConfig{}.validate().ok());
  LeeConfig c;
  c.mops.sigma_o = -1;
  EXPECT_NE(c.validate().error().message.find("lee.mops.sigma_o"), std::string::npos);
  c = {};
  c.classification.t2 = 0.05;
  EXPECT_NE(c.validate().error().message.find("lee.classification.t2"), std::string::npos);
  c = {};
  c.sift.ratio = 2.0;
  EXPECT_NE(c.validate().error().message.find("lee.sift.ratio"), std::string::npos);
  LeeObstacleDetectorConfig d;
  d.frame_gap = 0;
  EXPECT_NE(d.validate().error().message.find("lee.frame_gap"), std::string::npos);
}

TEST_F(LeePair, BadInputIsAOneLineError) {
  const LeeDetector lee;
  cv::Mat small(100, 100, CV_8U, cv::Scalar(0));
  auto r = lee.process_pair(view0_->image, small, *camera_, 0, 1);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("grey1"), std::string::npos);
  EXPECT_NE(r.error().message.find("640x480"), std::string::npos);
  cv::Mat f;
  view0_->image.convertTo(f, CV_32F);
  r = lee.process_pair(f, view1_->image, *camera_, 0, 1);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("grey0"), std::string::npos);
  r = lee.process_pair(view0_->image, view1_->image, *camera_, 0, 1, -2.0);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("baseline"), std::string::npos);
  EXPECT_EQ(r.error().message.find('\n'), std::string::npos);
}

TEST_F(LeePair, FeaturelessPairGivesNoGeometryButNoError) {
  const LeeDetector lee;
  const cv::Mat flat(480, 640, CV_8U, cv::Scalar(128));
  auto r = lee.process_pair(flat, flat, *camera_, 0, 1);
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->geometry_ok);
  EXPECT_NE(r->failure.find("too few matches"), std::string::npos) << r->failure;
  EXPECT_TRUE(r->points.empty());
  EXPECT_TRUE(r->obstacles.empty());
}

TEST_F(LeePair, MopsVariantRecoversMotionDepthAndTheObstacles) {
  const LeeDetector lee;
  auto res = lee.process_pair(view0_->image, view1_->image, *camera_, 1.0, 1.5, baseline());
  ASSERT_TRUE(res.ok()) << res.error().message;
  const LeeResult& r = *res;
  ASSERT_TRUE(r.geometry_ok) << r.failure;
  EXPECT_EQ(r.t0, 1.0);
  EXPECT_EQ(r.t1, 1.5);
  const SE3 T = test::view1_pose();
  EXPECT_LT(rotation_error_deg(r.R_1_0, T.rotation()), 0.5);
  EXPECT_LT(direction_error_deg(r.t_1_0, T.translation()), 5.0);
  EXPECT_NEAR(r.t_1_0.norm(), baseline(), 1e-12);
  // The wall (z = 6) is the dominant plane.
  EXPECT_NEAR(r.plane_distance, 6.0, 0.6);
  EXPECT_LT(direction_error_deg(r.plane_normal_0, Vec3::UnitZ()), 5.0);

  EXPECT_EQ(r.mops.features0, 500);
  EXPECT_GT(r.mops.putative, 80);
  EXPECT_GT(r.mops.triangulated, 50);
  EXPECT_GT(r.sift.triangulated, 100);
  EXPECT_GT(r.sift.inlier_ratio, 0.6);
  EXPECT_NEAR(r.mops.inlier_ratio, static_cast<double>(r.mops.triangulated) / r.mops.putative, 1e-12);

  // Triangulated depth against the rendered depth.
  std::vector<double> rel;
  for (const LeePoint& p : r.points) rel.push_back(std::abs(p.p_c0.z() - true_depth(p.uv0)) / true_depth(p.uv0));
  std::sort(rel.begin(), rel.end());
  ASSERT_GT(rel.size(), 150u);
  EXPECT_LT(rel[rel.size() / 2], 0.02);
  EXPECT_LT(rel[rel.size() * 8 / 10], 0.08);

  // The box face at z = 3 (left of centre) is an obstacle with a closed interior.
  const LeeObstacle* box = nullptr;
  for (const LeeObstacle& o : r.obstacles) {
    const Vec3& c = o.geometry.centre_w;
    if (std::abs(c.z() - 3.0) < 0.3 && c.x() < -0.1 && c.x() > -1.0 && o.geometry.point_count >= 8) box = &o;
  }
  ASSERT_NE(box, nullptr);
  EXPECT_EQ(box->type, ObstacleType::kClosed);
  EXPECT_NEAR(box->geometry.distance_nearest, 3.0, 0.4);
  // Something at the wall's distance too.
  bool wall = false;
  for (const LeeObstacle& o : r.obstacles) wall |= std::abs(o.geometry.centre_w.z() - 6.0) < 0.5;
  EXPECT_TRUE(wall);
  // Perception-format list, same order.
  const auto po = r.perception_obstacles();
  ASSERT_EQ(po.size(), r.obstacles.size());
  for (size_t i = 0; i < po.size(); ++i) EXPECT_EQ(po[i].centre_w, r.obstacles[i].geometry.centre_w);
  // Timings are filled.
  EXPECT_GT(r.timings.mops_detect, 0.0);
  EXPECT_GT(r.timings.mops_describe, 0.0);
  EXPECT_GT(r.timings.sift, 0.0);
  EXPECT_GE(r.timings.total, r.timings.matching_mops + r.timings.homography + r.timings.triangulation);
  // Projection matrices in pixels reproject a point where it was seen.
  const LeePoint& p = r.points.front();
  const Vec3 q = r.P1_px * p.p_c0.homogeneous();
  EXPECT_LE((q.head<2>() / q.z() - p.uv1).norm(), LeeConfig{}.geometry.max_reprojection_px + 1e-9);
}

TEST_F(LeePair, OutputDoesNotDependOnThreads) {
  LeeConfig c;
  const LeeDetector parallel(c);
  c.parallel = false;
  const LeeDetector sequential(c);
  auto a = parallel.process_pair(view0_->image, view1_->image, *camera_, 0, 1);
  auto b = sequential.process_pair(view0_->image, view1_->image, *camera_, 0, 1);
  auto a2 = parallel.process_pair(view0_->image, view1_->image, *camera_, 0, 1);
  ASSERT_TRUE(a.ok() && b.ok() && a2.ok());
  ASSERT_TRUE(a->geometry_ok);
  for (const LeeResult* o : {&*b, &*a2}) {
    ASSERT_EQ(a->points.size(), o->points.size());
    for (size_t i = 0; i < a->points.size(); ++i) EXPECT_EQ(a->points[i].p_c0, o->points[i].p_c0);
    ASSERT_EQ(a->obstacles.size(), o->obstacles.size());
    for (size_t i = 0; i < a->obstacles.size(); ++i) {
      EXPECT_EQ(a->obstacles[i].type, o->obstacles[i].type);
      EXPECT_EQ(a->obstacles[i].members, o->obstacles[i].members);
    }
    EXPECT_EQ(a->sift_matches.size(), o->sift_matches.size());
  }
  // Unit baseline when none is given: the same structure scaled by 1 / baseline.
  EXPECT_NEAR(a->t_1_0.norm(), 1.0, 1e-12);
}

TEST_F(LeePair, ContourVariantFindsOutlinesOnTheObjects) {
  LeeConfig c;
  c.outline.variant = OutlineVariant::kContours;
  const LeeDetector lee(c);
  auto res = lee.process_pair(view0_->image, view1_->image, *camera_, 0, 1, baseline());
  ASSERT_TRUE(res.ok()) << res.error().message;
  const LeeResult& r = *res;
  ASSERT_TRUE(r.geometry_ok) << r.failure;
  EXPECT_EQ(r.variant, OutlineVariant::kContours);
  EXPECT_TRUE(r.mops_matches.empty());
  EXPECT_EQ(r.mops.features0, 0);
  EXPECT_FALSE(r.contours.empty());
  EXPECT_GT(r.timings.contours, 0.0);
  ASSERT_FALSE(r.outlines.empty());
  for (const Outline& o : r.outlines) {
    EXPECT_GE(o.contour, 0);
    EXPECT_GE(o.points.size(), 3u);
    for (int i : o.points) EXPECT_EQ(r.points[static_cast<size_t>(i)].kind, FeatureKind::kSift);
  }
  bool near_object = false;
  for (const LeeObstacle& o : r.obstacles) near_object |= o.geometry.centre_w.z() < 3.5 && o.geometry.point_count >= 3;
  EXPECT_TRUE(near_object);
}

TEST_F(LeePair, DetectorAdapterReportsWorldObstaclesFromTheSecondFrame) {
  LeeObstacleDetector det(*camera_);
  EXPECT_EQ(det.name(), "lee");
  // World frame: view 0 sits at T_w_c0; view 1 at T_w_c0 * T_0_1.
  const SE3 T_w_c0(SO3::exp(Vec3(0.0, 0.3, 0.0)), Vec3(1.0, 2.0, 0.5));
  const SE3 T_w_c1 = T_w_c0 * test::view1_pose().inverse();
  auto input = [&](const cv::Mat& img, const SE3& T, double t) {
    perception::PerceptionInput in;
    in.t = t;
    in.T_w_c = T;
    in.image = perception::ImageView{img.data, img.cols, img.rows, img.step[0]};
    return in;
  };
  perception::PerceptionInput no_image;
  EXPECT_TRUE(det.detect(no_image).empty());
  EXPECT_NE(det.last_error().find("no image"), std::string::npos);
  EXPECT_TRUE(det.detect(input(view0_->image, T_w_c0, 0.0)).empty());  // first frame: nothing to pair
  EXPECT_FALSE(det.last_result().has_value());
  EXPECT_NE(det.last_error().find("no earlier frame"), std::string::npos);
  const auto obstacles = det.detect(input(view1_->image, T_w_c1, 0.1));
  ASSERT_TRUE(det.last_result().has_value());
  EXPECT_EQ(det.last_error(), "");
  EXPECT_NEAR(det.last_result()->baseline, baseline(), 1e-12);
  ASSERT_FALSE(obstacles.empty());
  // The box in the world, and its distance from view 1's centre.
  const Vec3 box_w = T_w_c0 * scene_->box_centre;
  double best = 1e9;
  const perception::Obstacle* hit = nullptr;
  for (const auto& o : obstacles) {
    if ((o.centre_w - box_w).norm() < best) {
      best = (o.centre_w - box_w).norm();
      hit = &o;
    }
  }
  ASSERT_NE(hit, nullptr);
  EXPECT_LT(best, 0.35);
  EXPECT_NEAR(hit->distance_centre, (hit->centre_w - T_w_c1.translation()).norm(), 1e-9);
  EXPECT_TRUE(hit->members.empty());
  EXPECT_GT(hit->point_count, 0);
  // Behind the Perception pipeline, which fills bearings and ids for every detector.
  perception::Perception perc({}, std::make_unique<LeeObstacleDetector>(*camera_));
  perc.process(input(view0_->image, T_w_c0, 0.0));
  const auto frame = perc.process(input(view1_->image, T_w_c1, 0.1));
  EXPECT_EQ(frame.detector, "lee");
  ASSERT_FALSE(frame.obstacles.empty());
  for (const auto& o : frame.obstacles) {
    EXPECT_GE(o.id, 0);
    EXPECT_TRUE(std::isfinite(o.azimuth));
  }
  // The same pose twice: no baseline, no pair.
  EXPECT_TRUE(det.detect(input(view1_->image, T_w_c1, 0.2)).empty());
  EXPECT_NE(det.last_error().find("min_baseline"), std::string::npos);
  det.reset();
  EXPECT_TRUE(det.detect(input(view1_->image, T_w_c1, 0.3)).empty());
}

}  // namespace
}  // namespace aeroptam::lee
