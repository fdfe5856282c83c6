// aeroptam run INPUT --out DIR: the whole system on a recording or a live camera.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "aeroptam/io/frame_source.hpp"
#include "aeroptam/io/sinks.hpp"
#include "aeroptam/perception/json.hpp"
#include "aeroptam/system/config_yaml.hpp"
#include "aeroptam/system/system.hpp"
#include "commands.hpp"

namespace aeroptam::app {
namespace {

struct RunArgs {
  std::string input;
  std::string calib;
  std::string out;
  std::string config;
  bool deterministic = false;
  bool pace = false;
  long max_frames = 0;
  double rate = 0;
  bool quiet = false;
};

int fail(const std::string& msg) {
  std::fprintf(stderr, "aeroptam: error: %s\n", msg.c_str());
  return 1;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<size_t>(pos);
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

// Writes the map as a PLY point cloud with each point's source pyramid level.
Status write_map(const std::filesystem::path& path, const map::MapSnapshot& snap) {
  io::PointCloud cloud;
  io::PointCloud::Property level{"level", true, {}};
  io::PointCloud::Property kf{"source_keyframe", true, {}};
  for (const auto& p : snap.points) {
    cloud.xyz.push_back(p.p_w);
    level.values.push_back(p.source_level);
    kf.values.push_back(p.source_kf);
  }
  cloud.properties = {level, kf};
  return io::write_ply(path, cloud);
}

Status write_keyframes(const std::filesystem::path& path, const map::MapSnapshot& snap) {
  std::string text = "# keyframes: id t tx ty tz qx qy qz qw (camera-to-world T_w_c, map units)\n";
  for (const auto& kf : snap.keyframes) {
    const SE3 T = kf.T_c_w.inverse();
    const auto& q = T.so3().quaternion();
    text += fmt::format("{} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f}\n", kf.id, kf.features->t,
                        T.translation().x(), T.translation().y(), T.translation().z(), q.x(), q.y(), q.z(), q.w());
  }
  return io::write_text_atomic(path, text);
}

int run(const RunArgs& a) {
  system::SystemConfig cfg;
  if (!a.config.empty()) {
    auto loaded = system::load_system_config(a.config);
    if (!loaded) return fail(loaded.error().message);
    cfg = *loaded;
  }
  if (a.deterministic) cfg.deterministic = true;
  if (a.pace) cfg.pace_to_mapper = true;

  io::SourceOptions so;
  so.rate_hz = a.rate;
  std::vector<io::SkippedFrame> skipped;
  so.on_skip = [&](const io::SkippedFrame& s) {
    std::fprintf(stderr, "\naeroptam: warning: skipped frame %lld (%s): %s\n", static_cast<long long>(s.index),
                 s.name.c_str(), s.reason.c_str());
  };
  std::optional<std::filesystem::path> calib_path;
  if (!a.calib.empty()) calib_path = a.calib;
  auto opened = io::open_input(a.input, calib_path, so);
  if (!opened) return fail(opened.error().message);
  if (!opened->calibration) {
    return fail(a.input + ": no calibration found next to the input; expected calib.yaml or sensor.yaml, or --calib FILE");
  }
  const Camera camera = opened->calibration->camera;
  auto sys = system::System::create(camera, cfg);
  if (!sys) return fail(sys.error().message);

  const std::filesystem::path out(a.out);
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) return fail(out.string() + ": cannot create the output folder: " + ec.message());
  if (auto st = io::write_text_atomic(out / "config.yaml", system::dump_system_config(cfg)); !st)
    return fail(st.error().message);
  auto traj = io::TumTrajectoryWriter::open(out / "trajectory.txt");
  if (!traj) return fail(traj.error().message);
  std::vector<std::string> cols = {"frame", "t", "status", "tracking_ms", "inliers", "keyframes", "map_points",
                                   "coarse", "keyframe_proposed", "relocalised"};
  for (int l = 0; l < map::kLevels; ++l) {
    cols.push_back(fmt::format("attempted_{}", l));
    cols.push_back(fmt::format("found_{}", l));
    cols.push_back(fmt::format("corners_{}", l));
    cols.push_back(fmt::format("threshold_{}", l));
  }
  auto frames_csv = io::CsvWriter::open(out / "frames.csv", cols);
  if (!frames_csv) return fail(frames_csv.error().message);
  std::string error;
  auto obstacles_jsonl = io::JsonlWriter::open(out / "obstacles.jsonl");
  if (!obstacles_jsonl) return fail(obstacles_jsonl.error().message);
  auto warnings_jsonl = io::JsonlWriter::open(out / "warnings.jsonl");
  if (!warnings_jsonl) return fail(warnings_jsonl.error().message);
  int warnings_started = 0;
  auto write_warning = [&](const perception::WarningEvent& ev) {
    if (auto st = (*warnings_jsonl)->write(perception::warning_line(ev)); !st) error = st.error().message;
    if (ev.kind == perception::WarningEvent::Kind::kStart) {
      ++warnings_started;
      if (!a.quiet) {
        // Highlighted on a terminal: the operator must not miss it.
        const char* on = isatty(STDERR_FILENO) ? "\033[1;97;41m" : "";
        const char* off = isatty(STDERR_FILENO) ? "\033[0m" : "";
        std::fprintf(stderr, "\n%sWARNING obstacle %d at %.2f map units, TTC %.1f s (t = %.2f s)%s\n", on,
                     ev.obstacle_id, ev.distance, ev.ttc, ev.t, off);
      }
    }
  };

  const bool tty = !a.quiet && isatty(STDERR_FILENO) != 0;
  const auto wall0 = std::chrono::steady_clock::now();
  std::vector<double> tracking_ms;
  long frames = 0, tracked = 0;
  long init_frame = -1;
  std::string last_message;
  const auto total = (*opened).source->size_hint();
  auto& source = *opened->source;
  while (a.max_frames <= 0 || frames < a.max_frames) {
    auto next = source.next();
    if (!next) {
      error = next.error().message;
      break;
    }
    if (!next->has_value()) break;
    const io::Frame& frame = **next;
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = (*sys)->process(frame.grey, frame.t_s);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ++frames;
    tracking_ms.push_back(ms);
    if (r.T_c_w) {
      ++tracked;
      if (init_frame < 0) init_frame = static_cast<long>(frame.index);
      if (auto st = (*traj)->on_pose(frame.t_s, r.T_c_w->inverse()); !st) {
        error = st.error().message;
        break;
      }
    }
    if (!r.message.empty()) last_message = r.message;
    if (const auto& pf = (*sys)->last_perception()) {
      if (auto st = (*obstacles_jsonl)->write(perception::obstacles_line(*pf)); !st) {
        error = st.error().message;
        break;
      }
      for (const auto& ev : pf->events) write_warning(ev);
    }
    const auto snap = (*sys)->map_snapshot();
    std::vector<io::CsvValue> row = {static_cast<int64_t>(frame.index), frame.t_s, std::string(tracking::to_string(r.status)), ms,
                                     static_cast<int64_t>(r.inliers), static_cast<int64_t>(snap->keyframes.size()),
                                     static_cast<int64_t>(snap->points.size()), static_cast<int64_t>(r.coarse_stage),
                                     static_cast<int64_t>(r.keyframe_proposed), static_cast<int64_t>(r.relocalised)};
    for (size_t l = 0; l < map::kLevels; ++l) {
      row.emplace_back(static_cast<int64_t>(r.attempted[l]));
      row.emplace_back(static_cast<int64_t>(r.found[l]));
      row.emplace_back(static_cast<int64_t>(r.corners[l]));
      row.emplace_back(static_cast<int64_t>(r.thresholds[l]));
    }
    if (auto st = (*frames_csv)->write_row(row); !st) {
      error = st.error().message;
      break;
    }
    if (tty) {
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
      const std::string of = total ? fmt::format("/{}", *total) : "";
      std::fprintf(stderr, "\r[%ld%s] %5.1f fps  %-12s kf %3zu  pts %5zu  %-60.60s", frames, of.c_str(),
                   frames / std::max(el, 1e-9), tracking::to_string(r.status), snap->keyframes.size(),
                   snap->points.size(), r.message.c_str());
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  for (const auto& ev : (*sys)->finish()) write_warning(ev);
  const auto snap = (*sys)->map_snapshot();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (auto st = write_map(out / "map.ply", *snap); !st && error.empty()) error = st.error().message;
  if (auto st = write_keyframes(out / "keyframes.txt", *snap); !st && error.empty()) error = st.error().message;
  const auto stats = (*sys)->mapper_stats();
  nlohmann::json skipped_json = nlohmann::json::array();
  for (const auto& s : source.skipped()) skipped_json.push_back({{"index", s.index}, {"name", s.name}, {"reason", s.reason}});
  nlohmann::json summary = {
      {"input", a.input},
      {"frames", frames},
      {"tracked_frames", tracked},
      {"tracked_fraction", frames > 0 ? static_cast<double>(tracked) / frames : 0.0},
      {"init_frame", init_frame},
      {"keyframes", snap->keyframes.size()},
      {"map_points", snap->points.size()},
      {"relocalisations", (*sys)->relocalisations()},
      {"warnings", warnings_started},
      {"tracking_ms", {{"median", percentile(tracking_ms, 0.5)}, {"p95", percentile(tracking_ms, 0.95)},
                       {"max", tracking_ms.empty() ? 0.0 : *std::max_element(tracking_ms.begin(), tracking_ms.end())}}},
      {"wall_s", wall},
      {"deterministic", cfg.deterministic},
      {"skipped_frames", skipped_json},
      {"mapper", {{"local_ba_runs", stats.local_ba_runs}, {"global_ba_runs", stats.global_ba_runs},
                  {"ba_aborted", stats.ba_aborted}, {"points_removed", stats.points_removed},
                  {"epipolar_tried", stats.epipolar_tried}, {"epipolar_added", stats.epipolar_added},
                  {"refound", stats.refound}}},
      {"last_message", last_message},
      {"error", error},
  };
  if (auto st = io::write_json_atomic(out / "run.json", summary); !st && error.empty()) error = st.error().message;
  if (!a.quiet) {
    std::cout << fmt::format("frames {}  tracked {} ({:.1f}%)  init frame {}  keyframes {}  points {}  relocalisations {}\n",
                             frames, tracked, frames > 0 ? 100.0 * tracked / frames : 0.0, init_frame,
                             snap->keyframes.size(), snap->points.size(), (*sys)->relocalisations())
              << fmt::format("obstacle warnings: {} (warnings.jsonl)\n", warnings_started)
              << fmt::format("tracking ms: median {:.2f}  p95 {:.2f}   wall {:.1f} s\n", percentile(tracking_ms, 0.5),
                             percentile(tracking_ms, 0.95), wall)
              << "outputs in " << out.string() << "\n";
  }
  if (!error.empty()) return fail(error);
  if (init_frame < 0) {
    return fail(fmt::format("{}: the input ended after {} frames without initialising the map (last status: {})",
                            a.input, frames, last_message.empty() ? "none" : last_message));
  }
  return 0;
}

}  // namespace

void register_run(CLI::App& app, Action& action) {
  auto args = std::make_shared<RunArgs>();
  auto* cmd = app.add_subcommand("run", "Track and map a recording or a live camera (PTAM core)");
  cmd->add_option("INPUT", args->input,
                  "sequence folder, EuRoC or TUM folder, image folder, video file, camera index or stream URL")
      ->required();
  cmd->add_option("--calib", args->calib, "calibration file (default: found next to the input)");
  cmd->add_option("--out", args->out, "output folder")->required();
  cmd->add_option("--config", args->config, "YAML configuration (any subset of config.yaml's keys)");
  cmd->add_flag("--deterministic", args->deterministic, "map inline on one thread: identical results run to run");
  cmd->add_flag("--pace", args->pace,
                "recorded input: mapping on its thread, but each frame waits until the mapper has taken in the queued keyframes");
  cmd->add_option("--max-frames", args->max_frames, "stop after this many frames");
  cmd->add_option("--rate", args->rate, "frame rate for a plain image folder (Hz)");
  cmd->add_flag("--quiet", args->quiet, "no progress or summary on the terminal");
  cmd->callback([args, &action] { action = [args] { return run(*args); }; });
}

}  // namespace aeroptam::app
