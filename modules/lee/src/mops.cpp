#include "aeroptam/lee/mops.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <unordered_map>

#include <opencv2/imgproc.hpp>

namespace aeroptam::lee {
namespace {

Error field_error(const char* field, const char* what) { return make_error("", std::string("lee.mops.") + field, what); }

bool positive_finite(double v) { return std::isfinite(v) && v > 0.0; }

/// Bilinear sample of a CV_32FC1 image at (x, y); the caller keeps (x, y) inside
/// [0, cols-1] x [0, rows-1] (the +1 neighbour is clamped at the last row/column).
float bilinear(const cv::Mat& img, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x));
  const int y0 = static_cast<int>(std::floor(y));
  const int x1 = std::min(x0 + 1, img.cols - 1);
  const int y1 = std::min(y0 + 1, img.rows - 1);
  const float ax = static_cast<float>(x - x0);
  const float ay = static_cast<float>(y - y0);
  const float* r0 = img.ptr<float>(y0);
  const float* r1 = img.ptr<float>(y1);
  const float top = r0[x0] + ax * (r0[x1] - r0[x0]);
  const float bottom = r1[x0] + ax * (r1[x1] - r1[x0]);
  return top + ay * (bottom - top);
}

cv::Mat to_float(const cv::Mat& grey) {
  AEROPTAM_CHECK(grey.channels() == 1, "MOPS needs a single-channel image");
  cv::Mat f;
  if (grey.depth() == CV_32F) {
    f = grey.clone();
  } else {
    grey.convertTo(f, CV_32F);
  }
  return f;
}

/// Splits `total` points across levels in proportion to weights, no level above its candidate
/// count, a saturated level's unused share going to the others (water filling), then rounding
/// by largest remainder (ties: lower level).
std::vector<int> split_budget(int total, const std::vector<double>& weights, const std::vector<int>& available) {
  const size_t n = weights.size();
  std::vector<int> quota(n, 0);
  long sum_available = 0;
  for (int a : available) sum_available += a;
  const int target = static_cast<int>(std::min<long>(total, sum_available));
  std::vector<char> saturated(n, 0);
  for (size_t l = 0; l < n; ++l) {
    if (available[l] == 0 || !(weights[l] > 0.0)) {
      saturated[l] = 1;
      quota[l] = 0;
    }
  }
  while (true) {
    int fixed = 0;
    double w = 0.0;
    for (size_t l = 0; l < n; ++l) {
      if (saturated[l]) {
        fixed += quota[l];
      } else {
        w += weights[l];
      }
    }
    const int rest = target - fixed;
    if (w <= 0.0 || rest <= 0) break;
    bool changed = false;
    for (size_t l = 0; l < n; ++l) {
      if (!saturated[l] && available[l] <= rest * weights[l] / w) {
        saturated[l] = 1;
        quota[l] = available[l];
        changed = true;
      }
    }
    if (changed) continue;
    std::vector<std::pair<double, size_t>> fractions;
    int given = 0;
    for (size_t l = 0; l < n; ++l) {
      if (saturated[l]) continue;
      const double share = rest * weights[l] / w;
      quota[l] = static_cast<int>(std::floor(share));
      given += quota[l];
      fractions.emplace_back(-(share - quota[l]), l);
    }
    std::stable_sort(fractions.begin(), fractions.end());
    for (size_t k = 0; given < rest && k < fractions.size(); ++k) {
      const size_t l = fractions[k].second;
      if (quota[l] < available[l]) {
        ++quota[l];
        ++given;
      }
    }
    break;
  }
  return quota;
}

}  // namespace

Status MopsConfig::validate() const {
  if (levels < 1) return field_error("levels", "expected >= 1");
  if (!(std::isfinite(pyramid_ratio) && pyramid_ratio > 1.0)) return field_error("pyramid_ratio", "expected > 1");
  if (!positive_finite(sigma_p)) return field_error("sigma_p", "expected a finite value > 0");
  if (!positive_finite(sigma_d)) return field_error("sigma_d", "expected a finite value > 0");
  if (!positive_finite(sigma_i)) return field_error("sigma_i", "expected a finite value > 0");
  if (!(std::isfinite(threshold) && threshold >= 0.0)) return field_error("threshold", "expected a finite value >= 0");
  if (!positive_finite(sigma_o)) return field_error("sigma_o", "expected a finite value > 0");
  if (num_points < 1) return field_error("num_points", "expected >= 1");
  if (!(c_robust > 0.0 && c_robust <= 1.0)) return field_error("c_robust", "expected in (0, 1]");
  if (max_candidates_per_level < 1) return field_error("max_candidates_per_level", "expected >= 1");
  if (!positive_finite(descriptor_window)) return field_error("descriptor_window", "expected a finite value > 0");
  if (descriptor_samples != 8) return field_error("descriptor_samples", "expected 8 (64-value descriptors)");
  if (descriptor_level_offset < 0 || descriptor_level_offset > 4)
    return field_error("descriptor_level_offset", "expected in [0, 4]");
  if (!(std::isfinite(min_patch_stddev) && min_patch_stddev > 0.0))
    return field_error("min_patch_stddev", "expected a finite value > 0");
  return {};
}

Status MopsMatchConfig::validate() const {
  if (!(outlier_ratio > 0.0 && std::isfinite(outlier_ratio)))
    return make_error("", "lee.mops_match.outlier_ratio", "expected a finite value > 0");
  if (!positive_finite(haar_bin_width)) return make_error("", "lee.mops_match.haar_bin_width", "expected a finite value > 0");
  return {};
}

MopsPyramid build_mops_pyramid(const cv::Mat& grey, double ratio, double sigma_p, int count) {
  AEROPTAM_CHECK(!grey.empty(), "empty image");
  AEROPTAM_CHECK(ratio > 1.0 && sigma_p > 0.0 && count >= 1, "bad pyramid parameters");
  MopsPyramid pyr;
  pyr.ratio = ratio;
  pyr.levels.push_back(to_float(grey));
  const cv::Matx23d decimate(ratio, 0.0, 0.0, 0.0, ratio, 0.0);  // dst(x, y) = src(s x, s y)
  for (int l = 1; l < count; ++l) {
    const cv::Mat& prev = pyr.levels.back();
    const int w = static_cast<int>(std::floor((prev.cols - 1) / ratio)) + 1;
    const int h = static_cast<int>(std::floor((prev.rows - 1) / ratio)) + 1;
    if (w < 8 || h < 8) break;
    cv::Mat smooth;
    cv::GaussianBlur(prev, smooth, cv::Size(0, 0), sigma_p, sigma_p, cv::BORDER_REFLECT_101);
    cv::Mat next;
    cv::warpAffine(smooth, next, decimate, cv::Size(w, h), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                   cv::BORDER_REFLECT_101);
    pyr.levels.push_back(std::move(next));
  }
  return pyr;
}

cv::Mat harris_strength(const cv::Mat& level, double sigma_d, double sigma_i) {
  cv::Mat smooth;
  cv::GaussianBlur(level, smooth, cv::Size(0, 0), sigma_d, sigma_d, cv::BORDER_REFLECT_101);
  cv::Mat ix, iy;
  // ksize 1: the [-1 0 1] kernel without smoothing; scale 0.5 makes it a central difference.
  cv::Sobel(smooth, ix, CV_32F, 1, 0, 1, 0.5, 0.0, cv::BORDER_REFLECT_101);
  cv::Sobel(smooth, iy, CV_32F, 0, 1, 1, 0.5, 0.0, cv::BORDER_REFLECT_101);
  cv::Mat ixx = ix.mul(ix), iyy = iy.mul(iy), ixy = ix.mul(iy);
  cv::GaussianBlur(ixx, ixx, cv::Size(0, 0), sigma_i, sigma_i, cv::BORDER_REFLECT_101);
  cv::GaussianBlur(iyy, iyy, cv::Size(0, 0), sigma_i, sigma_i, cv::BORDER_REFLECT_101);
  cv::GaussianBlur(ixy, ixy, cv::Size(0, 0), sigma_i, sigma_i, cv::BORDER_REFLECT_101);
  cv::Mat f(level.size(), CV_32F);
  for (int y = 0; y < f.rows; ++y) {
    const float* a = ixx.ptr<float>(y);
    const float* b = iyy.ptr<float>(y);
    const float* c = ixy.ptr<float>(y);
    float* out = f.ptr<float>(y);
    for (int x = 0; x < f.cols; ++x) {
      const double tr = static_cast<double>(a[x]) + b[x];
      const double det = static_cast<double>(a[x]) * b[x] - static_cast<double>(c[x]) * c[x];
      out[x] = tr > 1e-9 ? static_cast<float>(std::max(0.0, det) / tr) : 0.0f;
    }
  }
  return f;
}

std::vector<HarrisCorner> harris_maxima(const cv::Mat& f, double threshold, double border, bool subpixel) {
  AEROPTAM_CHECK(f.type() == CV_32FC1, "strength must be CV_32FC1");
  std::vector<HarrisCorner> out;
  const int b = std::max(1, static_cast<int>(std::ceil(border)));
  for (int y = b; y < f.rows - b; ++y) {
    const float* rm = f.ptr<float>(y - 1);
    const float* r0 = f.ptr<float>(y);
    const float* rp = f.ptr<float>(y + 1);
    for (int x = b; x < f.cols - b; ++x) {
      const float v = r0[x];
      if (!(v > threshold)) continue;
      // Strictly above the neighbours before it in raster order, at least the ones after: a
      // plateau keeps its first pixel.
      if (!(v > rm[x - 1] && v > rm[x] && v > rm[x + 1] && v > r0[x - 1])) continue;
      if (!(v >= r0[x + 1] && v >= rp[x - 1] && v >= rp[x] && v >= rp[x + 1])) continue;
      Vec2 uv(x, y);
      if (subpixel) {
        const double dx = 0.5 * (r0[x + 1] - r0[x - 1]);
        const double dy = 0.5 * (rp[x] - rm[x]);
        const double dxx = r0[x + 1] - 2.0 * v + r0[x - 1];
        const double dyy = rp[x] - 2.0 * v + rm[x];
        const double dxy = 0.25 * (rp[x + 1] - rp[x - 1] - rm[x + 1] + rm[x - 1]);
        const double det = dxx * dyy - dxy * dxy;
        if (det > 1e-12 && dxx < 0.0) {  // negative definite: a proper maximum
          const double ox = -(dyy * dx - dxy * dy) / det;
          const double oy = -(dxx * dy - dxy * dx) / det;
          if (std::abs(ox) <= 1.0 && std::abs(oy) <= 1.0) uv += Vec2(ox, oy);
        }
      }
      out.push_back({uv, static_cast<double>(v)});
    }
  }
  return out;
}

std::vector<int> anms(std::span<const Vec2> uv, std::span<const double> strength, int count, double c_robust,
                      std::vector<double>* radius) {
  AEROPTAM_CHECK(uv.size() == strength.size(), "anms: sizes differ");
  const size_t n = uv.size();
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return strength[a] > strength[b]; });
  std::vector<double> r2(n, std::numeric_limits<double>::infinity());
  for (size_t k = 0; k < n; ++k) {
    const int i = order[k];
    // Points able to suppress i have strength_j > strength_i / c_robust: a prefix of `order`.
    const double limit = strength[i] / c_robust;
    double best = std::numeric_limits<double>::infinity();
    for (size_t m = 0; m < k; ++m) {
      const int j = order[m];
      if (!(strength[j] > limit)) break;
      best = std::min(best, (uv[i] - uv[j]).squaredNorm());
    }
    r2[i] = best;
  }
  // Rank by radius, ties by strength order (position in `order`).
  std::vector<int> rank(n);
  for (size_t k = 0; k < n; ++k) rank[order[k]] = static_cast<int>(k);
  std::vector<int> by_radius(order);
  std::stable_sort(by_radius.begin(), by_radius.end(), [&](int a, int b) {
    if (r2[a] != r2[b]) return r2[a] > r2[b];
    return rank[a] < rank[b];
  });
  if (count >= 0 && static_cast<size_t>(count) < n) by_radius.resize(static_cast<size_t>(count));
  if (radius) {
    radius->resize(n);
    for (size_t i = 0; i < n; ++i) (*radius)[i] = std::sqrt(r2[i]);
  }
  return by_radius;
}

std::array<float, 3> haar_coefficients(const float* p) {
  double left = 0, right = 0, top = 0, bottom = 0, diag = 0, anti = 0;
  for (int y = 0; y < 8; ++y) {
    for (int x = 0; x < 8; ++x) {
      const double v = p[y * 8 + x];
      (x < 4 ? left : right) += v;
      (y < 4 ? top : bottom) += v;
      ((x < 4) == (y < 4) ? diag : anti) += v;
    }
  }
  return {static_cast<float>((left - right) / 32.0), static_cast<float>((top - bottom) / 32.0),
          static_cast<float>((diag - anti) / 32.0)};
}

Mops::Mops(MopsConfig config) : config_(config) {
  const Status s = config_.validate();
  AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
}

double Mops::descriptor_border() const {
  const double spacing = config_.descriptor_window / config_.descriptor_samples;
  const double half_extent = 0.5 * spacing * (config_.descriptor_samples - 1);
  return half_extent * std::sqrt(2.0);
}

double Mops::orientation_at(const cv::Mat& blurred, const Vec2& uv) const {
  const double x = std::clamp(uv.x(), 1.0, blurred.cols - 2.0);
  const double y = std::clamp(uv.y(), 1.0, blurred.rows - 2.0);
  const double gx = 0.5 * (bilinear(blurred, x + 1.0, y) - bilinear(blurred, x - 1.0, y));
  const double gy = 0.5 * (bilinear(blurred, x, y + 1.0) - bilinear(blurred, x, y - 1.0));
  if (std::abs(gx) + std::abs(gy) < 1e-12) return 0.0;
  return std::atan2(gy, gx);
}

MopsDetection Mops::detect(const cv::Mat& grey) const {
  const MopsConfig& c = config_;
  MopsDetection det;
  det.pyramid = build_mops_pyramid(grey, c.pyramid_ratio, c.sigma_p, c.levels + c.descriptor_level_offset);
  const int available_levels = static_cast<int>(det.pyramid.levels.size()) - c.descriptor_level_offset;
  const int n_levels = std::clamp(available_levels, 0, c.levels);
  const double sample_scale = std::pow(c.pyramid_ratio, c.descriptor_level_offset);
  const double border = descriptor_border();

  std::vector<std::vector<HarrisCorner>> corners(static_cast<size_t>(n_levels));
  std::vector<double> weights(static_cast<size_t>(n_levels), 0.0);
  std::vector<int> available(static_cast<size_t>(n_levels), 0);
  det.candidates_per_level.assign(static_cast<size_t>(n_levels), 0);
  for (int l = 0; l < n_levels; ++l) {
    const cv::Mat& sampling = det.pyramid.levels[static_cast<size_t>(l + c.descriptor_level_offset)];
    // Usable box at level l: the rotated window must stay inside the sampling level.
    const double x_max = (sampling.cols - 1) * sample_scale - border;
    const double y_max = (sampling.rows - 1) * sample_scale - border;
    if (x_max <= border || y_max <= border) continue;
    weights[static_cast<size_t>(l)] = (x_max - border) * (y_max - border);
    const cv::Mat f = harris_strength(det.pyramid.levels[static_cast<size_t>(l)], c.sigma_d, c.sigma_i);
    std::vector<HarrisCorner> all = harris_maxima(f, c.threshold, 1.0, c.subpixel);
    std::vector<HarrisCorner>& kept = corners[static_cast<size_t>(l)];
    for (const HarrisCorner& h : all) {
      if (h.uv.x() >= border && h.uv.x() <= x_max && h.uv.y() >= border && h.uv.y() <= y_max) kept.push_back(h);
    }
    det.candidates_per_level[static_cast<size_t>(l)] = static_cast<int>(kept.size());
    if (kept.size() > static_cast<size_t>(c.max_candidates_per_level)) {
      std::stable_sort(kept.begin(), kept.end(),
                       [](const HarrisCorner& a, const HarrisCorner& b) { return a.strength > b.strength; });
      kept.resize(static_cast<size_t>(c.max_candidates_per_level));
    }
    available[static_cast<size_t>(l)] = static_cast<int>(kept.size());
  }

  const std::vector<int> quota = split_budget(c.num_points, weights, available);
  for (int l = 0; l < n_levels; ++l) {
    const std::vector<HarrisCorner>& kept = corners[static_cast<size_t>(l)];
    if (kept.empty() || quota[static_cast<size_t>(l)] == 0) continue;
    std::vector<Vec2> uv(kept.size());
    std::vector<double> s(kept.size());
    for (size_t i = 0; i < kept.size(); ++i) {
      uv[i] = kept[i].uv;
      s[i] = kept[i].strength;
    }
    std::vector<double> radius;
    const std::vector<int> chosen = anms(uv, s, quota[static_cast<size_t>(l)], c.c_robust, &radius);
    cv::Mat blurred;
    cv::GaussianBlur(det.pyramid.levels[static_cast<size_t>(l)], blurred, cv::Size(0, 0), c.sigma_o, c.sigma_o,
                     cv::BORDER_REFLECT_101);
    const double scale = std::pow(c.pyramid_ratio, l);
    for (int i : chosen) {
      MopsFeature f;
      f.level = l;
      f.uv_level = uv[static_cast<size_t>(i)];
      f.uv = f.uv_level * scale;
      f.strength = s[static_cast<size_t>(i)];
      f.anms_radius = radius[static_cast<size_t>(i)];
      f.orientation = orientation_at(blurred, f.uv_level);
      det.features.push_back(f);
    }
  }
  return det;
}

bool Mops::describe_at(const MopsPyramid& pyramid, int level, const Vec2& uv_level, double orientation, float* out,
                       std::array<float, 3>* haar) const {
  const MopsConfig& c = config_;
  const size_t sl = static_cast<size_t>(level + c.descriptor_level_offset);
  if (level < 0 || sl >= pyramid.levels.size()) return false;
  const cv::Mat& img = pyramid.levels[sl];
  const double sample_scale = std::pow(pyramid.ratio, c.descriptor_level_offset);
  const Vec2 q = uv_level / sample_scale;
  const double spacing = c.descriptor_window / c.descriptor_samples / sample_scale;
  const double co = std::cos(orientation), si = std::sin(orientation);
  const int n = c.descriptor_samples;
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double oy = (i - 0.5 * (n - 1)) * spacing;
    for (int j = 0; j < n; ++j) {
      const double ox = (j - 0.5 * (n - 1)) * spacing;
      // Patch x axis along the gradient direction, y axis 90 degrees from it (image frame).
      const double x = q.x() + ox * co - oy * si;
      const double y = q.y() + ox * si + oy * co;
      if (!(x >= 0.0 && y >= 0.0 && x <= img.cols - 1 && y <= img.rows - 1)) return false;
      const float v = bilinear(img, x, y);
      out[i * n + j] = v;
      sum += v;
      sum2 += static_cast<double>(v) * v;
    }
  }
  const double count = n * n;
  const double mean = sum / count;
  const double var = std::max(0.0, sum2 / count - mean * mean);
  const double sd = std::sqrt(var);
  if (sd < c.min_patch_stddev) return false;
  for (int k = 0; k < n * n; ++k) out[k] = static_cast<float>((out[k] - mean) / sd);
  if (haar) *haar = haar_coefficients(out);
  return true;
}

MopsFeatures Mops::describe(const MopsDetection& detection) const {
  MopsFeatures out;
  const int dim = config_.descriptor_samples * config_.descriptor_samples;
  cv::Mat rows(static_cast<int>(detection.features.size()), dim, CV_32F);
  int n = 0;
  for (const MopsFeature& f : detection.features) {
    MopsFeature g = f;
    if (!describe_at(detection.pyramid, f.level, f.uv_level, f.orientation, rows.ptr<float>(n), &g.haar)) continue;
    out.features.push_back(g);
    ++n;
  }
  out.descriptors = rows.rowRange(0, n).clone();
  return out;
}

std::vector<cv::DMatch> match_mops(const MopsFeatures& query, const MopsFeatures& train, const MopsMatchConfig& config) {
  std::vector<cv::DMatch> out;
  const int nq = query.descriptors.rows;
  const int nt = train.descriptors.rows;
  if (nq == 0 || nt < 2) return out;
  AEROPTAM_CHECK(query.descriptors.cols == train.descriptors.cols && query.descriptors.type() == CV_32F &&
                     train.descriptors.type() == CV_32F,
                 "MOPS descriptors must be float rows of one length");
  AEROPTAM_CHECK(static_cast<size_t>(nq) == query.features.size() && static_cast<size_t>(nt) == train.features.size(),
                 "MOPS features and descriptors differ in count");
  const int dim = query.descriptors.cols;

  // Haar hash: bin k of width w covers [k w / 2, k w / 2 + w) (overlap by half), so a value lies
  // in bins floor(2c/w) - 1 and floor(2c/w); a train feature is stored in its 2^3 bins and a
  // query looks up its single most central bin, round(2c/w) - 1 in each dimension.
  std::unordered_map<uint64_t, std::vector<int>> bins;
  auto key = [](int a, int b, int c) {
    auto u = [](int v) { return static_cast<uint64_t>(static_cast<uint32_t>(v + (1 << 20))) & 0x1FFFFF; };
    return (u(a) << 42) | (u(b) << 21) | u(c);
  };
  const double w = config.haar_bin_width;
  if (config.haar_index) {
    for (int j = 0; j < nt; ++j) {
      const auto& h = train.features[static_cast<size_t>(j)].haar;
      int f[3];
      for (int d = 0; d < 3; ++d) f[d] = static_cast<int>(std::floor(2.0 * h[static_cast<size_t>(d)] / w));
      for (int m = 0; m < 8; ++m) bins[key(f[0] - (m & 1), f[1] - ((m >> 1) & 1), f[2] - ((m >> 2) & 1))].push_back(j);
    }
  }
  std::vector<int> everyone;
  if (!config.haar_index) {
    everyone.resize(static_cast<size_t>(nt));
    std::iota(everyone.begin(), everyone.end(), 0);
  }
  const std::vector<int> none;

  // One loop for both paths so that the index changes only the candidate set. Ties: lower index.
  struct Nn {
    int best = -1;
    double e1 = std::numeric_limits<double>::infinity();
    double e2 = std::numeric_limits<double>::infinity();
  };
  std::vector<Nn> nn(static_cast<size_t>(nq));
  double sum_e2 = 0.0;
  int count_e2 = 0;
  for (int i = 0; i < nq; ++i) {
    const float* a = query.descriptors.ptr<float>(i);
    const std::vector<int>* candidates = &everyone;
    if (config.haar_index) {
      const auto& h = query.features[static_cast<size_t>(i)].haar;
      int q[3];
      for (int d = 0; d < 3; ++d) q[d] = static_cast<int>(std::lround(2.0 * h[static_cast<size_t>(d)] / w)) - 1;
      const auto it = bins.find(key(q[0], q[1], q[2]));
      candidates = it == bins.end() ? &none : &it->second;
    }
    Nn& r = nn[static_cast<size_t>(i)];
    for (int j : *candidates) {
      const float* b = train.descriptors.ptr<float>(j);
      float e = 0.0f;
      for (int k = 0; k < dim; ++k) {
        const float d = a[k] - b[k];
        e += d * d;
      }
      const double ed = e;
      if (ed < r.e1) {
        r.e2 = r.e1;
        r.e1 = ed;
        r.best = j;
      } else if (ed < r.e2) {
        r.e2 = ed;
      }
    }
    if (std::isfinite(r.e2)) {
      sum_e2 += r.e2;
      ++count_e2;
    }
  }
  if (count_e2 == 0) return out;
  const double e_outlier = sum_e2 / count_e2;
  for (int i = 0; i < nq; ++i) {
    const Nn& r = nn[static_cast<size_t>(i)];
    if (r.best >= 0 && r.e1 < config.outlier_ratio * e_outlier)
      out.emplace_back(i, r.best, static_cast<float>(r.e1));
  }
  return out;
}

}  // namespace aeroptam::lee
