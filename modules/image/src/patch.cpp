#include "aeroptam/image/patch.hpp"

#include <limits>

#include "aeroptam/core/result.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace aeroptam::image {

void Template8::update_sums() {
  int s = 0;
  int s2 = 0;
  for (std::uint8_t p : pixels) {
    s += p;
    s2 += static_cast<int>(p) * p;
  }
  sum = s;
  sum_sq = s2;
}

std::optional<Template8> make_template_no_warp(const cv::Mat& image, Corner pos) {
  AEROPTAM_CHECK(image.type() == CV_8UC1, "make_template_no_warp needs a CV_8UC1 image");
  if (!patch_fits(image.size(), pos.x, pos.y)) return std::nullopt;
  Template8 t;
  for (int r = 0; r < kPatchSize; ++r) {
    const std::uint8_t* row = image.ptr<std::uint8_t>(pos.y - kPatchCentre + r) + (pos.x - kPatchCentre);
    for (int c = 0; c < kPatchSize; ++c) t.pixels[static_cast<std::size_t>(r * kPatchSize + c)] = row[c];
  }
  t.update_sums();
  return t;
}

namespace {

// The three image-dependent sums of one candidate; the template's sums are known.
//   N * ZMSSD = N (Saa + Sbb - 2 Sab) - (Sa - Sb)^2,   N = 64; exact in 64-bit integers.
inline int zmssd_from_sums(int sa, int saa, int sb, int sbb, int sab) {
  const long long d = static_cast<long long>(sa) - sb;
  const long long n_zm = kPatchPixels * (static_cast<long long>(saa) + sbb - 2LL * sab) - d * d;
  return static_cast<int>(n_zm / kPatchPixels);
}

// Widened template: 8 rows of 8 int16 (SSE) or the raw bytes (scalar).
struct PreparedTemplate {
#if defined(__SSE2__)
  __m128i rows[kPatchSize];
#endif
  const Template8* t;
};

inline PreparedTemplate prepare(const Template8& t) {
  PreparedTemplate p{};
  p.t = &t;
#if defined(__SSE2__)
  const __m128i zero = _mm_setzero_si128();
  for (int r = 0; r < kPatchSize; ++r) {
    const __m128i a8 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(t.pixels.data() + r * kPatchSize));
    p.rows[r] = _mm_unpacklo_epi8(a8, zero);
  }
#endif
  return p;
}

// `top_left` points at image pixel (x-4, y-4); `stride` in bytes.
inline int zmssd_kernel(const PreparedTemplate& p, const std::uint8_t* top_left, std::size_t stride) {
#if defined(__SSE2__)
  const __m128i zero = _mm_setzero_si128();
  __m128i acc_sum = zero;  // two 64-bit lanes, sums of |b - 0|
  __m128i acc_bb = zero;   // four int32 lanes
  __m128i acc_ab = zero;
  for (int r = 0; r < kPatchSize; ++r) {
    const __m128i b8 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(top_left + static_cast<std::size_t>(r) * stride));
    acc_sum = _mm_add_epi64(acc_sum, _mm_sad_epu8(b8, zero));
    const __m128i b16 = _mm_unpacklo_epi8(b8, zero);
    acc_bb = _mm_add_epi32(acc_bb, _mm_madd_epi16(b16, b16));
    acc_ab = _mm_add_epi32(acc_ab, _mm_madd_epi16(b16, p.rows[r]));
  }
  // Horizontal sums of the int32 lanes of acc_bb and acc_ab at once.
  __m128i lo = _mm_unpacklo_epi32(acc_bb, acc_ab);  // bb0 ab0 bb1 ab1
  __m128i hi = _mm_unpackhi_epi32(acc_bb, acc_ab);  // bb2 ab2 bb3 ab3
  __m128i s = _mm_add_epi32(lo, hi);                // bb02 ab02 bb13 ab13
  s = _mm_add_epi32(s, _mm_unpackhi_epi64(s, s));   // bb ab .. ..
  const int sbb = _mm_cvtsi128_si32(s);
  const int sab = _mm_cvtsi128_si32(_mm_srli_si128(s, 4));
  const int sb = _mm_cvtsi128_si32(acc_sum);  // low lane only (upper 8 bytes of each load are 0)
  return zmssd_from_sums(p.t->sum, p.t->sum_sq, sb, sbb, sab);
#else
  int sb = 0;
  int sbb = 0;
  int sab = 0;
  for (int r = 0; r < kPatchSize; ++r) {
    const std::uint8_t* b = top_left + static_cast<std::size_t>(r) * stride;
    const std::uint8_t* a = p.t->pixels.data() + r * kPatchSize;
    for (int c = 0; c < kPatchSize; ++c) {
      sb += b[c];
      sbb += b[c] * b[c];
      sab += a[c] * b[c];
    }
  }
  return zmssd_from_sums(p.t->sum, p.t->sum_sq, sb, sbb, sab);
#endif
}

inline const std::uint8_t* patch_top_left(const cv::Mat& image, int x, int y) {
  return image.ptr<std::uint8_t>(y - kPatchCentre) + (x - kPatchCentre);
}

}  // namespace

int zmssd_at(const Template8& t, const cv::Mat& image, int x, int y) {
  AEROPTAM_CHECK(image.type() == CV_8UC1, "zmssd_at needs a CV_8UC1 image");
  AEROPTAM_CHECK(patch_fits(image.size(), x, y), "zmssd_at: the 8x8 patch does not fit in the image");
  const PreparedTemplate p = prepare(t);
  return zmssd_kernel(p, patch_top_left(image, x, y), image.step[0]);
}

std::optional<PatchMatch> search_positions(const Template8& t, const cv::Mat& image, std::span<const Corner> positions,
                                           int max_score) {
  AEROPTAM_CHECK(image.type() == CV_8UC1, "search_positions needs a CV_8UC1 image");
  const PreparedTemplate p = prepare(t);
  const std::size_t stride = image.step[0];
  const cv::Size size = image.size();
  PatchMatch best{Corner{}, std::numeric_limits<int>::max()};
  for (const Corner& c : positions) {
    if (!patch_fits(size, c.x, c.y)) continue;
    const int s = zmssd_kernel(p, patch_top_left(image, c.x, c.y), stride);
    if (s < best.score) best = {c, s};
  }
  if (best.score < max_score) return best;
  return std::nullopt;
}

std::optional<PatchMatch> best_in_circle(const Template8& t, const cv::Mat& image, const LevelCorners& corners,
                                         const Vec2& centre, double radius, const CircleSearchOptions& how) {
  AEROPTAM_CHECK(image.type() == CV_8UC1, "best_in_circle needs a CV_8UC1 image");
  const PreparedTemplate p = prepare(t);
  const std::size_t stride = image.step[0];
  const cv::Size size = image.size();
  const SearchCircle skip(how.skip_centre, how.skip_radius);
  PatchMatch best{Corner{}, how.bound};  // replaced only by a score below the bound
  corners.for_each_in_circle(centre, radius, [&](const Corner& c) {
    if (!patch_fits(size, c.x, c.y) || skip.contains(c)) return;
    const int s = zmssd_kernel(p, patch_top_left(image, c.x, c.y), stride);
    if (s < best.score) best = {c, s};
  });
  if (best.score >= how.bound) return std::nullopt;
  return best;
}

std::optional<PatchMatch> search_in_circle(const Template8& t, const cv::Mat& image, const LevelCorners& corners,
                                           const Vec2& centre, double radius, int max_score) {
  CircleSearchOptions how;
  how.bound = max_score;
  return best_in_circle(t, image, corners, centre, radius, how);
}

}  // namespace aeroptam::image
