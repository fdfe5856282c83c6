// aeroptam info INPUT: what an input is, read end to end: frame count, size, first and last
// timestamps, calibration, skipped frames and ground truth.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "aeroptam/io/calibration.hpp"
#include "aeroptam/io/frame_source.hpp"
#include "aeroptam/io/groundtruth.hpp"
#include "commands.hpp"

namespace aeroptam::app {
namespace {

struct InfoArgs {
  std::string input;
  std::string calib;
  double rate = 0;
  bool json = false;
};

int fail(const std::string& message) {
  std::fprintf(stderr, "aeroptam: error: %s\n", message.c_str());
  return 1;
}

int run_info(const InfoArgs& a) {
  io::SourceOptions so;
  so.rate_hz = a.rate;
  so.on_skip = [](const io::SkippedFrame& s) {
    std::fprintf(stderr, "aeroptam: warning: skipped frame %lld (%s): %s\n", static_cast<long long>(s.index),
                 s.name.c_str(), s.reason.c_str());
  };
  std::optional<std::filesystem::path> calib_path;
  if (!a.calib.empty()) calib_path = a.calib;
  auto opened = io::open_input(a.input, calib_path, so);
  if (!opened) return fail(opened.error().message);
  io::FrameSource& src = *opened->source;

  size_t frames = 0;
  double t_first = 0, t_last = 0;
  int width = 0, height = 0;
  for (;;) {
    auto r = src.next();
    if (!r) return fail(r.error().message);
    if (!r->has_value()) break;
    const io::Frame& f = **r;
    if (frames == 0) {
      t_first = f.t_s;
      width = f.grey.cols;
      height = f.grey.rows;
    }
    t_last = f.t_s;
    ++frames;
  }

  std::optional<size_t> gt_count;
  std::optional<double> gt_first, gt_last;
  if (opened->groundtruth) {
    const std::optional<SE3> T_b_c = opened->calibration ? opened->calibration->T_body_cam : std::nullopt;
    auto gt = io::load_groundtruth(*opened->groundtruth, T_b_c);
    if (!gt) return fail(gt.error().message);
    gt_count = gt->size();
    gt_first = gt->front().t;
    gt_last = gt->back().t;
  }
  const double duration = t_last - t_first;
  const double rate = frames > 1 && duration > 0 ? static_cast<double>(frames - 1) / duration : 0.0;

  if (a.json) {
    nlohmann::json j = {
        {"input", a.input},
        {"kind", io::to_string(src.kind())},
        {"source", src.describe()},
        {"frames", frames},
        {"width", width},
        {"height", height},
        {"t_first", t_first},
        {"t_last", t_last},
        {"mean_rate_hz", rate},
    };
    nlohmann::json skipped = nlohmann::json::array();
    for (const auto& s : src.skipped()) skipped.push_back({{"index", s.index}, {"name", s.name}, {"reason", s.reason}});
    j["skipped"] = skipped;
    if (opened->calibration) {
      const auto& c = *opened->calibration;
      j["calibration"] = {{"path", c.path},        {"format", c.format},  {"model", c.camera.model_name()},
                          {"width", c.camera.width()}, {"height", c.camera.height()}, {"fx", c.camera.fx()},
                          {"fy", c.camera.fy()},   {"cx", c.camera.cx()}, {"cy", c.camera.cy()},
                          {"rate_hz", c.rate_hz},  {"has_T_body_cam", c.T_body_cam.has_value()},
                          {"shutter", io::shutter_name(c.shutter)}, {"summary", io::describe(c.camera)}};
    } else {
      j["calibration"] = nullptr;
    }
    if (gt_count) {
      j["groundtruth"] = {{"path", opened->groundtruth->path.string()}, {"poses", *gt_count}, {"t_first", *gt_first},
                          {"t_last", *gt_last}};
    } else {
      j["groundtruth"] = nullptr;
    }
    std::cout << j.dump(2) << "\n";
    return 0;
  }

  std::cout << fmt::format("input:        {}\n", src.describe());
  std::cout << fmt::format("frames:       {} of {}x{}\n", frames, width, height);
  std::cout << fmt::format("time:         {:.6f} .. {:.6f} s ({:.3f} s, mean {:.2f} Hz)\n", t_first, t_last, duration, rate);
  if (opened->calibration) {
    const auto& c = *opened->calibration;
    std::cout << fmt::format("calibration:  {} ({})\n", c.path, c.format);
    std::cout << fmt::format("camera:       {}\n", io::describe(c.camera));
    if (c.rate_hz > 0) std::cout << fmt::format("nominal rate: {} Hz\n", c.rate_hz);
    if (c.shutter != io::Shutter::kUnknown) std::cout << fmt::format("shutter:      {}\n", io::shutter_name(c.shutter));
    if (c.T_body_cam) {
      const Vec3& p = c.T_body_cam->translation();
      std::cout << fmt::format("T_body_cam:   t = [{:.6f}, {:.6f}, {:.6f}] m\n", p.x(), p.y(), p.z());
    }
  } else {
    std::cout << "calibration:  none found (give --calib FILE)\n";
  }
  std::cout << fmt::format("skipped:      {}\n", src.skipped().size());
  for (const auto& s : src.skipped()) std::cout << fmt::format("  frame {} ({}): {}\n", s.index, s.name, s.reason);
  if (gt_count) {
    std::cout << fmt::format("ground truth: {} poses, {:.6f} .. {:.6f} s ({})\n", *gt_count, *gt_first, *gt_last,
                             opened->groundtruth->path.string());
  } else {
    std::cout << "ground truth: none\n";
  }
  return 0;
}

}  // namespace

void register_info(CLI::App& app, Action& action) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand("info", "Read an input end to end and print what it holds (frames, calibration, "
                                             "skipped frames, ground truth)");
  cmd->add_option("input", args->input,
                  "Sequence folder, EuRoC or TUM folder, image folder, video file, camera index or stream URL")
      ->required();
  cmd->add_option("--calib", args->calib, "Calibration file (default: the one found next to the input)");
  cmd->add_option("--rate", args->rate, "Frame rate in Hz for inputs without timestamps (plain image folders)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--json", args->json, "Print one JSON object instead of text");
  cmd->callback([args, &action] { action = [args] { return run_info(*args); }; });
}

}  // namespace aeroptam::app
