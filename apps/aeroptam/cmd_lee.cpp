// aeroptam lee INPUT --out DIR: the Lee et al. 2011 baseline on frame pairs along a sequence.
#include <cstdio>
#include <deque>
#include <filesystem>
#include <iostream>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "aeroptam/io/frame_source.hpp"
#include "aeroptam/io/sinks.hpp"
#include "aeroptam/lee/lee.hpp"
#include "aeroptam/perception/json.hpp"
#include "commands.hpp"

namespace aeroptam::app {
namespace {
struct LeeArgs {
  std::string input;
  std::string calib;
  std::string out;
  std::string variant = "mops";
  int pair_gap = 5;
  int max_pairs = 0;
};

int fail(const std::string& m) {
  std::fprintf(stderr, "aeroptam: error: %s\n", m.c_str());
  return 1;
}

int run_lee(const LeeArgs& a) {
  if (a.pair_gap < 1) return fail("--pair-gap: expected at least 1 frame");
  lee::LeeConfig cfg;
  if (a.variant == "mops") cfg.outline.variant = lee::OutlineVariant::kMops;
  else if (a.variant == "contours") cfg.outline.variant = lee::OutlineVariant::kContours;
  else return fail("--variant: expected mops or contours, got '" + a.variant + "'");
  if (auto st = cfg.validate(); !st) return fail(st.error().message);
  std::optional<std::filesystem::path> calib;
  if (!a.calib.empty()) calib = a.calib;
  auto in = io::open_input(a.input, calib);
  if (!in) return fail(in.error().message);
  if (!in->calibration) return fail(a.input + ": no calibration found; expected calib.yaml or --calib FILE");
  const Camera cam = in->calibration->camera;
  std::error_code ec;
  std::filesystem::create_directories(a.out, ec);
  if (ec) return fail(a.out + ": cannot create the output folder: " + ec.message());
  const std::filesystem::path out(a.out);
  auto csv = io::CsvWriter::open(out / "lee_pairs.csv",
                                 {"frame0", "frame1", "t0", "t1", "geometry_ok", "mops_putative", "mops_triangulated",
                                  "sift_putative", "sift_triangulated", "points", "outlines", "obstacles",
                                  "ms_mops_detect", "ms_mops_describe", "ms_contours", "ms_sift", "ms_matching_mops",
                                  "ms_matching_sift", "ms_homography", "ms_triangulation", "ms_outlines",
                                  "ms_classification", "ms_total", "failure"});
  if (!csv) return fail(csv.error().message);
  auto obstacles = io::JsonlWriter::open(out / "obstacles.jsonl");
  if (!obstacles) return fail(obstacles.error().message);
  const lee::LeeDetector detector(cfg);
  std::deque<io::Frame> window;
  int pairs = 0, ok = 0;
  double total_ms = 0;
  while (a.max_pairs <= 0 || pairs < a.max_pairs) {
    auto f = in->source->next();
    if (!f) return fail(f.error().message);
    if (!f->has_value()) break;
    window.push_back(std::move(**f));
    if (static_cast<int>(window.size()) <= a.pair_gap) continue;
    const io::Frame& f0 = window.front();
    const io::Frame& f1 = window.back();
    auto r = detector.process_pair(f0.grey, f1.grey, cam, f0.t_s, f1.t_s);
    if (!r) return fail(r.error().message);
    ++pairs;
    ok += r->geometry_ok ? 1 : 0;
    total_ms += r->timings.total;
    const auto& tm = r->timings;
    auto st = (*csv)->write_row({f0.index, f1.index, f0.t_s, f1.t_s, static_cast<int64_t>(r->geometry_ok),
                                 static_cast<int64_t>(r->mops.putative), static_cast<int64_t>(r->mops.triangulated),
                                 static_cast<int64_t>(r->sift.putative), static_cast<int64_t>(r->sift.triangulated),
                                 static_cast<int64_t>(r->points.size()), static_cast<int64_t>(r->outlines.size()),
                                 static_cast<int64_t>(r->obstacles.size()), tm.mops_detect, tm.mops_describe,
                                 tm.contours, tm.sift, tm.matching_mops, tm.matching_sift, tm.homography,
                                 tm.triangulation, tm.outlines, tm.classification, tm.total, r->failure});
    if (!st) return fail(st.error().message);
    // Obstacles in the main pipeline's format, in the first view's camera frame (unit baseline).
    perception::PerceptionFrame pf;
    pf.t = f1.t_s;
    pf.frame_index = f1.index;
    pf.detector = a.variant == "mops" ? "lee" : "lee_contours";
    pf.map_points = r->points.size();
    pf.obstacles = r->perception_obstacles();
    if (auto w = (*obstacles)->write(perception::obstacles_line(pf)); !w) return fail(w.error().message);
    // Non-overlapping pairs: the next pair starts at this pair's second frame.
    while (window.size() > 1) window.pop_front();
  }
  std::cout << fmt::format("pairs {}  with geometry {}  mean {:.1f} ms per pair ({} variant)\noutputs in {}\n", pairs, ok,
                           pairs ? total_ms / pairs : 0.0, a.variant, out.string());
  return 0;
}
}  // namespace

void register_lee(CLI::App& app, Action& action) {
  auto args = std::make_shared<LeeArgs>();
  auto* cmd = app.add_subcommand("lee", "The Lee et al. 2011 obstacle baseline (MOPS + SIFT) on frame pairs");
  cmd->add_option("INPUT", args->input, "any input 'aeroptam run' reads")->required();
  cmd->add_option("--calib", args->calib, "calibration file (default: found next to the input)");
  cmd->add_option("--out", args->out, "output folder")->required();
  cmd->add_option("--variant", args->variant, "mops (outlines from MOPS) or contours (Canny + Suzuki-Abe)")->capture_default_str();
  cmd->add_option("--pair-gap", args->pair_gap, "frames between the two views of a pair")->capture_default_str();
  cmd->add_option("--max-pairs", args->max_pairs, "stop after this many pairs")->check(CLI::Range(1, 1000000000));
  cmd->callback([args, &action] { action = [args] { return run_lee(*args); }; });
}

}  // namespace aeroptam::app
