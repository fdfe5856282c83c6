// Procedural textures. Every recipe produces a relative albedo R (1 = the material's mean albedo)
// on an N x N periodic grid; the texel value is albedo * (1 + contrast * (R - 1)), clamped to
// [0.004, 0.98]. Recipes mix detail at several scales (texel noise, centimetre grain, decimetre
// planks, tiles, print) so that corners appear at every level of an image pyramid.
// All randomness comes from cv::RNG seeded with the material seed: identical on every run.
#include "texture.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace aeroptam::sim::detail {
namespace {

constexpr double kPi = std::numbers::pi;

/// Periodic value noise with lx x ly lattice cells, bicubic, normalised to zero mean, unit std.
cv::Mat value_noise(int n, int lx, int ly, cv::RNG& rng) {
  lx = std::clamp(lx, 1, n);
  ly = std::clamp(ly, 1, n);
  while (n % lx != 0) --lx;  // the lattice must divide the texture for it to tile
  while (n % ly != 0) --ly;
  cv::Mat lattice(ly, lx, CV_32F);
  rng.fill(lattice, cv::RNG::UNIFORM, -1.0, 1.0);
  const int kx = n / lx, ky = n / ly;
  cv::Mat out;
  if (kx == 1 && ky == 1) {
    out = lattice;
  } else {
    cv::Mat pad, big;
    cv::copyMakeBorder(lattice, pad, 2, 2, 2, 2, cv::BORDER_WRAP);
    cv::resize(pad, big, cv::Size((lx + 4) * kx, (ly + 4) * ky), 0, 0, cv::INTER_CUBIC);
    out = big(cv::Rect(2 * kx, 2 * ky, n, n)).clone();
  }
  cv::Scalar mean, stddev;
  cv::meanStdDev(out, mean, stddev);
  out = (out - mean[0]) / std::max(stddev[0], 1e-6);
  return out;
}

/// Fractal sum of value noise octaves from `cells` lattice cells, each octave twice as fine and
/// `gain` times as strong; unit std. `aspect` stretches the lattice along x (grain).
cv::Mat fbm(int n, int cells, int octaves, double gain, cv::RNG& rng, int aspect = 1) {
  cv::Mat sum = cv::Mat::zeros(n, n, CV_32F);
  double a = 1.0, norm = 0.0;
  for (int o = 0; o < octaves; ++o) {
    const int c = cells << o;
    if (c > n) break;
    sum += a * value_noise(n, std::max(1, c / aspect), c, rng);
    norm += a * a;
    a *= gain;
  }
  return sum / std::sqrt(norm);
}

cv::Mat white(int n, cv::RNG& rng) {
  cv::Mat m(n, n, CV_32F);
  rng.fill(m, cv::RNG::NORMAL, 0.0, 1.0);
  return m;
}

/// Gaussian blur with wrap-around borders.
cv::Mat blur_wrap(const cv::Mat& m, double sx, double sy) {
  const int px = std::min(m.cols - 1, static_cast<int>(std::ceil(4 * sx)) + 1);
  const int py = std::min(m.rows - 1, static_cast<int>(std::ceil(4 * sy)) + 1);
  cv::Mat pad, out;
  cv::copyMakeBorder(m, pad, py, py, px, px, cv::BORDER_WRAP);
  cv::GaussianBlur(pad, out, cv::Size(0, 0), sx, sy, cv::BORDER_REPLICATE);
  return out(cv::Rect(px, py, m.cols, m.rows)).clone();
}

cv::Mat normalised(const cv::Mat& m) {
  cv::Scalar mean, stddev;
  cv::meanStdDev(m, mean, stddev);
  return (m - mean[0]) / std::max(stddev[0], 1e-6);
}

/// A random word of capital or small letters.
std::string word(cv::RNG& rng, int min_len, int max_len, bool caps) {
  const int len = rng.uniform(min_len, max_len + 1);
  std::string w;
  for (int i = 0; i < len; ++i) w += static_cast<char>((caps ? 'A' : 'a') + rng.uniform(0, 26));
  return w;
}

/// Lines of small text filling the box r on canvas c (values `ink`).
void text_block(cv::Mat& c, cv::Rect r, double scale, float ink, cv::RNG& rng, int thickness = 1) {
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  int baseline = 0;
  const cv::Size glyph = cv::getTextSize("Hg", font, scale, thickness, &baseline);
  const int line_h = static_cast<int>(glyph.height * 1.9) + 1;
  for (int y = r.y + glyph.height; y < r.y + r.height; y += line_h) {
    int x = r.x;
    const bool last = y + line_h >= r.y + r.height || rng.uniform(0.0, 1.0) < 0.12;
    const int end = last ? r.x + static_cast<int>(r.width * rng.uniform(0.3, 0.8)) : r.x + r.width;
    while (x < end) {
      const std::string w = word(rng, 2, 9, false);
      const cv::Size s = cv::getTextSize(w, font, scale, thickness, &baseline);
      if (x + s.width > end) break;
      cv::putText(c, w, cv::Point(x, y), font, scale, cv::Scalar(ink), thickness, cv::LINE_8);
      x += s.width + static_cast<int>(glyph.width * 0.35) + 1;
    }
    if (last && rng.uniform(0.0, 1.0) < 0.5) y += line_h / 2;
  }
}

/// Headline text scaled to about `width` pixels.
void headline(cv::Mat& c, const std::string& text, cv::Point at, int width, float ink, int thickness) {
  const int font = cv::FONT_HERSHEY_DUPLEX;
  int baseline = 0;
  const cv::Size s = cv::getTextSize(text, font, 1.0, thickness, &baseline);
  const double scale = static_cast<double>(width) / std::max(1, s.width);
  cv::putText(c, text, at, font, scale, cv::Scalar(ink), std::max(1, static_cast<int>(thickness * scale)), cv::LINE_8);
}

/// Area-downsamples a 2N canvas of relative albedo to N.
cv::Mat down(const cv::Mat& canvas, int n) {
  cv::Mat out;
  cv::resize(canvas, out, cv::Size(n, n), 0, 0, cv::INTER_AREA);
  return out;
}

// ---- recipes: each returns relative albedo R (mean about 1) ----------------------------------

cv::Mat plain(int n, cv::RNG& rng) { return 1.0 + 0.12 * fbm(n, 4, 4, 0.5, rng) + 0.05 * white(n, rng); }

cv::Mat paint(int n, cv::RNG& rng) {
  cv::Mat r = 1.0 + 0.45 * fbm(n, 2, 7, 0.6, rng) + 0.25 * blur_wrap(white(n, rng), 0.8, 0.8);
  // Roller streaks: faint vertical bands.
  cv::Mat streak = value_noise(n, 48, 2, rng);
  r += 0.08 * streak;
  return r;
}

cv::Mat wood(int n, cv::RNG& rng) {
  const int planks = rng.uniform(3, 7);
  const double pw = static_cast<double>(n) / planks;
  cv::Mat warp = fbm(n, 4, 3, 0.5, rng, 4);
  cv::Mat grain = fbm(n, 16, 4, 0.6, rng, 8);   // fibres stretched along x
  cv::Mat fine = blur_wrap(white(n, rng), 2.5, 0.4);
  cv::Mat r(n, n, CV_32F);
  std::vector<double> tone(static_cast<std::size_t>(planks)), freq(static_cast<std::size_t>(planks)),
      joint(static_cast<std::size_t>(planks));
  for (int p = 0; p < planks; ++p) {
    tone[static_cast<std::size_t>(p)] = rng.uniform(-0.35, 0.35);
    freq[static_cast<std::size_t>(p)] = rng.uniform(10.0, 26.0);
    joint[static_cast<std::size_t>(p)] = rng.uniform(0.0, static_cast<double>(n));
  }
  for (int y = 0; y < n; ++y) {
    const int p = std::min(planks - 1, static_cast<int>(y / pw));
    const double yl = (y - p * pw) / pw;
    for (int x = 0; x < n; ++x) {
      const auto pi = static_cast<std::size_t>(p);
      const double ring = std::sin(2 * kPi * (yl * freq[pi] * 0.25 + 1.6 * warp.at<float>(y, x)) + x * 0.004);
      double v = 1.0 + tone[pi] + 0.35 * ring * ring * ring + 0.3 * grain.at<float>(y, x) + 0.2 * fine.at<float>(y, x);
      const double dy = std::min(y - p * pw, (p + 1) * pw - y);
      if (dy < 1.5) v -= 0.9;  // seam between planks
      const double dx = std::abs(std::fmod(x - joint[pi] + n, static_cast<double>(n)));
      if (dx < 1.5 || dx > n - 1.5) v -= 0.8;  // end joint
      r.at<float>(y, x) = static_cast<float>(v);
    }
  }
  return r;
}

cv::Mat carpet(int n, cv::RNG& rng) {
  cv::Mat r = 1.0 + 0.55 * blur_wrap(white(n, rng), 0.6, 0.6) + 0.35 * fbm(n, 32, 3, 0.5, rng) +
              0.15 * fbm(n, 4, 3, 0.5, rng);
  // Carpet tiles: 2 x 2 per texture, alternately turned (a different tone), with seams.
  const int half = n / 2;
  const double t1 = rng.uniform(0.12, 0.25);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const bool odd = ((x / half) + (y / half)) % 2 == 1;
      float& v = r.at<float>(y, x);
      if (odd) v += static_cast<float>(t1);
      if (x % half < 3 || y % half < 3) v -= 0.5f;
    }
  return r;
}

cv::Mat fabric(int n, cv::RNG& rng) {
  cv::Mat r = 1.0 + 0.12 * fbm(n, 8, 4, 0.55, rng) + 0.25 * white(n, rng);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x)
      r.at<float>(y, x) += static_cast<float>(0.3 * std::sin(2 * kPi * x / 4.0) * std::sin(2 * kPi * y / 4.0));
  return r;
}

cv::Mat curtain(int n, cv::RNG& rng) {
  cv::Mat r = 1.0 + 0.2 * blur_wrap(white(n, rng), 0.5, 6.0) + 0.2 * fbm(n, 8, 4, 0.5, rng, 1);
  const int folds = 8;
  cv::Mat wobble = value_noise(n, 1, 8, rng);
  std::vector<double> depth(folds);
  for (auto& d : depth) d = rng.uniform(0.5, 1.0);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const double u = static_cast<double>(x) / n * folds + 0.06 * wobble.at<float>(y, x);
      const int k = static_cast<int>(std::floor(u)) % folds;
      const double c = std::cos(2 * kPi * u);
      r.at<float>(y, x) += static_cast<float>(0.55 * depth[static_cast<std::size_t>((k + folds) % folds)] * c);
      if (y % 8 < 1) r.at<float>(y, x) -= 0.05f;
    }
  return r;
}

cv::Mat metal(int n, cv::RNG& rng) {
  return 1.0 + 0.5 * normalised(blur_wrap(white(n, rng), 12.0, 0.5)) + 0.25 * fbm(n, 4, 3, 0.5, rng);
}

cv::Mat paper(int n, cv::RNG& rng) {  // a book cover or printed page, fit to the face
  const int m = 2 * n;
  const float bg = static_cast<float>(rng.uniform(0.6, 1.3));
  cv::Mat c(m, m, CV_32F, cv::Scalar(bg));
  const float ink = bg > 0.95f ? 0.08f : 1.6f;
  const int margin = m / 12;
  if (rng.uniform(0.0, 1.0) < 0.6) {  // coloured band with the title
    const int y0 = rng.uniform(m / 10, m / 3);
    const int h = rng.uniform(m / 8, m / 4);
    cv::rectangle(c, cv::Rect(0, y0, m, h), cv::Scalar(rng.uniform(0.1, 1.8)), cv::FILLED);
    headline(c, word(rng, 4, 9, true), cv::Point(margin, y0 + h * 3 / 4), m - 2 * margin, ink, 2);
  } else {
    headline(c, word(rng, 4, 8, true), cv::Point(margin, m / 4), m - 2 * margin, ink, 2);
  }
  if (rng.uniform(0.0, 1.0) < 0.5) {  // picture
    cv::Rect pic(margin, m / 2, m - 2 * margin, m / 3);
    cv::Mat noise = fbm(512, 4, 4, 0.6, rng);
    cv::Mat pn;
    cv::resize(noise, pn, pic.size(), 0, 0, cv::INTER_LINEAR);
    cv::Mat picture = 1.0 + 0.5 * pn;
    picture.copyTo(c(pic));
    for (int k = 0; k < 4; ++k)
      cv::circle(c, cv::Point(rng.uniform(pic.x, pic.x + pic.width), rng.uniform(pic.y, pic.y + pic.height)),
                 rng.uniform(m / 40, m / 10), cv::Scalar(rng.uniform(0.1, 1.8)), cv::FILLED);
  } else {
    text_block(c, cv::Rect(margin, m / 2, m - 2 * margin, m / 3), m / 700.0, ink, rng, std::max(1, m / 400));
  }
  headline(c, word(rng, 5, 10, false), cv::Point(margin, m - margin), (m - 2 * margin) / 2, ink, 1);
  cv::rectangle(c, cv::Rect(0, 0, m, m), cv::Scalar(bg * 0.6), std::max(2, m / 80));
  return down(c, n) + 0.03 * white(n, rng);
}

cv::Mat poster(int n, cv::RNG& rng) {
  const int m = 2 * n;
  const float bg = static_cast<float>(rng.uniform(0.7, 1.5));
  cv::Mat c(m, m, CV_32F, cv::Scalar(bg));
  const int margin = m / 14;
  const float ink = 0.1f;
  const int shapes = rng.uniform(2, 6);
  for (int k = 0; k < shapes; ++k) {
    const cv::Scalar tone(rng.uniform(0.05, 1.8));
    const cv::Point p(rng.uniform(margin, m - margin), rng.uniform(m / 4, m * 2 / 3));
    if (rng.uniform(0.0, 1.0) < 0.5)
      cv::circle(c, p, rng.uniform(m / 14, m / 5), tone, cv::FILLED);
    else
      cv::rectangle(c, cv::Rect(p.x - m / 8, p.y - m / 10, rng.uniform(m / 8, m / 3), rng.uniform(m / 10, m / 4)), tone, cv::FILLED);
  }
  headline(c, word(rng, 4, 8, true), cv::Point(margin, margin + m / 10), m - 2 * margin, ink, 3);
  headline(c, word(rng, 3, 6, true) + " " + word(rng, 3, 7, true), cv::Point(margin, margin + m / 5), (m - 2 * margin) * 2 / 3, ink, 2);
  const int cols = rng.uniform(1, 3);
  const int cw = (m - 2 * margin - (cols - 1) * margin / 2) / cols;
  for (int k = 0; k < cols; ++k)
    text_block(c, cv::Rect(margin + k * (cw + margin / 2), m * 3 / 4, cw, m / 5), m / 900.0, ink, rng, std::max(1, m / 500));
  cv::rectangle(c, cv::Rect(0, 0, m, m), cv::Scalar(0.15), std::max(2, m / 100));
  return down(c, n) + 0.02 * white(n, rng);
}

cv::Mat spines(int n, cv::RNG& rng) {  // tiles along s; one texture height = the shelf opening
  const int m = 2 * n;
  cv::Mat c(m, m, CV_32F, cv::Scalar(0.15));  // dark back of the shelf
  int x = 0;
  while (x < m) {
    const int w = std::min(m - x, rng.uniform(m / 60, m / 16));
    const int h = static_cast<int>(m * rng.uniform(0.68, 0.97));
    const float tone = static_cast<float>(std::exp(rng.uniform(-1.6, 0.6)));
    cv::rectangle(c, cv::Rect(x, m - h, w - 1, h), cv::Scalar(tone), cv::FILLED);
    const float ink = tone > 0.8f ? 0.12f : 1.8f;
    // Bands near top and bottom, a label, title dashes.
    cv::rectangle(c, cv::Rect(x, m - h + h / 12, w - 1, std::max(2, h / 40)), cv::Scalar(ink), cv::FILLED);
    cv::rectangle(c, cv::Rect(x, m - h / 10, w - 1, std::max(2, h / 40)), cv::Scalar(ink), cv::FILLED);
    if (rng.uniform(0.0, 1.0) < 0.5)
      cv::rectangle(c, cv::Rect(x + w / 6, m - h * 2 / 3, std::max(1, w * 2 / 3), h / 6), cv::Scalar(rng.uniform(0.3, 1.8)), cv::FILLED);
    for (int y = m - h + h / 5; y < m - h / 5; y += rng.uniform(m / 60, m / 25)) {
      const int len = rng.uniform(m / 80, m / 30);
      cv::rectangle(c, cv::Rect(x + w / 3, y, std::max(1, w / 3), len), cv::Scalar(ink), cv::FILLED);
      y += len;
    }
    cv::line(c, cv::Point(x + w - 1, m - h), cv::Point(x + w - 1, m), cv::Scalar(0.05), 2);
    x += w;
  }
  return down(c, n) + 0.03 * white(n, rng);
}

cv::Mat tiles(int n, cv::RNG& rng) {
  const int per = 2, t = n / per;
  cv::Mat r = 1.0 + 0.25 * fbm(n, 16, 4, 0.6, rng) + 0.12 * white(n, rng);
  std::vector<double> tone(per * per);
  for (auto& v : tone) v = rng.uniform(-0.15, 0.15);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      float& v = r.at<float>(y, x);
      v += static_cast<float>(tone[static_cast<std::size_t>((y / t) * per + x / t)]);
      if (x % t < 3 || y % t < 3) v = 0.45f + 0.05f * v;
    }
  return r;
}

cv::Mat ceiling(int n, cv::RNG& rng) {
  const int per = 2, t = n / per;
  cv::Mat dots(n, n, CV_32F, cv::Scalar(0));
  for (int y = 0; y < n; y += 6)
    for (int x = (y / 6) % 2 * 3; x < n; x += 6)
      if (rng.uniform(0.0, 1.0) < 0.8) dots.at<float>(y, x) = 1.0f;
  cv::Mat r = 1.0 - 0.35 * blur_wrap(dots, 0.7, 0.7) * 3.0 + 0.1 * fbm(n, 8, 4, 0.5, rng);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x)
      if (x % t < 4 || y % t < 4) r.at<float>(y, x) = (x % t < 1 || y % t < 1) ? 0.5f : 1.15f;
  return r;
}

cv::Mat marble(int n, cv::RNG& rng) {
  cv::Mat turb = fbm(n, 2, 6, 0.6, rng);
  cv::Mat r(n, n, CV_32F);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const double v = std::abs(std::sin(2 * kPi * (x + y) / n * 2 + 2.5 * turb.at<float>(y, x)));
      r.at<float>(y, x) = static_cast<float>(1.0 + 0.15 * turb.at<float>(y, x) - 0.9 * std::pow(1.0 - v, 10.0));
    }
  r += 0.05 * white(n, rng);
  const int t = n / 2;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x)
      if (x % t < 2 || y % t < 2) r.at<float>(y, x) = 0.6f;
  return r;
}

cv::Mat whiteboard(int n, cv::RNG& rng) {
  const int m = 2 * n;
  cv::Mat c(m, m, CV_32F, cv::Scalar(1.15));
  cv::Mat ghost;
  cv::resize(fbm(256, 4, 4, 0.5, rng), ghost, cv::Size(m, m));
  c += 0.03 * ghost;
  const int frame = m / 40;
  const float ink = static_cast<float>(rng.uniform(0.05, 0.3));
  for (int k = 0; k < rng.uniform(3, 7); ++k) {  // boxes with words and arrows between them
    const cv::Rect b(rng.uniform(frame * 2, m * 3 / 4), rng.uniform(frame * 2, m * 3 / 4), rng.uniform(m / 10, m / 4), rng.uniform(m / 12, m / 6));
    cv::rectangle(c, b, cv::Scalar(ink), std::max(2, m / 300));
    cv::putText(c, word(rng, 3, 7, true), cv::Point(b.x + b.width / 10, b.y + b.height * 2 / 3), cv::FONT_HERSHEY_SCRIPT_SIMPLEX,
                b.width / 220.0, cv::Scalar(ink), std::max(1, m / 400));
    cv::arrowedLine(c, cv::Point(b.x + b.width, b.y + b.height / 2),
                    cv::Point(rng.uniform(frame, m - frame), rng.uniform(frame, m - frame)), cv::Scalar(ink), std::max(2, m / 400));
  }
  for (int k = 0; k < 4; ++k) {  // handwriting lines
    const int y = rng.uniform(m / 10, m - m / 10);
    cv::putText(c, word(rng, 4, 8, false) + " " + word(rng, 2, 6, false) + " " + word(rng, 3, 8, false),
                cv::Point(rng.uniform(frame * 2, m / 2), y), cv::FONT_HERSHEY_SCRIPT_SIMPLEX, m / 700.0, cv::Scalar(ink),
                std::max(1, m / 500));
  }
  cv::rectangle(c, cv::Rect(0, 0, m, m), cv::Scalar(0.7), frame);
  cv::rectangle(c, cv::Rect(frame, frame, m - 2 * frame, m - 2 * frame), cv::Scalar(0.35), std::max(1, m / 400));
  return down(c, n);
}

cv::Mat door(int n, cv::RNG& rng) {
  const int m = 2 * n;
  cv::Mat base;
  cv::Mat w = wood(n, rng);
  cv::transpose(w, w);  // grain runs vertically
  cv::resize(w, base, cv::Size(m, m));
  base = 1.0 + 0.4 * (base - 1.0);
  const int panels = rng.uniform(0, 2) == 0 ? 2 : 4;
  const int mx = m / 6, my = m / 14;
  const int rows = panels == 2 ? 2 : 4;
  const int ph = (m - (rows + 1) * my) / rows;
  for (int r = 0; r < rows; ++r) {
    const cv::Rect p(mx, my + r * (ph + my), m - 2 * mx, ph);
    cv::rectangle(base, p, cv::Scalar(0.45), std::max(2, m / 120));
    cv::rectangle(base, cv::Rect(p.x + m / 60, p.y + m / 60, p.width - m / 30, p.height - m / 30), cv::Scalar(1.35), std::max(1, m / 250));
  }
  // Handle plate, frame.
  cv::rectangle(base, cv::Rect(m * 13 / 16, m * 23 / 50, m / 24, m / 10), cv::Scalar(1.7), cv::FILLED);
  cv::rectangle(base, cv::Rect(m * 13 / 16 - m / 20, m * 12 / 25, m / 12, m / 70), cv::Scalar(0.25), cv::FILLED);
  cv::rectangle(base, cv::Rect(0, 0, m, m), cv::Scalar(0.3), std::max(3, m / 60));
  return down(base, n);
}

cv::Mat screen(int n, cv::RNG& rng) {
  const int m = 2 * n;
  cv::Mat c(m, m, CV_32F, cv::Scalar(0.15));
  const int bezel = m / 25;
  cv::rectangle(c, cv::Rect(bezel, bezel, m - 2 * bezel, m - 2 * bezel), cv::Scalar(0.5), cv::FILLED);
  for (int k = 0; k < rng.uniform(2, 5); ++k) {
    const cv::Rect wdw(rng.uniform(bezel, m / 2), rng.uniform(bezel, m / 2), rng.uniform(m / 4, m / 2), rng.uniform(m / 5, m / 2));
    const cv::Rect r = wdw & cv::Rect(bezel, bezel, m - 2 * bezel, m - 2 * bezel);
    cv::rectangle(c, r, cv::Scalar(1.8), cv::FILLED);
    cv::rectangle(c, cv::Rect(r.x, r.y, r.width, std::max(2, m / 40)) & r, cv::Scalar(0.9), cv::FILLED);
    text_block(c, cv::Rect(r.x + m / 80, r.y + m / 30, std::max(1, r.width - m / 40), std::max(1, r.height - m / 20)), m / 1400.0, 0.3f, rng);
  }
  cv::rectangle(c, cv::Rect(bezel, m - bezel - m / 30, m - 2 * bezel, m / 30), cv::Scalar(0.3), cv::FILLED);
  return down(c, n);
}

cv::Mat display(int n, cv::RNG& rng) {
  const int m = 2 * n;
  cv::Mat c(m, m, CV_32F, cv::Scalar(0.45));
  const int shelves = 3;
  for (int s = 1; s <= shelves; ++s) {
    const int y = s * m / (shelves + 1);
    cv::rectangle(c, cv::Rect(0, y, m, m / 60), cv::Scalar(1.5), cv::FILLED);
    int x = rng.uniform(m / 30, m / 10);
    while (x < m - m / 10) {
      const int w = rng.uniform(m / 20, m / 7), h = rng.uniform(m / 16, m / 5);
      const cv::Scalar tone(std::exp(rng.uniform(-1.5, 0.7)));
      if (rng.uniform(0.0, 1.0) < 0.5)
        cv::ellipse(c, cv::Point(x + w / 2, y - h / 2), cv::Size(w / 2, h / 2), 0, 0, 360, tone, cv::FILLED);
      else
        cv::rectangle(c, cv::Rect(x, y - h, w, h), tone, cv::FILLED);
      if (rng.uniform(0.0, 1.0) < 0.3)
        cv::rectangle(c, cv::Rect(x + w / 4, y - h * 2 / 3, w / 2, h / 4), cv::Scalar(rng.uniform(0.1, 1.8)), cv::FILLED);
      x += w + rng.uniform(m / 40, m / 8);
    }
  }
  // Reflections on the glass: soft diagonal streaks.
  cv::Mat refl(m, m, CV_32F, cv::Scalar(0));
  for (int k = 0; k < 3; ++k) {
    const int x0 = rng.uniform(0, m);
    cv::line(refl, cv::Point(x0, 0), cv::Point(x0 - m / 3, m), cv::Scalar(0.5), rng.uniform(m / 40, m / 12));
  }
  cv::GaussianBlur(refl, refl, cv::Size(0, 0), m / 80.0);
  c += refl;
  cv::rectangle(c, cv::Rect(0, 0, m, m), cv::Scalar(1.2), std::max(3, m / 70));
  return down(c, n);
}

cv::Mat concrete(int n, cv::RNG& rng) {
  cv::Mat r = 1.0 + 0.3 * fbm(n, 2, 8, 0.65, rng) + 0.1 * white(n, rng);
  cv::Mat pores(n, n, CV_32F, cv::Scalar(0));
  for (int k = 0; k < n * n / 400; ++k)
    cv::circle(pores, cv::Point(rng.uniform(0, n), rng.uniform(0, n)), rng.uniform(1, 3), cv::Scalar(1), cv::FILLED);
  r -= 0.5 * blur_wrap(pores, 0.6, 0.6);
  const int t = n / 2;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x)
      if (x % t < 2 || y % t < 2) r.at<float>(y, x) -= 0.35f;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      cv::circle(r, cv::Point(t / 4 + i * t + t / 2, t / 4 + j * t + t / 2), std::max(2, n / 80), cv::Scalar(0.4), cv::FILLED);
  return r;
}

}  // namespace

MipTexture::MipTexture(const std::vector<float>& level0, int size) : size_(size) {
  cv::Mat cur(size, size, CV_32F, const_cast<float*>(level0.data()));
  levels_ = 0;
  for (int n = size; n >= 1; n /= 2) ++levels_;
  std::size_t total = 0;
  for (int l = 0; l < levels_; ++l) total += static_cast<std::size_t>(size >> l) * static_cast<std::size_t>(size >> l);
  data_.resize(total);
  cv::Mat level = cur.clone();
  std::size_t off = 0;
  for (int l = 0; l < levels_; ++l) {
    offsets_.push_back(off);
    scales_.push_back(1.0f / static_cast<float>(1 << l));
    const int n = size >> l;
    std::copy(level.ptr<float>(), level.ptr<float>() + static_cast<std::size_t>(n) * static_cast<std::size_t>(n), data_.begin() + static_cast<std::ptrdiff_t>(off));
    off += static_cast<std::size_t>(n) * static_cast<std::size_t>(n);
    if (n > 1) {
      cv::Mat next;
      cv::resize(level, next, cv::Size(n / 2, n / 2), 0, 0, cv::INTER_AREA);
      level = next;
    }
  }
  mean_ = data_.back();
}

MipTexture make_texture(const Material& mat) {
  const int n = mat.resolution;
  cv::RNG rng(0x9E3779B97F4A7C15ULL ^ (static_cast<std::uint64_t>(mat.seed) * 0x100000001B3ULL) ^
              (static_cast<std::uint64_t>(mat.texture) << 40));
  cv::Mat r;
  switch (mat.texture) {
    case TextureKind::kPlain: r = plain(n, rng); break;
    case TextureKind::kPaint: r = paint(n, rng); break;
    case TextureKind::kWood: r = wood(n, rng); break;
    case TextureKind::kCarpet: r = carpet(n, rng); break;
    case TextureKind::kFabric: r = fabric(n, rng); break;
    case TextureKind::kCurtain: r = curtain(n, rng); break;
    case TextureKind::kMetal: r = metal(n, rng); break;
    case TextureKind::kPaper: r = paper(n, rng); break;
    case TextureKind::kPoster: r = poster(n, rng); break;
    case TextureKind::kSpines: r = spines(n, rng); break;
    case TextureKind::kTiles: r = tiles(n, rng); break;
    case TextureKind::kCeiling: r = ceiling(n, rng); break;
    case TextureKind::kMarble: r = marble(n, rng); break;
    case TextureKind::kWhiteboard: r = whiteboard(n, rng); break;
    case TextureKind::kDoor: r = door(n, rng); break;
    case TextureKind::kScreen: r = screen(n, rng); break;
    case TextureKind::kDisplay: r = display(n, rng); break;
    case TextureKind::kConcrete: r = concrete(n, rng); break;
  }
  std::vector<float> texels(static_cast<std::size_t>(n) * static_cast<std::size_t>(n));
  const float a = static_cast<float>(mat.albedo), k = static_cast<float>(mat.contrast);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x)
      texels[static_cast<std::size_t>(y) * static_cast<std::size_t>(n) + static_cast<std::size_t>(x)] =
          std::clamp(a * (1.0f + k * (r.at<float>(y, x) - 1.0f)), 0.004f, 0.98f);
  return MipTexture(texels, n);
}

}  // namespace aeroptam::sim::detail
