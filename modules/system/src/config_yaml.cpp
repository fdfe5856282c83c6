#include "aeroptam/system/config_yaml.hpp"

#include <charconv>
#include <fstream>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "aeroptam/fast/policy.hpp"
#include "aeroptam/perception/json.hpp"

namespace aeroptam::system {
namespace {

// One description of every field, used both to read and to write (so the two cannot drift).
// A visitor gets (key, field&) for leaves and (key, lambda) for nested sections.
template <class V>
void visit_fields(V& v, image::FastConfig& c) {
  v("max_redetect_rounds", c.max_redetect_rounds);
  v("candidate_min_shi_tomasi", c.candidate_min_shi_tomasi);
  v("candidate_min_count", c.candidate_min_count);
  v("candidate_floor_shi_tomasi", c.candidate_floor_shi_tomasi);
  v("candidate_border", c.candidate_border);
  v("shi_tomasi_half_box", c.shi_tomasi_half_box);
  v("mask", c.mask);
}
template <class V>
void visit_fields(V& v, fast::AdaptiveFastConfig& c) {
  v("num_i", c.num_i);
  v("thresh_i", c.thresh_i);
  v("min_thresh_i", c.min_thresh_i);
  v("max_thresh_i", c.max_thresh_i);
  v("least_num", c.least_num);
  v.named("step_policy", c.step_policy, [](const std::string& t) { return fast::parse_step_policy(t); },
          [](fast::StepPolicy p) { return fast::to_string(p); });
  v("gamma", c.gamma);
  v("min_factor", c.min_factor);
  v("fixed_step", c.fixed_step);
  v("raise_factor", c.raise_factor);
  v("raise_step", c.raise_step);
  v("raise_every_frame", c.raise_every_frame);
  v("apply_every_frame", c.apply_every_frame);
  v("least_num_before_adapting", c.least_num_before_adapting);
  v("max_rounds", c.max_rounds);
}
template <class V>
void visit_fields(V& v, fast::EthzFastConfig& c) {
  v("max_patches_per_frame", c.max_patches_per_frame);
  v("adaptive_thrs_mult", c.adaptive_thrs_mult);
  v("thresh_i", c.thresh_i);
  v("min_thresh_i", c.min_thresh_i);
  v("max_thresh_i", c.max_thresh_i);
}
template <class V>
void visit_fields(V& v, fast::OrbGridConfig& c) {
  v("cell_size", c.cell_size);
  v("ini_th_fast", c.ini_th_fast);
  v("min_th_fast", c.min_th_fast);
  v("nonmax_suppression", c.nonmax_suppression);
}
template <class V>
void visit_fields(V& v, fast::FastPolicyConfig& c) {
  v.named("policy", c.policy, [](const std::string& t) { return fast::parse_fast_policy(t); },
          [](fast::FastPolicy p) { return fast::to_string(p); });
  v.section("fixed", [&](auto& sub) { sub("thresh_i", c.fixed.thresh_i); });
  v.section("adaptive", [&](auto& sub) { visit_fields(sub, c.adaptive); });
  v.section("ethz", [&](auto& sub) { visit_fields(sub, c.ethz); });
  v.section("orb_grid", [&](auto& sub) { visit_fields(sub, c.orb_grid); });
}
template <class V>
void visit_fields(V& v, image::PyramidConfig& c) {
  v("num_levels", c.num_levels);
  v("min_top_level_size", c.min_top_level_size);
}
template <class V>
void visit_fields(V& v, TwoViewConfig& c) {
  v("ransac_iterations", c.ransac_iterations);
  v("sigma_px", c.sigma_px);
  v("homography_ratio", c.homography_ratio);
  v("min_parallax_deg", c.min_parallax_deg);
  v("min_point_parallax_deg", c.min_point_parallax_deg);
  v("min_inliers", c.min_inliers);
  v("min_good_fraction", c.min_good_fraction);
  v("ambiguity_ratio", c.ambiguity_ratio);
}
template <class V>
void visit_fields(V& v, tracking::InitialiserConfig& c) {
  v("max_corners", c.max_corners);
  v("corner_quality", c.corner_quality);
  v("corner_min_distance", c.corner_min_distance);
  v("min_trails", c.min_trails);
  v("min_median_motion_px", c.min_median_motion_px);
  v("retry_motion_step_px", c.retry_motion_step_px);
  v("max_fb_error_px", c.max_fb_error_px);
  v("klt_window", c.klt_window);
  v("klt_levels", c.klt_levels);
  v("max_attempts_per_reference", c.max_attempts_per_reference);
  v("restart_surviving_fraction", c.restart_surviving_fraction);
  v("preferred_parallax_deg", c.preferred_parallax_deg);
  v("defer_min_surviving_fraction", c.defer_min_surviving_fraction);
  v("defer_max_s", c.defer_max_s);
  v("history_max_frames", c.history_max_frames);
  v.section("two_view", [&](auto& sub) { visit_fields(sub, c.two_view); });
}
template <class V>
void visit_fields(V& v, tracking::PoseUpdateConfig& c) {
  v("iterations", c.iterations);
  v("fix_sigma_after", c.fix_sigma_after);
  v("min_sigma2", c.min_sigma2);
  v("prior", c.prior);
  v("tukey_c", c.tukey_c);
  v("inlier_max_error", c.inlier_max_error);
}
template <class V>
void visit_fields(V& v, tracking::TrackerConfig& c) {
  v.section("pyramid", [&](auto& sub) { visit_fields(sub, c.pyramid); });
  v.section("fast", [&](auto& sub) { visit_fields(sub, c.fast); });
  v.section("corner_policy", [&](auto& sub) { visit_fields(sub, c.corner_policy); });
  v.section("initialiser", [&](auto& sub) { visit_fields(sub, c.initialiser); });
  v.section("pose", [&](auto& sub) { visit_fields(sub, c.pose); });
  v("rolling_shutter_readout_s", c.rolling_shutter_readout_s);
  v.named("rolling_shutter_estimate", c.rolling_shutter_estimate, [](const std::string& t) { return tracking::parse_readout_estimation(t); },
          [](tracking::TrackerConfig::ReadoutEstimation e) { return tracking::to_string(e); });
  v("rolling_shutter_prior_information", c.rolling_shutter_prior_information);
  v("dim_max_zmssd_per_energy", c.dim_max_zmssd_per_energy);
  v("velocity_decay", c.velocity_decay);
  v("rotation_estimator", c.rotation_estimator);
  v("rotation_iterations", c.rotation_iterations);
  v("coarse_speed_threshold", c.coarse_speed_threshold);
  v("coarse_min_points", c.coarse_min_points);
  v("coarse_max_points", c.coarse_max_points);
  v("coarse_radius_px", c.coarse_radius_px);
  v("coarse_min_correction_px", c.coarse_min_correction_px);
  v("fine_max_points", c.fine_max_points);
  v("fine_radius_px", c.fine_radius_px);
  v("fine_radius_after_coarse_px", c.fine_radius_after_coarse_px);
  v("max_zmssd", c.find.max_zmssd);
  v("subpixel", c.find.subpixel);
  v("keep_unrefined", c.find.keep_unrefined);
  v("drop_diverged", c.drop_diverged);
  v("max_zmssd_per_energy", c.find.max_zmssd_per_energy);
  v("energy_gate_min_fast_threshold", c.energy_gate_min_fast_threshold);
  v("subpixel_iterations", c.find.subpix.max_iterations);
  v("subpixel_max_shift_px", c.find.subpix.max_shift_px);
  v("good_ratio", c.good_ratio);
  v("lost_ratio", c.lost_ratio);
  v("min_coarse_attempted", c.min_coarse_attempted);
  v("retry_without_coarse", c.retry_without_coarse);
  v("coarse_compare_prediction", c.coarse_compare_prediction);
  v("coarse_compare_max_interval_s", c.coarse_compare_max_interval_s);
  v("template_refresh_limit", c.template_refresh_limit);
  v("consistent_min_inliers", c.consistent_min_inliers);
  v("consistent_min_fraction", c.consistent_min_fraction);
  v("coarse_min_previous_ratio", c.coarse_min_previous_ratio);
  v("coarse_blind_max_speed", c.coarse_blind_max_speed);
  v("weak_candidates_below_measurements", c.weak_candidates_below_measurements);
  v("lost_after_bad_frames", c.lost_after_bad_frames);
  v("new_map_after_lost_s", c.new_map_after_lost_s);
  v("min_inliers", c.min_inliers);
  v("good_min_inliers", c.good_min_inliers);
  v("keyframe_min_frames", c.keyframe_min_frames);
  v("keyframe_distance_ratio", c.keyframe_distance_ratio);
  v("keyframe_low_overlap_ratio", c.keyframe_low_overlap_ratio);
  v("keyframe_turn_deg", c.keyframe_turn_deg);
  v("keyframe_min_inliers_dodgy", c.keyframe_min_inliers_dodgy);
  v("keyframe_measurement_max_error", c.keyframe_measurement_max_error);
  v("initial_velocity_frames", c.initial_velocity_frames);
  v("initial_velocity_first", c.initial_velocity_first);
  v("seed", c.seed);
}
template <class V>
void visit_fields(V& v, mapping::MapperConfig& c) {
  v("initial_baseline", c.initial_baseline);
  v("min_initial_points", c.min_initial_points);
  v("max_queue", c.max_queue);
  v("local_ba_neighbours", c.local_ba_neighbours);
  v("local_ba_iterations", c.local_ba_iterations);
  v("global_ba_iterations", c.global_ba_iterations);
  v("global_ba_every", c.global_ba_every);
  v("epipolar_max_distance_px", c.epipolar_max_distance_px);
  v("epipolar_depth_sigmas", c.epipolar_depth_sigmas);
  v("min_depth_ratio", c.min_depth_ratio);
  v("max_depth_ratio", c.max_depth_ratio);
  v("candidate_thinning_px", c.candidate_thinning_px);
  v("epipolar_max_zmssd", c.epipolar_max_zmssd);
  v("min_parallax_deg", c.min_parallax_deg);
  v("point_depth_sigma_px", c.point_depth_sigma_px);
  v("uncertain_min_parallax_deg", c.uncertain_min_parallax_deg);
  v("refind_radius_px", c.refind_radius_px);
  v("ba_outlier_sigma", c.ba_outlier_sigma);
  v("max_outliers", c.max_outliers);
}
template <class V>
void visit_fields(V& v, relocalisation::RelocaliserConfig& c) {
  v("max_candidates", c.max_candidates);
  v("align_iterations", c.align_iterations);
  v("max_score_ratio", c.max_score_ratio);
}
template <class V>
void visit_fields(V& v, SystemConfig& c) {
  v("deterministic", c.deterministic);
  v("pace_to_mapper", c.pace_to_mapper);
  v("perception_enabled", c.perception_enabled);
  v("junction_corner_rotation", c.junction_corner_rotation);
  v.section("tracker", [&](auto& sub) { visit_fields(sub, c.tracker); });
  v.section("mapper", [&](auto& sub) { visit_fields(sub, c.mapper); });
  v.section("relocaliser", [&](auto& sub) { visit_fields(sub, c.relocaliser); });
  v.perception("perception", c.perception);
}

// YAML scalars carry no type: true/false are booleans, whole numbers integers, other numbers
// doubles, the rest strings (the JSON reader then checks each field's type).
nlohmann::json yaml_to_json(const YAML::Node& n) {
  if (n.IsMap()) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& kv : n) j[kv.first.as<std::string>()] = yaml_to_json(kv.second);
    return j;
  }
  if (n.IsSequence()) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& v : n) j.push_back(yaml_to_json(v));
    return j;
  }
  if (!n.IsScalar()) return nullptr;
  const std::string text = n.Scalar();
  if (text == "true") return true;
  if (text == "false") return false;
  if (n.Tag() != "!") {  // unquoted: may be a number
    long long i = 0;
    auto [pi, ei] = std::from_chars(text.data(), text.data() + text.size(), i);
    if (ei == std::errc() && pi == text.data() + text.size()) return i;
    double d = 0;
    auto [pd, ed] = std::from_chars(text.data(), text.data() + text.size(), d);
    if (ed == std::errc() && pd == text.data() + text.size()) return d;
  }
  return text;
}

// ---------------------------------------------------------------------------------- reader
struct Reader {
  const YAML::Node node;
  std::string file;
  std::string prefix;
  std::optional<Error> error;
  std::set<std::string> known;

  std::string where(const YAML::Node& n, const std::string& key) const {
    const auto m = n.Mark();
    return m.line >= 0 ? fmt::format("{}: {}{}", m.line + 1, prefix, key) : prefix + key;
  }
  template <class T>
  void operator()(const std::string& key, T& field) {
    known.insert(key);
    if (error || !node[key]) return;
    const YAML::Node n = node[key];
    try {
      field = n.as<T>();
    } catch (const YAML::Exception&) {
      error = make_error(file, where(n, key), fmt::format("expected {}", type_name<T>()));
    }
  }
  template <class T, class Parse, class Print>
  void named(const std::string& key, T& field, Parse&& parse, Print&&) {
    std::string text;
    (*this)(key, text);
    if (error || !node[key]) return;
    auto r = parse(text);
    if (!r) {
      error = make_error(file, where(node[key], key), r.error().message);
      return;
    }
    field = *r;
  }
  template <class F>
  void section(const std::string& key, F&& f) {
    known.insert(key);
    if (error || !node[key]) return;
    const YAML::Node n = node[key];
    if (!n.IsMap()) {
      error = make_error(file, where(n, key), "expected a mapping of settings");
      return;
    }
    Reader sub{n, file, prefix + key + ".", std::nullopt, {}};
    f(sub);
    sub.check_unknown();
    if (sub.error) error = sub.error;
  }
  // The perception section goes through perception's own JSON mapping (one list of field names).
  void perception(const std::string& key, perception::PerceptionConfig& field) {
    known.insert(key);
    if (error || !node[key]) return;
    const YAML::Node n = node[key];
    if (!n.IsMap()) {
      error = make_error(file, where(n, key), "expected a mapping of settings");
      return;
    }
    auto r = perception::perception_config_from_json(yaml_to_json(n), file);
    if (!r) {
      error = r.error();
      return;
    }
    field = *r;
  }
  void check_unknown() {
    if (error) return;
    for (const auto& kv : node) {
      const auto key = kv.first.as<std::string>();
      if (!known.count(key)) {
        error = make_error(file, where(kv.first, key), "unknown setting");
        return;
      }
    }
  }
  template <class T>
  static const char* type_name() {
    if constexpr (std::is_same_v<T, std::array<int, 4>>) return "a list of 4 integers (levels 0..3)";
    else if constexpr (std::is_same_v<T, std::vector<std::array<int, 4>>>)
      return "a list of rectangles [x0, y0, x1, y1] (level-0 pixels)";
    else if constexpr (std::is_same_v<T, std::string>) return "a name";
    else if constexpr (std::is_same_v<T, bool>) return "true or false";
    else if constexpr (std::is_integral_v<T>) return "an integer";
    else return "a number";
  }
};

// ---------------------------------------------------------------------------------- writer
struct Writer {
  YAML::Emitter& out;
  template <class T>
  void operator()(const std::string& key, T& field) {
    if constexpr (std::is_same_v<T, std::array<int, 4>>) {
      out << YAML::Key << key << YAML::Value;
      flow_ints(field);
    } else if constexpr (std::is_same_v<T, std::vector<std::array<int, 4>>>) {
      out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
      for (const auto& r : field) flow_ints(r);
      out << YAML::EndSeq;
    } else {
      out << YAML::Key << key << YAML::Value << field;
    }
  }
  template <class T, class Parse, class Print>
  void named(const std::string& key, T& field, Parse&&, Print&& print) {
    out << YAML::Key << key << YAML::Value << print(field);
  }
  // [a, b, c, d] on one line (yaml-cpp has no emitter for std::array).
  void flow_ints(const std::array<int, 4>& r) {
    out << YAML::Flow << YAML::BeginSeq;
    for (int x : r) out << x;
    out << YAML::EndSeq;
  }
  template <class F>
  void section(const std::string& key, F&& f) {
    out << YAML::Key << key << YAML::Value << YAML::BeginMap;
    f(*this);
    out << YAML::EndMap;
  }
  void perception(const std::string& key, perception::PerceptionConfig& field) {
    out << YAML::Key << key << YAML::Value;
    emit_json(perception::to_json(field));
  }
  void emit_json(const nlohmann::json& j) {
    if (j.is_object()) {
      out << YAML::BeginMap;
      for (const auto& [k, v] : j.items()) {
        out << YAML::Key << k << YAML::Value;
        emit_json(v);
      }
      out << YAML::EndMap;
    } else if (j.is_array()) {
      out << YAML::Flow << YAML::BeginSeq;
      for (const auto& v : j) emit_json(v);
      out << YAML::EndSeq;
    } else if (j.is_boolean()) {
      out << j.get<bool>();
    } else if (j.is_number_integer()) {
      out << j.get<long long>();
    } else if (j.is_number()) {
      out << j.get<double>();
    } else if (j.is_string()) {
      out << j.get<std::string>();
    } else {
      out << YAML::Null;
    }
  }
};

}  // namespace

Result<SystemConfig> parse_system_config(const std::string& yaml, const std::string& name, const SystemConfig& base) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::ParserException& e) {
    return make_error(name, std::to_string(e.mark.line + 1), "not valid YAML: " + e.msg);
  }
  SystemConfig c = base;
  if (root.IsNull()) return c;
  if (!root.IsMap()) return make_error(name, "", "expected a mapping of settings at the top level");
  Reader r{root, name, "", std::nullopt, {}};
  visit_fields(r, c);
  r.check_unknown();
  if (r.error) return *r.error;
  if (auto s = c.validate(); !s) return make_error(name, "", s.error().message);
  return c;
}

Result<SystemConfig> load_system_config(const std::filesystem::path& path, const SystemConfig& base) {
  std::ifstream f(path);
  if (!f) return make_error(path.string(), "", "cannot open the configuration file");
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_system_config(ss.str(), path.string(), base);
}

std::string dump_system_config(const SystemConfig& config) {
  SystemConfig c = config;
  YAML::Emitter out;
  out.SetDoublePrecision(10);
  out << YAML::BeginMap;
  Writer w{out};
  visit_fields(w, c);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace aeroptam::system
