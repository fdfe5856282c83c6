// aeroptam eval-obstacles RUN_DIR SIM_DIR: the run's warnings against the simulator's truth.
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <optional>
#include <filesystem>
#include <iostream>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "aeroptam/eval/obstacle_eval.hpp"
#include "aeroptam/eval/trajectory_eval.hpp"
#include "aeroptam/io/groundtruth.hpp"
#include "commands.hpp"
#include "eval_json.hpp"

namespace aeroptam::app {
namespace {
struct Args {
  std::string run;
  std::string sim;
  bool json = false;
  eval::ObstacleEvalOptions options;
};

int run_eval_obstacles(const Args& a) {
  auto truth = eval::load_sim_truth(std::filesystem::path(a.sim) / "truth.csv");
  if (!truth) {
    std::fprintf(stderr, "aeroptam: error: %s\n", truth.error().message.c_str());
    return 1;
  }
  auto warnings = eval::load_warning_intervals(std::filesystem::path(a.run) / "warnings.jsonl");
  if (!warnings) {
    std::fprintf(stderr, "aeroptam: error: %s\n", warnings.error().message.c_str());
    return 1;
  }
  const auto r = eval::evaluate_warnings(*truth, *warnings, a.options);
  // Distance error: the run's scale from the Sim(3) alignment of its trajectory to the truth.
  std::optional<eval::DistanceErrorResult> dist;
  std::string dist_note;
  const auto run_dir = std::filesystem::path(a.run), sim_dir = std::filesystem::path(a.sim);
  auto est = io::load_tum_trajectory(run_dir / "trajectory.txt");
  auto gt = io::load_tum_trajectory(sim_dir / "groundtruth.txt");
  auto perceived = eval::load_perceived_distances(run_dir / "obstacles.jsonl");
  if (!est) dist_note = est.error().message;
  else if (!gt) dist_note = gt.error().message;
  else if (!perceived) dist_note = perceived.error().message;
  else if (auto err = eval::evaluate(*est, *gt, {}); !err) dist_note = err.error().message;
  else dist = eval::evaluate_distances(*truth, *perceived, err->scale);
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  if (a.json) {
    nlohmann::json j = warning_scores_json(r);
    j["distance"] = dist ? nlohmann::json{{"frames", dist->frames},
                                          {"metres_per_map_unit", num(dist->metres_per_map_unit)},
                                          {"median_abs_m", num(dist->median_abs_m)},
                                          {"p90_abs_m", num(dist->p90_abs_m)},
                                          {"median_rel", num(dist->median_rel)},
                                          {"median_signed_m", num(dist->median_signed_m)}}
                         : nlohmann::json{{"error", dist_note}};
    std::cout << j.dump() << "\n";
  } else {
    std::cout << fmt::format("close approaches (true TTC < {:.1f} s)  {}\n", a.options.ttc_threshold_s, r.approaches)
              << fmt::format("warned                               {}  (recall {:.0f}%)\n", r.warned, 100 * r.recall)
              << fmt::format("lead time                            median {:.2f} s  min {:.2f} s\n", r.median_lead_s,
                             r.min_lead_s)
              << fmt::format("false-warning frames                 {} of {} ({:.1f}%)\n", r.false_frames, r.frames,
                             100 * r.false_fraction)
              << fmt::format("warnings in the run                  {}\n", r.warnings);
    if (dist) {
      std::cout << fmt::format("nearest-obstacle distance error      median {:.3f} m ({:.0f}%)  p90 {:.3f} m  bias {:+.3f} m  ({} frames, {:.3f} m per map unit)\n",
                               dist->median_abs_m, 100 * dist->median_rel, dist->p90_abs_m, dist->median_signed_m,
                               dist->frames, dist->metres_per_map_unit);
    } else {
      std::cout << "nearest-obstacle distance error      not measured: " << dist_note << "\n";
    }
  }
  return 0;
}
}  // namespace

void register_eval_obstacles(CLI::App& app, Action& action) {
  auto args = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("eval-obstacles", "Obstacle warnings of a run against a simulated flight's truth.csv");
  cmd->add_option("RUN_DIR", args->run, "output folder of 'aeroptam run' (warnings.jsonl)")->required();
  cmd->add_option("SIM_DIR", args->sim, "the simulated sequence folder (truth.csv)")->required();
  cmd->add_flag("--json", args->json, "print one JSON object");
  cmd->add_option("--ttc", args->options.ttc_threshold_s, "TTC threshold of a close approach, s")
      ->capture_default_str()
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            char* end = nullptr;
            const double v = std::strtod(text.c_str(), &end);
            const bool ok = end != text.c_str() && *end == '\0' && std::isfinite(v) && v >= 0.01 && v <= 3600.0;
            return ok ? std::string() : "expected seconds in [0.01, 3600], got '" + text + "'";
          },
          "SECONDS"));
  cmd->callback([args, &action] { action = [args] { return run_eval_obstacles(*args); }; });
}

}  // namespace aeroptam::app
