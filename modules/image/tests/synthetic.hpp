#pragma once
// Synthetic images with known ground truth for the image module's tests (seeded, deterministic).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include <opencv2/core.hpp>

#include "aeroptam/core/types.hpp"

namespace aeroptam::image::testing {

/// A smooth random texture: a sum of Gaussian blobs of random sign, position and width on a grey
/// background, defined on the continuous plane (so that warped renderings are exact).
class SmoothTexture {
 public:
  SmoothTexture(unsigned seed, double width, double height, int blobs, double min_sigma, double max_sigma,
                double amplitude = 60.0)
      : x0_(-0.2 * width), y0_(-0.2 * height), cell_(5.0 * max_sigma) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> ux(-0.2 * width, 1.2 * width);
    std::uniform_real_distribution<double> uy(-0.2 * height, 1.2 * height);
    std::uniform_real_distribution<double> us(min_sigma, max_sigma);
    std::uniform_real_distribution<double> ua(-amplitude, amplitude);
    nx_ = static_cast<int>(std::ceil(1.4 * width / cell_)) + 1;
    ny_ = static_cast<int>(std::ceil(1.4 * height / cell_)) + 1;
    cells_.resize(static_cast<std::size_t>(nx_ * ny_));
    for (int i = 0; i < blobs; ++i) {
      const Blob b{ux(rng), uy(rng), us(rng), ua(rng)};
      // Register the blob in every cell its 5-sigma disc touches.
      const int cx0 = cell_x(b.x - 5 * b.s), cx1 = cell_x(b.x + 5 * b.s);
      const int cy0 = cell_y(b.y - 5 * b.s), cy1 = cell_y(b.y + 5 * b.s);
      for (int cy = cy0; cy <= cy1; ++cy) {
        for (int cx = cx0; cx <= cx1; ++cx) cells_[static_cast<std::size_t>(cy * nx_ + cx)].push_back(b);
      }
    }
  }
  /// Intensity at continuous position (x, y); 128 outside the textured area.
  double operator()(double x, double y) const {
    double v = 128.0;
    const double fx = (x - x0_) / cell_;
    const double fy = (y - y0_) / cell_;
    if (fx < 0 || fy < 0 || fx >= nx_ || fy >= ny_) return v;
    for (const Blob& b : cells_[static_cast<std::size_t>(static_cast<int>(fy) * nx_ + static_cast<int>(fx))]) {
      const double dx = x - b.x;
      const double dy = y - b.y;
      const double r2 = dx * dx + dy * dy;
      if (r2 > 25.0 * b.s * b.s) continue;
      v += b.a * std::exp(-0.5 * r2 / (b.s * b.s));
    }
    return v;
  }

 private:
  struct Blob {
    double x, y, s, a;
  };
  int cell_x(double x) const { return std::clamp(static_cast<int>((x - x0_) / cell_), 0, nx_ - 1); }
  int cell_y(double y) const { return std::clamp(static_cast<int>((y - y0_) / cell_), 0, ny_ - 1); }
  double x0_, y0_, cell_;
  int nx_ = 0, ny_ = 0;
  std::vector<std::vector<Blob>> cells_;
};

/// Renders f at the pixel centres (x, y) -> f(x, y), rounded and clamped to 8 bits. With
/// supersample = n > 1 each pixel is the mean of n x n samples over its area (a camera-like
/// pixel integration, which avoids aliasing when a scene is rendered minified).
inline cv::Mat render(int w, int h, const std::function<double(double, double)>& f, int supersample = 1) {
  cv::Mat m(h, w, CV_8UC1);
  const int n = supersample;
  for (int y = 0; y < h; ++y) {
    auto* row = m.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      double acc = 0.0;
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) acc += f(x - 0.5 + (i + 0.5) / n, y - 0.5 + (j + 0.5) / n);
      }
      const double v = std::round(acc / (n * n));
      row[x] = static_cast<std::uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v));
    }
  }
  return m;
}

/// Uniform random 8-bit noise image.
inline cv::Mat random_image(int w, int h, unsigned seed) {
  cv::Mat m(h, w, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

}  // namespace aeroptam::image::testing
