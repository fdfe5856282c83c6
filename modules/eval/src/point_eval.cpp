#include "aeroptam/eval/point_eval.hpp"

#include "aeroptam/eval/trajectory_eval.hpp"
#include "jsonl.hpp"
#include "text.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
// yaml-cpp reaches this library through aeroptam_io (its PRIVATE dependency, carried by the static
// library); see the note to the lead about listing it in modules/eval/CMakeLists.txt.
#include <yaml-cpp/yaml.h>

#include "aeroptam/io/calibration.hpp"
#include "aeroptam/io/sinks.hpp"

namespace aeroptam::eval {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// ---------------------------------------------------------------------------------- geometry


StageTime stage_time(const std::string& name, const std::vector<double>& v) {
  StageTime s;
  s.name = name;
  if (v.empty()) return s;
  s.median = percentile(v, 0.5);
  s.p95 = percentile(v, 0.95);
  double sum = 0.0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  return s;
}

// ---------------------------------------------------------------------------------- files
Result<Vec3> yaml_vec3(const YAML::Node& n, const std::string& file, const std::string& where) {
  if (!n || !n.IsSequence() || n.size() != 3) return make_error(file, where, "expected [x, y, z]");
  try {
    return Vec3(n[0].as<double>(), n[1].as<double>(), n[2].as<double>());
  } catch (const YAML::Exception&) {
    return make_error(file, where, "expected three numbers");
  }
}

/// RFC 4180 split of one CSV line ("" inside quotes is a quote).

/// A CSV file read by column name.
struct CsvTable {
  std::map<std::string, size_t> col;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> lines;
};

Result<CsvTable> read_csv(const std::filesystem::path& path, const std::vector<std::string>& required,
                          const std::string& what) {
  std::ifstream f(path);
  if (!f) return make_error(path.string(), "", "cannot open (expected " + what + ")");
  CsvTable t;
  std::string line;
  if (!std::getline(f, line)) return make_error(path.string(), "1", "empty file, expected a header line");
  t.header = detail::split_csv_line(line);
  for (size_t i = 0; i < t.header.size(); ++i) t.col[t.header[i]] = i;
  for (const auto& need : required)
    if (!t.col.count(need)) return make_error(path.string(), "1", "expected a column '" + need + "'");
  int lineno = 1;
  while (std::getline(f, line)) {
    ++lineno;
    if (line.empty() || line == "\r") continue;
    auto cells = detail::split_csv_line(line);
    if (cells.size() != t.header.size())
      return make_error(path.string(), std::to_string(lineno),
                        fmt::format("expected {} cells, got {}", t.header.size(), cells.size()));
    t.rows.push_back(std::move(cells));
    t.lines.push_back(lineno);
  }
  return t;
}

Vec3 json_vec3(const nlohmann::json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != 3) return Vec3::Constant(kNaN);
  Vec3 v;
  for (int i = 0; i < 3; ++i) v[i] = j[key][static_cast<size_t>(i)].is_number() ? j[key][static_cast<size_t>(i)].get<double>() : kNaN;
  return v;
}
double json_num(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : kNaN;
}

std::vector<Vec3> transform_points(const Sim3& S, const std::vector<Vec3>& pts) {
  std::vector<Vec3> out;
  out.reserve(pts.size());
  for (const Vec3& p : pts) out.push_back(S * p);
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------------- scene
Result<std::vector<SceneObject>> load_scene_objects(const std::filesystem::path& yaml) {
  const std::string file = yaml.string();
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::BadFile&) {
    return make_error(file, "", "cannot open (expected the simulator's obstacles.yaml)");
  } catch (const YAML::Exception& e) {
    return make_error(file, std::to_string(e.mark.line + 1), "not valid YAML: " + e.msg);
  }
  const YAML::Node objs = root["objects"];
  if (!objs || !objs.IsSequence()) return make_error(file, "objects", "expected a list of objects");
  std::vector<SceneObject> out;
  for (size_t i = 0; i < objs.size(); ++i) {
    const YAML::Node o = objs[i];
    const std::string where = fmt::format("objects[{}]", i);
    SceneObject so;
    try {
      so.id = o["id"] ? o["id"].as<int>() : static_cast<int>(i);
      so.name = o["name"] ? o["name"].as<std::string>() : "";
      so.type = o["type"] ? o["type"].as<std::string>() : "";
      so.obstacle = o["obstacle"] ? o["obstacle"].as<bool>() : true;
    } catch (const YAML::Exception&) {
      return make_error(file, where, "expected id (integer), name, type (text) and obstacle (true/false)");
    }
    auto bmin = yaml_vec3(o["bounds"] ? o["bounds"]["min"] : YAML::Node(), file, where + ".bounds.min");
    if (!bmin) return bmin.error();
    auto bmax = yaml_vec3(o["bounds"] ? o["bounds"]["max"] : YAML::Node(), file, where + ".bounds.max");
    if (!bmax) return bmax.error();
    so.bounds_min = *bmin;
    so.bounds_max = *bmax;
    const YAML::Node parts = o["parts"];
    if (!parts || !parts.IsSequence() || parts.size() == 0)
      return make_error(file, where + ".parts", "expected a non-empty list of box / cylinder parts");
    for (size_t k = 0; k < parts.size(); ++k) {
      const std::string pw = fmt::format("{}.parts[{}]", where, k);
      const YAML::Node p = parts[k];
      try {
        if (p["box"]) {
          SceneBox b;
          auto c = yaml_vec3(p["box"]["centre"], file, pw + ".box.centre");
          if (!c) return c.error();
          auto s = yaml_vec3(p["box"]["size"], file, pw + ".box.size");
          if (!s) return s.error();
          b.centre = *c;
          b.size = *s;
          b.yaw = p["box"]["yaw"] ? p["box"]["yaw"].as<double>() * kDegToRad : 0.0;
          so.parts.emplace_back(b);
        } else if (p["cylinder"]) {
          SceneCylinder c;
          auto base = yaml_vec3(p["cylinder"]["base"], file, pw + ".cylinder.base");
          if (!base) return base.error();
          c.base = *base;
          c.radius = p["cylinder"]["radius"].as<double>();
          c.height = p["cylinder"]["height"].as<double>();
          so.parts.emplace_back(c);
        } else {
          return make_error(file, pw, "expected 'box' or 'cylinder'");
        }
      } catch (const YAML::Exception&) {
        return make_error(file, pw, "expected numbers for yaw / radius / height");
      }
    }
    out.push_back(std::move(so));
  }
  return out;
}

double distance_to_object(const SceneObject& object, const Vec3& p_w) {
  double best = kInf;
  for (const auto& part : object.parts) best = std::min(best, distance_to_surface(part, p_w));
  return best;
}

double distance_to_scene(const std::vector<SceneObject>& objects, const Vec3& p_w, bool obstacles_only) {
  double best = kInf;
  for (const auto& o : objects)
    if (!obstacles_only || o.obstacle) best = std::min(best, distance_to_object(o, p_w));
  return best;
}

bool inside_inflated_bounds(const SceneObject& object, const Vec3& p_w, double margin) {
  const Vec3 m = Vec3::Constant(margin);
  return p_w.allFinite() && (p_w.array() >= (object.bounds_min - m).array()).all() &&
         (p_w.array() <= (object.bounds_max + m).array()).all();
}

// ---------------------------------------------------------------------------------- poses
std::optional<SE3> pose_at(const std::vector<io::StampedPose>& gt, double t, double max_dt_s) {
  if (gt.empty() || !std::isfinite(t)) return std::nullopt;
  const auto it = std::lower_bound(gt.begin(), gt.end(), t, [](const io::StampedPose& p, double v) { return p.t < v; });
  const io::StampedPose* after = it != gt.end() ? &*it : nullptr;
  const io::StampedPose* before = it != gt.begin() ? &*(it - 1) : nullptr;
  if (after && std::abs(after->t - t) <= 1e-6) return after->T_w_c;
  if (before && std::abs(before->t - t) <= 1e-6) return before->T_w_c;
  if (before && after && t - before->t <= max_dt_s && after->t - t <= max_dt_s && after->t > before->t) {
    const double a = (t - before->t) / (after->t - before->t);
    const Eigen::Quaterniond q = before->T_w_c.so3().quaternion().slerp(a, after->T_w_c.so3().quaternion());
    const Vec3 p = (1.0 - a) * before->T_w_c.translation() + a * after->T_w_c.translation();
    return SE3(SO3(q), p);
  }
  const io::StampedPose* nearest = nullptr;
  if (before) nearest = before;
  if (after && (!nearest || after->t - t < t - nearest->t)) nearest = after;
  if (nearest && std::abs(nearest->t - t) <= max_dt_s) return nearest->T_w_c;
  return std::nullopt;
}

Vec3 lee_point_to_world(const Vec3& p_c0, const SE3& T_w_c0, double baseline) { return T_w_c0 * (baseline * p_c0); }

std::optional<Sim3> local_alignment(const std::vector<io::StampedPose>& est, const std::vector<io::StampedPose>& gt,
                                    double t, const SE3& T_w_c_est_t, double half_window_s, double max_dt_s,
                                    double min_chord) {
  if (est.size() < 2) return std::nullopt;
  auto nearest = [&](double tt) {
    const auto it = std::lower_bound(est.begin(), est.end(), tt, [](const io::StampedPose& p, double v) { return p.t < v; });
    if (it == est.end()) return est.size() - 1;
    if (it == est.begin()) return size_t{0};
    const size_t i = static_cast<size_t>(it - est.begin());
    return (tt - est[i - 1].t <= est[i].t - tt) ? i - 1 : i;
  };
  size_t a = nearest(t - half_window_s), b = nearest(t + half_window_s);
  if (a == b) {  // sparse poses (keyframes) or the end of the trajectory: widen to a neighbour
    if (b + 1 < est.size()) ++b;
    else --a;  // est.size() >= 2, so a > 0 here
  }
  const auto ga = pose_at(gt, est[a].t, max_dt_s), gb = pose_at(gt, est[b].t, max_dt_s), gt_t = pose_at(gt, t, max_dt_s);
  if (!ga || !gb || !gt_t) return std::nullopt;
  const double chord_gt = (gb->translation() - ga->translation()).norm();
  const double chord_est = (est[b].T_w_c.translation() - est[a].T_w_c.translation()).norm();
  if (!(chord_gt >= min_chord) || !(chord_gt > 0.0) || !(chord_est > 0.0)) return std::nullopt;
  const double s = chord_gt / chord_est;
  // p_gt = T_gt * (s * T_est^-1 * p) = s R_gt R_est^T p + (C_gt - s R_gt R_est^T C_est).
  const SO3 R = gt_t->so3() * T_w_c_est_t.so3().inverse();
  return Sim3(s, R, gt_t->translation() - s * (R * T_w_c_est_t.translation()));
}

double distance_to_cloud(const std::vector<Vec3>& cloud, const Vec3& p) {
  double best = kInf;
  for (const Vec3& q : cloud) best = std::min(best, (q - p).squaredNorm());
  return std::sqrt(best);
}

double median_spacing(const std::vector<Vec3>& cloud) {
  if (cloud.size() < 2) return 0.0;
  std::vector<double> d;
  d.reserve(cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    double best = kInf;
    for (size_t j = 0; j < cloud.size(); ++j)
      if (j != i) best = std::min(best, (cloud[i] - cloud[j]).squaredNorm());
    d.push_back(std::sqrt(best));
  }
  return percentile(d, 0.5);
}

PointErrorStats point_error_stats(std::vector<double> errors, double within) {
  PointErrorStats s;
  s.within = within;
  errors.erase(std::remove_if(errors.begin(), errors.end(), [](double e) { return !std::isfinite(e); }), errors.end());
  if (errors.empty()) return s;
  s.p90 = percentile(errors, 0.9);
  size_t ok = 0;
  for (double e : errors) ok += e <= within ? 1 : 0;
  s.fraction_within = static_cast<double>(ok) / static_cast<double>(errors.size());
  s.stats = compute_stats(std::move(errors));
  return s;
}

std::vector<int> relevant_obstacles(const std::vector<SceneObject>& objects, const std::vector<io::StampedPose>& gt,
                                    const Camera& camera, double relevant_distance) {
  std::vector<int> out;
  for (const auto& o : objects) {
    if (!o.obstacle) continue;
    bool relevant = false;
    for (const auto& pose : gt) {
      const Vec3 c = pose.T_w_c.translation();
      double best = kInf;
      Vec3 nearest = Vec3::Zero();
      for (const auto& part : o.parts) {
        const Vec3 q = closest_surface_point(part, c);
        const double d = (q - c).norm();
        if (d < best) {
          best = d;
          nearest = q;
        }
      }
      if (!(best <= relevant_distance)) continue;
      const Vec3 p_c = pose.T_w_c.inverse() * nearest;
      if (p_c.z() <= 1e-6) continue;
      const auto uv = camera.project(p_c);
      if (uv && camera.in_image(*uv)) {
        relevant = true;
        break;
      }
    }
    if (relevant) out.push_back(o.id);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<int> found_obstacles(const std::vector<SceneObject>& objects, const std::vector<int>& relevant,
                                 const std::vector<Vec3>& centres_w, double margin) {
  std::vector<int> out;
  for (const auto& o : objects) {
    if (std::find(relevant.begin(), relevant.end(), o.id) == relevant.end()) continue;
    if (std::any_of(centres_w.begin(), centres_w.end(), [&](const Vec3& c) { return inside_inflated_bounds(o, c, margin); }))
      out.push_back(o.id);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// ---------------------------------------------------------------------------------- readers
Result<std::vector<LeePairRow>> load_lee_pairs(const std::filesystem::path& csv) {
  auto t = read_csv(csv,
                    {"frame0", "frame1", "t0", "t1", "geometry_ok", "mops_putative", "mops_triangulated", "sift_putative",
                     "sift_triangulated", "points", "outlines", "obstacles", "ms_total"},
                    "lee_pairs.csv of 'aeroptam lee'");
  if (!t) return t.error();
  std::vector<LeePairRow> out;
  for (size_t r = 0; r < t->rows.size(); ++r) {
    const auto& cells = t->rows[r];
    auto num = [&](const char* name, double& v) { return detail::to_double(cells[t->col.at(name)], v); };
    LeePairRow row;
    double f0, f1, ok, mp, mt, sp, st, pts, outl, obs;
    if (!num("frame0", f0) || !num("frame1", f1) || !num("t0", row.t0) || !num("t1", row.t1) || !num("geometry_ok", ok) ||
        !num("mops_putative", mp) || !num("mops_triangulated", mt) || !num("sift_putative", sp) ||
        !num("sift_triangulated", st) || !num("points", pts) || !num("outlines", outl) || !num("obstacles", obs))
      return make_error(csv.string(), std::to_string(t->lines[r]), "expected numbers in the count and time columns");
    row.frame0 = static_cast<int64_t>(f0);
    row.frame1 = static_cast<int64_t>(f1);
    row.geometry_ok = ok != 0.0;
    row.mops_putative = static_cast<int>(mp);
    row.mops_triangulated = static_cast<int>(mt);
    row.sift_putative = static_cast<int>(sp);
    row.sift_triangulated = static_cast<int>(st);
    row.points = static_cast<int>(pts);
    row.outlines = static_cast<int>(outl);
    row.obstacles = static_cast<int>(obs);
    for (size_t c = 0; c < t->header.size(); ++c) {
      if (t->header[c].rfind("ms_", 0) != 0) continue;
      double v = 0;
      if (!detail::to_double(cells[c], v))
        return make_error(csv.string(), std::to_string(t->lines[r]), "expected a number in " + t->header[c]);
      row.stage_ms.emplace_back(t->header[c].substr(3), v);
    }
    if (t->col.count("failure")) row.failure = cells[t->col.at("failure")];
    out.push_back(std::move(row));
  }
  return out;
}

Result<std::vector<ObstacleFrameRecord>> load_obstacle_frames(const std::filesystem::path& jsonl) {
  std::vector<ObstacleFrameRecord> out;
  const auto st = detail::for_each_jsonl(jsonl, "obstacles.jsonl", [&](const nlohmann::json& j, int lineno) -> Status {
    if (!j.is_object() || !j.contains("t") || !j["t"].is_number() || !j.contains("obstacles") || !j["obstacles"].is_array())
      return make_error(jsonl.string(), std::to_string(lineno), "expected fields t (number) and obstacles (array)");
    ObstacleFrameRecord fr;
    fr.t = j["t"].get<double>();
    fr.frame = j.contains("frame") && j["frame"].is_number_integer() ? j["frame"].get<int64_t>() : -1;
    fr.detector = j.contains("detector") && j["detector"].is_string() ? j["detector"].get<std::string>() : "";
    for (const auto& o : j["obstacles"]) {
      ObstacleRecord r;
      r.id = o.contains("id") && o["id"].is_number_integer() ? o["id"].get<int>() : -1;
      r.points = o.contains("points") && o["points"].is_number_integer() ? o["points"].get<int>() : 0;
      r.centre = json_vec3(o, "centre_w_mu");
      r.nearest = json_vec3(o, "nearest_w_mu");
      r.distance_centre = json_num(o, "distance_centre_mu");
      r.distance_nearest = json_num(o, "distance_nearest_mu");
      fr.obstacles.push_back(r);
    }
    out.push_back(std::move(fr));
    return Status::success();
  });
  if (!st) return st.error();
  return out;
}

Result<std::vector<TrackingRow>> load_tracking_rows(const std::filesystem::path& csv) {
  auto t = read_csv(csv, {"frame", "t", "status", "tracking_ms"}, "frames.csv of 'aeroptam run'");
  if (!t) return t.error();
  std::vector<size_t> att, fnd;
  for (int l = 0; t->col.count(fmt::format("attempted_{}", l)) && t->col.count(fmt::format("found_{}", l)); ++l) {
    att.push_back(t->col.at(fmt::format("attempted_{}", l)));
    fnd.push_back(t->col.at(fmt::format("found_{}", l)));
  }
  std::vector<TrackingRow> out;
  for (size_t r = 0; r < t->rows.size(); ++r) {
    const auto& cells = t->rows[r];
    TrackingRow row;
    double frame = 0;
    if (!detail::to_double(cells[t->col.at("frame")], frame) || !detail::to_double(cells[t->col.at("t")], row.t) ||
        !detail::to_double(cells[t->col.at("tracking_ms")], row.tracking_ms))
      return make_error(csv.string(), std::to_string(t->lines[r]), "expected numbers in frame, t, tracking_ms");
    row.frame = static_cast<int64_t>(frame);
    row.status = cells[t->col.at("status")];
    for (size_t l = 0; l < att.size(); ++l) {
      double a = 0, b = 0;
      if (!detail::to_double(cells[att[l]], a) || !detail::to_double(cells[fnd[l]], b))
        return make_error(csv.string(), std::to_string(t->lines[r]), "expected numbers in attempted_* / found_*");
      row.attempted += static_cast<int>(a);
      row.found += static_cast<int>(b);
    }
    out.push_back(std::move(row));
  }
  return out;
}

std::vector<WarningInterval> lee_oracle_warnings(const std::vector<LeeWarningPair>& pairs, double ttc_threshold_s) {
  std::vector<WarningInterval> out;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const auto& p = pairs[i];
    const bool warn = p.horizontal_speed > 0.0 && p.min_centre_distance < ttc_threshold_s * p.horizontal_speed;
    if (!warn) continue;
    // Decided when the pair's second frame is in; held until the next pair's decision (or one pair
    // period after the last pair).
    const double end = i + 1 < pairs.size() ? pairs[i + 1].t1 : p.t1 + (p.t1 - p.t0);
    if (!out.empty() && std::abs(out.back().t_end - p.t1) < 1e-9) out.back().t_end = end;
    else out.push_back({-1, p.t1, end});
  }
  return out;
}

// ---------------------------------------------------------------------------------- options
Status PointEvalOptions::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!(std::isfinite(found_margin_m) && found_margin_m >= 0.0)) return make_error("", "margin", "expected a value >= 0 (m)");
  if (!positive(relevant_distance_m)) return make_error("", "relevant-distance", "expected a value > 0 (m)");
  if (!positive(within_m)) return make_error("", "within", "expected a value > 0 (m)");
  if (!positive(within_relative)) return make_error("", "within-relative", "expected a value > 0");
  if (!(std::isfinite(min_baseline_m) && min_baseline_m >= 0.0)) return make_error("", "min-baseline", "expected a value >= 0 (m)");
  if (!positive(max_dt_s)) return make_error("", "max-dt", "expected a value > 0 (s)");
  if (!positive(ttc_threshold_s)) return make_error("", "ttc", "expected a value > 0 (s)");
  if (!positive(local_half_window_s)) return make_error("", "local-window", "expected a value > 0 (s)");
  return {};
}

const char* to_string(EvaluatedMethod method) { return method == EvaluatedMethod::kLee ? "lee" : "ptam"; }

// ---------------------------------------------------------------------------------- the whole thing
namespace {

namespace fs = std::filesystem;

/// keyframes.txt of a run: "id t tx ty tz qx qy qz qw" (T_w_c, map units) per line.
Result<std::map<int, io::StampedPose>> load_keyframes(const fs::path& path) {
  std::ifstream f(path);
  if (!f) return make_error(path.string(), "", "cannot open (expected keyframes.txt of a run)");
  std::map<int, io::StampedPose> out;
  std::string line;
  int lineno = 0;
  while (std::getline(f, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    int id = 0;
    double t = 0, x = 0, y = 0, z = 0, qx = 0, qy = 0, qz = 0, qw = 0;
    if (!(ss >> id >> t >> x >> y >> z >> qx >> qy >> qz >> qw))
      return make_error(path.string(), std::to_string(lineno), "expected 'id t tx ty tz qx qy qz qw'");
    out[id] = {t, SE3(SO3(Eigen::Quaterniond(qw, qx, qy, qz)), Vec3(x, y, z))};
  }
  return out;
}

/// The reference cloud of a real clip: a PTAM run's map in the ground truth's frame.
Result<std::vector<Vec3>> reference_cloud(const fs::path& run, const std::vector<io::StampedPose>& gt,
                                          const PointEvalOptions& opt) {
  auto traj = io::load_tum_trajectory(run / "trajectory.txt");
  if (!traj) return traj.error();
  EvalOptions eo;
  eo.max_dt_s = opt.max_dt_s;
  auto e = evaluate(*traj, gt, eo);
  if (!e) return make_error((run / "trajectory.txt").string(), "", "reference run cannot be aligned: " + e.error().message);
  auto ply = io::read_ply(run / "map.ply");
  if (!ply) return ply.error();
  return transform_points(e->S_gt_est, ply->xyz);
}

struct Geometry {
  const std::vector<SceneObject>* scene = nullptr;  // simulator
  const std::vector<Vec3>* cloud = nullptr;         // real clip reference
  double error(const Vec3& p, bool obstacles_only = false) const {
    if (scene) return distance_to_scene(*scene, p, obstacles_only);
    if (cloud) return distance_to_cloud(*cloud, p);
    return kNaN;
  }
};

std::vector<io::StampedPose> poses_within(const std::vector<io::StampedPose>& gt, double t0, double t1) {
  std::vector<io::StampedPose> out;
  for (const auto& p : gt)
    if (p.t >= t0 - 1e-9 && p.t <= t1 + 1e-9) out.push_back(p);
  return out;
}

int count_on_obstacles(const std::vector<SceneObject>& scene, const std::vector<Vec3>& centres, double margin) {
  int n = 0;
  for (const Vec3& c : centres)
    if (std::any_of(scene.begin(), scene.end(), [&](const SceneObject& o) { return o.obstacle && inside_inflated_bounds(o, c, margin); }))
      ++n;
  return n;
}

void fill_obstacle_truth(PointEvalReport& r, const std::vector<SceneObject>& scene, const std::vector<io::StampedPose>& gt,
                         const std::optional<Camera>& camera, const std::vector<Vec3>& centres, double t_first,
                         double t_last, const PointEvalOptions& opt) {
  r.detections = static_cast<int>(centres.size());
  r.detections_on_obstacle = count_on_obstacles(scene, centres, opt.found_margin_m);
  if (!camera) return;
  r.relevant = relevant_obstacles(scene, poses_within(gt, t_first, t_last), *camera, opt.relevant_distance_m);
  for (int id : r.relevant)
    for (const auto& o : scene)
      if (o.id == id) r.relevant_names.push_back(o.name);
  r.found = found_obstacles(scene, r.relevant, centres, opt.found_margin_m);
}

Status evaluate_ptam(PointEvalReport& r, const fs::path& run, const std::vector<io::StampedPose>& gt, const Geometry& geo,
                     const std::vector<SceneObject>* scene, const std::optional<Camera>& camera, bool is_reference,
                     const PointEvalOptions& opt) {
  auto rows = load_tracking_rows(run / "frames.csv");
  if (!rows) return rows.error();
  r.units = static_cast<int>(rows->size());
  long att = 0, fnd = 0;
  int searched = 0;
  std::vector<double> ms, ms_tracked;
  for (const auto& row : *rows) {
    ms.push_back(row.tracking_ms);
    if (row.status == "good" || row.status == "dodgy") ms_tracked.push_back(row.tracking_ms);
    if (row.attempted > 0) {
      ++searched;
      att += row.attempted;
      fnd += row.found;
    }
  }
  r.mean_attempted = searched ? static_cast<double>(att) / searched : 0.0;
  r.mean_found = searched ? static_cast<double>(fnd) / searched : 0.0;
  r.inlier_ratio = att ? static_cast<double>(fnd) / static_cast<double>(att) : 0.0;
  r.times.push_back(stage_time("tracking", ms));
  r.times.push_back(stage_time("tracking_tracked", ms_tracked));

  auto traj = io::load_tum_trajectory(run / "trajectory.txt");
  if (!traj) return traj.error();
  r.units_with_result = static_cast<int>(traj->size());
  EvalOptions eo;
  eo.max_dt_s = opt.max_dt_s;
  auto e = evaluate(*traj, gt, eo);
  if (!e) {
    r.alignment_note = "no Sim(3) alignment of trajectory.txt: " + e.error().message;
    return {};
  }
  r.aligned = true;
  r.alignment_scale = e->scale;
  r.ate_rmse = e->ate.rmse;
  r.alignment_note = fmt::format("Sim(3) of trajectory.txt to the ground truth ({} poses)", e->matched);
  const Sim3& S = e->S_gt_est;

  auto obstacles = load_obstacle_frames(run / "obstacles.jsonl");
  if (!obstacles) return obstacles.error();
  if (!obstacles->empty()) r.detector = obstacles->front().detector;
  std::vector<Vec3> centres, centres_local;
  std::vector<double> near_err, near_err_obst, centre_err;
  for (const auto& fr : *obstacles)
    for (const auto& o : fr.obstacles) {
      if (o.centre.allFinite()) centres.push_back(S * o.centre);
      if (is_reference) continue;
      if (o.nearest.allFinite()) {
        near_err.push_back(geo.error(S * o.nearest));
        if (scene) near_err_obst.push_back(geo.error(S * o.nearest, true));
      }
      if (o.centre.allFinite()) centre_err.push_back(geo.error(S * o.centre));
    }
  if (!is_reference && (geo.scene || geo.cloud)) {
    auto ply = io::read_ply(run / "map.ply");
    if (!ply) return ply.error();
    std::vector<double> err, err_obst;
    for (const Vec3& p : ply->xyz) {
      err.push_back(geo.error(S * p));
      if (scene) err_obst.push_back(geo.error(S * p, true));
    }
    r.map_points = point_error_stats(err, opt.within_m);
    if (scene) r.map_points_obstacles = point_error_stats(err_obst, opt.within_m);
    r.obstacle_nearest = point_error_stats(near_err, opt.within_m);

    // Local mapping (Lee's benefit): obstacles through their frame's pose, map points through
    // their source keyframe.
    std::vector<double> near_local, near_local_rel, map_local;
    for (const auto& fr : *obstacles) {
      const auto T_est = pose_at(*traj, fr.t, 1e-6);
      const auto T_gt = pose_at(gt, fr.t, opt.max_dt_s);
      const auto S_loc = T_est ? local_alignment(*traj, gt, fr.t, *T_est, opt.local_half_window_s, opt.max_dt_s,
                                                 opt.min_baseline_m)
                               : std::nullopt;
      for (const auto& o : fr.obstacles) {
        if (S_loc && o.centre.allFinite()) centres_local.push_back(*S_loc * o.centre);
        if (!o.nearest.allFinite()) continue;
        if (!S_loc) {
          ++r.local_skipped;
          continue;
        }
        const Vec3 q = *S_loc * o.nearest;
        near_local.push_back(geo.error(q));
        if (T_gt) near_local_rel.push_back(near_local.back() / std::max(1e-9, (q - T_gt->translation()).norm()));
      }
    }
    const auto kf_prop = std::find_if(ply->properties.begin(), ply->properties.end(),
                                      [](const io::PointCloud::Property& p) { return p.name == "source_keyframe"; });
    if (kf_prop != ply->properties.end() && fs::exists(run / "keyframes.txt")) {
      auto kfs = load_keyframes(run / "keyframes.txt");
      if (!kfs) return kfs.error();
      // The chord from the keyframes' own final poses (consistent with the final map; they also
      // reach back before the first tracked pose, e.g. the initialiser's first keyframe), else from
      // the tracked trajectory.
      std::vector<io::StampedPose> kf_poses;
      for (const auto& [id, kf] : *kfs) kf_poses.push_back(kf);
      std::sort(kf_poses.begin(), kf_poses.end(), [](const io::StampedPose& a, const io::StampedPose& b) { return a.t < b.t; });
      std::map<int, std::optional<Sim3>> per_kf;
      for (const auto& [id, kf] : *kfs) {
        per_kf[id] = local_alignment(kf_poses, gt, kf.t, kf.T_w_c, opt.local_half_window_s, opt.max_dt_s, opt.min_baseline_m);
        if (!per_kf[id])
          per_kf[id] = local_alignment(*traj, gt, kf.t, kf.T_w_c, opt.local_half_window_s, opt.max_dt_s, opt.min_baseline_m);
      }
      for (size_t i = 0; i < ply->xyz.size(); ++i) {
        const auto it = per_kf.find(static_cast<int>(kf_prop->values[i]));
        if (it == per_kf.end() || !it->second) {
          ++r.local_skipped;
          continue;
        }
        map_local.push_back(geo.error(*it->second * ply->xyz[i]));
      }
      r.map_points_local = point_error_stats(map_local, opt.within_m);
    }
    r.obstacle_nearest_local = point_error_stats(near_local, opt.within_m);
    r.obstacle_nearest_local_relative = point_error_stats(near_local_rel, opt.within_relative);
    if (scene) r.obstacle_nearest_obstacles = point_error_stats(near_err_obst, opt.within_m);
    r.obstacle_centre = point_error_stats(centre_err, opt.within_m);
  }
  if (scene && !rows->empty()) {
    fill_obstacle_truth(r, *scene, gt, camera, centres, rows->front().t, rows->back().t, opt);
    r.detections_local = static_cast<int>(centres_local.size());
    r.detections_on_obstacle_local = count_on_obstacles(*scene, centres_local, opt.found_margin_m);
    r.found_local = found_obstacles(*scene, r.relevant, centres_local, opt.found_margin_m);
  }
  return {};
}

Status evaluate_lee(PointEvalReport& r, const fs::path& run, const std::vector<io::StampedPose>& gt, const Geometry& geo,
                    const std::vector<SceneObject>* scene, const std::optional<Camera>& camera,
                    const std::optional<std::vector<TruthFrame>>& truth, const PointEvalOptions& opt) {
  auto pairs = load_lee_pairs(run / "lee_pairs.csv");
  if (!pairs) return pairs.error();
  auto frames = load_obstacle_frames(run / "obstacles.jsonl");
  if (!frames) return frames.error();
  if (frames->size() != pairs->size())
    return make_error((run / "obstacles.jsonl").string(), "",
                      fmt::format("expected one line per pair of lee_pairs.csv ({}), got {}", pairs->size(), frames->size()));
  r.units = static_cast<int>(pairs->size());
  long put = 0, tri = 0, mp = 0, mt = 0, sp = 0, st = 0;
  std::map<std::string, std::vector<double>> stage;
  std::vector<std::string> stage_order;
  for (const auto& p : *pairs) {
    r.units_with_result += p.geometry_ok ? 1 : 0;
    mp += p.mops_putative;
    mt += p.mops_triangulated;
    sp += p.sift_putative;
    st += p.sift_triangulated;
    for (const auto& [name, v] : p.stage_ms) {
      if (!stage.count(name)) stage_order.push_back(name);
      stage[name].push_back(v);
    }
  }
  put = mp + sp;
  tri = mt + st;
  const double n = std::max<double>(1.0, static_cast<double>(pairs->size()));
  r.mean_attempted = static_cast<double>(put) / n;
  r.mean_found = static_cast<double>(tri) / n;
  r.mean_mops_putative = static_cast<double>(mp) / n;
  r.mean_sift_putative = static_cast<double>(sp) / n;
  r.inlier_ratio = put ? static_cast<double>(tri) / static_cast<double>(put) : 0.0;
  r.mops_inlier_ratio = mp ? static_cast<double>(mt) / static_cast<double>(mp) : 0.0;
  r.sift_inlier_ratio = sp ? static_cast<double>(st) / static_cast<double>(sp) : 0.0;
  for (const auto& name : stage_order) r.times.push_back(stage_time(name, stage[name]));
  if (!frames->empty()) r.detector = frames->front().detector;

  std::vector<Vec3> centres;
  std::vector<double> near_err, near_rel, near_err_obst, centre_err;
  std::vector<LeeWarningPair> warn_pairs, own_pairs;
  for (size_t i = 0; i < pairs->size(); ++i) {
    const LeePairRow& p = (*pairs)[i];
    const ObstacleFrameRecord& fr = (*frames)[i];
    if (fr.frame >= 0 && fr.frame != p.frame1)
      return make_error((run / "obstacles.jsonl").string(), std::to_string(i + 1),
                        fmt::format("frame {} does not match lee_pairs.csv's frame1 {}", fr.frame, p.frame1));
    // Lee's own rule, in the pair's baseline units: speed 1 / (t1 - t0), distance from view 0.
    LeeWarningPair own{p.t0, p.t1, p.t1 > p.t0 ? 1.0 / (p.t1 - p.t0) : 0.0, kInf};
    for (const auto& o : fr.obstacles) {
      const double d = std::isfinite(o.distance_centre) ? o.distance_centre : (o.centre.allFinite() ? o.centre.norm() : kInf);
      own.min_centre_distance = std::min(own.min_centre_distance, d);
    }
    own_pairs.push_back(own);
    LeeWarningPair wp{p.t0, p.t1, 0.0, kInf};
    const auto T0 = pose_at(gt, p.t0, opt.max_dt_s);
    const auto T1 = pose_at(gt, p.t1, opt.max_dt_s);
    if (!T0 || !T1) {
      ++r.pairs_without_pose;
      warn_pairs.push_back(wp);
      continue;
    }
    const Vec3 C0 = T0->translation(), C1 = T1->translation();
    const double b = (C1 - C0).norm();
    if (p.t1 > p.t0) wp.horizontal_speed = (C1 - C0).head<2>().norm() / (p.t1 - p.t0);
    if (b < opt.min_baseline_m || b <= 0.0) {
      ++r.pairs_skipped_baseline;
      warn_pairs.push_back(wp);
      continue;
    }
    for (const auto& o : fr.obstacles) {
      if (o.centre.allFinite()) {
        const Vec3 c = lee_point_to_world(o.centre, *T0, b);
        centres.push_back(c);
        wp.min_centre_distance = std::min(wp.min_centre_distance, (c - C1).norm());
        centre_err.push_back(geo.error(c));
      }
      if (o.nearest.allFinite()) {
        const Vec3 q = lee_point_to_world(o.nearest, *T0, b);
        near_err.push_back(geo.error(q));
        near_rel.push_back(near_err.back() / std::max(1e-9, (q - C0).norm()));
        if (scene) near_err_obst.push_back(geo.error(q, true));
      }
    }
    warn_pairs.push_back(wp);
  }
  r.aligned = true;
  r.alignment_note = fmt::format(
      "per pair: ground-truth pose of view 0 and the true baseline |C1 - C0| as scale (known-scale benefit); "
      "{} pairs below {:.3f} m skipped, {} without a pose",
      r.pairs_skipped_baseline, opt.min_baseline_m, r.pairs_without_pose);
  if (geo.scene || geo.cloud) {
    r.obstacle_nearest = point_error_stats(near_err, opt.within_m);
    r.obstacle_nearest_relative = point_error_stats(near_rel, opt.within_relative);
    if (scene) r.obstacle_nearest_obstacles = point_error_stats(near_err_obst, opt.within_m);
    r.obstacle_centre = point_error_stats(centre_err, opt.within_m);
  }
  if (scene && !pairs->empty()) fill_obstacle_truth(r, *scene, gt, camera, centres, pairs->front().t0, pairs->back().t1, opt);
  if (truth && !pairs->empty()) {
    // Truth over the span the pairs cover, so a --max-pairs run is not charged for the rest.
    std::vector<TruthFrame> span;
    for (const auto& tf : *truth)
      if (tf.t >= pairs->front().t0 - 1e-9 && tf.t <= pairs->back().t1 + 1e-9) span.push_back(tf);
    ObstacleEvalOptions eo;
    eo.ttc_threshold_s = opt.ttc_threshold_s;
    r.oracle_warnings = evaluate_warnings(span, lee_oracle_warnings(warn_pairs, opt.ttc_threshold_s), eo);
    r.own_warnings = evaluate_warnings(span, lee_oracle_warnings(own_pairs, opt.ttc_threshold_s), eo);
    r.warnings_note =
        "aeroptam lee writes no warnings.jsonl; oracle rule: true scale and true horizontal speed per pair, warn while "
        "an obstacle centre is within ttc x speed of the view-1 camera; own rule: d_c0 (baselines) x (t1 - t0) < ttc";
  } else {
    r.warnings_note = "no truth.csv: warnings not evaluated";
  }
  return {};
}

}  // namespace

Result<PointEvalReport> evaluate_points(const fs::path& run_dir, const fs::path& seq_dir, const PointEvalOptions& options,
                                        const std::optional<fs::path>& reference_run) {
  if (const Status s = options.validate(); !s) return s.error();
  if (!fs::is_directory(run_dir)) return make_error(run_dir.string(), "", "expected an output folder of 'aeroptam run' or 'aeroptam lee'");
  if (!fs::is_directory(seq_dir)) return make_error(seq_dir.string(), "", "expected a sequence folder");
  auto gt = io::load_tum_trajectory(seq_dir / "groundtruth.txt");
  if (!gt) return gt.error();

  PointEvalReport r;
  r.method = fs::exists(run_dir / "lee_pairs.csv") ? EvaluatedMethod::kLee : EvaluatedMethod::kPtam;

  std::optional<std::vector<SceneObject>> scene;
  std::optional<Camera> camera;
  std::optional<std::vector<TruthFrame>> truth;
  std::optional<std::vector<Vec3>> cloud;
  if (fs::exists(seq_dir / "obstacles.yaml")) {
    auto s = load_scene_objects(seq_dir / "obstacles.yaml");
    if (!s) return s.error();
    scene = std::move(*s);
    r.reference = "scene";
    if (fs::exists(seq_dir / "calib.yaml")) {
      auto c = io::load_calibration(seq_dir / "calib.yaml");
      if (!c) return c.error();
      camera = c->camera;
    }
    if (fs::exists(seq_dir / "truth.csv")) {
      auto t = load_sim_truth(seq_dir / "truth.csv");
      if (!t) return t.error();
      truth = std::move(*t);
    }
  }
  bool is_reference = false;
  if (!scene && reference_run) {
    std::error_code ec;
    is_reference = fs::equivalent(*reference_run, run_dir, ec);
    auto c = reference_cloud(*reference_run, *gt, options);
    if (!c) return c.error();
    cloud = std::move(*c);
    r.reference = "reference_map";
    r.reference_spacing = median_spacing(*cloud);
  }
  if (!scene && !cloud) r.reference = "none";
  Geometry geo;
  if (scene) geo.scene = &*scene;
  if (cloud) geo.cloud = &*cloud;

  const Status s = r.method == EvaluatedMethod::kLee
                       ? evaluate_lee(r, run_dir, *gt, geo, scene ? &*scene : nullptr, camera, truth, options)
                       : evaluate_ptam(r, run_dir, *gt, geo, scene ? &*scene : nullptr, camera, is_reference, options);
  if (!s) return s.error();
  if (is_reference) r.alignment_note += " (this run is the reference: its point errors are not measured)";
  return r;
}

}  // namespace aeroptam::eval
