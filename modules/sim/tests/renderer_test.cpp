// Renderer: depth agrees with the scene geometry, output is deterministic, normal light gives
// corners on every pyramid level and dim light far fewer.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "aeroptam/sim/flight.hpp"
#include "aeroptam/sim/renderer.hpp"
#include "aeroptam/sim/sequence.hpp"

namespace aeroptam::sim {
namespace {

Scene meeting_room() {
  auto s = load_builtin_scene("meeting-room");
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  return s.ok() ? std::move(s.value()) : Scene{};
}

/// A camera pose from a position and a look-at point (camera y roughly down).
SE3 look_at(const Vec3& eye, const Vec3& target) {
  const Vec3 z = (target - eye).normalized();
  const Vec3 x = z.cross(Vec3::UnitZ()).normalized();
  const Vec3 y = z.cross(x);
  Mat3 R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return SE3(SO3::from_matrix(R), eye);
}

/// Independent ray cast against every solid of the scene: nearest hit distance along dir (unit).
double cast_all(const Scene& scene, const Vec3& o, const Vec3& dir) {
  double best = 1e300;
  for (const auto& obj : scene.objects)
    for (const auto& p : obj.parts)
      if (const auto l = ray_intersect(p.shape, o, dir); l && *l < best) best = *l;
  return best;
}

class RendererModels : public ::testing::TestWithParam<std::string> {};

// For a grid of pixels, the rendered depth equals the distance to the first surface along the
// pixel's ray computed from the primitives (boxes exactly; cylinders are drawn as prisms, so a few
// millimetres). Pixels on depth edges may see the other surface; they must be rare.
TEST_P(RendererModels, DepthMatchesRayCastGeometry) {
  const Scene scene = meeting_room();
  auto cam = default_camera(GetParam(), 320, 180);
  ASSERT_TRUE(cam.ok()) << cam.error().message;
  auto r = Renderer::create(scene, *cam);
  ASSERT_TRUE(r.ok()) << r.error().message;
  for (const SE3& T_w_c : {look_at(Vec3(2.2, 3.0, 1.2), Vec3(4.5, 2.8, 0.6)), look_at(Vec3(3.0, 1.5, 1.0), Vec3(0.5, 0.3, 0.9)),
                           look_at(Vec3(6.0, 4.5, 1.6), Vec3(7.9, 3.0, 1.3))}) {
    FrameSettings fs;
    const RenderOutput out = r->render(T_w_c, fs);
    ASSERT_EQ(out.depth.type(), CV_32F);
    int checked = 0, agree = 0;
    for (int v = 2; v < cam->height(); v += 6)
      for (int u = 2; u < cam->width(); u += 6) {
        const Vec3 b = cam->unproject(Vec2(u, v));
        if (!(b.z() > 0.2)) continue;
        const Vec3 dir_c = b.normalized();
        const double l = cast_all(scene, T_w_c.translation(), T_w_c.so3() * dir_c);
        if (l > 1e10) continue;
        const double z_expected = l * dir_c.z();
        const double z = out.depth.at<float>(v, u);
        ++checked;
        if (std::abs(z - z_expected) < 0.004 + 1e-3 * z_expected) ++agree;
      }
    EXPECT_GT(checked, 800);
    EXPECT_GT(agree, 0.97 * checked) << GetParam() << ": " << agree << " of " << checked;
  }
}

// Known 3D points of the geometry project to pixels whose depth is that of the point's plane seen
// through the pixel centre (on a grazing table top the depth changes a lot within one pixel, so the
// comparison is made at the pixel centre, and against the point's own depth within a pixel's worth).
TEST_P(RendererModels, ProjectedScenePointsHaveTheirDepth) {
  const Scene scene = meeting_room();
  auto cam = default_camera(GetParam(), 320, 180);
  ASSERT_TRUE(cam.ok());
  auto r = Renderer::create(scene, *cam);
  ASSERT_TRUE(r.ok());
  const SE3 T_w_c = look_at(Vec3(2.4, 3.0, 1.5), Vec3(5.0, 3.0, 0.7));
  const RenderOutput out = r->render(T_w_c, FrameSettings{});
  // Points on the table top (z = 0.76, away from the things on it), the whiteboard (x = 7.97) and
  // the far wall (x = 8), each seen unoccluded from this pose, with their plane n . p = d.
  struct Known {
    Vec3 p_w, n;
    double d;
  };
  const std::vector<Known> points = {{Vec3(4.3, 3.0, 0.76), Vec3::UnitZ(), 0.76},  {Vec3(6.0, 2.5, 0.76), Vec3::UnitZ(), 0.76},
                                     {Vec3(6.9, 2.7, 0.76), Vec3::UnitZ(), 0.76},  {Vec3(7.97, 2.6, 1.6), Vec3::UnitX(), 7.97},
                                     {Vec3(7.97, 3.4, 1.25), Vec3::UnitX(), 7.97}, {Vec3(8.0, 1.0, 2.2), Vec3::UnitX(), 8.0}};
  const SE3 T_c_w = T_w_c.inverse();
  for (const Known& k : points) {
    const Vec3 p_c = T_c_w * k.p_w;
    const auto uv = cam->project(p_c);
    ASSERT_TRUE(uv.has_value());
    const int u = static_cast<int>(std::lround(uv->x())), v = static_cast<int>(std::lround(uv->y()));
    ASSERT_TRUE(u >= 0 && v >= 0 && u < cam->width() && v < cam->height()) << k.p_w.transpose();
    // The plane seen through the pixel centre.
    const Vec3 b = cam->unproject(Vec2(u, v));
    const Vec3 dir_w = T_w_c.so3() * b;
    const double l = (k.d - k.n.dot(T_w_c.translation())) / k.n.dot(dir_w);
    const double z_centre = l * b.z();
    const float z = out.depth.at<float>(v, u);
    EXPECT_NEAR(z, z_centre, 1e-4 * z_centre + 1e-5) << GetParam() << " point " << k.p_w.transpose();
    // Half a pixel away from the point's own projection: within the depth slope of the plane.
    const double slope = p_c.norm() / cam->fx() * p_c.norm() / std::abs(k.n.dot(T_w_c.translation() - k.p_w));
    EXPECT_NEAR(z, p_c.z(), 0.75 * slope * p_c.z() + 1e-3) << GetParam() << " point " << k.p_w.transpose();
  }
}

INSTANTIATE_TEST_SUITE_P(AllModels, RendererModels, ::testing::Values("pinhole", "radtan", "atan", "equidistant"));

TEST(Renderer, RendersAreDeterministic) {
  const Scene scene = meeting_room();
  auto cam = default_camera("radtan", 320, 180);
  ASSERT_TRUE(cam.ok());
  auto r1 = Renderer::create(scene, *cam);
  auto r2 = Renderer::create(scene, *cam);
  ASSERT_TRUE(r1.ok() && r2.ok());
  const SE3 T = look_at(Vec3(1.0, 3.0, 0.9), Vec3(4.0, 3.0, 0.8));
  for (LightMode light : {LightMode::kNormal, LightMode::kDim}) {
    FrameSettings fs;
    fs.light = light;
    fs.noise_seed = 42;
    const cv::Mat a = r1->render(T, fs).image;
    const cv::Mat a_again = r1->render(T, fs).image;
    const cv::Mat b = r2->render(T, fs).image;
    ASSERT_EQ(a.type(), CV_8U);
    EXPECT_EQ(cv::norm(a, a_again, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
    fs.noise_seed = 43;
    const cv::Mat c = r1->render(T, fs).image;
    EXPECT_GT(cv::norm(a, c, cv::NORM_L1), 0.0);  // the noise seed does change the noise
    EXPECT_LT(cv::mean(cv::abs(a - c))[0] + cv::mean(cv::abs(c - a))[0], 8.0);  // ... and only the noise
  }
}

struct Pyramid {
  int corners[4];
};

Pyramid fast_pyramid(const cv::Mat& image) {
  Pyramid p{};
  cv::Mat level = image;
  for (int l = 0; l < 4; ++l) {
    std::vector<cv::KeyPoint> kp;
    cv::FAST(level, kp, 10, true);
    p.corners[l] = static_cast<int>(kp.size());
    cv::Mat half;
    cv::resize(level, half, cv::Size(level.cols / 2, level.rows / 2), 0, 0, cv::INTER_AREA);
    level = half;
  }
  return p;
}

// FAST-10 on a 4-level half-sampled pyramid of 640x360 frames of the default flight.
TEST(Renderer, NormalLightGivesCornersOnEveryLevelAndDimLightFarFewer) {
  const Scene scene = meeting_room();
  auto cam = default_camera("radtan", 640, 360);
  ASSERT_TRUE(cam.ok());
  auto r = Renderer::create(scene, *cam);
  ASSERT_TRUE(r.ok());
  auto flight = make_flight("approach-chairs", scene, 1);
  ASSERT_TRUE(flight.ok());
  long normal_total = 0, dim_total = 0;
  for (double t : {3.0, 6.0, 16.0}) {
    FrameSettings fs;
    fs.noise_seed = 5;
    fs.want_depth = false;
    fs.light = LightMode::kNormal;
    const cv::Mat normal = r->render(flight->camera_pose(t), fs).image;
    fs.light = LightMode::kDim;
    const cv::Mat dim = r->render(flight->camera_pose(t), fs).image;
    const Pyramid n = fast_pyramid(normal), d = fast_pyramid(dim);
    std::printf("t=%.1f s  FAST-10 per level  normal %d %d %d %d   dim %d %d %d %d   (mean grey %.0f / %.0f)\n", t,
                n.corners[0], n.corners[1], n.corners[2], n.corners[3], d.corners[0], d.corners[1], d.corners[2],
                d.corners[3], cv::mean(normal)[0], cv::mean(dim)[0]);
    EXPECT_GT(n.corners[0], 500) << t;
    EXPECT_GT(n.corners[1], 200) << t;
    EXPECT_GT(n.corners[2], 100) << t;
    EXPECT_GT(n.corners[3], 50) << t;
    EXPECT_LT(d.corners[0], n.corners[0] / 5) << t;
    for (int l = 0; l < 4; ++l) {
      normal_total += n.corners[l];
      dim_total += d.corners[l];
    }
    EXPECT_LT(cv::mean(dim)[0], 0.6 * cv::mean(normal)[0]);  // dim is dark
  }
  EXPECT_LT(dim_total * 5, normal_total);
}

TEST(Renderer, BlackoutFramesAreBlackAndBlurIsAnAverage) {
  const Scene scene = meeting_room();
  auto cam = default_camera("pinhole", 160, 90);
  ASSERT_TRUE(cam.ok());
  auto r = Renderer::create(scene, *cam);
  ASSERT_TRUE(r.ok());
  const SE3 T = look_at(Vec3(1.0, 3.0, 0.9), Vec3(4.0, 3.0, 0.8));
  FrameSettings fs;
  fs.blackout = true;
  const cv::Mat black = r->render(T, fs).image;
  EXPECT_LT(cv::mean(black)[0], 3.0);
  fs.blackout = false;
  const cv::Mat sharp = r->render(T, fs).image;
  EXPECT_GT(cv::mean(sharp)[0], 60.0);
  // Motion blur over a sideways sweep smooths the image: fewer strong gradients.
  std::vector<SE3> sweep;
  for (int k = 0; k < 8; ++k) sweep.push_back(SE3(T.so3(), T.translation() + Vec3(0, 0.01 * k, 0)));
  const cv::Mat blurred = r->render_blurred(sweep, fs).image;
  cv::Mat gx_s, gx_b;
  cv::Sobel(sharp, gx_s, CV_32F, 1, 0);
  cv::Sobel(blurred, gx_b, CV_32F, 1, 0);
  EXPECT_LT(cv::norm(gx_b, cv::NORM_L1), 0.9 * cv::norm(gx_s, cv::NORM_L1));
}

}  // namespace
}  // namespace aeroptam::sim
