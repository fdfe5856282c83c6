#include "aeroptam/image/shi_tomasi.hpp"

#include <cmath>
#include <cstdint>

#include "aeroptam/core/result.hpp"

namespace aeroptam::image {

double shi_tomasi_score(const cv::Mat& grey, int x, int y, int half_box) {
  AEROPTAM_CHECK(grey.type() == CV_8UC1, "shi_tomasi_score needs a CV_8UC1 image");
  AEROPTAM_CHECK(half_box >= 1, "shi_tomasi_score half_box must be >= 1");
  const int m = half_box + 1;
  AEROPTAM_CHECK(x >= m && y >= m && x < grey.cols - m && y < grey.rows - m,
                 "shi_tomasi_score position too close to the image border");
  // Integer sums are exact: |d| <= 255, at most (2*15+1)^2 terms for any sane half_box.
  long long sxx = 0;
  long long syy = 0;
  long long sxy = 0;
  for (int r = y - half_box; r <= y + half_box; ++r) {
    const std::uint8_t* up = grey.ptr<std::uint8_t>(r - 1);
    const std::uint8_t* row = grey.ptr<std::uint8_t>(r);
    const std::uint8_t* down = grey.ptr<std::uint8_t>(r + 1);
    for (int c = x - half_box; c <= x + half_box; ++c) {
      const int dx = static_cast<int>(row[c + 1]) - static_cast<int>(row[c - 1]);
      const int dy = static_cast<int>(down[c]) - static_cast<int>(up[c]);
      sxx += dx * dx;
      syy += dy * dy;
      sxy += dx * dy;
    }
  }
  const double n2 = 2.0 * (2 * half_box + 1) * (2 * half_box + 1);
  const double a = static_cast<double>(sxx) / n2;
  const double b = static_cast<double>(syy) / n2;
  const double c = static_cast<double>(sxy) / n2;
  // Smaller eigenvalue; the discriminant (a - b)^2 + 4c^2 is >= 0 by construction.
  const double disc = (a - b) * (a - b) + 4.0 * c * c;
  return 0.5 * (a + b - std::sqrt(disc));
}

}  // namespace aeroptam::image
