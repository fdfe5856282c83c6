// Micro-benchmarks of the FAST threshold schemes (fast module: fixed, adaptive, ethz, orb-grid) on
// one seeded synthetic 640x480 indoor-like frame, bright and dimmed to 10 % (both with sensor noise
// sigma = 2 grey levels).
//
// What to read off: the extra time per frame of the adaptive policy is
//   BM_Detect/adaptive_* - BM_Detect/fixed_* on the same frame. On the bright frame the adaptive
// thresholds equal PTAM's (only the policy's bookkeeping differs); on the dim frame the steady
// state runs one FAST round at the lowered thresholds (more corners), and a keyframe candidate
// arriving with PTAM's thresholds pays the loop's extra rounds (BM_AdaptiveFirstCandidateFrame).
//
// Needs aeroptam::fast linked (bench/CMakeLists.txt: "fast" in AEROPTAM_BENCH_MODULES); without it
// this file builds to an empty benchmark binary instead of breaking the build.
#include <benchmark/benchmark.h>

#if __has_include("aeroptam/fast/policy.hpp")

#include <cstddef>

#include <opencv2/imgproc.hpp>

#include "aeroptam/fast/policy.hpp"
#include "aeroptam/image/pyramid.hpp"

namespace {

using aeroptam::fast::CornerDetector;
using aeroptam::fast::FastPolicy;
using aeroptam::fast::FastPolicyConfig;
using aeroptam::image::FrameCorners;
using aeroptam::image::ImagePyramid;
using aeroptam::image::LevelCounts;

// Random filled rectangles and discs of random grey on a gradient, slightly blurred; `gain`
// scales the whole image (a dim exposure), then Gaussian noise of `noise` grey levels. Seeded.
cv::Mat scene(double gain, double noise) {
  cv::RNG rng(1);
  cv::Mat im(480, 640, CV_8UC1);
  for (int y = 0; y < im.rows; ++y) im.row(y).setTo(60 + 80 * y / im.rows);
  for (int i = 0; i < 400; ++i) {
    const cv::Point p(rng.uniform(-20, im.cols), rng.uniform(-20, im.rows));
    const cv::Scalar grey(rng.uniform(20, 236));
    if (i % 3 == 0) {
      cv::circle(im, p, rng.uniform(3, 25), grey, cv::FILLED, cv::LINE_AA);
    } else {
      cv::rectangle(im, cv::Rect(p.x, p.y, rng.uniform(4, 60), rng.uniform(4, 60)), grey, cv::FILLED);
    }
  }
  cv::GaussianBlur(im, im, cv::Size(0, 0), 0.8);
  cv::Mat scaled;
  im.convertTo(scaled, CV_16S, gain);
  cv::Mat n(im.size(), CV_16S);
  rng.fill(n, cv::RNG::NORMAL, 0, noise);
  scaled += n;
  cv::Mat out;
  scaled.convertTo(out, CV_8U);
  return out;
}

const ImagePyramid& bright() {
  static const ImagePyramid p = ImagePyramid::build(scene(1.0, 2.0)).value();
  return p;
}

const ImagePyramid& dim() {
  static const ImagePyramid p = ImagePyramid::build(scene(0.1, 2.0)).value();
  return p;
}

CornerDetector make(FastPolicy policy, bool every_frame = false) {
  FastPolicyConfig c;
  c.policy = policy;
  c.adaptive.apply_every_frame = every_frame;
  return CornerDetector::create(c).value();
}

void report(benchmark::State& state, const LevelCounts& counts, const FrameCorners& fc) {
  static const char* const kCount[4] = {"n0", "n1", "n2", "n3"};
  static const char* const kThresh[4] = {"t0", "t1", "t2", "t3"};
  for (std::size_t i = 0; i < 4; ++i) {
    state.counters[kCount[i]] = counts.corners[i];
    state.counters[kThresh[i]] = fc.thresholds[i];
  }
  state.counters["rounds"] = fc.rounds;
}

// Steady state: the detector has seen 30 frames of the scene first (one keyframe candidate in
// every 10, as a tracker with PTAM's keyframe spacing would flag them), then ordinary frames.
void BM_Detect(benchmark::State& state, FastPolicy policy, bool every_frame, bool is_dim) {
  const ImagePyramid& pyr = is_dim ? dim() : bright();
  CornerDetector det = make(policy, every_frame);
  FrameCorners fc;
  LevelCounts counts;
  for (int f = 0; f < 30; ++f) det.detect(pyr, fc, f % 10 == 0);
  for (auto _ : state) {
    counts = det.detect(pyr, fc, false);
    benchmark::DoNotOptimize(fc.levels[0].size());
  }
  report(state, counts, fc);
}
BENCHMARK_CAPTURE(BM_Detect, fixed_bright, FastPolicy::fixed, false, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Detect, adaptive_bright, FastPolicy::adaptive, false, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Detect, fixed_dim, FastPolicy::fixed, false, true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Detect, adaptive_dim, FastPolicy::adaptive, false, true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Detect, adaptive_every_frame_dim, FastPolicy::adaptive, true, true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Detect, ethz_dim, FastPolicy::ethz, false, true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Detect, orb_grid_dim, FastPolicy::orb_grid, false, true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Detect, orb_grid_bright, FastPolicy::orb_grid, false, false)->Unit(benchmark::kMicrosecond);

// The worst frame of the adaptive policy: a keyframe candidate in the dim scene while the
// thresholds are still PTAM's (the first dim candidate after bright frames): every round of the
// loop. A fresh detector per iteration (its construction is included; it is tiny next to FAST).
void BM_AdaptiveFirstCandidateFrame(benchmark::State& state) {
  FrameCorners fc;
  LevelCounts counts;
  for (auto _ : state) {
    CornerDetector det = make(FastPolicy::adaptive);
    counts = det.detect(dim(), fc, true);
    benchmark::DoNotOptimize(fc.levels[0].size());
  }
  report(state, counts, fc);
}
BENCHMARK(BM_AdaptiveFirstCandidateFrame)->Unit(benchmark::kMicrosecond);

}  // namespace

#endif  // __has_include("aeroptam/fast/policy.hpp")

BENCHMARK_MAIN();
