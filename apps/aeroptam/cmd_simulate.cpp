// aeroptam simulate: render a simulated drone flight through a built-in (or given) scene into a
// sequence folder with ground truth and obstacle truth (modules/sim, sequence.hpp for the files).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "aeroptam/sim/flight.hpp"
#include "aeroptam/sim/scene.hpp"
#include "aeroptam/sim/sequence.hpp"
#include "commands.hpp"

namespace aeroptam::app {
namespace {

struct SimulateArgs {
  std::string scene;
  std::string scene_file;
  std::string light = "dim";
  std::string flight;
  std::string out;
  std::uint64_t seed = 1;
  std::string size = "640x360";
  double rate = 30.0;
  std::string camera_model = "radtan";
  int blur = 0;
  double exposure_jitter = 0.0;
  double rolling_shutter = 0.0;
  std::vector<std::string> blackouts;
  int frames = 0;
  int supersample = 2;
  bool list = false;
  bool quiet = false;
};

int fail(const Error& e) {
  std::fprintf(stderr, "aeroptam: error: %s\n", e.message.c_str());
  return 1;
}

/// The library names settings by field ("size: ...", "rate: ..."); on the command line they are
/// flags ("--size: ...").
Error as_flag(const Error& e) { return Error{"--" + e.message}; }

Result<std::pair<int, int>> parse_size(const std::string& s) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') || w <= 0 || h <= 0)
    return make_error("", "--size", "expected WIDTHxHEIGHT such as 640x360, got '" + s + "'");
  return std::make_pair(w, h);
}

Result<std::pair<double, double>> parse_blackout(const std::string& s) {
  double start = 0, duration = 0;
  char colon = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%lf%c%lf%c", &start, &colon, &duration, &extra) != 3 || colon != ':' || start < 0 || duration <= 0)
    return make_error("", "--blackout", "expected START:DURATION in seconds such as 6.5:1.0, got '" + s + "'");
  return std::make_pair(start, duration);
}

int list_scenes() {
  const auto names = sim::builtin_scene_names();
  if (names.empty()) return fail(make_error("", "scene", "no built-in scenes found (set AEROPTAM_CONFIG_DIR)"));
  for (const auto& n : names) {
    auto scene = sim::load_builtin_scene(n);
    if (!scene) {
      std::cout << n << "  (does not load: " << scene.error().message << ")\n";
      continue;
    }
    std::cout << n << ": " << scene->description << "\n";
    for (const auto& f : scene->flights)
      std::cout << "  " << f.name << (f.name == scene->default_flight ? " (default)" : "") << ": " << f.description << "\n";
  }
  return 0;
}

int run_simulate(const SimulateArgs& a) {
  if (a.list) return list_scenes();
  if (a.out.empty()) return fail(make_error("", "--out", "expected the output folder (--out DIR)"));
  if (!a.scene.empty() && !a.scene_file.empty()) return fail(make_error("", "--scene", "give --scene or --scene-file, not both"));
  auto light = sim::parse_light_mode(a.light);
  if (!light) return fail(make_error("", "--light", "expected 'normal' or 'dim', got '" + a.light + "'"));
  auto size = parse_size(a.size);
  if (!size) return fail(size.error());
  auto camera = sim::default_camera(a.camera_model, size->first, size->second);
  if (!camera) return fail(as_flag(camera.error()));
  sim::SequenceOptions opt;
  opt.light = *light;
  opt.seed = a.seed;
  opt.rate_hz = a.rate;
  opt.blur_samples = a.blur;
  opt.exposure_jitter = a.exposure_jitter;
  opt.rolling_shutter_readout = a.rolling_shutter;
  opt.max_frames = a.frames;
  opt.render.supersample = a.supersample;
  for (const auto& b : a.blackouts) {
    auto bo = parse_blackout(b);
    if (!bo) return fail(bo.error());
    opt.blackouts.push_back(*bo);
  }
  if (const Status s = opt.validate(); !s.ok()) return fail(as_flag(s.error()));

  std::filesystem::path scene_path = a.scene_file;
  if (a.scene_file.empty()) {
    auto found = sim::find_scene_file(a.scene.empty() ? "meeting-room" : a.scene);
    if (!found) return fail(as_flag(found.error()));
    scene_path = *found;
  }
  auto scene = sim::load_scene(scene_path);
  if (!scene) return fail(scene.error());
  opt.scene_label = a.scene_file.empty() ? scene->name : a.scene_file;
  const std::string flight_name = a.flight.empty() ? scene->default_flight : a.flight;
  if (!scene->find_flight(flight_name)) {
    std::string list;
    for (const auto& f : scene->flights) list += (list.empty() ? "" : ", ") + f.name;
    return fail(make_error("", "--flight", "no flight '" + flight_name + "' in scene '" + scene->name + "' (available: " + list + ")"));
  }
  auto flight = sim::make_flight(flight_name, *scene, a.seed);
  if (!flight) return fail(flight.error());

  const int total_frames = static_cast<int>(flight->duration() * a.rate + 1e-9) + 1;
  const int frames = a.frames > 0 ? std::min(a.frames, total_frames) : total_frames;
  if (!a.quiet)
    std::fprintf(stderr, "aeroptam simulate: scene %s, flight %s (%.1f s), light %s, %dx%d %s @ %g Hz, seed %llu -> %s (%d frames)\n",
                 scene->name.c_str(), flight_name.c_str(), flight->duration(), a.light.c_str(), size->first, size->second,
                 a.camera_model.c_str(), a.rate, static_cast<unsigned long long>(a.seed), a.out.c_str(), frames);
  int next_report = 1;
  if (!a.quiet)
    opt.progress = [&](int done, int total) {
      if (done * 10 >= next_report * total || done == total) {
        std::fprintf(stderr, "  %d/%d frames\n", done, total);
        while (next_report * total <= done * 10) ++next_report;
      }
    };
  const auto t0 = std::chrono::steady_clock::now();
  auto summary = sim::write_sequence(*scene, *flight, *camera, opt, a.out);
  if (!summary) return fail(summary.error());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string nearest = summary->min_distance_id >= 0
                                  ? scene->objects[static_cast<std::size_t>(summary->min_distance_id)].name
                                  : std::string("none");
  std::cout << fmt::format("wrote          {} ({} frames, {:.2f} s of flight)\n", a.out, summary->frames, summary->duration)
            << fmt::format("scene          {} / flight {} / light {}\n", scene->name, flight_name, a.light)
            << fmt::format("closest        {:.3f} m to '{}' at frame {}\n", summary->min_distance, nearest,
                           summary->min_distance_frame)
            << fmt::format("max h. speed   {:.2f} m/s\n", summary->max_horizontal_speed)
            << fmt::format("blackout       {} frames\n", summary->blackout_frames)
            << fmt::format("time           {:.1f} s ({:.1f} frames/s)\n", seconds, summary->frames / std::max(seconds, 1e-9));
  return 0;
}

}  // namespace

void register_simulate(CLI::App& app, Action& action) {
  auto args = std::make_shared<SimulateArgs>();
  auto* cmd = app.add_subcommand(
      "simulate",
      "Render a simulated quadrotor flight into a sequence folder (images/, frames.txt, groundtruth.txt, calib.yaml, "
      "obstacles.yaml, truth.csv, flight.csv, sim.yaml)");
  cmd->add_option("--scene", args->scene, "built-in scene: meeting-room (default), hallway, atrium (see --list)");
  cmd->add_option("--scene-file", args->scene_file, "a scene YAML file instead of a built-in scene");
  cmd->add_option("--light", args->light, "normal or dim")->capture_default_str();
  cmd->add_option("--flight", args->flight, "flight of the scene (default: the scene's default flight)");
  cmd->add_option("--out", args->out, "output sequence folder (created)");
  cmd->add_option("--seed", args->seed, "seed of hover wobble, sensor noise and exposure jitter")->capture_default_str();
  cmd->add_option("--size", args->size, "image size WIDTHxHEIGHT (intrinsics scale with it)")->capture_default_str();
  cmd->add_option("--rate", args->rate, "frame rate in Hz")->capture_default_str();
  cmd->add_option("--camera-model", args->camera_model, "pinhole, radtan, atan or equidistant")->capture_default_str();
  cmd->add_option("--blur", args->blur, "motion blur: sub-frames averaged over the exposure (0 = off)")->capture_default_str();
  cmd->add_option("--exposure-jitter", args->exposure_jitter, "std of the per-frame log exposure (0 = off)")
      ->capture_default_str();
  cmd->add_option("--rolling-shutter", args->rolling_shutter,
                  "rolling shutter: seconds from the first row's exposure to the last's (0 = global shutter; calib.yaml says which)")
      ->capture_default_str();
  cmd->add_option("--blackout", args->blackouts, "START:DURATION in seconds of black frames (repeatable)");
  cmd->add_option("--frames", args->frames, "stop after this many frames (0 = the whole flight)")->capture_default_str();
  cmd->add_option("--supersample", args->supersample, "edge anti-aliasing samples per axis (1 = off)")->capture_default_str();
  cmd->add_flag("--list", args->list, "list the built-in scenes and their flights");
  cmd->add_flag("--quiet", args->quiet, "no progress on stderr");
  cmd->callback([args, &action] { action = [args] { return run_simulate(*args); }; });
}

}  // namespace aeroptam::app
