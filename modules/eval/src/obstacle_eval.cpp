#include "aeroptam/eval/obstacle_eval.hpp"

#include "aeroptam/eval/point_eval.hpp"
#include "aeroptam/eval/trajectory_eval.hpp"
#include "jsonl.hpp"
#include "text.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace aeroptam::eval {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

Result<std::vector<TruthFrame>> load_sim_truth(const std::filesystem::path& csv) {
  std::ifstream f(csv);
  if (!f) return make_error(csv.string(), "", "cannot open the simulator truth (expected truth.csv)");
  std::string line;
  if (!std::getline(f, line)) return make_error(csv.string(), "1", "empty file, expected a header line");
  const auto header = detail::split_csv_line(line);
  std::map<std::string, size_t> col;
  for (size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  for (const char* need : {"frame", "t", "distance", "ttc"}) {
    if (!col.count(need)) return make_error(csv.string(), "1", std::string("expected a column '") + need + "'");
  }
  std::vector<TruthFrame> out;
  int lineno = 1;
  while (std::getline(f, line)) {
    ++lineno;
    if (line.empty()) continue;
    const auto cells = detail::split_csv_line(line);
    TruthFrame tf;
    double frame = 0;
    if (cells.size() != header.size() || !detail::to_double(cells[col["frame"]], frame) ||
        !detail::to_double(cells[col["t"]], tf.t) || !detail::to_double(cells[col["distance"]], tf.distance) ||
        !detail::to_double(cells[col["ttc"]], tf.ttc)) {
      return make_error(csv.string(), std::to_string(lineno), "expected numbers in frame, t, distance, ttc");
    }
    tf.frame = static_cast<int>(frame);
    out.push_back(tf);
  }
  return out;
}

Result<std::vector<WarningInterval>> load_warning_intervals(const std::filesystem::path& jsonl) {
  std::vector<WarningInterval> out;
  std::map<int, size_t> open;  // obstacle id -> index of its open interval
  const auto st = detail::for_each_jsonl(jsonl, "warnings.jsonl of a run", [&](const nlohmann::json& j, int lineno) -> Status {
    if (!j.is_object() || !j.contains("event") || !j.contains("obstacle_id") || !j.contains("t"))
      return make_error(jsonl.string(), std::to_string(lineno), "expected fields event, obstacle_id, t");
    const int id = j["obstacle_id"].get<int>();
    const double t = j["t"].get<double>();
    if (j["event"] == "start") {
      open[id] = out.size();
      out.push_back({id, t, kInf});
    } else if (auto it = open.find(id); it != open.end()) {
      out[it->second].t_end = t;
      open.erase(it);
    }
    return Status::success();
  });
  if (!st) return st.error();
  return out;
}

Result<std::vector<PerceivedDistance>> load_perceived_distances(const std::filesystem::path& jsonl) {
  auto frames = load_obstacle_frames(jsonl);
  if (!frames) return frames.error();
  std::vector<PerceivedDistance> out;
  for (const auto& fr : *frames) {
    double best = kInf;
    for (const auto& o : fr.obstacles)
      if (std::isfinite(o.distance_nearest)) best = std::min(best, o.distance_nearest);
    if (std::isfinite(best)) out.push_back({fr.t, best});
  }
  return out;
}

DistanceErrorResult evaluate_distances(const std::vector<TruthFrame>& truth, const std::vector<PerceivedDistance>& perceived,
                                       double metres_per_map_unit, double max_dt_s) {
  DistanceErrorResult r;
  r.metres_per_map_unit = metres_per_map_unit;
  std::vector<double> abs_err, rel_err, signed_err;
  size_t j = 0;
  for (const auto& p : perceived) {
    while (j + 1 < truth.size() && std::abs(truth[j + 1].t - p.t) <= std::abs(truth[j].t - p.t)) ++j;
    if (truth.empty() || std::abs(truth[j].t - p.t) > max_dt_s) continue;
    const double d_true = truth[j].distance;
    if (!std::isfinite(d_true) || d_true <= 0) continue;
    const double e = metres_per_map_unit * p.distance_mu - d_true;
    signed_err.push_back(e);
    abs_err.push_back(std::abs(e));
    rel_err.push_back(std::abs(e) / d_true);
  }
  r.frames = static_cast<int>(abs_err.size());
  auto q = [](const std::vector<double>& v, double f) { return v.empty() ? std::numeric_limits<double>::quiet_NaN() : percentile(v, f); };
  r.median_abs_m = q(abs_err, 0.5);
  r.p90_abs_m = q(abs_err, 0.9);
  r.median_rel = q(rel_err, 0.5);
  r.median_signed_m = q(signed_err, 0.5);
  return r;
}

ObstacleEvalResult evaluate_warnings(const std::vector<TruthFrame>& truth, const std::vector<WarningInterval>& warnings,
                                     const ObstacleEvalOptions& options) {
  ObstacleEvalResult r;
  r.frames = static_cast<int>(truth.size());
  r.warnings = static_cast<int>(warnings.size());
  const double thr = options.ttc_threshold_s;
  auto active_at = [&](double t) {
    return std::any_of(warnings.begin(), warnings.end(), [&](const WarningInterval& w) { return w.t_start <= t && t < w.t_end; });
  };
  for (const auto& tf : truth) {
    if (active_at(tf.t) && !(tf.ttc <= options.false_ttc_factor * thr)) ++r.false_frames;
  }
  for (size_t i = 0; i < truth.size();) {
    if (!(truth[i].ttc < thr)) {
      ++i;
      continue;
    }
    size_t j = i;
    size_t closest = i;
    while (j < truth.size() && truth[j].ttc < thr) {
      if (truth[j].distance < truth[closest].distance) closest = j;
      ++j;
    }
    ++r.approaches;
    const double t_first = truth[i].t, t_last = truth[j - 1].t;
    double start = kInf;
    for (const auto& w : warnings) {
      if (w.t_start <= t_last && w.t_end >= t_first - thr) start = std::min(start, w.t_start);
    }
    if (std::isfinite(start)) {
      ++r.warned;
      r.lead_times.push_back(truth[closest].t - start);
    }
    i = j;
  }
  r.recall = r.approaches > 0 ? static_cast<double>(r.warned) / r.approaches : 1.0;
  r.false_fraction = r.frames > 0 ? static_cast<double>(r.false_frames) / r.frames : 0.0;
  if (!r.lead_times.empty()) {
    auto lt = r.lead_times;
    std::sort(lt.begin(), lt.end());
    r.min_lead_s = lt.front();
    r.median_lead_s = lt.size() % 2 ? lt[lt.size() / 2] : 0.5 * (lt[lt.size() / 2 - 1] + lt[lt.size() / 2]);
  }
  return r;
}

}  // namespace aeroptam::eval
