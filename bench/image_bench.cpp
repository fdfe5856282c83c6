// Micro-benchmarks of the image module (pyramid, FAST, ZMSSD search, warped templates, sub-pixel
// refinement, small blurry image) on a seeded synthetic 640x480 textured image.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "aeroptam/image/fast_detector.hpp"
#include "aeroptam/image/patch.hpp"
#include "aeroptam/image/patch_warp.hpp"
#include "aeroptam/image/pyramid.hpp"
#include "aeroptam/image/small_blurry_image.hpp"
#include "aeroptam/image/subpixel.hpp"

namespace {

using aeroptam::Mat2;
using aeroptam::Vec2;
using namespace aeroptam::image;

// A cluttered indoor-like scene: random filled rectangles and discs of random grey on a
// gradient background, slightly blurred, with mild sensor noise. Seeded.
cv::Mat textured_image(unsigned seed, int w = 640, int h = 480) {
  cv::RNG rng(seed);
  cv::Mat im(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y) im.row(y).setTo(60 + 80 * y / h);
  for (int i = 0; i < 400; ++i) {
    const cv::Point p(rng.uniform(-20, w), rng.uniform(-20, h));
    const cv::Scalar grey(rng.uniform(20, 236));
    if (i % 3 == 0) {
      cv::circle(im, p, rng.uniform(3, 25), grey, cv::FILLED, cv::LINE_AA);
    } else {
      cv::rectangle(im, cv::Rect(p.x, p.y, rng.uniform(4, 60), rng.uniform(4, 60)), grey, cv::FILLED);
    }
  }
  cv::GaussianBlur(im, im, cv::Size(0, 0), 0.8);
  cv::Mat noise(h, w, CV_16S);
  rng.fill(noise, cv::RNG::NORMAL, 0, 2.0);
  cv::Mat out;
  cv::add(im, noise, out, cv::noArray(), CV_8U);
  return out;
}

const cv::Mat& image_a() {
  static const cv::Mat im = textured_image(1);
  return im;
}

const ImagePyramid& pyramid_a() {
  static const ImagePyramid p = ImagePyramid::build(image_a()).value();
  return p;
}

void BM_PyramidBuild(benchmark::State& state) {
  ImagePyramid p;
  for (auto _ : state) {
    const aeroptam::Status s = p.assign(image_a());
    benchmark::DoNotOptimize(p.level(3).data);
    if (!s.ok()) state.SkipWithError(s.error().message.c_str());
  }
}
BENCHMARK(BM_PyramidBuild)->Unit(benchmark::kMicrosecond);

void BM_FastAllLevels(benchmark::State& state) {
  FastDetector det;  // PTAM's thresholds 10, 15, 15, 10
  FrameCorners fc;
  LevelCounts counts;
  for (auto _ : state) {
    counts = det.detect(pyramid_a(), fc);
    benchmark::DoNotOptimize(fc.levels[0].size());
  }
  for (int l = 0; l < 4; ++l) state.counters["corners_L" + std::to_string(l)] = counts.corners[static_cast<std::size_t>(l)];
}
BENCHMARK(BM_FastAllLevels)->Unit(benchmark::kMicrosecond);

void BM_FastLevel0(benchmark::State& state) {
  FastDetector det;
  LevelCorners lc;
  for (auto _ : state) {
    det.detect_level(pyramid_a().level(0), static_cast<int>(state.range(0)), lc);
    benchmark::DoNotOptimize(lc.size());
  }
  state.counters["corners"] = static_cast<double>(lc.size());
}
BENCHMARK(BM_FastLevel0)->Arg(10)->Arg(20)->Unit(benchmark::kMicrosecond);

void BM_MapperCandidates(benchmark::State& state) {
  FastDetector det;
  FrameCorners fc;
  det.detect(pyramid_a(), fc);
  FrameCandidates cand;
  for (auto _ : state) {
    det.detect_candidates(pyramid_a(), fc, cand);
    benchmark::DoNotOptimize(cand.levels[0].size());
  }
  std::size_t n = 0;
  for (const auto& l : cand.levels) n += l.size();
  state.counters["candidates"] = static_cast<double>(n);
}
BENCHMARK(BM_MapperCandidates)->Unit(benchmark::kMicrosecond);

// One PTAM fine-stage search: a template from the previous frame, the current frame's level-0
// corners within a 10 px circle (PTAM's fine radius) around a predicted position.
void BM_ZmssdSearch(benchmark::State& state) {
  const double radius = static_cast<double>(state.range(0));
  static const ImagePyramid cur = ImagePyramid::build(textured_image(1)).value();
  FastDetector det;
  FrameCorners fc;
  det.detect(cur, fc);
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> ux(40, 600);
  std::uniform_int_distribution<int> uy(40, 440);
  std::vector<Template8> templates;
  std::vector<Vec2> predictions;
  for (int i = 0; i < 256; ++i) {
    const Corner c{ux(rng), uy(rng)};
    templates.push_back(*make_template_no_warp(pyramid_a().level(0), c));
    predictions.emplace_back(c.x + 2.5, c.y - 1.5);
  }
  std::size_t i = 0;
  std::size_t found = 0;
  std::size_t candidates = 0;
  for (auto _ : state) {
    const std::size_t k = i++ & 255U;
    const auto m = search_in_circle(templates[k], cur.level(0), fc.levels[0], predictions[k], radius);
    found += m ? 1 : 0;
    benchmark::DoNotOptimize(m);
  }
  for (std::size_t k = 0; k < 256; ++k) {
    fc.levels[0].for_each_in_circle(predictions[k], radius, [&](const Corner&) { ++candidates; });
  }
  state.counters["corners_per_search"] = static_cast<double>(candidates) / 256.0;
  state.counters["found_fraction"] = static_cast<double>(found) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_ZmssdSearch)->Arg(10)->Arg(30)->Unit(benchmark::kNanosecond);

// The raw ZMSSD kernel over a fixed list of positions (ns per patch comparison = time / 1024).
void BM_ZmssdKernel(benchmark::State& state) {
  const Template8 t = *make_template_no_warp(pyramid_a().level(0), {320, 240});
  std::mt19937 rng(6);
  std::uniform_int_distribution<int> ux(8, 630);
  std::uniform_int_distribution<int> uy(8, 470);
  std::vector<Corner> pos;
  for (int i = 0; i < 1024; ++i) pos.push_back({ux(rng), uy(rng)});
  for (auto _ : state) {
    const auto m = search_positions(t, pyramid_a().level(0), pos, 1 << 30);
    benchmark::DoNotOptimize(m);
  }
  state.SetItemsProcessed(state.iterations() * 1024);
}
BENCHMARK(BM_ZmssdKernel)->Unit(benchmark::kMicrosecond);

void BM_WarpedTemplate(benchmark::State& state) {
  Mat2 a;
  a << 1.7, -0.9, 0.9, 1.7;  // det 3.7 -> level 1
  for (auto _ : state) {
    const auto w = make_warped_template(pyramid_a(), 0, Vec2(321.3, 240.7), a);
    benchmark::DoNotOptimize(w);
  }
}
BENCHMARK(BM_WarpedTemplate)->Unit(benchmark::kNanosecond);

void BM_SubPixel(benchmark::State& state) {
  const Template8 t = *make_template_no_warp(pyramid_a().level(0), {320, 240});
  std::size_t ok = 0;
  for (auto _ : state) {
    const auto r = refine_subpixel(t, pyramid_a().level(0), Vec2(320.4, 239.7));
    ok += r ? 1 : 0;
    benchmark::DoNotOptimize(r);
  }
  state.counters["converged_fraction"] = static_cast<double>(ok) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_SubPixel)->Unit(benchmark::kNanosecond);

void BM_SbiBuild(benchmark::State& state) {
  for (auto _ : state) {
    const SmallBlurryImage s = SmallBlurryImage::from_pyramid(pyramid_a());
    benchmark::DoNotOptimize(s.image().data);
  }
}
BENCHMARK(BM_SbiBuild)->Unit(benchmark::kMicrosecond);

void BM_SbiAlign(benchmark::State& state) {
  const SmallBlurryImage a = SmallBlurryImage::from_pyramid(pyramid_a());
  cv::Mat shifted;
  const cv::Mat rot = cv::getRotationMatrix2D(cv::Point2f(319.5F, 239.5F), 3.0, 1.0);
  cv::warpAffine(image_a(), shifted, rot, image_a().size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  const SmallBlurryImage b = SmallBlurryImage::from_pyramid(ImagePyramid::build(shifted).value());
  const int iterations = static_cast<int>(state.range(0));
  for (auto _ : state) {
    const SbiAlignment r = b.align_to(a, iterations);
    benchmark::DoNotOptimize(r.score);
  }
}
BENCHMARK(BM_SbiAlign)->Arg(6)->Arg(10)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
