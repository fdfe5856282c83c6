// Micro-benchmarks of the geometry module on seeded synthetic scenes (640x480 pinhole, f = 500,
// 0.5 px noise): a local bundle adjustment (5 keyframes, 2000 points, first keyframe fixed), one
// LM iteration of it and the full solve; two-view initialisation from 500 matches (non-planar and
// planar scenes); PnP RANSAC; two-view triangulation.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/core/lie.hpp"
#include "aeroptam/geometry/bundle_adjustment.hpp"
#include "aeroptam/geometry/pnp.hpp"
#include "aeroptam/geometry/triangulate.hpp"
#include "aeroptam/geometry/two_view.hpp"

namespace {

using namespace aeroptam;

constexpr double kPi = 3.14159265358979323846;

Camera camera() { return Camera::create(640, 480, PinholeParams{500.0, 500.0, 319.5, 239.5}).value(); }

SE3 look_at(const Vec3& C_w, const Vec3& target_w) {
  const Vec3 z = (target_w - C_w).normalized();
  const Vec3 x = Vec3(0, 1, 0).cross(z).normalized();
  Mat3 R_w_c;
  R_w_c << x, z.cross(x), z;
  return SE3(SO3::from_matrix(R_w_c), C_w).inverse();
}

std::optional<Vec2> observe(const Camera& cam, const Vec3& p_c, std::mt19937& rng) {
  const auto uv = cam.project(p_c);
  if (!uv || !cam.in_image(*uv, 2.0)) return std::nullopt;
  std::normal_distribution<double> n(0.0, 0.5);
  return Vec2(*uv + Vec2(n(rng), n(rng)));
}

/// Local BA as the mapper runs it: 5 keyframes 0.3 m apart, 2000 points 2.5-5.5 m away, poses
/// perturbed by ~1 degree / 5 cm and points by 10 cm; the first keyframe is fixed.
BAProblem local_ba_problem() {
  const Camera cam = camera();
  std::mt19937 rng(7);
  BAProblem p;
  p.cameras = {cam};
  std::vector<SE3> truth;
  for (int k = 0; k < 5; ++k) truth.push_back(look_at(Vec3(-0.6 + 0.3 * k, 0.05 * k, 0.0), Vec3(0, 0, 4.0)));
  std::uniform_real_distribution<double> cube(-1.5, 1.5);
  std::normal_distribution<double> n(0.0, 1.0);
  while (p.p_w.size() < 2000) {
    const Vec3 X(cube(rng), cube(rng), 4.0 + cube(rng));
    const int point = static_cast<int>(p.p_w.size());
    int seen = 0;
    std::vector<BAProblem::Observation> obs;
    for (int k = 0; k < 5; ++k) {
      if (const auto uv = observe(cam, truth[static_cast<size_t>(k)] * X, rng)) {
        obs.push_back({k, point, *uv, 1.0});
        ++seen;
      }
    }
    if (seen < 2) continue;
    p.observations.insert(p.observations.end(), obs.begin(), obs.end());
    p.p_w.push_back(X + 0.06 * Vec3(n(rng), n(rng), n(rng)));
  }
  p.T_c_w = truth;
  for (size_t k = 1; k < 5; ++k) {
    Vec6 xi;
    xi << 0.03 * Vec3(n(rng), n(rng), n(rng)), 0.01 * Vec3(n(rng), n(rng), n(rng));
    p.T_c_w[k] = SE3::exp(xi) * truth[k];
  }
  p.cam_fixed = {true, false, false, false, false};
  return p;
}

void run_ba(benchmark::State& state, int max_iterations) {
  const BAProblem start = local_ba_problem();
  BAConfig config;
  config.max_iterations = max_iterations;
  config.max_robust_rounds = max_iterations == 1 ? 1 : config.max_robust_rounds;
  int iterations = 0;
  for (auto _ : state) {
    state.PauseTiming();
    BAProblem problem = start;
    state.ResumeTiming();
    const auto report = run_bundle_adjustment(problem, config);
    benchmark::DoNotOptimize(report);
    iterations = report->iterations;
  }
  state.counters["observations"] = static_cast<double>(start.observations.size());
  state.counters["lm_iterations"] = iterations;
}

// One LM iteration of a local BA (problem setup + one linearisation, Schur solve and step).
void BM_LocalBA_5kf_2000pts_OneIteration(benchmark::State& state) { run_ba(state, 1); }
BENCHMARK(BM_LocalBA_5kf_2000pts_OneIteration)->Unit(benchmark::kMillisecond);

// The full local BA (PTAM: at most 20 iterations; robust sigma rounds included).
void BM_LocalBA_5kf_2000pts_Full(benchmark::State& state) { run_ba(state, 20); }
BENCHMARK(BM_LocalBA_5kf_2000pts_Full)->Unit(benchmark::kMillisecond);

void two_view_matches(bool planar, int n, std::vector<Vec3>& b0, std::vector<Vec3>& b1) {
  const Camera cam = camera();
  std::mt19937 rng(planar ? 11 : 12);
  const SE3 T_1_0(SO3::exp(4.0 * kPi / 180.0 * Vec3(0.3, 1.0, -0.2).normalized()), Vec3(-0.30, 0.04, 0.08));
  std::uniform_real_distribution<double> u(0.0, 639.0), v(0.0, 479.0), depth(1.0, 5.0);
  const Vec3 normal = Vec3(0.25, -0.15, -1.0).normalized();
  while (static_cast<int>(b0.size()) < n) {
    const Vec3 ray = cam.unproject(Vec2(u(rng), v(rng)));
    const Vec3 p0 = planar ? Vec3(ray * (normal.dot(Vec3(0, 0, 2.5)) / normal.dot(ray))) : Vec3(ray * (depth(rng) / ray.z()));
    const auto a = observe(cam, p0, rng);
    const auto b = observe(cam, T_1_0 * p0, rng);
    if (!a || !b) continue;
    b0.push_back(cam.unproject(*a));
    b1.push_back(cam.unproject(*b));
  }
}

void BM_TwoView_500(benchmark::State& state) {
  std::vector<Vec3> b0, b1;
  two_view_matches(state.range(0) != 0, 500, b0, b1);
  for (auto _ : state) {
    const auto r = initialise_two_view(b0, b1, 500.0);
    if (!r.ok()) state.SkipWithError(r.error().message.c_str());
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_TwoView_500)->ArgName("planar")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_PnPRansac_300_30pctOutliers(benchmark::State& state) {
  const Camera cam = camera();
  std::mt19937 rng(13);
  const SE3 T_c_w = look_at(Vec3(0.7, -0.4, -0.3), Vec3(0.2, 0.1, 3.5));
  std::uniform_real_distribution<double> cube(-1.5, 1.5), unit(0.0, 1.0), u(0.0, 639.0), v(0.0, 479.0);
  std::vector<Vec3> p_w, bearings;
  while (p_w.size() < 300) {
    const Vec3 X(cube(rng), cube(rng), 3.5 + cube(rng));
    const auto uv = observe(cam, T_c_w * X, rng);
    if (!uv) continue;
    p_w.push_back(X);
    bearings.push_back(cam.unproject(unit(rng) < 0.3 ? Vec2(u(rng), v(rng)) : *uv));
  }
  for (auto _ : state) {
    const auto r = solve_pnp_ransac(p_w, bearings, 500.0);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_PnPRansac_300_30pctOutliers)->Unit(benchmark::kMicrosecond);

void BM_TriangulateTwoView(benchmark::State& state) {
  const SE3 T0 = look_at(Vec3(0, 0, 0), Vec3(0, 0, 3));
  const SE3 T1 = look_at(Vec3(0.3, 0, 0), Vec3(0, 0, 3));
  const Vec3 p(0.2, -0.1, 3.0);
  const Vec3 b0 = (T0 * p).normalized(), b1 = (T1 * p).normalized();
  for (auto _ : state) benchmark::DoNotOptimize(triangulate(T0, T1, b0, b1));
}
BENCHMARK(BM_TriangulateTwoView);

}  // namespace

BENCHMARK_MAIN();
