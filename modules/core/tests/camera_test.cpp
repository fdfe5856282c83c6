// Camera models: validation, Jacobians against central differences, project/unproject round
// trips over the whole image, agreement with OpenCV's radtan and fisheye models, and the
// Undistorter on synthetic images whose ideal version is known analytically.
#include "aeroptam/core/camera.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

namespace aeroptam {
namespace {

Camera make_camera(int width, int height, const CameraParams& params) {
  auto camera = Camera::create(width, height, params);
  if (!camera) {
    ADD_FAILURE() << camera.error().message;
    return {};
  }
  return *camera;
}

// A VGA calibration with a sixth-order radial term (radtan, mild in the image; made-up values).
RadTanParams vga_k3_params() {
  return {540.0, 536.5, 326.25, 236.5, 0.18, -0.6, 0.0035, -0.002, 0.8};
}
// A wide-FOV calibration (radtan, strong: its image corners are ~60 degrees off-axis, where the
// polynomial is extrapolated; made-up values).
RadTanParams wide_fov_params() { return {196.0, 198.5, 330.5, 236.0, 0.23, -0.25, -0.0011, 0.0014, 0.065}; }
// PTAM's example camera.cfg [1.0245 1.36692 0.498765 0.526057 0.921826] for 640x480, converted
// to our pixel convention (fx = W fx_n, cx = W cx_n - 0.5).
AtanParams ptam_atan_params() {
  return {640 * 1.0245, 480 * 1.36692, 640 * 0.498765 - 0.5, 480 * 0.526057 - 0.5, 0.921826};
}
// TUM-VI's 512x512 fisheye (equidistant); its corners lie beyond 90 degrees off-axis.
EquidistantParams tumvi_params() {
  return {190.97847715128717,     190.9733070521226,     254.93170605935475,
          256.8974428996504,      0.0034823894022493434, 0.0007150348452162257,
          -0.0020532361418706202, 0.00020293673591811182};
}

struct NamedCamera {
  std::string name;
  int width, height;
  CameraParams params;
  double min_valid_fraction;  // of a pixel grid over the whole image that has a valid round trip
};

std::vector<NamedCamera> all_cameras() {
  return {
      {"pinhole", 640, 480, PinholeParams{500.0, 505.0, 319.5, 239.5}, 1.0},
      {"radtan_vga_k3", 640, 480, vga_k3_params(), 1.0},
      {"radtan_wide_fov", 640, 480, wide_fov_params(), 0.9},
      {"atan_ptam", 640, 480, ptam_atan_params(), 1.0},
      {"equidistant_tumvi", 512, 512, tumvi_params(), 0.85},
      {"equidistant_strong", 640, 480,
       EquidistantParams{300.0, 300.0, 320.0, 240.0, -0.05, 0.01, -0.002, 0.0001}, 1.0},
  };
}

// Points in front of the camera spread over its image, at depths 0.3..8 (seeded).
std::vector<Vec3> points_in_view(const Camera& camera, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, camera.width() - 1.0);
  std::uniform_real_distribution<double> v(0.0, camera.height() - 1.0);
  std::uniform_real_distribution<double> depth(0.3, 8.0);
  std::vector<Vec3> points;
  while (static_cast<int>(points.size()) < count) {
    const Vec3 b = camera.unproject(Vec2(u(rng), v(rng)));
    if (b.z() < 0.05) continue;  // keep well inside the field of view
    points.push_back(b * depth(rng));
  }
  return points;
}

class CameraModelTest : public ::testing::TestWithParam<NamedCamera> {
 protected:
  Camera camera_ = make_camera(GetParam().width, GetParam().height, GetParam().params);
};

TEST_P(CameraModelTest, JacobianMatchesCentralDifferences) {
  int checked = 0;
  for (const Vec3& p : points_in_view(camera_, 300, 7)) {
    Mat23 J;
    const auto uv = camera_.project(p, &J);
    if (!uv) continue;
    Mat23 numeric;
    const double h = 1e-6 * p.norm();
    bool all_valid = true;
    for (int i = 0; i < 3; ++i) {
      Vec3 dp = Vec3::Zero();
      dp(i) = h;
      const auto plus = camera_.project(p + dp);
      const auto minus = camera_.project(p - dp);
      if (!plus || !minus) {
        all_valid = false;
        break;
      }
      numeric.col(i) = (*plus - *minus) / (2.0 * h);
    }
    if (!all_valid) continue;
    EXPECT_LT((J - numeric).norm(), 1e-6 * J.norm()) << "at p_c = " << p.transpose() << "\nJ =\n"
                                                     << J << "\nnumeric =\n"
                                                     << numeric;
    ++checked;
  }
  EXPECT_GT(checked, 250);
}

TEST_P(CameraModelTest, JacobianOnTheOpticalAxisMatchesCentralDifferences) {
  // r = 0 is where the radial models switch to their limits.
  for (const Vec3& p : {Vec3(0, 0, 2), Vec3(1e-9, -2e-9, 1), Vec3(1e-4, 2e-4, 1)}) {
    Mat23 J;
    ASSERT_TRUE(camera_.project(p, &J));
    Mat23 numeric;
    const double h = 1e-6;
    for (int i = 0; i < 3; ++i) {
      Vec3 dp = Vec3::Zero();
      dp(i) = h;
      numeric.col(i) = (*camera_.project(p + dp) - *camera_.project(p - dp)) / (2.0 * h);
    }
    EXPECT_LT((J - numeric).norm(), 1e-6 * J.norm()) << "at p_c = " << p.transpose();
  }
}

TEST_P(CameraModelTest, ProjectOfUnprojectIsIdentityOverTheImage) {
  int total = 0, valid = 0;
  double worst = 0.0;
  // Every 4th pixel plus the last row and column, at the pixel and at a fractional offset.
  const auto grid = [](int size) {
    std::vector<int> values;
    for (int i = 0; i < size - 1; i += 4) values.push_back(i);
    values.push_back(size - 1);
    return values;
  };
  for (const int v : grid(camera_.height())) {
    for (const int u : grid(camera_.width())) {
      for (const Vec2& uv : {Vec2(u, v), Vec2(u - 0.37, v - 0.81)}) {
        ++total;
        const Vec3 b = camera_.unproject(uv);
        ASSERT_NEAR(b.norm(), 1.0, 1e-12) << "at " << uv.transpose();
        const auto back = camera_.project(b);
        if (!back) continue;
        ++valid;
        worst = std::max(worst, (*back - uv).norm());
        EXPECT_LT((*back - uv).norm(), 1e-6) << "at " << uv.transpose();
      }
    }
  }
  const double fraction = static_cast<double>(valid) / total;
  EXPECT_GE(fraction, GetParam().min_valid_fraction) << valid << " of " << total;
  RecordProperty("valid_fraction", std::to_string(fraction));
  char worst_text[32];
  std::snprintf(worst_text, sizeof(worst_text), "%.3g", worst);
  RecordProperty("worst_round_trip_px", worst_text);
}

TEST_P(CameraModelTest, UnprojectOfProjectIsTheBearing) {
  for (const Vec3& p : points_in_view(camera_, 300, 11)) {
    const auto uv = camera_.project(p);
    if (!uv) continue;
    EXPECT_LT((camera_.unproject(*uv) - p.normalized()).norm(), 1e-9)
        << "at p_c = " << p.transpose();
  }
}

TEST_P(CameraModelTest, PointsBehindTheCameraDoNotProject) {
  Mat23 J = Mat23::Constant(42.0);
  for (const Vec3& p : {Vec3(0, 0, 0), Vec3(0.1, 0.2, -1.0), Vec3(1, 1, Camera::kMinDepth),
                        Vec3(0, 0, std::nan("")), Vec3(std::nan(""), 0, 1)}) {
    EXPECT_FALSE(camera_.project(p, &J)) << p.transpose();
  }
  EXPECT_TRUE((J.array() == 42.0).all()) << "J written for an invalid projection";
  EXPECT_TRUE(camera_.project(Vec3(0, 0, 2 * Camera::kMinDepth)));
}

TEST_P(CameraModelTest, OpticalAxisMapsToThePrincipalPoint) {
  const auto uv = camera_.project(Vec3(0, 0, 3));
  ASSERT_TRUE(uv);
  EXPECT_NEAR(uv->x(), camera_.cx(), 1e-12);
  EXPECT_NEAR(uv->y(), camera_.cy(), 1e-12);
  EXPECT_LT((camera_.unproject(Vec2(camera_.cx(), camera_.cy())) - Vec3::UnitZ()).norm(), 1e-15);
}

TEST_P(CameraModelTest, LinearKeepsTheIntrinsicsAndDropsTheDistortion) {
  const Camera lin = camera_.linear();
  EXPECT_EQ(lin.model_name(), "pinhole");
  EXPECT_EQ(lin.width(), camera_.width());
  EXPECT_EQ(lin.height(), camera_.height());
  EXPECT_EQ(lin.K(), camera_.K());
  const Vec3 p(0.3, -0.2, 2.0);
  const Vec3 k_p = camera_.K() * p;
  EXPECT_LT((*lin.project(p) - k_p.head<2>() / k_p.z()).norm(), 1e-12);
}

INSTANTIATE_TEST_SUITE_P(AllModels, CameraModelTest, ::testing::ValuesIn(all_cameras()),
                         [](const auto& info) { return info.param.name; });

// ---- create() and accessors -------------------------------------------------------------------

TEST(CameraCreate, RejectsBadInputNamingTheField) {
  const double nan = std::nan("");
  const double inf = std::numeric_limits<double>::infinity();
  const auto message = [](const Result<Camera>& r) {
    return r ? std::string("ok") : r.error().message;
  };
  EXPECT_EQ(message(Camera::create(0, 480, PinholeParams{500, 500, 320, 240})),
            "width: expected a positive image width in pixels, got 0");
  EXPECT_EQ(message(Camera::create(640, -3, PinholeParams{500, 500, 320, 240})),
            "height: expected a positive image height in pixels, got -3");
  EXPECT_EQ(message(Camera::create(640, 480, PinholeParams{nan, 500, 320, 240})),
            "fx: expected a finite positive focal length, got nan");
  EXPECT_EQ(message(Camera::create(640, 480, PinholeParams{500, -1, 320, 240})),
            "fy: expected a finite positive focal length, got -1");
  EXPECT_EQ(message(Camera::create(640, 480, PinholeParams{500, 500, inf, 240})),
            "cx: expected a finite principal point coordinate, got inf");
  RadTanParams radtan = vga_k3_params();
  radtan.p2 = nan;
  EXPECT_EQ(message(Camera::create(640, 480, radtan)),
            "p2: expected a finite distortion coefficient, got nan");
  EquidistantParams fisheye = tumvi_params();
  fisheye.k4 = -inf;
  EXPECT_EQ(message(Camera::create(512, 512, fisheye)),
            "k4: expected a finite distortion coefficient, got -inf");
  for (const double w : {0.0, -0.5, std::numbers::pi, 4.0, nan}) {
    AtanParams atan = ptam_atan_params();
    atan.w = w;
    const std::string m = message(Camera::create(640, 480, atan));
    EXPECT_EQ(m.rfind("w: expected a field-of-view parameter in (0, pi) radians, got ", 0), 0u)
        << m;
  }
  EXPECT_TRUE(Camera::create(640, 480, ptam_atan_params()));
}

TEST(CameraCreate, AccessorsAndNames) {
  const Camera c = make_camera(640, 480, vga_k3_params());
  EXPECT_EQ(c.model_name(), "radtan");
  EXPECT_EQ(c.fx(), 540.0);
  EXPECT_EQ(c.fy(), 536.5);
  EXPECT_EQ(c.cx(), 326.25);
  EXPECT_EQ(c.cy(), 236.5);
  Mat3 K;
  K << 540.0, 0, 326.25, 0, 536.5, 236.5, 0, 0, 1;
  EXPECT_EQ(c.K(), K);
  EXPECT_TRUE(std::holds_alternative<RadTanParams>(c.params()));
  EXPECT_EQ(make_camera(640, 480, PinholeParams{1, 1, 0, 0}).model_name(), "pinhole");
  EXPECT_EQ(make_camera(640, 480, ptam_atan_params()).model_name(), "atan");
  EXPECT_EQ(make_camera(512, 512, tumvi_params()).model_name(), "equidistant");
  static_assert(std::is_trivially_copyable_v<Camera>, "Camera is a cheap value type");
}

TEST(CameraInImage, UsesPixelCentresAndTheBorder) {
  const Camera c = make_camera(640, 480, PinholeParams{500, 500, 320, 240});
  EXPECT_TRUE(c.in_image(Vec2(0, 0)));
  EXPECT_TRUE(c.in_image(Vec2(639, 479)));
  EXPECT_FALSE(c.in_image(Vec2(-0.01, 10)));
  EXPECT_FALSE(c.in_image(Vec2(639.01, 10)));
  EXPECT_FALSE(c.in_image(Vec2(10, 479.5)));
  EXPECT_TRUE(c.in_image(Vec2(5, 5), 5));
  EXPECT_FALSE(c.in_image(Vec2(4.9, 100), 5));
  EXPECT_TRUE(c.in_image(Vec2(634, 474), 5));
  EXPECT_FALSE(c.in_image(Vec2(634.1, 100), 5));
}

// ---- agreement with OpenCV and PTAM -----------------------------------------------------------

void expect_matches_opencv_radtan(const RadTanParams& p, int width, int height) {
  const Camera camera = make_camera(width, height, p);
  const std::vector<Vec3> points = points_in_view(camera, 500, 3);
  std::vector<cv::Point3d> object;
  for (const Vec3& x : points) object.emplace_back(x.x(), x.y(), x.z());
  const cv::Matx33d K(p.fx, 0, p.cx, 0, p.fy, p.cy, 0, 0, 1);
  const cv::Matx<double, 1, 5> dist(p.k1, p.k2, p.p1, p.p2, p.k3);
  std::vector<cv::Point2d> image;
  cv::projectPoints(object, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, image);
  int checked = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto uv = camera.project(points[i]);
    ASSERT_TRUE(uv) << points[i].transpose();
    EXPECT_NEAR(uv->x(), image[i].x, 1e-8);
    EXPECT_NEAR(uv->y(), image[i].y, 1e-8);
    ++checked;
  }
  EXPECT_EQ(checked, 500);
}

TEST(CameraRadTan, MatchesCvProjectPointsVgaK3) {
  expect_matches_opencv_radtan(vga_k3_params(), 640, 480);
}
TEST(CameraRadTan, MatchesCvProjectPointsWideFov) {
  expect_matches_opencv_radtan(wide_fov_params(), 640, 480);
}

TEST(CameraRadTan, RejectsPointsBeyondTheMonotonicRadius) {
  // r_d = r (1 - 0.5 r^2): d(r_d)/dr = 1 - 1.5 r^2 vanishes at r^2 = 2/3.
  const Camera c = make_camera(640, 480, RadTanParams{400, 400, 320, 240, -0.5, 0, 0, 0, 0});
  const double r_edge = std::sqrt(2.0 / 3.0);
  EXPECT_TRUE(c.project(Vec3(r_edge * 0.999, 0, 1)));
  EXPECT_TRUE(c.project(Vec3(0, -r_edge * 0.999, 1)));
  EXPECT_FALSE(c.project(Vec3(r_edge * 1.001, 0, 1)));
  EXPECT_FALSE(c.project(Vec3(1.0, 1.0, 1)));  // would fold back towards the centre
  EXPECT_FALSE(c.project(Vec3(100.0, 0, 1)));
  // The image of the valid disc ends at r_d = r_edge (1 - r_edge^2 / 2); pixels beyond it have no
  // preimage: unproject still returns a unit bearing, which does not round-trip.
  const double rd_max = r_edge * (1.0 - 0.5 * r_edge * r_edge);
  const Vec2 inside(320 + 400 * rd_max * 0.99, 240);
  EXPECT_LT((*c.project(c.unproject(inside)) - inside).norm(), 1e-6);
  const Vec3 b = c.unproject(Vec2(320 + 400 * rd_max * 1.05, 240));
  EXPECT_NEAR(b.norm(), 1.0, 1e-12);
  const auto back = c.project(b);
  EXPECT_TRUE(!back || std::abs(back->x() - (320 + 400 * rd_max * 1.05)) > 1.0);
}

TEST(CameraRadTan, HigherOrderEdgeIsFoundExactly) {
  // d(r_d)/dr = 1 + 3 k1 s + 5 k2 s^2 + 7 k3 s^3 with roots at s = 1, 2, 3 (and positive between
  // 2 and 3, negative after 3): the edge is the first one, s = 1.
  //   7 k3 (s-1)(s-2)(s-3) = 7 k3 (s^3 - 6 s^2 + 11 s - 6) = 1 + ... => 7 k3 = -1/6.
  const double c3 = -1.0 / 6.0;
  RadTanParams p{400, 400, 320, 240, 0, 0, 0, 0, 0};
  p.k3 = c3 / 7.0;
  p.k2 = -6.0 * c3 / 5.0;
  p.k1 = 11.0 * c3 / 3.0;
  const Camera c = make_camera(640, 480, p);
  EXPECT_TRUE(c.project(Vec3(std::sqrt(0.999), 0, 1)));
  EXPECT_FALSE(c.project(Vec3(std::sqrt(1.001), 0, 1)));
  EXPECT_FALSE(c.project(Vec3(std::sqrt(2.5), 0, 1)));  // monotonic again there, but past the edge
}

TEST(CameraEquidistant, MatchesCvFisheyeProjectPoints) {
  for (const EquidistantParams& p :
       {tumvi_params(), EquidistantParams{300, 310, 320, 240, -0.05, 0.01, -0.002, 0.0001}}) {
    const Camera camera = make_camera(640, 480, p);
    const std::vector<Vec3> points = points_in_view(camera, 500, 5);
    std::vector<cv::Point3d> object;
    for (const Vec3& x : points) object.emplace_back(x.x(), x.y(), x.z());
    const cv::Matx33d K(p.fx, 0, p.cx, 0, p.fy, p.cy, 0, 0, 1);
    const cv::Vec4d dist(p.k1, p.k2, p.k3, p.k4);
    std::vector<cv::Point2d> image;
    cv::fisheye::projectPoints(object, image, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist);
    for (std::size_t i = 0; i < points.size(); ++i) {
      const auto uv = camera.project(points[i]);
      ASSERT_TRUE(uv) << points[i].transpose();
      EXPECT_NEAR(uv->x(), image[i].x, 1e-8);
      EXPECT_NEAR(uv->y(), image[i].y, 1e-8);
    }
  }
}

TEST(CameraEquidistant, RejectsAnglesBeyondTheMonotonicEdge) {
  // theta_d = theta (1 - 0.2 theta^2): d/dtheta = 1 - 0.6 theta^2 vanishes at theta = 1.29 rad.
  const Camera c = make_camera(640, 480, EquidistantParams{300, 300, 320, 240, -0.2, 0, 0, 0});
  const double edge = std::sqrt(1.0 / 0.6);
  EXPECT_TRUE(c.project(Vec3(std::tan(edge * 0.999), 0, 1)));
  EXPECT_FALSE(c.project(Vec3(std::tan(edge * 1.001), 0, 1)));
  // Fields of view beyond 180 degrees stay unprojectable only to z > 0 here.
  const Camera wide = make_camera(512, 512, tumvi_params());
  const Vec3 corner = wide.unproject(Vec2(0, 0));
  EXPECT_NEAR(corner.norm(), 1.0, 1e-12);
  EXPECT_FALSE(wide.project(corner));
}

TEST(CameraAtan, MatchesPtamFormula) {
  // PTAM's ATANCamera::Project: r_d factor = atan(r * 2 tan(w/2)) / (w r) on the normalised plane.
  const AtanParams p = ptam_atan_params();
  const Camera c = make_camera(640, 480, p);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> xy(-1.2, 1.2);
  for (int i = 0; i < 200; ++i) {
    const Vec3 pc(xy(rng), xy(rng), 1.5);
    const Vec2 n = pc.head<2>() / pc.z();
    const double r = n.norm();
    const double factor = std::atan(r * 2.0 * std::tan(p.w / 2.0)) / (p.w * r);
    const Vec2 expected(p.cx + p.fx * factor * n.x(), p.cy + p.fy * factor * n.y());
    const auto uv = c.project(pc);
    ASSERT_TRUE(uv);
    EXPECT_LT((*uv - expected).norm(), 1e-9);
  }
  // Near the centre the model is a pinhole with focal length f 2 tan(w/2) / w.
  Mat23 J;
  ASSERT_TRUE(c.project(Vec3(0, 0, 1), &J));
  const double scale = 2.0 * std::tan(p.w / 2.0) / p.w;
  EXPECT_NEAR(J(0, 0), p.fx * scale, 1e-9);
  EXPECT_NEAR(J(1, 1), p.fy * scale, 1e-9);
  // Pixels beyond the model's 90-degree edge unproject to a unit bearing at the edge.
  const Vec3 far = c.unproject(Vec2(p.cx + p.fx * 0.5 * std::numbers::pi / p.w * 1.2, p.cy));
  EXPECT_NEAR(far.norm(), 1.0, 1e-12);
  EXPECT_NEAR(far.z(), 0.0, 1e-12);
  EXPECT_GT(far.x(), 0.99);
}

// ---- Undistorter ------------------------------------------------------------------------------

// A smooth checkerboard of 32-pixel period on the ideal (pinhole) image.
double checker(double u, double v) {
  return 128.0 + 100.0 * std::sin(2.0 * std::numbers::pi * u / 32.0) *
                     std::sin(2.0 * std::numbers::pi * v / 32.0);
}

TEST(Undistorter, RecoversTheIdealImageFromASyntheticDistortedOne) {
  const RadTanParams p = vga_k3_params();
  const Camera distorted = make_camera(640, 480, p);
  const Camera ideal = distorted.linear();
  const cv::Matx33d K(p.fx, 0, p.cx, 0, p.fy, p.cy, 0, 0, 1);
  const cv::Matx<double, 1, 5> dist(p.k1, p.k2, p.p1, p.p2, p.k3);

  // Distorted image: each distorted pixel takes the analytic ideal value at its undistorted pixel,
  // found by OpenCV (independent of the code under test).
  std::vector<cv::Point2d> pixels;
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) pixels.emplace_back(u, v);
  }
  std::vector<cv::Point2d> undistorted;
  cv::undistortPoints(
      pixels, undistorted, K, dist, cv::noArray(), K,
      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-14));
  cv::Mat src(480, 640, CV_8UC1);
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      const cv::Point2d q = undistorted[v * 640 + u];
      src.at<uchar>(v, u) = cv::saturate_cast<uchar>(checker(q.x, q.y));
    }
  }
  // Ideal pixels whose distorted location OpenCV puts safely inside the source image.
  std::vector<cv::Point3d> rays;
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) rays.emplace_back((u - p.cx) / p.fx, (v - p.cy) / p.fy, 1.0);
  }
  std::vector<cv::Point2d> sources;
  cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, sources);

  const Undistorter undistorter(distorted, ideal);
  EXPECT_EQ(undistorter.target().model_name(), "pinhole");
  cv::Mat out;
  undistorter.apply(src, out);
  ASSERT_EQ(out.size(), cv::Size(640, 480));
  ASSERT_EQ(out.type(), CV_8UC1);
  double error = 0.0, error_without = 0.0;
  int count = 0, outside_zero = 0, outside = 0;
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      const cv::Point2d s = sources[v * 640 + u];
      if (s.x < -2 || s.y < -2 || s.x > 641 || s.y > 481) {
        ++outside;
        outside_zero += out.at<uchar>(v, u) == 0;
      }
      if (s.x < 1 || s.y < 1 || s.x > 638 || s.y > 478) continue;
      const double truth = checker(u, v);
      error += std::abs(out.at<uchar>(v, u) - truth);
      error_without += std::abs(src.at<uchar>(v, u) - truth);
      ++count;
    }
  }
  error /= count;
  error_without /= count;
  EXPECT_GT(count, 640 * 480 * 9 / 10);
  EXPECT_LT(error, 1.0) << "mean abs error in grey levels";
  EXPECT_GT(error_without, 10.0 * error)
      << "the distortion must matter for this test to mean anything";
  EXPECT_EQ(outside_zero, outside) << "pixels with no source are filled with 0";
  RecordProperty("mean_abs_error_grey", std::to_string(error));
}

// Renders a Gaussian dot at a known distorted pixel, undistorts, and finds the dot at the ideal
// pinhole pixel of the same 3D point.
void expect_dot_lands_on_the_pinhole_pixel(const Camera& distorted, const Vec3& p_c,
                                           double tolerance_px) {
  const auto uv_d = distorted.project(p_c);
  ASSERT_TRUE(uv_d);
  const Vec3 k_p = distorted.K() * p_c;
  const Vec2 uv_ideal = k_p.head<2>() / k_p.z();
  cv::Mat src(distorted.height(), distorted.width(), CV_8UC1);
  const double sigma = 1.5;
  for (int v = 0; v < src.rows; ++v) {
    for (int u = 0; u < src.cols; ++u) {
      const double d2 = (Vec2(u, v) - *uv_d).squaredNorm();
      src.at<uchar>(v, u) = cv::saturate_cast<uchar>(250.0 * std::exp(-0.5 * d2 / (sigma * sigma)));
    }
  }
  const Undistorter undistorter(distorted, distorted.linear());
  cv::Mat out;
  undistorter.apply(src, out);
  Vec2 sum = Vec2::Zero();
  double mass = 0.0;
  const int cu = static_cast<int>(std::lround(uv_ideal.x())),
            cv_ = static_cast<int>(std::lround(uv_ideal.y()));
  for (int v = cv_ - 8; v <= cv_ + 8; ++v) {
    for (int u = cu - 8; u <= cu + 8; ++u) {
      ASSERT_TRUE(distorted.in_image(Vec2(u, v)));
      const double w = out.at<uchar>(v, u);
      sum += w * Vec2(u, v);
      mass += w;
    }
  }
  ASSERT_GT(mass, 1000.0) << "the dot did not arrive near " << uv_ideal.transpose();
  EXPECT_LT((sum / mass - uv_ideal).norm(), tolerance_px)
      << distorted.model_name() << ": distorted " << uv_d->transpose() << ", ideal "
      << uv_ideal.transpose() << ", found " << (sum / mass).transpose();
  EXPECT_GT((*uv_d - uv_ideal).norm(), 3.0)
      << "pick a point where the distortion is visible: " << distorted.model_name() << " at "
      << p_c.transpose();
}

TEST(Undistorter, KnownPointLandsOnItsPinholePixel) {
  // Points where each model moves the pixel by several pixels. PTAM's ATAN with w = 0.92 is close
  // to its linear part halfway out, so its points sit nearer the centre.
  const Camera radtan = make_camera(640, 480, vga_k3_params());
  for (const Vec3& p : {Vec3(-0.5, 0.35, 1.2), Vec3(0.55, -0.3, 1.3)}) {
    expect_dot_lands_on_the_pinhole_pixel(radtan, p, 0.1);
  }
  const Camera atan = make_camera(640, 480, ptam_atan_params());
  for (const Vec3& p : {Vec3(0.15, 0.1, 1.0), Vec3(-0.2, -0.12, 1.1)}) {
    expect_dot_lands_on_the_pinhole_pixel(atan, p, 0.1);
  }
  const Camera fisheye =
      make_camera(640, 480, EquidistantParams{300, 300, 320, 240, -0.05, 0.01, -0.002, 0.0001});
  for (const Vec3& p : {Vec3(-0.3, 0.21, 1.12), Vec3(0.33, -0.18, 1.18)}) {
    expect_dot_lands_on_the_pinhole_pixel(fisheye, p, 0.1);
  }
}

TEST(Undistorter, IdentityMapCopiesTheImageAndIsMovable) {
  const Camera c = make_camera(64, 48, PinholeParams{50, 50, 31.5, 23.5});
  cv::Mat src(48, 64, CV_8UC3);
  cv::randu(src, cv::Scalar::all(0), cv::Scalar::all(256));
  Undistorter first(c, c);
  Undistorter undistorter = std::move(first);
  cv::Mat out;
  undistorter.apply(src, out);
  ASSERT_EQ(out.type(), CV_8UC3);
  EXPECT_EQ(cv::norm(out, src, cv::NORM_INF), 0.0);
  cv::Mat in_place = src.clone();
  undistorter.apply(in_place, in_place);
  EXPECT_EQ(cv::norm(in_place, src, cv::NORM_INF), 0.0);
}

TEST(UndistorterDeathTest, WrongSourceSizeIsABug) {
  const Camera c = make_camera(64, 48, PinholeParams{50, 50, 31.5, 23.5});
  const Undistorter undistorter(c, c);
  const cv::Mat wrong(10, 10, CV_8UC1, cv::Scalar(0));
  cv::Mat out;
  EXPECT_DEATH(undistorter.apply(wrong, out), "source image is 10x10");
}

}  // namespace
}  // namespace aeroptam
