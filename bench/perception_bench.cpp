// Perception per frame on a 5000-point room-like map snapshot (floor, two walls, five
// furniture-sized boxes), and its parts: k-d tree build, noise filter, K-means.
//
//   BM_PerceptionFrame/<mode>: one Perception::process() call, default config (K-means detector)
//     mode 0 "unchanged": the snapshot equals the previous one (most frames: the map changes only
//                         when the mapper adds a keyframe or BA moves points);
//     mode 1 "refined":   every point moved a little since the previous frame (after a BA step):
//                         full noise filter + warm-started K-means;
//     mode 2 "cold":      a fresh Perception (first frame, k-means++ seeding + Lloyd from scratch);
//     mode 3 "keyframe":  50 points (with ids) appear or disappear each frame, as when the mapper
//                         adds a keyframe (or culls points): noise filter (incremental, a full
//                         pass due every 25 frames: rebuild_fraction 0.25 of 5000 = 1250 changes,
//                         staged over 5 frames: a tree build, then 1250 counts per frame) +
//                         warm K-means with bounds carried by id (at most 3 Lloyd steps a frame);
//     mode 4 "growth":    a sliding window over a stream of room samples: every frame 50 new
//                         points (new ids) arrive and the 50 oldest leave.
//   Counters p50_us / p95_us / p99_us / max_us: the distribution of the frames' times (the mean
//   hides the frames that do more: the staged full pass, more Lloyd steps; max includes the
//   machine's own hiccups, p99 is the robust worst case).
//   BM_PerceptionFrameFullNoise/<mode>: noise filter counted from scratch on every change
//                         (rebuild_fraction 0: the cost of a full pass, and of the filter before
//                         it was incremental).
//   BM_PerceptionFrameNoNoise/<mode>: K-means without the neighbourhood noise filter.
//   BM_PerceptionFrameEuclidean/<mode>: the same with the region-growing detector.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <random>

#include "aeroptam/perception/detector.hpp"
#include "aeroptam/perception/kdtree.hpp"
#include "aeroptam/perception/kmeans.hpp"
#include "aeroptam/perception/perception.hpp"

namespace {

using aeroptam::SE3;
using aeroptam::SO3;
using aeroptam::Vec3;
namespace perc = aeroptam::perception;

std::vector<Vec3> room(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> pts;
  auto box = [&](const Vec3& c, const Vec3& h, int n) {
    for (int i = 0; i < n; ++i) pts.push_back(c + Vec3(u(rng) * h.x(), u(rng) * h.y(), u(rng) * h.z()));
  };
  box(Vec3(4, 0, 0), Vec3(4, 3, 0.005), 1500);                                                          // floor
  box(Vec3(8, 0, 1.5), Vec3(0.005, 3, 1.5), 750);                                                       // far wall
  box(Vec3(4, 3, 1.5), Vec3(4, 0.005, 1.5), 750);                                                       // side wall
  for (int b = 0; b < 5; ++b) box(Vec3(2.0 + 1.2 * b, -1.5 + 0.7 * b, 0.5), Vec3(0.3, 0.3, 0.5), 400);  // chairs
  return pts;
}

SE3 camera(double x) {
  aeroptam::Mat3 R;
  R.col(0) = Vec3(0, -1, 0);
  R.col(1) = Vec3(0, 0, -1);
  R.col(2) = Vec3(1, 0, 0);
  return SE3(SO3::from_matrix(R), Vec3(x, 0, 1));
}

void BM_KdTreeBuild(benchmark::State& state) {
  const auto pts = room(1);
  for (auto _ : state) {
    perc::PointKdTree tree(pts);
    benchmark::DoNotOptimize(tree.size());
  }
}
BENCHMARK(BM_KdTreeBuild)->Unit(benchmark::kMicrosecond);

void BM_NoiseFilterCounts(benchmark::State& state) {
  const auto pts = room(1);
  const perc::PointKdTree tree(pts);
  const double r = 4.0 * perc::median_nn_distance(tree);
  for (auto _ : state) {
    size_t kept = 0;
    for (const Vec3& p : pts) kept += tree.radius_count(p, r, 4) >= 4;
    benchmark::DoNotOptimize(kept);
  }
}
BENCHMARK(BM_NoiseFilterCounts)->Unit(benchmark::kMicrosecond);

void BM_KMeansCold(benchmark::State& state) {
  const auto pts = room(1);
  const int k = static_cast<int>(state.range(0));
  int iterations = 0;
  for (auto _ : state) {
    const auto r = perc::kmeans(pts, k, {});
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.inertia);
  }
  state.counters["iterations"] = iterations;
}
BENCHMARK(BM_KMeansCold)->Arg(25)->Arg(100)->Unit(benchmark::kMicrosecond);

// Mode 4's stream: 40 rooms' worth of samples, each room shuffled, so that any window of 5000
// consecutive points covers the whole room.
const std::vector<Vec3>& stream() {
  static const std::vector<Vec3> s = [] {
    std::vector<Vec3> all;
    std::mt19937 rng(3);
    for (uint32_t r = 1; r <= 40; ++r) {
      auto pts = room(r);
      std::shuffle(pts.begin(), pts.end(), rng);
      all.insert(all.end(), pts.begin(), pts.end());
    }
    return all;
  }();
  return s;
}

void run_frames(benchmark::State& state, perc::DetectorKind kind, bool noise = true, double rebuild_fraction = 0.25) {
  const int mode = static_cast<int>(state.range(0));
  perc::PerceptionConfig cfg;
  cfg.detector.kind = kind;
  cfg.detector.kmeans.noise.enabled = noise;
  cfg.detector.kmeans.noise.rebuild_fraction = rebuild_fraction;
  // Two snapshots that differ by a small refinement of every point.
  const auto a = room(1);
  auto b = a;
  std::vector<uint64_t> ids(std::max(a.size(), stream().size()));
  for (size_t i = 0; i < ids.size(); ++i) ids[i] = i;
  std::mt19937 rng(9);
  std::normal_distribution<double> g(0.0, 0.002);
  for (auto& p : b) p += Vec3(g(rng), g(rng), g(rng));
  auto perception = std::make_unique<perc::Perception>(cfg);
  int64_t frame = 0;
  size_t obstacles = 0;
  auto input = [&](const std::vector<Vec3>& pts) {
    perc::PerceptionInput in;
    in.t = static_cast<double>(frame) / 30.0;
    in.frame_index = frame;
    in.T_w_c = camera(0.01 * static_cast<double>(frame % 200));
    in.points_w = pts;
    if (mode == 3) {
      const size_t n = frame % 2 == 1 ? pts.size() - 50 : pts.size();
      in.points_w = std::span<const Vec3>(pts.data(), n);
      in.point_ids = std::span<const uint64_t>(ids.data(), n);
    }
    if (mode == 4) {
      const size_t n = a.size();
      const size_t start = 50 * static_cast<size_t>(frame) % (stream().size() - n);
      in.points_w = std::span<const Vec3>(stream().data() + start, n);
      in.point_ids = std::span<const uint64_t>(ids.data() + start, n);
    }
    ++frame;
    return in;
  };
  perception->process(input(a));  // warm up: first frame
  // Per-frame times: the mean hides the frames that do more (a staged full pass, many Lloyd steps).
  std::vector<double> frame_us;
  for (auto _ : state) {
    if (mode == 2) {
      state.PauseTiming();
      perception = std::make_unique<perc::Perception>(cfg);
      state.ResumeTiming();
    }
    const auto& pts = (mode == 1 && frame % 2 == 1) ? b : a;
    const auto t0 = std::chrono::steady_clock::now();
    const perc::PerceptionFrame f = perception->process(input(pts));
    frame_us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    obstacles = f.obstacles.size();
    benchmark::DoNotOptimize(f.obstacles.data());
  }
  state.counters["obstacles"] = static_cast<double>(obstacles);
  if (!frame_us.empty()) {
    std::sort(frame_us.begin(), frame_us.end());
    auto at = [&](double q) { return frame_us[static_cast<size_t>(q * static_cast<double>(frame_us.size() - 1))]; };
    state.counters["p50_us"] = at(0.5);
    state.counters["p95_us"] = at(0.95);
    state.counters["p99_us"] = at(0.99);
    state.counters["max_us"] = frame_us.back();
  }
  const char* labels[] = {"unchanged", "refined", "cold", "keyframe", "growth"};
  state.SetLabel(labels[mode]);
}

void BM_PerceptionFrame(benchmark::State& state) { run_frames(state, perc::DetectorKind::kKMeans); }
BENCHMARK(BM_PerceptionFrame)->Arg(0)->Arg(1)->Arg(2)->Arg(3)->Arg(4)->Unit(benchmark::kMicrosecond);

void BM_PerceptionFrameFullNoise(benchmark::State& state) {
  run_frames(state, perc::DetectorKind::kKMeans, true, 0.0);
}
BENCHMARK(BM_PerceptionFrameFullNoise)->Arg(3)->Arg(4)->Unit(benchmark::kMicrosecond);

void BM_PerceptionFrameNoNoise(benchmark::State& state) { run_frames(state, perc::DetectorKind::kKMeans, false); }
BENCHMARK(BM_PerceptionFrameNoNoise)->Arg(1)->Arg(2)->Arg(3)->Arg(4)->Unit(benchmark::kMicrosecond);

void BM_PerceptionFrameEuclidean(benchmark::State& state) { run_frames(state, perc::DetectorKind::kEuclidean); }
BENCHMARK(BM_PerceptionFrameEuclidean)->Arg(0)->Arg(1)->Arg(3)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
