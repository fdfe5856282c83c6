#include "aeroptam/perception/json.hpp"

#include <cmath>
#include <optional>
#include <set>
#include <utility>
#include <vector>

namespace aeroptam::perception {
namespace {

using nlohmann::json;
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

json num(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }
json vec(const Vec3& v) {
  if (!v.allFinite()) return nullptr;
  return json::array({v.x(), v.y(), v.z()});
}
json metres(double mu, const std::optional<double>& scale) { return scale ? num(mu * *scale) : json(nullptr); }

// Reads one JSON object into a config struct, remembering the first error.
class Reader {
 public:
  Reader(const json* j, std::string path, const std::string& file, std::optional<Error>& err)
      : j_(j), path_(std::move(path)), file_(file), err_(err) {
    if (j_ && !j_->is_object()) fail("", "expected an object");
  }

  template <class T>
  void get(const char* key, T& out) {
    const json* v = find(key);
    if (!v) return;
    if constexpr (std::is_same_v<T, bool>) {
      if (!v->is_boolean()) return fail(key, "expected true or false");
      out = v->get<bool>();
    } else if constexpr (std::is_integral_v<T>) {
      if (!v->is_number_integer()) return fail(key, "expected an integer");
      out = v->get<T>();
    } else {
      if (!v->is_number()) return fail(key, "expected a number");
      out = v->get<T>();
    }
  }
  void get_vec3(const char* key, Vec3& out) {
    const json* v = find(key);
    if (!v) return;
    if (!v->is_array() || v->size() != 3 || !(*v)[0].is_number() || !(*v)[1].is_number() || !(*v)[2].is_number())
      return fail(key, "expected an array of 3 numbers");
    out = Vec3((*v)[0].get<double>(), (*v)[1].get<double>(), (*v)[2].get<double>());
  }
  template <class E>
  void get_enum(const char* key, E& out, const std::vector<std::pair<const char*, E>>& names) {
    const json* v = find(key);
    if (!v) return;
    std::string allowed;
    for (const auto& [n, e] : names) {
      allowed += (allowed.empty() ? "" : ", ") + std::string("\"") + n + "\"";
      if (v->is_string() && v->get<std::string>() == n) {
        out = e;
        return;
      }
    }
    fail(key, "expected one of " + allowed);
  }
  Reader child(const char* key) {
    known_.insert(key);
    const json* c = (j_ && j_->is_object() && j_->contains(key)) ? &(*j_)[key] : nullptr;
    return Reader(c, path_ + "." + key, file_, err_);
  }
  void finish() {
    if (!j_ || !j_->is_object()) return;
    for (const auto& [k, v] : j_->items())
      if (!known_.count(k)) fail(k.c_str(), "unknown key");
  }

 private:
  const json* find(const char* key) {
    known_.insert(key);
    if (!j_ || !j_->is_object() || !j_->contains(key)) return nullptr;
    return &(*j_)[key];
  }
  void fail(const char* key, const std::string& what) {
    if (!err_) err_ = make_error(file_, path_ + (*key ? std::string(".") + key : std::string()), what);
  }
  const json* j_;
  std::string path_;
  const std::string& file_;
  std::optional<Error>& err_;
  std::set<std::string> known_;
};

const std::vector<std::pair<const char*, DetectorKind>> kDetectorNames = {{"kmeans", DetectorKind::kKMeans},
                                                                          {"euclidean", DetectorKind::kEuclidean}};
const std::vector<std::pair<const char*, KChoice>> kKChoiceNames = {{"points_per_cluster", KChoice::kPointsPerCluster},
                                                                    {"fixed", KChoice::kFixed}};
const std::vector<std::pair<const char*, KMeansInit>> kInitNames = {{"kmeans++", KMeansInit::kPlusPlus},
                                                                    {"random", KMeansInit::kRandom}};
const std::vector<std::pair<const char*, VerticalSource>> kVerticalNames = {
    {"first_camera", VerticalSource::kFirstCamera},
    {"given", VerticalSource::kGiven},
    {"dominant_plane", VerticalSource::kDominantPlane},
    {"input", VerticalSource::kInput}};
const std::vector<std::pair<const char*, DistanceMode>> kDistanceNames = {{"centre", DistanceMode::kCentre},
                                                                          {"nearest", DistanceMode::kNearest}};

template <class E>
const char* name_of(E e, const std::vector<std::pair<const char*, E>>& names) {
  for (const auto& [n, v] : names)
    if (v == e) return n;
  return "?";
}

}  // namespace

const char* to_string(VerticalSource source) { return name_of(source, kVerticalNames); }

json obstacles_line(const PerceptionFrame& f) {
  const auto& s = f.metres_per_map_unit;
  json obstacles = json::array();
  for (const Obstacle& o : f.obstacles) {
    obstacles.push_back({{"id", o.id},
                         {"points", o.point_count},
                         {"centre_w_mu", vec(o.centre_w)},
                         {"box_min_w_mu", vec(o.box_min_w)},
                         {"box_max_w_mu", vec(o.box_max_w)},
                         {"nearest_w_mu", vec(o.nearest_w)},
                         {"centre_b_mu", vec(o.centre_b)},
                         {"distance_centre_mu", num(o.distance_centre)},
                         {"distance_nearest_mu", num(o.distance_nearest)},
                         {"distance_centre_m", metres(o.distance_centre, s)},
                         {"distance_nearest_m", metres(o.distance_nearest, s)},
                         {"azimuth_deg", num(o.azimuth * kRadToDeg)},
                         {"elevation_deg", num(o.elevation * kRadToDeg)},
                         {"closing_speed_mu_s", num(o.closing_speed)},
                         {"ttc_s", num(o.ttc)},
                         {"in_corridor", o.in_corridor},
                         {"warning", o.warning}});
  }
  return {{"t", f.t},
          {"frame", f.frame_index},
          {"detector", f.detector},
          {"map_points", f.map_points},
          {"perception_ms", f.process_ms},
          {"camera_w_mu", vec(f.camera_w)},
          {"up_w", vec(f.up_w)},
          {"up_source", to_string(f.up_source)},
          {"velocity_w_mu_s", vec(f.velocity_w)},
          {"horizontal_speed_mu_s", num(f.horizontal_speed)},
          {"horizontal_speed_m_s", metres(f.horizontal_speed, s)},
          {"warning_thresh_mu", num(f.warning_thresh)},
          {"metres_per_map_unit", s ? num(*s) : json(nullptr)},
          {"active_warnings", f.active_warnings},
          {"obstacles", std::move(obstacles)}};
}

json warning_line(const WarningEvent& e) {
  std::optional<double> s;
  if (e.metres_per_map_unit > 0.0) s = e.metres_per_map_unit;
  const bool end = e.kind == WarningEvent::Kind::kEnd;
  json j = {{"event", end ? "end" : "start"},
            {"obstacle_id", e.obstacle_id},
            {"t", e.t},
            {"frame", e.frame},
            {"t_start", e.t_start},
            {"frame_start", e.frame_start},
            {"reason", e.reason},
            {"distance_mu", num(e.distance)},
            {"distance_centre_mu", num(e.distance_centre)},
            {"distance_nearest_mu", num(e.distance_nearest)},
            {"distance_centre_m", metres(e.distance_centre, s)},
            {"distance_nearest_m", metres(e.distance_nearest, s)},
            {"ttc_s", num(e.ttc)},
            {"lead_time_s", num(e.lead_time)},
            {"horizontal_speed_mu_s", num(e.speed)},
            {"warning_thresh_mu", num(e.warning_thresh)},
            {"metres_per_map_unit", s ? num(*s) : json(nullptr)}};
  if (end) {
    j["duration_s"] = e.t - e.t_start;
    j["min_distance_mu"] = num(e.min_distance);
  }
  return j;
}

json to_json(const PerceptionConfig& c) {
  const auto& km = c.detector.kmeans;
  const auto& eu = c.detector.euclidean;
  const auto& v = c.vertical;
  const auto& w = c.warning;
  return {{"detector",
           {{"kind", name_of(c.detector.kind, kDetectorNames)},
            {"kmeans",
             {{"clu_thresh", km.clu_thresh},
              {"k_choice", name_of(km.k_choice, kKChoiceNames)},
              {"points_per_cluster", km.points_per_cluster},
              {"k_min", km.k_min},
              {"k_max", km.k_max},
              {"k_fixed", km.k_fixed},
              {"k_dead_band", km.k_dead_band},
              {"init", name_of(km.kmeans.init, kInitNames)},
              {"seed", km.kmeans.seed},
              {"max_iterations", km.kmeans.max_iterations},
              {"tolerance", km.kmeans.tolerance},
              {"warm_start", km.warm_start},
              {"warm_max_iterations", km.warm_max_iterations},
              {"noise",
               {{"enabled", km.noise.enabled},
                {"min_neighbours", km.noise.min_neighbours},
                {"radius", km.noise.radius},
                {"radius_factor", km.noise.radius_factor},
                {"rebuild_fraction", km.noise.rebuild_fraction},
                {"full_pass_chunk", km.noise.full_pass_chunk}}}}},
            {"euclidean",
             {{"clu_thresh", eu.clu_thresh},
              {"max_cluster_size", eu.max_cluster_size},
              {"tolerance", eu.tolerance},
              {"tolerance_factor", eu.tolerance_factor}}}}},
          {"tracker", {{"gate_factor", c.tracker.gate_factor}, {"max_missed_frames", c.tracker.max_missed_frames}}},
          {"vertical",
           {{"source", name_of(v.source, kVerticalNames)},
            {"up_in_first_camera", vec(v.up_in_first_camera)},
            {"up_w", vec(v.up_w)},
            {"plane_max_tilt_deg", v.plane_max_tilt_deg},
            {"plane_min_inlier_fraction", v.plane_min_inlier_fraction},
            {"plane_inlier_factor", v.plane_inlier_factor},
            {"plane_ransac_iterations", v.plane_ransac_iterations},
            {"plane_seed", v.plane_seed}}},
          {"speed", {{"window_s", c.speed.window_s}, {"max_gap_s", c.speed.max_gap_s}}},
          {"warning",
           {{"warning_factor_s", w.warning_factor_s},
            {"hysteresis_s", w.hysteresis_s},
            {"start_frames", w.start_frames},
            {"clear_frames", w.clear_frames},
            {"distance", name_of(w.distance, kDistanceNames)},
            {"corridor", w.corridor},
            {"corridor_half_angle_deg", w.corridor_half_angle_deg},
            {"corridor_half_angle_vertical_deg", w.corridor_half_angle_vertical_deg},
            {"path_half_width_s", w.path_half_width_s},
            {"path_half_angle_deg", w.path_half_angle_deg},
            {"path_min_points", w.path_min_points},
            {"require_closing", w.require_closing},
            {"tracking_lost_timeout_s", w.tracking_lost_timeout_s}}},
          {"scale",
           {{"metres_per_map_unit", c.scale.metres_per_map_unit},
            {"from_external_speed", c.scale.from_external_speed},
            {"from_external_height", c.scale.from_external_height},
            {"min_travel_m", c.scale.min_travel_m}}},
          {"body", {{"forward_in_camera", vec(c.body.forward_in_camera)}}}};
}

Result<PerceptionConfig> perception_config_from_json(const json& j, const std::string& file) {
  PerceptionConfig c;
  std::optional<Error> err;
  Reader root(&j, "perception", file, err);
  {
    Reader d = root.child("detector");
    d.get_enum("kind", c.detector.kind, kDetectorNames);
    {
      auto& km = c.detector.kmeans;
      Reader r = d.child("kmeans");
      r.get("clu_thresh", km.clu_thresh);
      r.get_enum("k_choice", km.k_choice, kKChoiceNames);
      r.get("points_per_cluster", km.points_per_cluster);
      r.get("k_min", km.k_min);
      r.get("k_max", km.k_max);
      r.get("k_fixed", km.k_fixed);
      r.get("k_dead_band", km.k_dead_band);
      r.get_enum("init", km.kmeans.init, kInitNames);
      r.get("seed", km.kmeans.seed);
      r.get("max_iterations", km.kmeans.max_iterations);
      r.get("tolerance", km.kmeans.tolerance);
      r.get("warm_start", km.warm_start);
      r.get("warm_max_iterations", km.warm_max_iterations);
      Reader n = r.child("noise");
      n.get("enabled", km.noise.enabled);
      n.get("min_neighbours", km.noise.min_neighbours);
      n.get("radius", km.noise.radius);
      n.get("radius_factor", km.noise.radius_factor);
      n.get("rebuild_fraction", km.noise.rebuild_fraction);
      n.get("full_pass_chunk", km.noise.full_pass_chunk);
      n.finish();
      r.finish();
    }
    {
      auto& eu = c.detector.euclidean;
      Reader r = d.child("euclidean");
      r.get("clu_thresh", eu.clu_thresh);
      r.get("max_cluster_size", eu.max_cluster_size);
      r.get("tolerance", eu.tolerance);
      r.get("tolerance_factor", eu.tolerance_factor);
      r.finish();
    }
    d.finish();
  }
  {
    Reader r = root.child("tracker");
    r.get("gate_factor", c.tracker.gate_factor);
    r.get("max_missed_frames", c.tracker.max_missed_frames);
    r.finish();
  }
  {
    auto& v = c.vertical;
    Reader r = root.child("vertical");
    r.get_enum("source", v.source, kVerticalNames);
    r.get_vec3("up_in_first_camera", v.up_in_first_camera);
    r.get_vec3("up_w", v.up_w);
    r.get("plane_max_tilt_deg", v.plane_max_tilt_deg);
    r.get("plane_min_inlier_fraction", v.plane_min_inlier_fraction);
    r.get("plane_inlier_factor", v.plane_inlier_factor);
    r.get("plane_ransac_iterations", v.plane_ransac_iterations);
    r.get("plane_seed", v.plane_seed);
    r.finish();
  }
  {
    Reader r = root.child("speed");
    r.get("window_s", c.speed.window_s);
    r.get("max_gap_s", c.speed.max_gap_s);
    r.finish();
  }
  {
    auto& w = c.warning;
    Reader r = root.child("warning");
    r.get("warning_factor_s", w.warning_factor_s);
    r.get("hysteresis_s", w.hysteresis_s);
    r.get("start_frames", w.start_frames);
    r.get("clear_frames", w.clear_frames);
    r.get_enum("distance", w.distance, kDistanceNames);
    r.get("corridor", w.corridor);
    r.get("corridor_half_angle_deg", w.corridor_half_angle_deg);
    r.get("corridor_half_angle_vertical_deg", w.corridor_half_angle_vertical_deg);
    r.get("path_half_width_s", w.path_half_width_s);
    r.get("path_half_angle_deg", w.path_half_angle_deg);
    r.get("path_min_points", w.path_min_points);
    r.get("require_closing", w.require_closing);
    r.get("tracking_lost_timeout_s", w.tracking_lost_timeout_s);
    r.finish();
  }
  {
    Reader r = root.child("scale");
    r.get("metres_per_map_unit", c.scale.metres_per_map_unit);
    r.get("from_external_speed", c.scale.from_external_speed);
    r.get("from_external_height", c.scale.from_external_height);
    r.get("min_travel_m", c.scale.min_travel_m);
    r.finish();
  }
  {
    Reader r = root.child("body");
    r.get_vec3("forward_in_camera", c.body.forward_in_camera);
    r.finish();
  }
  root.finish();
  if (err) return *err;
  if (Status s = c.validate(); !s) return make_error(file, "", s.error().message);
  return c;
}

}  // namespace aeroptam::perception
