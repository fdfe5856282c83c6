#pragma once
// Deterministic synthetic data for the lee tests: procedural "Mondrian" textures (random grey
// rectangles, lightly blurred: plenty of corners for Harris and blobs for SIFT) and a small ray
// caster of textured fronto-parallel rectangles (optionally with a rectangular hole) seen by a
// pinhole camera, returning the 8-bit image and the true depth of every pixel.
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/core/lie.hpp"

namespace aeroptam::lee::test {

inline constexpr double kPi = 3.14159265358979323846;
inline double deg(double r) { return r * 180.0 / kPi; }
inline double rad(double d) { return d * kPi / 180.0; }

inline Camera pinhole(int w = 640, int h = 480, double f = 500.0) {
  auto cam = Camera::create(w, h, PinholeParams{f, f, (w - 1) / 2.0, (h - 1) / 2.0});
  EXPECT_TRUE(cam.ok());
  return cam.value();
}

/// Random grey rectangles on a grey ground, blurred by `blur` pixels; CV_32FC1 in [lo, hi].
inline cv::Mat mondrian(int w, int h, uint32_t seed, int rects = 400, double blur = 1.0, float lo = 30.f,
                        float hi = 225.f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> grey(lo, hi);
  std::uniform_int_distribution<int> ux(0, w - 1), uy(0, h - 1);
  std::uniform_int_distribution<int> size(6, std::max(8, std::min(w, h) / 8));
  cv::Mat img(h, w, CV_32F, cv::Scalar(0.5f * (lo + hi)));
  for (int i = 0; i < rects; ++i) {
    const int x = ux(rng), y = uy(rng);
    const int rw = size(rng), rh = size(rng);
    cv::rectangle(img, cv::Rect(x, y, rw, rh), cv::Scalar(grey(rng)), cv::FILLED);
  }
  if (blur > 0) cv::GaussianBlur(img, img, cv::Size(0, 0), blur);
  return img;
}

inline cv::Mat to_u8(const cv::Mat& f) {
  cv::Mat u;
  f.convertTo(u, CV_8U);
  return u;
}

/// A textured rectangle in the plane z = const of the world frame, x in [x0, x1], y in [y0, y1],
/// minus an optional hole; texture texel (x0, y0) at the rectangle's corner, `texel` metres wide.
struct Panel {
  double z = 5.0;
  double x0 = -1, x1 = 1, y0 = -1, y1 = 1;
  std::optional<cv::Rect2d> hole;  // x, y, width, height in metres
  cv::Mat texture;                 // CV_32FC1
  double texel = 0.01;
};

inline Panel make_panel(double z, double x0, double x1, double y0, double y1, uint32_t seed, double texel,
                        std::optional<cv::Rect2d> hole = std::nullopt) {
  Panel p;
  p.z = z;
  p.x0 = x0;
  p.x1 = x1;
  p.y0 = y0;
  p.y1 = y1;
  p.hole = hole;
  p.texel = texel;
  const int w = static_cast<int>(std::ceil((x1 - x0) / texel)) + 2;
  const int h = static_cast<int>(std::ceil((y1 - y0) / texel)) + 2;
  const int rects = std::max(40, w * h / 900);
  p.texture = mondrian(w, h, seed, rects, 1.0);
  return p;
}

struct Rendered {
  cv::Mat image;  // CV_8UC1
  cv::Mat depth;  // CV_64FC1, z in the camera frame (inf where nothing is seen)
};

inline float sample(const cv::Mat& t, double x, double y) {
  x = std::clamp(x, 0.0, t.cols - 1.001);
  y = std::clamp(y, 0.0, t.rows - 1.001);
  const int ix = static_cast<int>(x), iy = static_cast<int>(y);
  const double ax = x - ix, ay = y - iy;
  const float* r0 = t.ptr<float>(iy);
  const float* r1 = t.ptr<float>(iy + 1);
  return static_cast<float>((1 - ay) * ((1 - ax) * r0[ix] + ax * r0[ix + 1]) + ay * ((1 - ax) * r1[ix] + ax * r1[ix + 1]));
}

/// Ray casts the panels from camera pose T_c_w with 2x2 supersampling (depth from the centre ray).
inline Rendered render(const std::vector<Panel>& panels, const Camera& cam, const SE3& T_c_w, float background = 128.f) {
  const SE3 T_w_c = T_c_w.inverse();
  const Mat3 R = T_w_c.rotation();
  const Vec3 C = T_w_c.translation();
  const Mat3 Kinv = cam.K().inverse();
  Rendered out;
  out.image = cv::Mat(cam.height(), cam.width(), CV_8U);
  out.depth = cv::Mat(cam.height(), cam.width(), CV_64F);
  auto cast = [&](double u, double v, double* depth) -> float {
    const Vec3 d_c = Kinv * Vec3(u, v, 1.0);
    const Vec3 d = R * d_c;
    double best = std::numeric_limits<double>::infinity();
    float value = background;
    for (const Panel& p : panels) {
      if (std::abs(d.z()) < 1e-12) continue;
      const double s = (p.z - C.z()) / d.z();
      if (!(s > 0.0) || s >= best) continue;
      const Vec3 P = C + s * d;
      if (P.x() < p.x0 || P.x() > p.x1 || P.y() < p.y0 || P.y() > p.y1) continue;
      if (p.hole && P.x() > p.hole->x && P.x() < p.hole->x + p.hole->width && P.y() > p.hole->y &&
          P.y() < p.hole->y + p.hole->height)
        continue;
      best = s;
      value = sample(p.texture, (P.x() - p.x0) / p.texel, (P.y() - p.y0) / p.texel);
    }
    if (depth) *depth = std::isfinite(best) ? best * d_c.z() : std::numeric_limits<double>::infinity();
    return value;
  };
  for (int v = 0; v < cam.height(); ++v) {
    for (int u = 0; u < cam.width(); ++u) {
      double depth = 0;
      cast(u, v, &depth);
      double acc = 0;
      for (int k = 0; k < 4; ++k) acc += cast(u - 0.25 + 0.5 * (k & 1), v - 0.25 + 0.5 * (k >> 1), nullptr);
      out.image.at<uint8_t>(v, u) = cv::saturate_cast<uint8_t>(acc / 4.0);
      out.depth.at<double>(v, u) = depth;
    }
  }
  return out;
}

/// The test scene in view 0's frame (world = camera 0): a wall at z = 6 filling the view, a box
/// face at z = 3 on the left, a window frame at z = 2.5 on the right (the wall seen through it).
struct Scene {
  std::vector<Panel> panels;
  Vec3 box_centre{-0.55, -0.05, 3.0};
  Vec3 frame_centre{0.85, -0.05, 2.5};
};

inline Scene make_scene() {
  Scene s;
  s.panels.push_back(make_panel(6.0, -6, 6, -5, 5, 11, 6.0 / 500.0));
  s.panels.push_back(make_panel(3.0, -1.0, -0.1, -0.55, 0.45, 22, 3.0 / 500.0));
  s.panels.push_back(make_panel(2.5, 0.35, 1.35, -0.6, 0.5, 33, 2.5 / 500.0, cv::Rect2d(0.55, -0.4, 0.6, 0.7)));
  return s;
}

/// View 1's pose: a sideways and forward step with a small rotation (T_1_0 maps view 0 into 1).
inline SE3 view1_pose() { return SE3(SO3::exp(Vec3(0.01, -0.025, 0.005)), Vec3(-0.3, 0.03, 0.1)); }

}  // namespace aeroptam::lee::test
