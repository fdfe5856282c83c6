// aeroptam eval-points RUN_OR_LEE_DIR SEQ_DIR: matches, point accuracy against the true geometry,
// obstacles found and timings of a PTAM run or an `aeroptam lee` output (eval/point_eval.hpp).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "aeroptam/eval/point_eval.hpp"
#include "commands.hpp"
#include "eval_json.hpp"

namespace aeroptam::app {
namespace {
struct EvalPointsArgs {
  std::string run;
  std::string seq;
  std::string reference;
  bool json = false;
  eval::PointEvalOptions options;
};

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json stats_json(const std::optional<eval::PointErrorStats>& s) {
  if (!s) return nullptr;
  return {{"count", s->stats.count}, {"median", num(s->stats.median)}, {"mean", num(s->stats.mean)},
          {"rmse", num(s->stats.rmse)},  {"p90", num(s->p90)},          {"max", num(s->stats.max)},
          {"within", s->within},         {"fraction_within", s->fraction_within}};
}

nlohmann::json to_json(const eval::PointEvalReport& r) {
  nlohmann::json times = nlohmann::json::array();
  for (const auto& t : r.times) times.push_back({{"stage", t.name}, {"median_ms", t.median}, {"p95_ms", t.p95}, {"mean_ms", t.mean}});
  nlohmann::json j = {{"method", eval::to_string(r.method)},
                      {"detector", r.detector},
                      {"reference", r.reference},
                      {"units", r.units},
                      {"units_with_result", r.units_with_result},
                      {"mean_attempted", r.mean_attempted},
                      {"mean_found", r.mean_found},
                      {"inlier_ratio", r.inlier_ratio},
                      {"times", times},
                      {"aligned", r.aligned},
                      {"alignment_note", r.alignment_note},
                      {"map_points_error_m", stats_json(r.map_points)},
                      {"map_points_error_obstacles_m", stats_json(r.map_points_obstacles)},
                      {"obstacle_nearest_error_m", stats_json(r.obstacle_nearest)},
                      {"obstacle_nearest_error_obstacles_m", stats_json(r.obstacle_nearest_obstacles)},
                      {"obstacle_centre_error_m", stats_json(r.obstacle_centre)},
                      {"map_points_error_local_m", stats_json(r.map_points_local)},
                      {"obstacle_nearest_error_local_m", stats_json(r.obstacle_nearest_local)},
                      {"obstacle_nearest_relative_error_local", stats_json(r.obstacle_nearest_local_relative)},
                      {"obstacle_nearest_relative_error", stats_json(r.obstacle_nearest_relative)},
                      {"local_skipped", r.local_skipped},
                      {"detections", r.detections},
                      {"detections_on_obstacle", r.detections_on_obstacle},
                      {"relevant", r.relevant},
                      {"relevant_names", r.relevant_names},
                      {"found", r.found},
                      {"warnings_note", r.warnings_note}};
  if (r.method == eval::EvaluatedMethod::kLee) {
    j["mops_inlier_ratio"] = r.mops_inlier_ratio;
    j["sift_inlier_ratio"] = r.sift_inlier_ratio;
    j["mean_mops_putative"] = r.mean_mops_putative;
    j["mean_sift_putative"] = r.mean_sift_putative;
    j["pairs_skipped_baseline"] = r.pairs_skipped_baseline;
    j["pairs_without_pose"] = r.pairs_without_pose;
  } else {
    j["found_local"] = r.found_local;
    j["detections_local"] = r.detections_local;
    j["detections_on_obstacle_local"] = r.detections_on_obstacle_local;
    j["alignment_scale"] = r.alignment_scale;
    j["ate_rmse_m"] = r.ate_rmse;
  }
  if (r.reference == "reference_map") j["reference_spacing_m"] = r.reference_spacing;
  for (const auto& [key, ow] : {std::pair{"oracle_warnings", &r.oracle_warnings}, std::pair{"own_warnings", &r.own_warnings}}) {
    if (!*ow) continue;
    j[key] = warning_scores_json(**ow);
  }
  return j;
}

std::string stats_text(const std::optional<eval::PointErrorStats>& s) {
  if (!s) return "-";
  if (s->stats.count == 0) return "no points";
  return fmt::format("{} points, median {:.3f} m, p90 {:.3f} m, {:.0f}% within {:.2f} m", s->stats.count, s->stats.median,
                     s->p90, 100 * s->fraction_within, s->within);
}

int run_eval_points(const EvalPointsArgs& a) {
  std::optional<std::filesystem::path> ref;
  if (!a.reference.empty()) ref = a.reference;
  auto r = eval::evaluate_points(a.run, a.seq, a.options, ref);
  if (!r) {
    std::fprintf(stderr, "aeroptam: error: %s\n", r.error().message.c_str());
    return 1;
  }
  if (a.json) {
    std::cout << to_json(*r).dump() << "\n";
    return 0;
  }
  const bool lee = r->method == eval::EvaluatedMethod::kLee;
  std::cout << fmt::format("method               {} ({})\n", eval::to_string(r->method), r->detector);
  if (lee) {
    std::cout << fmt::format("pairs                {} ({} with geometry)\n", r->units, r->units_with_result)
              << fmt::format("matches per pair     {:.1f} putative, {:.1f} triangulated (ratio {:.2f}; MOPS {:.2f}, SIFT {:.2f})\n",
                             r->mean_attempted, r->mean_found, r->inlier_ratio, r->mops_inlier_ratio, r->sift_inlier_ratio);
  } else {
    std::cout << fmt::format("frames               {} ({} with a pose)\n", r->units, r->units_with_result)
              << fmt::format("map points per frame {:.1f} attempted, {:.1f} found (ratio {:.2f})\n", r->mean_attempted,
                             r->mean_found, r->inlier_ratio);
  }
  for (const auto& t : r->times)
    std::cout << fmt::format("time {:<16}median {:.2f} ms  p95 {:.2f} ms  mean {:.2f} ms\n", t.name, t.median, t.p95, t.mean);
  std::cout << fmt::format("alignment            {}\n", r->aligned ? r->alignment_note : "none: " + r->alignment_note);
  std::cout << fmt::format("reference            {}\n", r->reference);
  if (!lee && r->aligned) std::cout << fmt::format("trajectory ATE       {:.4f} m (Sim(3) scale {:.4f})\n", r->ate_rmse, r->alignment_scale);
  if (r->reference == "reference_map")
    std::cout << fmt::format("reference spacing    median {:.4f} m between neighbouring reference points\n", r->reference_spacing);
  if (!lee) std::cout << fmt::format("map points error     {}\n", stats_text(r->map_points));
  if (!lee && r->map_points_local)
    std::cout << fmt::format("  local (Lee's aid)  {}\n", stats_text(r->map_points_local));
  std::cout << fmt::format("obstacle nearest pts {}\n", stats_text(r->obstacle_nearest));
  if (!lee && r->obstacle_nearest_local)
    std::cout << fmt::format("  local (Lee's aid)  {}\n", stats_text(r->obstacle_nearest_local));
  std::cout
            << fmt::format("obstacle centres     {}\n", stats_text(r->obstacle_centre));
  if (r->reference == "scene") {
    std::cout << fmt::format("detections           {} ({} on a true obstacle)\n", r->detections, r->detections_on_obstacle);
    std::string names;
    for (size_t i = 0; i < r->relevant.size(); ++i) {
      const bool f = std::find(r->found.begin(), r->found.end(), r->relevant[i]) != r->found.end();
      names += fmt::format("{}{}{}", names.empty() ? "" : ", ", r->relevant_names[i], f ? " (found)" : "");
    }
    std::cout << fmt::format("obstacles found      {} of {}: {}\n", r->found.size(), r->relevant.size(), names);
    if (!lee)
      std::cout << fmt::format("  local (Lee's aid)  {} of {} found; {} of {} detections on a true obstacle\n",
                               r->found_local.size(), r->relevant.size(), r->detections_on_obstacle_local, r->detections_local);
  }
  for (const auto& [label, ow] : {std::pair{"oracle warnings ", &r->oracle_warnings}, std::pair{"own warnings    ", &r->own_warnings}})
    if (*ow)
      std::cout << fmt::format("{}     recall {} / {}, median lead {:.2f} s, false frames {:.1f}%\n", label, (*ow)->warned,
                               (*ow)->approaches, (*ow)->median_lead_s, 100 * (*ow)->false_fraction);
  if (!r->warnings_note.empty() && lee) std::cout << fmt::format("warnings note        {}\n", r->warnings_note);
  return 0;
}
}  // namespace

void register_eval_points(CLI::App& app, Action& action) {
  auto args = std::make_shared<EvalPointsArgs>();
  auto* cmd = app.add_subcommand("eval-points",
                                 "Matches, point accuracy, obstacles found and timings of a run or an 'aeroptam lee' output");
  cmd->add_option("RUN_OR_LEE_DIR", args->run, "output folder of 'aeroptam run' or 'aeroptam lee'")->required();
  cmd->add_option("SEQ_DIR", args->seq, "the sequence folder (groundtruth.txt; obstacles.yaml, truth.csv when simulated)")
      ->required();
  cmd->add_option("--reference", args->reference,
                  "real clips: a PTAM run on the same clip whose mocap-aligned map is the reference geometry");
  cmd->add_flag("--json", args->json, "print one JSON object");
  auto& o = args->options;
  cmd->add_option("--margin", o.found_margin_m, "a true obstacle is found when a detected centre is inside its bounds grown by this, m")
      ->capture_default_str();
  cmd->add_option("--relevant-distance", o.relevant_distance_m,
                  "a true obstacle is relevant when it comes this close (and is in view), m")
      ->capture_default_str();
  cmd->add_option("--within", o.within_m, "report the fraction of points with an error up to this, m")->capture_default_str();
  cmd->add_option("--min-baseline", o.min_baseline_m, "Lee pairs with a shorter true baseline are skipped, m")
      ->capture_default_str();
  cmd->add_option("--max-dt", o.max_dt_s, "largest time difference for a ground-truth pose, s")->capture_default_str();
  cmd->add_option("--ttc", o.ttc_threshold_s, "TTC threshold of the warning rule and of a close approach, s")
      ->capture_default_str();
  cmd->add_option("--local-window", o.local_half_window_s,
                  "PTAM points mapped locally with the true pose: half window of the scale chord, s")
      ->capture_default_str();
  cmd->callback([args, &action] { action = [args] { return run_eval_points(*args); }; });
}

}  // namespace aeroptam::app
