#pragma once
// Synthetic grey images with a known, scalable contrast for the fast module's tests (seeded,
// deterministic).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <opencv2/core.hpp>

namespace aeroptam::fast::testing {

/// A multi-scale random checker: the sum of four checkerboards of square cells (4, 8, 16 and 32
/// level-0 pixels, random offsets), each cell holding a uniform random value in [-1, 1], scaled so
/// that the texture T(x, y) spans [-amplitude, amplitude]. Corners on every pyramid level, with FAST
/// scores spread over [0, ~2 amplitude].
class RandomChecker {
 public:
  RandomChecker(unsigned seed, int width, int height) : width_(width), height_(height) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int k = 0; k < 4; ++k) {
      Layer layer;
      layer.cell = 4 << k;
      layer.ox = static_cast<int>(rng() % static_cast<unsigned>(layer.cell));
      layer.oy = static_cast<int>(rng() % static_cast<unsigned>(layer.cell));
      layer.nx = width / layer.cell + 2;
      layer.ny = height / layer.cell + 2;
      layer.values.resize(static_cast<std::size_t>(layer.nx * layer.ny));
      for (double& v : layer.values) v = u(rng);
      layers_.push_back(std::move(layer));
    }
  }

  /// Texture in [-1, 1] at pixel (x, y).
  double operator()(int x, int y) const {
    double v = 0.0;
    for (const Layer& l : layers_) {
      const int cx = (x + l.ox) / l.cell;
      const int cy = (y + l.oy) / l.cell;
      v += l.values[static_cast<std::size_t>(cy * l.nx + cx)];
    }
    return v / static_cast<double>(layers_.size());
  }

  /// The image mean + amplitude * T(x, y), rounded and clamped to 8 bits. A dim scene is a small
  /// amplitude (and a low mean); amplitude 0 is flat.
  cv::Mat render(double mean, double amplitude) const {
    cv::Mat m(height_, width_, CV_8UC1);
    for (int y = 0; y < height_; ++y) {
      auto* row = m.ptr<std::uint8_t>(y);
      for (int x = 0; x < width_; ++x) {
        const double v = std::round(mean + amplitude * (*this)(x, y));
        row[x] = static_cast<std::uint8_t>(std::clamp(v, 0.0, 255.0));
      }
    }
    return m;
  }

 private:
  struct Layer {
    int cell = 4, ox = 0, oy = 0, nx = 0, ny = 0;
    std::vector<double> values;
  };
  int width_;
  int height_;
  std::vector<Layer> layers_;
};

/// Adds seeded Gaussian noise of `sigma` grey levels (rounded, clamped).
inline cv::Mat add_noise(const cv::Mat& image, double sigma, unsigned seed) {
  cv::Mat n(image.size(), CV_16SC1);
  cv::RNG rng(seed);
  rng.fill(n, cv::RNG::NORMAL, 0.0, sigma);
  cv::Mat wide;
  image.convertTo(wide, CV_16SC1);
  wide += n;
  cv::Mat out;
  wide.convertTo(out, CV_8UC1);  // saturating
  return out;
}

/// The "contrast ladder": a 640x480 image of uniform `background` with 70 bright 8x8 blocks, block
/// k (k = 0..69, row-major on a 10 x 7 grid with a 64-pixel pitch, top-left corner at
/// (32 + 64 i, 32 + 64 j)) having contrast contrasts[k] (blocks beyond contrasts.size() are absent).
/// The blocks are aligned to 8 pixels, so every pyramid level is exact (2x2 averages of uniform
/// squares): block k is an 8x8, 4x4, 2x2, 1x1 square of contrast C_k on levels 0..3, and they are
/// far enough apart that no FAST circle touches two. Every corner of block k has FAST score
/// C_k - 1 (its dark arc differs by exactly C_k), and the background has no corner, so the count
/// on level L at threshold t is exactly corners_per_block(L) * #{k : C_k > t}.
inline cv::Mat contrast_ladder(const std::vector<int>& contrasts, int background = 40) {
  cv::Mat m(480, 640, CV_8UC1, cv::Scalar(background));
  for (std::size_t k = 0; k < contrasts.size() && k < 70; ++k) {
    const int i = static_cast<int>(k % 10);
    const int j = static_cast<int>(k / 10);
    m(cv::Rect(32 + 64 * i, 32 + 64 * j, 8, 8)).setTo(cv::Scalar(background + contrasts[k]));
  }
  return m;
}

}  // namespace aeroptam::fast::testing
