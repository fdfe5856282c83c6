#pragma once
// JSON of evaluation results shared by the eval-* commands.
#include <nlohmann/json.hpp>

#include "aeroptam/eval/obstacle_eval.hpp"

namespace aeroptam::app {

/// The warning scores of `aeroptam eval-obstacles --json` (also eval-points' oracle/own warnings).
inline nlohmann::json warning_scores_json(const eval::ObstacleEvalResult& r) {
  return {{"approaches", r.approaches},       {"warned", r.warned},
          {"recall", r.recall},               {"lead_times_s", r.lead_times},
          {"median_lead_s", r.median_lead_s}, {"min_lead_s", r.min_lead_s},
          {"frames", r.frames},               {"false_frames", r.false_frames},
          {"false_fraction", r.false_fraction}, {"warnings", r.warnings}};
}

}  // namespace aeroptam::app
