// Time per frame of the tracker (System::process: pyramid, FAST, projection, patch search,
// pose update, perception), with the mapper on its own thread as in a live run. Before each timed
// frame the benchmark waits for the mapper to take in queued keyframes (outside the timing), so
// every frame is tracked against the map a real-time mapper would have and the two cores do not
// compete inside the measurement.
//
//   BM_TrackSequence/tum_fr1_xyz_37:   640x480 real sequence of ../shared/data (skipped if absent)
//   BM_TrackSequence/visp_cube_orbit_852: 852 real 640x480 frames of a camera orbiting a cube
//                                        (../shared/data; the longest real sequence we have)
//   BM_TrackSequence/sim_survey_640x480: simulated meeting-room survey, 240 frames, 640x480
//   BM_TrackSequence/sim_survey_640x360: the same at the AR.Drone's 640x360
//   BM_RealTime/sim_room_600_640x480: PTAM's speed setting (its 13.5 ms: a 600-frame synthetic
//     room): the survey's first 600 frames at 640x480 fed at their 30 Hz in real time, the mapper
//     on its own thread and never waited for, as in a live flight. Counters as above plus the
//     mapper's keeping up: keyframe_latency_median_ms / _max_ms (proposal to in the map),
//     mapper_busy (fraction of the wall time it worked), keyframes_deferred (frames whose due
//     keyframe the full queue refused), max_queue.
// Counters: median_ms, p95_ms, max_ms of the per-frame times (manual time = their sum per pass),
// tracked = fraction of frames with a pose; tracked_median_ms / tracked_p95_ms over the frames
// with a pose only, init_median_ms over the frames before the map exists (initialising: the
// KLT trails and two-view attempts, a different cost).
// AEROPTAM_BENCH_CONFIG=FILE.yaml times a configuration other than the default (the format of
// `aeroptam run --config`; `deterministic` is always off here).
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <glog/logging.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <thread>

#include "aeroptam/io/frame_source.hpp"
#include "aeroptam/sim/sequence.hpp"
#include "aeroptam/system/config_yaml.hpp"
#include "aeroptam/system/system.hpp"

namespace {

namespace fs = std::filesystem;
using namespace aeroptam;

struct Loaded {
  Camera camera = *Camera::create(1, 1, PinholeParams{1, 1, 0, 0});
  bool rolling_shutter = false;  // declared by the calibration
  std::vector<std::pair<double, cv::Mat>> frames;
  std::string error;
};

Loaded load(const fs::path& dir) {
  Loaded out;
  auto in = io::open_input(dir.string(), std::nullopt);
  if (!in) {
    out.error = in.error().message;
    return out;
  }
  out.camera = in->calibration->camera;
  out.rolling_shutter = in->calibration->shutter == io::Shutter::kRolling;
  while (true) {
    auto f = in->source->next();
    if (!f || !f->has_value()) break;
    out.frames.emplace_back((*f)->t_s, (*f)->grey.clone());
  }
  return out;
}

fs::path render_survey(int w, int h, int frames = 240) {
  const fs::path dir = fs::temp_directory_path() / fmt::format("aeroptam_bench_survey_{}x{}_{}", w, h, frames);
  if (fs::exists(dir / "frames.txt")) return dir;
  auto scene = sim::load_builtin_scene("meeting-room");
  auto flight = sim::make_flight("survey", *scene, 1);
  auto cam = sim::default_camera("radtan", w, h);
  sim::SequenceOptions opt;
  opt.max_frames = frames;
  const fs::path tmp = dir.string() + ".tmp";
  fs::remove_all(tmp);
  if (!sim::write_sequence(*scene, *flight, *cam, opt, tmp)) return {};
  fs::rename(tmp, dir);
  return dir;
}

// The default configuration, or AEROPTAM_BENCH_CONFIG's (a bad file ends the bench with its error).
const system::SystemConfig& bench_config() {
  static const system::SystemConfig cfg = [] {
    const char* path = std::getenv("AEROPTAM_BENCH_CONFIG");
    if (path == nullptr || *path == '\0') return system::SystemConfig{};
    auto c = system::load_system_config(path);
    if (!c.ok()) {
      std::fprintf(stderr, "AEROPTAM_BENCH_CONFIG: %s\n", c.error().message.c_str());
      std::exit(2);
    }
    return *c;
  }();
  return cfg;
}

// How frames reach the tracker: after the mapper took in the queued keyframes (outside the timing),
// or in real time: each frame at its timestamp (from the first frame's wall time), the mapper never
// waited for; a frame more than 1 ms late is processed at once (counted: late_frames).
enum class Feed { kAfterMapper, kRealTime };

void run(benchmark::State& state, const Loaded& seq, Feed feed = Feed::kAfterMapper) {
  const system::SystemConfig& base = bench_config();  // a bad file ends the bench here
  if (!seq.error.empty() || seq.frames.empty()) {
    state.SkipWithError(seq.error.empty() ? "no frames" : seq.error.c_str());
    return;
  }
  std::vector<double> ms, ms_tracked, ms_init, latency;
  int tracked = 0, frames = 0, deferred = 0, late = 0, max_queue = 0;
  double busy = 0, wall = 0;
  for (auto _ : state) {
    system::SystemConfig cfg = base;
    cfg.deterministic = false;
    cfg.pace_to_mapper = false;
    tracking::resolve_readout_estimation(cfg.tracker, seq.rolling_shutter);  // as aeroptam run
    auto sys = system::System::create(seq.camera, cfg);
    double total = 0;
    const auto start = std::chrono::steady_clock::now();
    const double t_first = seq.frames.front().first;
    for (const auto& [t, img] : seq.frames) {
      if (feed == Feed::kAfterMapper) {
        (*sys)->wait_for_mapper();
      } else {
        const auto due = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                     std::chrono::duration<double>(t - t_first));
        if (std::chrono::steady_clock::now() > due + std::chrono::milliseconds(1)) ++late;
        std::this_thread::sleep_until(due);
      }
      const auto t0 = std::chrono::steady_clock::now();
      const auto r = (*sys)->process(img, t);
      const double d = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      total += d;
      ms.push_back(d);
      if (r.T_c_w) ms_tracked.push_back(d);
      if (r.status == tracking::TrackingStatus::kInitialising) ms_init.push_back(d);
      tracked += r.T_c_w ? 1 : 0;
      deferred += r.keyframe_deferred ? 1 : 0;
      ++frames;
    }
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const auto stats = (*sys)->mapper_stats();  // before finish(): its final global BA is not live work
    latency.insert(latency.end(), stats.keyframe_latency_s.begin(), stats.keyframe_latency_s.end());
    busy += stats.busy_s;
    max_queue = std::max(max_queue, stats.max_queue);
    (*sys)->finish();
    state.SetIterationTime(total / 1000.0);
  }
  auto q = [](std::vector<double>& v, double p) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[static_cast<size_t>(p * static_cast<double>(v.size() - 1))];
  };
  state.counters["median_ms"] = q(ms, 0.5);
  state.counters["p95_ms"] = q(ms, 0.95);
  state.counters["max_ms"] = q(ms, 1.0);
  state.counters["tracked_median_ms"] = q(ms_tracked, 0.5);
  state.counters["tracked_p95_ms"] = q(ms_tracked, 0.95);
  state.counters["init_median_ms"] = q(ms_init, 0.5);
  state.counters["tracked"] = static_cast<double>(tracked) / std::max(frames, 1);
  if (feed == Feed::kRealTime) {
    state.counters["keyframe_latency_median_ms"] = 1e3 * q(latency, 0.5);
    state.counters["keyframe_latency_max_ms"] = 1e3 * q(latency, 1.0);
    state.counters["mapper_busy"] = wall > 0 ? busy / wall : 0.0;
    state.counters["keyframes_deferred"] = deferred;
    state.counters["max_queue"] = max_queue;
    state.counters["late_frames"] = late;
  }
  state.SetItemsProcessed(frames);
}

const Loaded& real(const char* name) {
  static std::map<std::string, Loaded> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  const fs::path dir = fs::path(AEROPTAM_DATA_DIR) / name;
  Loaded l;
  if (fs::exists(dir)) {
    l = load(dir);
  } else {
    l.error = dir.string() + " not found (real data folder absent)";
  }
  return cache.emplace(name, std::move(l)).first->second;
}
const Loaded& sim480() {
  static const Loaded seq = load(render_survey(640, 480));
  return seq;
}
const Loaded& sim360() {
  static const Loaded seq = load(render_survey(640, 360));
  return seq;
}

void BM_TrackTum(benchmark::State& state) { run(state, real("tum_fr1_xyz_37")); }
void BM_TrackVisp(benchmark::State& state) { run(state, real("visp_cube_orbit_852")); }
void BM_TrackSim480(benchmark::State& state) { run(state, sim480()); }
void BM_TrackSim360(benchmark::State& state) { run(state, sim360()); }
void BM_RealTimeRoom(benchmark::State& state) {
  static const Loaded seq = load(render_survey(640, 480, 600));
  run(state, seq, Feed::kRealTime);
}

BENCHMARK(BM_TrackTum)->Name("BM_TrackSequence/tum_fr1_xyz_37")->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_TrackVisp)->Name("BM_TrackSequence/visp_cube_orbit_852")->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_TrackSim480)->Name("BM_TrackSequence/sim_survey_640x480")->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_TrackSim360)->Name("BM_TrackSequence/sim_survey_640x360")->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_RealTimeRoom)->Name("BM_RealTime/sim_room_600_640x480")->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

int main(int argc, char** argv) {
  // Ceres logs through glog: the warnings of a failed Cholesky step it recovers from are noise in
  // the tables (the aeroptam binary silences them the same way). Errors still show.
  FLAGS_minloglevel = google::GLOG_ERROR;
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
