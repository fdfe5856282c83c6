// The Lee et al. baseline (modules/lee): MOPS, SIFT, matching and whole pairs at 640x480.
//
//   BM_MopsDetect / BM_MopsDescribe / BM_MopsDetectDescribe: one 640x480 frame (pyramid, Harris,
//     orientation, ANMS to 500 points; descriptors).
//   BM_Sift: OpenCV SIFT detect + compute on one frame (OpenCV may use its own worker threads).
//   BM_MatchMops: brute force with the outlier distance constraint, 500 x 500 (arg 1: Haar index).
//   BM_MatchSift: FLANN 2-NN + ratio test between the two frames' SIFT features.
//   BM_LeePair/<variant>/<parallel>: LeeDetector::process_pair on a synthetic pair (a textured
//     plane seen from two poses: a homography warp), variant 0 = MOPS outlines, 1 = contours;
//     parallel 1 = MOPS and SIFT tasks in parallel (the method), 0 = one after the other.
//   BM_LeePairReal/<variant>: the same on frames 0 and 10 of tum_fr1_xyz_37 (radtan camera),
//     skipped when ../shared/data is absent.
// Counters: features, putative matches, triangulated points, obstacles; for whole pairs also the
// last iteration's stage times in ms (t_mops = MOPS detect + describe, or contours; t_sift; t_match
// = both matchers; t_geom = homography + triangulation; t_outline = outlines + classification).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "aeroptam/io/calibration.hpp"
#include "aeroptam/lee/lee.hpp"

namespace {

using aeroptam::Camera;
using aeroptam::PinholeParams;
namespace lee = aeroptam::lee;

/// Random grey rectangles, blurred (corners for Harris, blobs for SIFT); 8-bit.
cv::Mat mondrian(int w, int h, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> grey(30.f, 225.f);
  std::uniform_int_distribution<int> ux(0, w - 1), uy(0, h - 1), size(6, 60);
  cv::Mat img(h, w, CV_32F, cv::Scalar(128.f));
  for (int i = 0; i < 500; ++i)
    cv::rectangle(img, cv::Rect(ux(rng), uy(rng), size(rng), size(rng)), cv::Scalar(grey(rng)), cv::FILLED);
  cv::GaussianBlur(img, img, cv::Size(0, 0), 1.2);
  cv::Mat u8;
  img.convertTo(u8, CV_8U);
  return u8;
}

struct SyntheticPair {
  Camera camera;
  cv::Mat grey0, grey1;
};

/// A plane at 4 m facing the camera, seen after a 0.3 m sideways step and a small rotation:
/// view 1 = view 0 warped by H = K (R + t n^T / d) K^-1.
const SyntheticPair& synthetic_pair() {
  static const SyntheticPair pair = [] {
    SyntheticPair p;
    p.camera = Camera::create(640, 480, PinholeParams{500.0, 500.0, 319.5, 239.5}).value();
    p.grey0 = mondrian(640, 480, 42);
    const aeroptam::Mat3 K = p.camera.K();
    const aeroptam::Mat3 R = aeroptam::SO3::exp(aeroptam::Vec3(0.01, -0.02, 0.005)).matrix();
    const aeroptam::Vec3 t(-0.3, 0.02, 0.05), n(0, 0, 1);
    const aeroptam::Mat3 H = K * (R + t * n.transpose() / 4.0) * K.inverse();
    cv::Mat Hcv(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Hcv.at<double>(r, c) = H(r, c);
    cv::warpPerspective(p.grey0, p.grey1, Hcv, p.grey0.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
    return p;
  }();
  return pair;
}

void BM_MopsDetect(benchmark::State& state) {
  const lee::Mops mops;
  const cv::Mat& img = synthetic_pair().grey0;
  for (auto _ : state) benchmark::DoNotOptimize(mops.detect(img));
  state.counters["features"] = static_cast<double>(mops.detect(img).features.size());
}
BENCHMARK(BM_MopsDetect)->Unit(benchmark::kMillisecond);

void BM_MopsDescribe(benchmark::State& state) {
  const lee::Mops mops;
  const lee::MopsDetection d = mops.detect(synthetic_pair().grey0);
  for (auto _ : state) benchmark::DoNotOptimize(mops.describe(d));
}
BENCHMARK(BM_MopsDescribe)->Unit(benchmark::kMillisecond);

void BM_MopsDetectDescribe(benchmark::State& state) {
  const lee::Mops mops;
  const cv::Mat& img = synthetic_pair().grey0;
  for (auto _ : state) benchmark::DoNotOptimize(mops.describe(mops.detect(img)));
}
BENCHMARK(BM_MopsDetectDescribe)->Unit(benchmark::kMillisecond);

void BM_Sift(benchmark::State& state) {
  const cv::Mat& img = synthetic_pair().grey0;
  size_t n = 0;
  for (auto _ : state) {
    const lee::SiftFeatures f = lee::detect_sift(img);
    n = f.keypoints.size();
    benchmark::DoNotOptimize(f.descriptors.data);
  }
  state.counters["features"] = static_cast<double>(n);
}
BENCHMARK(BM_Sift)->Unit(benchmark::kMillisecond);

void BM_MatchMops(benchmark::State& state) {
  const lee::Mops mops;
  const lee::MopsFeatures a = mops.describe(mops.detect(synthetic_pair().grey0));
  const lee::MopsFeatures b = mops.describe(mops.detect(synthetic_pair().grey1));
  lee::MopsMatchConfig c;
  c.haar_index = state.range(0) != 0;
  size_t n = 0;
  for (auto _ : state) {
    const auto m = lee::match_mops(a, b, c);
    n = m.size();
    benchmark::DoNotOptimize(m.data());
  }
  state.counters["matches"] = static_cast<double>(n);
}
BENCHMARK(BM_MatchMops)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_MatchSift(benchmark::State& state) {
  const lee::SiftFeatures a = lee::detect_sift(synthetic_pair().grey0);
  const lee::SiftFeatures b = lee::detect_sift(synthetic_pair().grey1);
  size_t n = 0;
  for (auto _ : state) {
    const auto m = lee::match_sift(a, b);
    n = m.size();
    benchmark::DoNotOptimize(m.data());
  }
  state.counters["matches"] = static_cast<double>(n);
}
BENCHMARK(BM_MatchSift)->Unit(benchmark::kMillisecond);

void report(benchmark::State& state, const lee::LeeResult& r) {
  state.counters["mops_putative"] = r.mops.putative;
  state.counters["sift_putative"] = r.sift.putative;
  state.counters["points"] = static_cast<double>(r.points.size());
  state.counters["obstacles"] = static_cast<double>(r.obstacles.size());
  state.counters["geometry_ok"] = r.geometry_ok ? 1 : 0;
  // Stage times of the last iteration, ms (MOPS and SIFT tasks overlap when parallel).
  const lee::LeeTimings& t = r.timings;
  state.counters["t_mops"] = t.mops_detect + t.mops_describe + t.contours;
  state.counters["t_sift"] = t.sift;
  state.counters["t_match"] = t.matching_mops + t.matching_sift;
  state.counters["t_geom"] = t.homography + t.triangulation;
  state.counters["t_outline"] = t.outlines + t.classification;
}

void BM_LeePair(benchmark::State& state) {
  lee::LeeConfig c;
  c.outline.variant = state.range(0) == 0 ? lee::OutlineVariant::kMops : lee::OutlineVariant::kContours;
  c.parallel = state.range(1) != 0;
  const lee::LeeDetector det(c);
  const SyntheticPair& p = synthetic_pair();
  lee::LeeResult last;
  for (auto _ : state) last = det.process_pair(p.grey0, p.grey1, p.camera, 0.0, 0.1).value();
  report(state, last);
}
BENCHMARK(BM_LeePair)->Args({0, 1})->Args({0, 0})->Args({1, 1})->Unit(benchmark::kMillisecond);

void BM_LeePairReal(benchmark::State& state) {
  const std::filesystem::path dir = std::filesystem::path(AEROPTAM_DATA_DIR) / "tum_fr1_xyz_37";
  auto calib = aeroptam::io::load_calibration(dir / "calib.yaml");
  if (!std::filesystem::exists(dir) || !calib) {
    state.SkipWithError("tum_fr1_xyz_37 not found (../shared/data); skipped");
    return;
  }
  std::ifstream frames(dir / "frames.txt");
  std::vector<std::string> files;
  for (std::string line; std::getline(frames, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    double t = 0;
    std::string f;
    s >> t >> f;
    files.push_back(f);
  }
  if (files.size() < 11) {
    state.SkipWithError("tum_fr1_xyz_37 has fewer than 11 frames");
    return;
  }
  const cv::Mat g0 = cv::imread((dir / files[0]).string(), cv::IMREAD_GRAYSCALE);
  const cv::Mat g1 = cv::imread((dir / files[10]).string(), cv::IMREAD_GRAYSCALE);
  lee::LeeConfig c;
  c.outline.variant = state.range(0) == 0 ? lee::OutlineVariant::kMops : lee::OutlineVariant::kContours;
  const lee::LeeDetector det(c);
  lee::LeeResult last;
  for (auto _ : state) last = det.process_pair(g0, g1, calib->camera, 0.0, 0.33).value();
  report(state, last);
}
BENCHMARK(BM_LeePairReal)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
