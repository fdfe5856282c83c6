// Simulator speed: rendering one 640x360 frame of the default flight (meeting-room,
// approach-chairs), normal and dim light, on one thread (OpenCV's own threads off).
//   aeroptam_sim_bench [--benchmark_filter=...]
// Reports frames/s as the "fps" counter.
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include "aeroptam/sim/flight.hpp"
#include "aeroptam/sim/renderer.hpp"
#include "aeroptam/sim/sequence.hpp"

namespace {

using namespace aeroptam;

struct Setup {
  sim::Scene scene;
  std::unique_ptr<sim::Flight> flight;
  std::unique_ptr<sim::Renderer> renderer;
};

/// One renderer per (camera model, size), built on first use.
Setup& setup(const std::string& model, int width, int height) {
  static std::map<std::string, std::unique_ptr<Setup>> cache;
  const std::string key = model + std::to_string(width) + "x" + std::to_string(height);
  auto& s = cache[key];
  if (s) return *s;
  cv::setNumThreads(1);
  s = std::make_unique<Setup>();
  auto scene = sim::load_builtin_scene("meeting-room");
  if (!scene) {
    std::fprintf(stderr, "%s\n", scene.error().message.c_str());
    std::exit(1);
  }
  s->scene = std::move(scene.value());
  auto flight = sim::make_flight("approach-chairs", s->scene, 1);
  auto camera = sim::default_camera(model, width, height);
  if (!flight || !camera) std::exit(1);
  s->flight = std::make_unique<sim::Flight>(std::move(flight.value()));
  auto r = sim::Renderer::create(s->scene, *camera);
  if (!r) std::exit(1);
  s->renderer = std::make_unique<sim::Renderer>(std::move(r.value()));
  return *s;
}

void render(benchmark::State& state, sim::LightMode light, const std::string& model, int blur) {
  Setup& s = setup(model, 640, 360);
  sim::FrameSettings fs;
  fs.light = light;
  fs.want_depth = false;
  int k = 0;
  for (auto _ : state) {
    // Walk along the flight so the view (and its cost) varies like a real sequence.
    const double t = (k % 600) / 30.0;
    fs.noise_seed = static_cast<std::uint64_t>(k++);
    if (blur > 1) {
      std::vector<SE3> poses;
      for (int j = 0; j < blur; ++j) poses.push_back(s.flight->camera_pose(t + 0.03 * ((j + 0.5) / blur - 0.5)));
      benchmark::DoNotOptimize(s.renderer->render_blurred(poses, fs));
    } else {
      benchmark::DoNotOptimize(s.renderer->render(s.flight->camera_pose(t), fs));
    }
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Render640x360Normal(benchmark::State& st) { render(st, sim::LightMode::kNormal, "radtan", 0); }
void BM_Render640x360Dim(benchmark::State& st) { render(st, sim::LightMode::kDim, "radtan", 0); }
void BM_Render640x360DimPinhole(benchmark::State& st) { render(st, sim::LightMode::kDim, "pinhole", 0); }
void BM_Render640x360DimBlur4(benchmark::State& st) { render(st, sim::LightMode::kDim, "radtan", 4); }

void BM_RendererCreate(benchmark::State& state) {
  cv::setNumThreads(1);
  auto scene = sim::load_builtin_scene("meeting-room");
  auto camera = sim::default_camera("radtan", 640, 360);
  for (auto _ : state) benchmark::DoNotOptimize(sim::Renderer::create(*scene, *camera));
}

BENCHMARK(BM_Render640x360Normal)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Render640x360Dim)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Render640x360DimPinhole)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Render640x360DimBlur4)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RendererCreate)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
