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

#include <atomic>
#include <csignal>
#include <cmath>
#include <optional>
#include <thread>

#include "aeroptam/eval/trajectory_eval.hpp"
#include "aeroptam/io/frame_source.hpp"
#include "aeroptam/io/sinks.hpp"
#include "aeroptam/perception/json.hpp"
#include "aeroptam/system/config_yaml.hpp"
#include "aeroptam/report/report.hpp"
#include "aeroptam/station/station.hpp"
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
  long start = 0;
  double rate = 0;
  bool quiet = false;
  // Ground station.
  std::optional<std::string> serve;  // HOST:PORT, "" for the default
  bool allow_remote = false;
  std::string web_root;
  std::optional<double> speed;
  bool paused = false;
};

// SIGINT / SIGTERM: the run stops at the next frame and writes everything (a second signal ends
// the process at once). A lock-free atomic flag is all a signal handler may touch.
std::atomic<bool> g_interrupted{false};
static_assert(std::atomic<bool>::is_always_lock_free);
extern "C" void on_signal(int sig) {
  if (g_interrupted) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_interrupted = true;
}

const char* ttc_text(double ttc, std::string& buf) {
  buf = std::isfinite(ttc) ? fmt::format("{:.1f}", ttc) : "inf";
  return buf.c_str();
}

int fail(const std::string& msg) {
  std::fprintf(stderr, "aeroptam: error: %s\n", msg.c_str());
  return 1;
}


// Writes the map as a PLY point cloud with each point's source pyramid level, in the first map's
// frame (S_w0_w: the map's frame in it; identity unless the tracker started a new map).
Status write_map(const std::filesystem::path& path, const map::MapSnapshot& snap, const Sim3& S_w0_w) {
  io::PointCloud cloud;
  io::PointCloud::Property level{"level", true, {}};
  io::PointCloud::Property kf{"source_keyframe", true, {}};
  for (const auto& p : snap.points) {
    cloud.xyz.push_back(S_w0_w * p.p_w);
    level.values.push_back(p.source_level);
    kf.values.push_back(p.source_kf);
  }
  cloud.properties = {level, kf};
  return io::write_ply(path, cloud);
}

Status write_keyframes(const std::filesystem::path& path, const map::MapSnapshot& snap, const Sim3& S_w0_w) {
  std::string text = "# keyframes: id t tx ty tz qx qy qz qw (camera-to-world T_w_c, map units)\n";
  for (const auto& kf : snap.keyframes) {
    const SE3 T = S_w0_w.transform_pose(kf.T_c_w.inverse());
    const auto& q = T.so3().quaternion();
    text += fmt::format("{} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f}\n", kf.id, kf.features->t,
                        T.translation().x(), T.translation().y(), T.translation().z(), q.x(), q.y(), q.z(), q.w());
  }
  return io::write_text_atomic(path, text);
}

int run(const RunArgs& a) {
  if (a.paused && !a.serve) return fail("--paused: the run waits for the ground station's Resume or Step; use it with --serve");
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
  // The progress bar (frames/s, status) only on a terminal; a warning's leading newline ends its line.
  const bool tty = !a.quiet && isatty(STDERR_FILENO) != 0;
  so.on_skip = [tty](const io::SkippedFrame& s) {
    std::fprintf(stderr, "%saeroptam: warning: skipped frame %lld (%s): %s\n", tty ? "\n" : "",
                 static_cast<long long>(s.index), s.name.c_str(), s.reason.c_str());
  };
  std::optional<std::filesystem::path> calib_path;
  if (!a.calib.empty()) calib_path = a.calib;
  auto opened = io::open_input(a.input, calib_path, so);
  if (!opened) return fail(opened.error().message);
  if (!opened->calibration) {
    return fail(a.input + ": no calibration found next to the input; expected calib.yaml or sensor.yaml, or --calib FILE");
  }
  // A declared rolling shutter gets its readout time estimated while tracking (auto, the default).
  tracking::resolve_readout_estimation(cfg.tracker, opened->calibration->shutter == io::Shutter::kRolling);
  const bool estimating_readout = cfg.tracker.rolling_shutter_estimate == tracking::TrackerConfig::ReadoutEstimation::kOn;
  const Camera camera = opened->calibration->camera;
  const bool live = opened->source->kind() == io::SourceKind::kCamera || opened->source->kind() == io::SourceKind::kStream;
  if (a.pace && live) return fail("--pace: a live camera cannot wait for the mapper; use it with recordings");
  auto sys = system::System::create(camera, cfg);
  if (!sys) return fail(sys.error().message);

  // Ground station (--serve): recorded input plays at --speed x real time (default 1 when serving).
  std::unique_ptr<station::Playback> playback;
  std::unique_ptr<station::Station> gcs;
  if (a.serve) {
    station::StationConfig sc;
    if (auto st = station::parse_listen_address(*a.serve, sc); !st) return fail(st.error().message);
    sc.allow_remote = a.allow_remote;
    if (!a.web_root.empty()) {
      sc.web_root = a.web_root;
    } else {
      auto root = station::default_web_root();
      if (!root) return fail(root.error().message);
      sc.web_root = *root;
    }
    const double speed = a.speed.value_or(1.0);
    if (!(std::isfinite(speed) && speed >= 0 && speed <= 100)) return fail(fmt::format("--speed {}: expected 0..100 (x real time, 0 = as fast as possible)", speed));
    playback = std::make_unique<station::Playback>(speed, live);
    if (a.paused) {
      if (live) return fail("--paused: a live camera cannot be held back; use it with recordings");
      if (auto p = playback->pause(); !p) return fail("--paused: " + p.error().message);
    }
    auto started = station::Station::start(sc, **sys, *playback);
    if (!started) return fail(started.error().message);
    gcs = std::move(*started);
    (*sys)->add_observer(gcs.get());
    std::fprintf(stderr, "aeroptam: ground station at %s\n", gcs->url().c_str());
  } else if (a.speed) {
    if (!(std::isfinite(*a.speed) && *a.speed >= 0 && *a.speed <= 100)) return fail(fmt::format("--speed {}: expected 0..100 (x real time, 0 = as fast as possible)", *a.speed));
    if (*a.speed > 0) playback = std::make_unique<station::Playback>(*a.speed, live);
  }
  g_interrupted = false;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  // Wakes a paced or paused playback, and a source waiting for a frame (a stalled live camera),
  // when a signal arrives.
  std::jthread signal_watch([&playback, src = opened->source.get()](std::stop_token st) {
    while (!st.stop_requested()) {
      if (g_interrupted) {
        if (playback) playback->stop();
        src->interrupt();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });

  const std::filesystem::path out(a.out);
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) return fail(out.string() + ": cannot create the output folder: " + ec.message());
  if (auto st = io::write_text_atomic(out / "config.yaml", system::dump_system_config(cfg)); !st)
    return fail(st.error().message);
  auto traj = io::TumTrajectoryWriter::open(out / "trajectory.txt");
  if (!traj) return fail(traj.error().message);
  std::vector<std::string> cols = {"frame", "t", "status", "tracking_ms", "inliers", "keyframes", "map_points",
                                   "coarse", "keyframe_proposed", "keyframe_deferred", "relocalised", "map"};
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
  report::ReportInput rep;
  auto write_warning = [&](const perception::WarningEvent& ev) {
    if (auto st = (*warnings_jsonl)->write(perception::warning_line(ev)); !st) error = st.error().message;
    if (ev.kind == perception::WarningEvent::Kind::kEnd) {
      report::WarningSpan w;
      w.obstacle_id = ev.obstacle_id;
      w.t_start = ev.t_start;
      w.t_end = ev.t;
      w.lead_time = ev.lead_time;
      w.min_distance = ev.min_distance;
      w.end_reason = ev.reason;
      rep.warnings.push_back(w);
    }
    if (ev.kind == perception::WarningEvent::Kind::kStart) {
      ++warnings_started;

      if (!a.quiet) {
        // Highlighted on a terminal: the operator must not miss it.
        const char* on = isatty(STDERR_FILENO) ? "\033[1;97;41m" : "";
        const char* off = isatty(STDERR_FILENO) ? "\033[0m" : "";
        std::string ttc;
        std::fprintf(stderr, "\n%sWARNING obstacle %d at %.2f map units, TTC %s s (t = %.2f s)%s\n", on,
                     ev.obstacle_id, ev.distance, ttc_text(ev.ttc, ttc), ev.t, off);
      }
    }
  };

  const auto wall0 = std::chrono::steady_clock::now();
  std::vector<double> tracking_ms;
  long frames = 0, tracked = 0, keyframes_deferred = 0;
  long backfilled = 0;  // frames of the initialisation posed once the map existed
  double readout_s = cfg.tracker.rolling_shutter_readout_s;  // the rolling shutter's, after the last frame
  long init_frame = -1;
  std::string last_message;
  const auto total = (*opened).source->size_hint();
  auto& source = *opened->source;
  std::vector<io::StampedPose> estimate;
  bool interrupted = false;
  // --start N: the first N frames are read and dropped (a run that starts later in the input).
  for (long skipped_start = 0; skipped_start < a.start; ++skipped_start) {
    auto next = source.next();
    if (!next) {
      error = next.error().message;
      break;
    }
    if (!next->has_value()) break;
  }
  while (a.max_frames <= 0 || frames < a.max_frames) {
    if (g_interrupted) {
      interrupted = true;
      break;
    }
    auto next = source.next();
    if (!next) {
      error = next.error().message;
      break;
    }
    if (!next->has_value()) {
      interrupted = g_interrupted;  // the signal watcher ended a source that was waiting
      break;
    }
    const io::Frame& frame = **next;
    if (playback && !playback->wait_turn(frame.t_s)) {
      interrupted = true;
      break;
    }
    if (gcs) gcs->begin_frame();
    const auto t0 = std::chrono::steady_clock::now();
    tracking::FrameResult r;
    try {
      r = (*sys)->process(frame.grey, frame.t_s);
    } catch (const std::exception& e) {
      // Unexpected (expected failures are values): this frame ends the run, the outputs of the
      // frames before it are still written.
      error = fmt::format("{}: frame {} (t = {:.6f} s): {}", a.input, frame.index, frame.t_s, one_line(e.what()));
      break;
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (gcs) gcs->set_tracking_ms(ms);
    readout_s = r.readout_s;
    {
      report::FrameRow row;
      row.t = frame.t_s;
      row.status = tracking::to_string(r.status);
      row.tracking_ms = ms;
      for (size_t l = 0; l < report::kLevels; ++l) {
        row.corners[l] = r.corners[l];
        row.found[l] = r.found[l];
      }
      if (const auto& pf = (*sys)->last_perception()) {
        for (const auto& o : pf->obstacles) {
          const double d = perception::rule_distance(o, cfg.perception.warning.distance);
          if (std::isfinite(d) && (!row.nearest_obstacle || d < *row.nearest_obstacle)) row.nearest_obstacle = d;
        }
        row.warning = !pf->active_warnings.empty();
      }
      rep.frames.push_back(std::move(row));
    }
    // One pose out: into the estimate (the report's alignment) and trajectory.txt, in the first
    // map's frame. The poses of the initialisation's earlier frames come first: no pose was
    // written before them.
    Status pose_written;
    auto write_pose = [&](double t, const SE3& T_c_w) {
      const SE3 T_w0_c = r.S_w0_w.transform_pose(T_c_w.inverse());
      estimate.push_back({t, T_w0_c});
      pose_written = (*traj)->on_pose(t, T_w0_c);
      return pose_written.ok();
    };
    for (const auto& [t_b, T_c_w_b] : r.backfilled) {
      ++backfilled;
      if (!write_pose(t_b, T_c_w_b)) break;
    }
    ++frames;
    tracking_ms.push_back(ms);
    keyframes_deferred += r.keyframe_deferred ? 1 : 0;
    if (pose_written && r.T_c_w) {
      ++tracked;
      if (init_frame < 0) init_frame = static_cast<long>(frame.index);
      write_pose(frame.t_s, *r.T_c_w);
    }
    if (!pose_written) {
      error = pose_written.error().message;
      break;
    }
    if (!r.message.empty()) last_message = r.message;
    if (const auto& pf = (*sys)->last_perception()) {
      if (!pf->tracked) {
        // No obstacles line for a frame without a pose; only its "tracking-lost" events.
      } else if (auto st = (*obstacles_jsonl)->write(perception::obstacles_line(*pf)); !st) {
        error = st.error().message;
        break;
      }
      for (const auto& ev : pf->events) write_warning(ev);
    }
    const auto snap = (*sys)->map_snapshot();
    std::vector<io::CsvValue> row = {static_cast<int64_t>(frame.index), frame.t_s, std::string(tracking::to_string(r.status)), ms,
                                     static_cast<int64_t>(r.inliers), static_cast<int64_t>(snap->keyframes.size()),
                                     static_cast<int64_t>(snap->points.size()), static_cast<int64_t>(r.coarse_stage),
                                     static_cast<int64_t>(r.keyframe_proposed), static_cast<int64_t>(r.keyframe_deferred),
                                     static_cast<int64_t>(r.relocalised),
                                     static_cast<int64_t>(r.map_id)};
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
  if (interrupted) std::fprintf(stderr, "aeroptam: interrupted after %ld frames; writing the outputs\n", frames);
  // The mapper's busy share is of the frame loop's time (its final global BA comes after it).
  const double loop_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const std::vector<perception::WarningEvent> final_events = (*sys)->finish();
  for (const auto& ev : final_events) write_warning(ev);
  const auto snap = (*sys)->map_snapshot();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (auto st = write_map(out / "map.ply", *snap, (*sys)->S_w0_w()); !st && error.empty()) error = st.error().message;
  if (auto st = write_keyframes(out / "keyframes.txt", *snap, (*sys)->S_w0_w()); !st && error.empty()) error = st.error().message;
  const auto stats = (*sys)->mapper_stats();
  if (!stats.thread_error.empty() && error.empty()) error = "the mapping thread stopped: " + one_line(stats.thread_error);
  const double latency_median_ms = 1e3 * eval::percentile(stats.keyframe_latency_s, 0.5);
  const double latency_max_ms = 1e3 * eval::percentile(stats.keyframe_latency_s, 1.0);
  const double mapper_busy = loop_wall > 0 ? stats.busy_s / loop_wall : 0.0;
  // An input that ended before the map existed is a failed run: run.json says why, as the exit
  // does, unless an earlier error (the frames, a file) explains the run.
  const std::string not_initialised =
      init_frame >= 0 ? std::string()
                      : fmt::format("{}: the input ended after {} frames without initialising the map (last status: {})",
                                    a.input, frames, last_message.empty() ? "none" : last_message);
  nlohmann::json skipped_json = nlohmann::json::array();
  for (const auto& s : source.skipped()) skipped_json.push_back({{"index", s.index}, {"name", s.name}, {"reason", s.reason}});
  nlohmann::json summary = {
      {"input", a.input},
      {"frames", frames},
      {"tracked_frames", tracked},
      {"tracked_fraction", frames > 0 ? static_cast<double>(tracked) / frames : 0.0},
      {"backfilled_frames", backfilled},
      {"posed_frames", tracked + backfilled},
      {"init_frame", init_frame},
      {"keyframes", snap->keyframes.size()},
      {"map_points", snap->points.size()},
      {"relocalisations", (*sys)->relocalisations()},
      {"maps", (*sys)->maps()},
      {"warnings", warnings_started},
      {"tracking_ms", {{"median", eval::percentile(tracking_ms, 0.5)}, {"p95", eval::percentile(tracking_ms, 0.95)},
                       {"max", tracking_ms.empty() ? 0.0 : *std::max_element(tracking_ms.begin(), tracking_ms.end())}}},
      {"wall_s", wall},
      {"deterministic", cfg.deterministic},
      {"rolling_shutter", {{"estimated", estimating_readout}, {"readout_s", readout_s}}},
      {"skipped_frames", skipped_json},
      {"mapper", {{"local_ba_runs", stats.local_ba_runs}, {"global_ba_runs", stats.global_ba_runs},
                  {"ba_aborted", stats.ba_aborted}, {"points_removed", stats.points_removed},
                  {"epipolar_tried", stats.epipolar_tried}, {"epipolar_added", stats.epipolar_added},
                  {"refound", stats.refound},
                  {"keyframes_taken_in", stats.keyframe_latency_s.size()},
                  {"keyframes_deferred", keyframes_deferred},
                  {"keyframes_dropped", stats.keyframes_dropped},
                  {"max_queue", stats.max_queue},
                  {"keyframe_latency_ms", {{"median", latency_median_ms}, {"max", latency_max_ms}}},
                  {"busy_s", stats.busy_s},
                  {"busy_fraction", mapper_busy}}},
      {"last_message", last_message},
      {"interrupted", interrupted},
      {"error", error.empty() ? not_initialised : error},
  };
  if (auto st = io::write_json_atomic(out / "run.json", summary); !st && error.empty()) error = st.error().message;

  // report.html: one self-contained page. With ground truth, the trajectory and the map are
  // shown in its frame after Sim(3) alignment.
  rep.title = a.input;
  rep.summary = {{"input", a.input},
                 {"frames", std::to_string(frames)},
                 {"tracked", fmt::format("{} ({:.1f}%)", tracked, frames > 0 ? 100.0 * tracked / frames : 0.0)},
                 {"initialised at frame", std::to_string(init_frame)},
                 {"posed before initialisation", std::to_string(backfilled)},
                 {"keyframes", std::to_string(snap->keyframes.size())},
                 {"map points", std::to_string(snap->points.size())},
                 {"relocalisations", std::to_string((*sys)->relocalisations())},
                 {"obstacle warnings", std::to_string(warnings_started)},
                 {"mapping", cfg.deterministic ? "deterministic (inline)" : (cfg.pace_to_mapper ? "threaded, paced" : "threaded")},
                 {"wall time", fmt::format("{:.1f} s", wall)}};
  if (interrupted) rep.summary.emplace_back("interrupted", "yes (signal)");
  std::optional<Sim3> S_gt_est;
  if (opened->groundtruth && estimate.size() >= 3) {
    const std::optional<SE3> T_b_c = opened->calibration ? opened->calibration->T_body_cam : std::nullopt;
    if (auto gt = io::load_groundtruth(*opened->groundtruth, T_b_c)) {
      if (auto err = eval::evaluate(estimate, *gt, {})) {
        S_gt_est = err->S_gt_est;
        rep.summary.emplace_back("ATE (Sim3-aligned)", fmt::format("{:.4f} m RMSE over {:.2f} m of path ({} poses)", err->ate.rmse,
                                                                   err->gt_path_length, err->matched));
        for (const auto& g : *gt) rep.ground_truth.emplace_back(g.t, g.T_w_c.translation());
        rep.position_unit = "m";
      } else {
        rep.summary.emplace_back("ATE", "not computed: " + err.error().message);
      }
    } else {
      rep.summary.emplace_back("ground truth", "not loaded: " + gt.error().message);
    }
  }
  for (const auto& e : estimate) rep.trajectory.emplace_back(e.t, S_gt_est ? Vec3(*S_gt_est * e.T_w_c.translation()) : e.T_w_c.translation());
  for (const auto& p : snap->points) rep.map_points.push_back(S_gt_est ? Vec3(*S_gt_est * p.p_w) : p.p_w);
  rep.distance_unit = "map units";
  if (auto st = report::write_report(out / "report.html", rep); !st && error.empty()) error = st.error().message;
  if (!a.quiet) {
    // Threaded mapping: did the mapper keep up with the input (deterministic mode maps inline)?
    std::string mapper_line;
    if (!cfg.deterministic) {
      const size_t taken_in = stats.keyframe_latency_s.size();
      const std::string taken = taken_in == 0 ? std::string("no keyframe through its queue")
                                              : fmt::format("{} keyframes taken in {:.0f} ms after their proposal (median; max {:.0f})",
                                                            taken_in, latency_median_ms, latency_max_ms);
      mapper_line = fmt::format("mapper: {}, busy {:.0f} % of the time, {} frames' keyframes deferred (its queue full)\n",
                                taken, 100.0 * mapper_busy, keyframes_deferred);
    }
    std::cout << fmt::format("frames {}  tracked {} ({:.1f}%)  init frame {} (+{} posed before it)  keyframes {}  points {}  relocalisations {}\n",
                             frames, tracked, frames > 0 ? 100.0 * tracked / frames : 0.0, init_frame, backfilled,
                             snap->keyframes.size(), snap->points.size(), (*sys)->relocalisations())
              << fmt::format("obstacle warnings: {} (warnings.jsonl)\n", warnings_started)
              << fmt::format("tracking ms: median {:.2f}  p95 {:.2f}   wall {:.1f} s\n", eval::percentile(tracking_ms, 0.5),
                             eval::percentile(tracking_ms, 0.95), wall)
              << mapper_line
              << "outputs in " << out.string() << "\n"
              << "report: " << (out / "report.html").string() << "\n";
    if (estimating_readout) {
      std::cout << fmt::format("rolling shutter: readout estimated {:.1f} ms (tracker.rolling_shutter_estimate: on)\n",
                               1e3 * readout_s);
    } else if (opened->calibration->shutter == io::Shutter::kRolling && cfg.tracker.rolling_shutter_readout_s == 0.0) {
      std::cout << fmt::format(
          "note: {} declares a rolling shutter; it was tracked with one pose per image (tracker.rolling_shutter_estimate: "
          "off, rolling_shutter_readout_s: 0)\n",
          opened->calibration->path);
    }
  }
  if (gcs) {
    // The operator inspects the final map until Ctrl-C (or SIGTERM).
    gcs->set_finished(final_events);
    if (!g_interrupted) std::fprintf(stderr, "aeroptam: input ended; serving the final state at %s until interrupted (Ctrl-C)\n", gcs->url().c_str());
    while (!g_interrupted) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    gcs->stop();
  }
  if (!error.empty()) return fail(error);  // a file that could not be written comes first
  if (!not_initialised.empty()) return fail(not_initialised);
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
  auto* deterministic =
      cmd->add_flag("--deterministic", args->deterministic, "map inline on one thread: identical results run to run");
  cmd->add_flag("--pace", args->pace,
                "recorded input: mapping on its thread, but each frame waits until the mapper has taken in the queued keyframes and finished their bundle adjustment")
      ->excludes(deterministic);
  cmd->add_option("--max-frames", args->max_frames, "stop after this many frames")->check(CLI::Range(1L, 1000000000L));
  cmd->add_option("--start", args->start, "skip the first N frames of the input (frame indices stay the input's)")
      ->check(CLI::Range(0L, 1000000000L));
  cmd->add_option("--rate", args->rate, "frame rate for a plain image folder (Hz)");
  cmd->add_flag("--quiet", args->quiet, "no progress or summary on the terminal");
  cmd->add_option("--serve", args->serve,
                  "serve the ground station page at HOST:PORT (default 127.0.0.1:8080) and keep serving after the input ends")
      ->expected(0, 1)
      ->default_str("127.0.0.1:8080");
  cmd->add_flag("--allow-remote", args->allow_remote, "allow --serve on a non-loopback address (the network sees the map and camera)");
  cmd->add_option("--web-root", args->web_root, "folder of the station page (default: share/aeroptam/web next to the binary)");
  cmd->add_option("--speed", args->speed, "recorded input: x real time from the timestamps (0 = as fast as possible; default 1 with --serve, else 0)");
  cmd->add_flag("--paused", args->paused,
                "with --serve, recorded input: hold before the first frame until the page's Resume or Step");
  cmd->callback([args, &action] { action = [args] { return run(*args); }; });
}

}  // namespace aeroptam::app
