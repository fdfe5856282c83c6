#include "aeroptam/image/small_blurry_image.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <opencv2/imgproc.hpp>

namespace aeroptam::image {

Status SbiConfig::validate() const {
  if (!(blur_sigma > 0.0) || !std::isfinite(blur_sigma)) return make_error("", "sbi.blur_sigma", "expected > 0");
  return Status::success();
}

SmallBlurryImage SmallBlurryImage::from_pyramid(const ImagePyramid& pyramid, const SbiConfig& config) {
  {
    const Status s = config.validate();
    AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
  }
  AEROPTAM_CHECK(!pyramid.empty(), "SmallBlurryImage from an empty pyramid");
  constexpr int kSbiLevel = 4;  // scale 16
  const int top = std::min(pyramid.num_levels() - 1, kSbiLevel - 1);
  AEROPTAM_CHECK(pyramid.level(0).cols >= 32 && pyramid.level(0).rows >= 32,
                 "SmallBlurryImage needs a level-0 image of at least 32x32 pixels");
  cv::Mat small;
  cv::Mat tmp;
  half_sample(pyramid.level(top), small);
  for (int l = top + 1; l < kSbiLevel; ++l) {
    half_sample(small, tmp);
    std::swap(small, tmp);
  }
  SmallBlurryImage sbi;
  cv::Mat f;
  small.convertTo(f, CV_32F);
  f -= cv::mean(f)[0];
  cv::GaussianBlur(f, sbi.image_, cv::Size(0, 0), config.blur_sigma, config.blur_sigma, cv::BORDER_REFLECT_101);
  sbi.image_ -= cv::mean(sbi.image_)[0];

  const int w = sbi.image_.cols;
  const int h = sbi.image_.rows;
  sbi.grad_x_ = cv::Mat::zeros(h, w, CV_32F);
  sbi.grad_y_ = cv::Mat::zeros(h, w, CV_32F);
  for (int y = 1; y < h - 1; ++y) {
    const float* up = sbi.image_.ptr<float>(y - 1);
    const float* row = sbi.image_.ptr<float>(y);
    const float* down = sbi.image_.ptr<float>(y + 1);
    float* gx = sbi.grad_x_.ptr<float>(y);
    float* gy = sbi.grad_y_.ptr<float>(y);
    for (int x = 1; x < w - 1; ++x) {
      gx[x] = 0.5F * (row[x + 1] - row[x - 1]);
      gy[x] = 0.5F * (down[x] - up[x]);
    }
  }
  return sbi;
}

double SmallBlurryImage::zmssd(const SmallBlurryImage& other) const {
  AEROPTAM_CHECK(!empty() && size() == other.size(), "SmallBlurryImage::zmssd needs thumbnails of equal size");
  const double n = cv::norm(image_, other.image_, cv::NORM_L2SQR);
  return n;
}

namespace {

// Warps `src` by W(x) = R (x - c) + c + t into `dst` (same size); NaN where W(x) falls outside.
void warp_se2(const cv::Mat& src, double angle, const Vec2& t, const Vec2& c, std::vector<float>& dst) {
  const int w = src.cols;
  const int h = src.rows;
  dst.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), std::nanf(""));
  const double ca = std::cos(angle);
  const double sa = std::sin(angle);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double dx = x - c.x();
      const double dy = y - c.y();
      const double sx = ca * dx - sa * dy + c.x() + t.x();
      const double sy = sa * dx + ca * dy + c.y() + t.y();
      if (!(sx >= 0.0 && sy >= 0.0 && sx <= w - 1 && sy <= h - 1)) continue;
      const int x0 = std::min(static_cast<int>(sx), w - 2);
      const int y0 = std::min(static_cast<int>(sy), h - 2);
      const auto fx = static_cast<float>(sx - x0);
      const auto fy = static_cast<float>(sy - y0);
      const float* r0 = src.ptr<float>(y0) + x0;
      const float* r1 = src.ptr<float>(y0 + 1) + x0;
      dst[static_cast<std::size_t>(y * w + x)] =
          (1.0F - fy) * ((1.0F - fx) * r0[0] + fx * r0[1]) + fy * ((1.0F - fx) * r1[0] + fx * r1[1]);
    }
  }
}

}  // namespace

SbiAlignment SmallBlurryImage::align_to(const SmallBlurryImage& target, int iterations) const {
  AEROPTAM_CHECK(!empty() && size() == target.size(), "SmallBlurryImage::align_to needs thumbnails of equal size");
  AEROPTAM_CHECK(iterations >= 1, "SmallBlurryImage::align_to needs >= 1 iteration");
  const int w = image_.cols;
  const int h = image_.rows;
  const Vec2 c(0.5 * (w - 1), 0.5 * (h - 1));
  SbiAlignment a;
  std::vector<float> warped;
  using Mat4d = Eigen::Matrix4d;
  using Vec4d = Eigen::Vector4d;

  // One pass: accumulates the ESM normal equations (if wanted) and the SSD at the current warp.
  auto pass = [&](bool build, Mat4d& jtj, Vec4d& jtd) {
    warp_se2(image_, a.angle, a.translation, c, warped);
    std::array<double, 9> acc{};
    jtd.setZero();
    double ssd = 0.0;
    int n = 0;
    for (int y = 1; y < h - 1; ++y) {
      const float* tg = target.image_.ptr<float>(y);
      const float* tgx = target.grad_x_.ptr<float>(y);
      const float* tgy = target.grad_y_.ptr<float>(y);
      for (int x = 1; x < w - 1; ++x) {
        const auto i = static_cast<std::size_t>(y * w + x);
        const float here = warped[i];
        const float l = warped[i - 1];
        const float r = warped[i + 1];
        const float u = warped[i - static_cast<std::size_t>(w)];
        const float d = warped[i + static_cast<std::size_t>(w)];
        if (std::isnan(here + l + r + u + d)) continue;
        const double diff = static_cast<double>(here) - tg[x] + a.offset;
        ssd += diff * diff;
        ++n;
        if (!build) continue;
        // ESM: the mean of the warped-current and target gradients, both in target coordinates.
        const double gx = 0.5 * (0.5 * (r - l) + tgx[x]);
        const double gy = 0.5 * (0.5 * (d - u) + tgy[x]);
        const double gr = -(y - c.y()) * gx + (x - c.x()) * gy;
        // Lower triangle of J^T J for J = (gx, gy, gr, 1), accumulated by hand (hot loop).
        acc[0] += gx * gx;
        acc[1] += gy * gx;
        acc[2] += gy * gy;
        acc[3] += gr * gx;
        acc[4] += gr * gy;
        acc[5] += gr * gr;
        acc[6] += gx;
        acc[7] += gy;
        acc[8] += gr;
        jtd[0] += diff * gx;
        jtd[1] += diff * gy;
        jtd[2] += diff * gr;
        jtd[3] += diff;
      }
    }
    jtj << acc[0], acc[1], acc[3], acc[6],  //
        acc[1], acc[2], acc[4], acc[7],     //
        acc[3], acc[4], acc[5], acc[8],     //
        acc[6], acc[7], acc[8], static_cast<double>(n);
    a.score = ssd;
    a.pixels = n;
  };

  Mat4d jtj;
  Vec4d jtd;
  for (int it = 0; it < iterations; ++it) {
    pass(true, jtj, jtd);
    const Eigen::LDLT<Mat4d> ldlt(jtj);
    if (a.pixels < 4 || ldlt.info() != Eigen::Success || !ldlt.isPositive()) break;
    const Vec4d u = ldlt.solve(jtd);
    if (!u.allFinite()) break;
    // New warp W o Delta with Delta = (R(-u2), -u01) about c:
    //   angle += -u2,  t += R(angle) (-u01),  offset -= u3.
    const double ca = std::cos(a.angle);
    const double sa = std::sin(a.angle);
    const Vec2 dt(-u[0], -u[1]);
    a.translation += Vec2(ca * dt.x() - sa * dt.y(), sa * dt.x() + ca * dt.y());
    a.angle -= u[2];
    a.offset -= u[3];
  }
  pass(false, jtj, jtd);  // score at the final warp
  return a;
}

}  // namespace aeroptam::image
