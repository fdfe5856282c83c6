#pragma once
// Private to the sim module: procedural, seeded, mip-mapped albedo textures.
//
// A texture is a square power-of-two float image of linear albedo that wraps around (tiles
// seamlessly). sample() is trilinear (bilinear on two mip levels) with texel coordinates of level
// 0 and a level of detail log2(texels per pixel); that filtering is the texture anti-aliasing.
#include <cmath>
#include <cstdint>
#include <vector>

#include "aeroptam/sim/scene.hpp"

namespace aeroptam::sim::detail {

class MipTexture {
 public:
  MipTexture() = default;
  /// Takes a square power-of-two CV_32F image (passed as its data) and builds the mip chain.
  MipTexture(const std::vector<float>& level0, int size);

  int size() const { return size_; }
  int levels() const { return levels_; }
  float mean() const { return mean_; }

  /// Bilinear lookup on level l; (u, v) in level-0 texels, wrapping. Texel coordinates must stay
  /// above -kFloorOffset (they do: faces start at s, t = 0 and offsets are positive).
  float sample_level(int l, float u, float v) const {
    const auto li = static_cast<std::size_t>(l);
    const int n = size_ >> l;
    const int mask = n - 1;
    const float* d = data_.data() + offsets_[li];
    const float s = scales_[li];
    const float x = u * s - 0.5f + kFloorOffset, y = v * s - 0.5f + kFloorOffset;
    const int ix = static_cast<int>(x), iy = static_cast<int>(y);  // floor: x, y > 0 here
    const float ax = x - static_cast<float>(ix), ay = y - static_cast<float>(iy);
    const int x0 = ix & mask, x1 = (ix + 1) & mask;
    const int y0 = (iy & mask) * n, y1 = ((iy + 1) & mask) * n;
    const float top = d[y0 + x0] + ax * (d[y0 + x1] - d[y0 + x0]);
    const float bot = d[y1 + x0] + ax * (d[y1 + x1] - d[y1 + x0]);
    return top + ay * (bot - top);
  }
  /// Trilinear lookup; lod = log2(level-0 texels per pixel), clamped to the chain.
  float sample(float u, float v, float lod) const {
    if (!(lod > 0.0f)) return sample_level(0, u, v);
    const float max_l = static_cast<float>(levels_ - 1);
    if (lod >= max_l) return mean_;
    const int l = static_cast<int>(lod);
    const float f = lod - static_cast<float>(l);
    const float a = sample_level(l, u, v);
    if (f < 1.0f / 64.0f) return a;
    return a + f * (sample_level(l + 1, u, v) - a);
  }

 private:
  int size_ = 0;
  int levels_ = 0;
  float mean_ = 0.0f;
  std::vector<float> data_;
  std::vector<std::size_t> offsets_;
  std::vector<float> scales_;  // 2^-l
  // Added before truncating to int so that truncation is floor; a multiple of every level size.
  static constexpr float kFloorOffset = 16384.0f;
};

/// Generates the material's texture (deterministic in material.seed and its parameters).
MipTexture make_texture(const Material& material);

}  // namespace aeroptam::sim::detail
