#pragma once
// JSON for the perception outputs and config.
//
// Responsible for: one obstacles.jsonl line per frame, one warnings.jsonl line per start/end
// event, and the PerceptionConfig <-> JSON mapping (the YAML config loader converts its
// "perception:" node to JSON and calls perception_config_from_json, so field names match).
// Not responsible for: writing files (io::JsonlWriter does, flushed per line).
//
// Units in the files: lengths in map units end in "_mu", metres in "_m" (null when the scale is
// unknown), speeds "_mu_s", times "_s", angles "_deg". Non-finite numbers (an infinite TTC, a
// field an image detector cannot measure) are written as null.
//
// obstacles.jsonl line: {"t","frame","detector","map_points","perception_ms","camera_w_mu":[3],"up_w":[3],
//   "up_source","velocity_w_mu_s":[3],"horizontal_speed_mu_s","horizontal_speed_m_s",
//   "warning_thresh_mu","metres_per_map_unit","active_warnings":[ids],
//   "obstacles":[{"id","points","centre_w_mu":[3],"box_min_w_mu":[3],"box_max_w_mu":[3],
//   "nearest_w_mu":[3],"centre_b_mu":[3],"distance_centre_mu","distance_nearest_mu",
//   "distance_centre_m","distance_nearest_m","azimuth_deg","elevation_deg",
//   "closing_speed_mu_s","ttc_s","in_corridor","warning"}]}
// warnings.jsonl line: {"event":"start"|"end","obstacle_id","t","frame","t_start","frame_start",
//   "duration_s" (end only),"reason","distance_mu","distance_centre_mu","distance_nearest_mu",
//   "distance_centre_m","distance_nearest_m","min_distance_mu" (end only),"ttc_s",
//   "lead_time_s","horizontal_speed_mu_s","warning_thresh_mu","metres_per_map_unit"}
#include <nlohmann/json.hpp>
#include <string>

#include "aeroptam/core/result.hpp"
#include "aeroptam/perception/perception.hpp"

namespace aeroptam::perception {

nlohmann::json obstacles_line(const PerceptionFrame& frame);
nlohmann::json warning_line(const WarningEvent& event);

nlohmann::json to_json(const PerceptionConfig& config);
/// Missing keys keep their defaults; an unknown key, a wrong type or a value that fails
/// validate() is an Error "<file>:perception.<path>: <what was expected>".
Result<PerceptionConfig> perception_config_from_json(const nlohmann::json& j, const std::string& file = "");

const char* to_string(VerticalSource source);

}  // namespace aeroptam::perception
