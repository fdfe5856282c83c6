#include "aeroptam/report/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <numeric>

#include <fmt/format.h>

#include "aeroptam/core/hash.hpp"
#include "aeroptam/io/sinks.hpp"
#include "svg.hpp"

namespace aeroptam::report {

namespace {

using detail::draw_axes;
using detail::draw_legend;
using detail::draw_series;
using detail::LegendItem;
using detail::no_data;
using detail::percentile_sorted;
using detail::PlotBox;
using detail::px;
using detail::svg_open;
using detail::value_text;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr size_t kMaxVertices = 2000;    // per series
constexpr size_t kMaxMapPoints = 5000;   // per trajectory view
constexpr size_t kMaxBandRuns = 2000;    // status band rectangles before binning by pixel column
constexpr size_t kMaxPathSegments = 100; // trajectory pieces split at time gaps

// Time plots share one geometry so their time axes line up on the page.
constexpr double kTimeW = 1080, kTimeLeft = 66, kTimeRight = 18;

// Colours. Levels follow the usual categorical palette; statuses read as traffic lights.
constexpr std::array<const char*, kLevels> kLevelColour = {"#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd"};
constexpr const char* kEstColour = "#1f5fbf";
constexpr const char* kGtColour = "#222831";
constexpr const char* kMapColour = "#8a94a6";
constexpr const char* kWarnColour = "#d32f2f";

enum StatusKind { kInit = 0, kGood, kDodgy, kLost, kOther, kStatusKinds };
constexpr std::array<const char*, kStatusKinds> kStatusName = {"initialising", "good", "dodgy", "lost", "other"};
constexpr std::array<const char*, kStatusKinds> kStatusColour = {"#9e9e9e", "#2e9d4a", "#f0a30a", "#d32f2f",
                                                                 "#6d4c9f"};

StatusKind status_kind(const std::string& s) {
  for (int k = 0; k < kOther; ++k) {
    if (s == kStatusName[static_cast<size_t>(k)]) return static_cast<StatusKind>(k);
  }
  return kOther;
}

bool finite(double v) { return std::isfinite(v); }
bool finite(const Vec3& p) { return p.allFinite(); }

std::string pct(double num, double den) {
  if (!(den > 0)) return "n/a";
  return fmt::format("{:.1f} %", 100.0 * num / den);
}

/// A number for a table cell: 3 decimals below 1000, else 1.
std::string number(double v) { return value_text(v, std::fabs(v) < 1000 ? 3 : 1); }

/// Unit suffix for axis labels: "x (m)".
std::string with_unit(std::string_view what, std::string_view unit) {
  if (unit.empty()) return std::string(what);
  return fmt::format("{} ({})", what, unit);
}

// ------------------------------------------------------------------------------ timebase

/// The time axis shared by the time plots: seconds since t0, from 0 to `hi`. Every frame with a
/// finite timestamp covers [start, end) (until the next frame; the last one for the median
/// frame interval), which the status band and the warning flags draw.
struct Timebase {
  bool valid = false;
  double t0 = 0.0;
  double hi = 1.0;
  std::vector<double> start, end;  ///< per frame, relative to t0; NaN for non-finite t
};

Timebase make_timebase(const ReportInput& in) {
  Timebase tb;
  const size_t n = in.frames.size();
  tb.start.assign(n, kNaN);
  tb.end.assign(n, kNaN);
  double tmin = std::numeric_limits<double>::infinity(), tmax = -tmin;
  for (const auto& f : in.frames) {
    if (!finite(f.t)) continue;
    tmin = std::min(tmin, f.t);
    tmax = std::max(tmax, f.t);
  }
  if (!finite(tmin)) {  // no timed frame: the warnings alone may still have times
    for (const auto& w : in.warnings) {
      if (finite(w.t_start)) tmin = std::min(tmin, w.t_start);
      if (finite(w.t_start)) tmax = std::max(tmax, w.t_start);
      if (finite(w.t_end)) tmax = std::max(tmax, w.t_end);
    }
    if (!finite(tmin)) return tb;
  }
  tb.valid = true;
  tb.t0 = tmin;
  if (!finite(tmax - tmin)) {  // absurd timestamps: nothing sensible to draw
    tb.valid = false;
    return tb;
  }
  // Median frame interval, for the last frame's extent.
  std::vector<double> dts;
  double prev = kNaN;
  for (const auto& f : in.frames) {
    if (!finite(f.t)) continue;
    if (finite(prev) && f.t > prev) dts.push_back(f.t - prev);
    prev = f.t;
  }
  std::sort(dts.begin(), dts.end());
  const double dt = dts.empty() ? 0.0 : percentile_sorted(dts, 0.5);
  double end_all = tmax + dt;
  for (const auto& w : in.warnings) {
    if (finite(w.t_end) && finite(w.t_end - tb.t0)) end_all = std::max(end_all, w.t_end);
  }
  tb.hi = end_all - tb.t0;
  if (!(tb.hi > 1e-9) || !finite(tb.hi)) tb.hi = 1.0;  // a single instant
  // Frame intervals.
  size_t last = n;
  for (size_t i = 0; i < n; ++i) {
    if (!finite(in.frames[i].t)) continue;
    tb.start[i] = in.frames[i].t - tb.t0;
    if (last != n) tb.end[last] = std::max(tb.start[last], tb.start[i]);
    last = i;
  }
  if (last != n) tb.end[last] = dt > 0 ? std::min(tb.hi, tb.start[last] + dt) : tb.hi;
  return tb;
}

/// Pixel intervals merged where they touch at the drawing resolution (bounds the rectangle count
/// to about one per pixel), at least 1 px wide so a short warning still shows.
std::vector<std::pair<double, double>> merge_px(std::vector<std::pair<double, double>> iv) {
  std::vector<std::pair<double, double>> out;
  for (auto& [a, b] : iv) {
    if (b - a < 1.0) b = a + 1.0;
  }
  std::sort(iv.begin(), iv.end());
  for (const auto& [a, b] : iv) {
    if (!out.empty() && a <= out.back().second + 0.5) {
      out.back().second = std::max(out.back().second, b);
    } else {
      out.emplace_back(a, b);
    }
  }
  return out;
}

PlotBox time_box(const Timebase& tb, double top, double height) {
  PlotBox b;
  b.left = kTimeLeft;
  b.top = top;
  b.width = kTimeW - kTimeLeft - kTimeRight;
  b.height = height;
  b.x0 = 0.0;
  b.x1 = tb.hi;
  return b;
}

std::string time_label(const Timebase& tb) {
  return tb.t0 == 0.0 ? std::string("time (s)") : std::string("time since the first frame (s)");
}

// ------------------------------------------------------------------------------- summary

struct Counts {
  std::array<size_t, kStatusKinds> status{};
  size_t warning_frames = 0;
  std::vector<double> tracking_ms;  ///< finite values, sorted
  double min_distance = kNaN;
};

Counts count(const ReportInput& in) {
  Counts c;
  for (const auto& f : in.frames) {
    ++c.status[status_kind(f.status)];
    if (f.warning) ++c.warning_frames;
    if (finite(f.tracking_ms)) c.tracking_ms.push_back(f.tracking_ms);
    if (f.nearest_obstacle && finite(*f.nearest_obstacle)) {
      c.min_distance = finite(c.min_distance) ? std::min(c.min_distance, *f.nearest_obstacle) : *f.nearest_obstacle;
    }
  }
  std::sort(c.tracking_ms.begin(), c.tracking_ms.end());
  return c;
}

double path_length(const std::vector<std::pair<double, Vec3>>& traj) {
  double len = 0.0;
  const Vec3* prev = nullptr;
  for (const auto& [t, p] : traj) {
    if (!finite(p)) continue;
    if (prev != nullptr) len += (p - *prev).norm();
    prev = &p;
  }
  return len;
}

std::string kv_table(const std::vector<std::pair<std::string, std::string>>& rows, bool escape_values) {
  std::string out = "<table class=\"kv\">\n";
  for (const auto& [k, v] : rows) {
    fmt::format_to(std::back_inserter(out), "<tr><th>{}</th><td>{}</td></tr>\n", escape_html(k),
                   escape_values ? escape_html(v) : v);
  }
  out += "</table>\n";
  return out;
}

std::string summary_section(const ReportInput& in, const Counts& c, const Timebase& tb) {
  const double n = static_cast<double>(in.frames.size());
  std::vector<std::pair<std::string, std::string>> rows;
  rows.reserve(20);  // also keeps GCC 12's -Warray-bounds false positive on the first insert away
  rows.emplace_back("frames", fmt::format("{}", in.frames.size()));
  if (tb.valid) rows.emplace_back("duration", value_text(tb.hi, 2) + " s");
  const size_t tracked = c.status[kGood] + c.status[kDodgy];
  rows.emplace_back("tracked (good or dodgy)",
                    in.frames.empty() ? "n/a"
                                      : fmt::format("{} ({} of {} frames)", pct(static_cast<double>(tracked), n),
                                                    tracked, in.frames.size()));
  for (int k = 0; k < kStatusKinds; ++k) {
    const size_t m = c.status[static_cast<size_t>(k)];
    if (k == kOther && m == 0) continue;
    rows.emplace_back(fmt::format("{} frames", kStatusName[static_cast<size_t>(k)]),
                      fmt::format("{} ({})", m, pct(static_cast<double>(m), n)));
  }
  rows.emplace_back("warnings", fmt::format("{}", in.warnings.size()));
  rows.emplace_back("frames with a warning active", fmt::format("{}", c.warning_frames));
  rows.emplace_back("nearest obstacle distance (min)",
                    finite(c.min_distance) ? number(c.min_distance) + " " + in.distance_unit : "n/a (none seen)");
  const auto& ms = c.tracking_ms;
  if (ms.empty()) {
    rows.emplace_back("tracking time median / p95 / max", "n/a");
  } else {
    rows.emplace_back("tracking time median / p95 / max",
                      fmt::format("{} / {} / {} ms", value_text(percentile_sorted(ms, 0.5), 2),
                                  value_text(percentile_sorted(ms, 0.95), 2), value_text(ms.back(), 2)));
  }
  rows.emplace_back("trajectory poses", fmt::format("{} (path length {} {})", in.trajectory.size(),
                                                    number(path_length(in.trajectory)), in.position_unit));
  if (!in.ground_truth.empty()) {
    rows.emplace_back("ground truth poses", fmt::format("{} (path length {} {})", in.ground_truth.size(),
                                                        number(path_length(in.ground_truth)), in.position_unit));
  }
  rows.emplace_back("map points", fmt::format("{}", in.map_points.size()));
  if (tb.valid && tb.t0 != 0.0) rows.emplace_back("first frame timestamp (t = 0 on this page)", value_text(tb.t0, 6));

  std::string out = "<section id=\"summary\">\n<h2>Summary</h2>\n<div class=\"cols\">\n";
  if (!in.summary.empty()) {
    out += "<div><h3>Run</h3>\n" + kv_table(in.summary, true) + "</div>\n";
  }
  out += "<div><h3>From the frames</h3>\n" + kv_table(rows, true) + "</div>\n</div>\n</section>\n";
  return out;
}

// ---------------------------------------------------------------------------- trajectory

struct Views {
  std::array<int, 2> top{0, 1};
  std::array<int, 2> side{0, 2};
};

constexpr std::array<const char*, 3> kAxisName = {"x", "y", "z"};

Views choose_views(const ReportInput& in, const std::vector<Vec3>& est, const std::vector<Vec3>& maps) {
  Views v;
  if (!in.ground_truth.empty()) return v;  // the ground truth's own x-y and x-z
  const std::vector<Vec3>& pts = est.size() >= 2 ? est : maps;
  if (pts.size() < 2) return v;
  Vec3 mean = Vec3::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Vec3 var = Vec3::Zero();
  for (const auto& p : pts) var += (p - mean).cwiseAbs2();
  std::array<int, 3> order = {0, 1, 2};
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return var[a] > var[b]; });
  v.top = {order[0], order[1]};
  v.side = {order[0], order[2]};
  return v;
}

/// Trajectory pieces: a new piece starts where the time step exceeds 5 median steps (tracking
/// was lost), so no straight line is drawn across the gap.
std::vector<std::vector<Vec3>> split_pieces(const std::vector<std::pair<double, Vec3>>& traj) {
  std::vector<std::pair<double, Vec3>> pts;
  for (const auto& tp : traj) {
    if (finite(tp.second)) pts.push_back(tp);
  }
  std::vector<double> dts;
  for (size_t i = 1; i < pts.size(); ++i) {
    const double dt = pts[i].first - pts[i - 1].first;
    if (finite(dt) && dt > 0) dts.push_back(dt);
  }
  std::sort(dts.begin(), dts.end());
  const double gap = dts.empty() ? kNaN : 5.0 * percentile_sorted(dts, 0.5);
  std::vector<std::vector<Vec3>> pieces;
  for (size_t i = 0; i < pts.size(); ++i) {
    const double dt = i > 0 ? pts[i].first - pts[i - 1].first : 0.0;
    if (pieces.empty() || (finite(gap) && finite(dt) && dt > gap)) pieces.emplace_back();
    pieces.back().push_back(pts[i].second);
  }
  if (pieces.size() > kMaxPathSegments) {  // tracking flickered: draw one line
    std::vector<Vec3> all;
    for (auto& p : pieces) all.insert(all.end(), p.begin(), p.end());
    pieces.assign(1, std::move(all));
  }
  return pieces;
}

void draw_pieces(std::string& out, const PlotBox& box, const std::vector<std::vector<Vec3>>& pieces,
                 const std::array<int, 2>& ax, std::string_view cls, std::string_view colour,
                 std::string_view attrs) {
  size_t total = 0;
  for (const auto& p : pieces) total += p.size();
  if (total == 0) return;
  const size_t usable = kMaxVertices - 6 * pieces.size();
  for (const auto& piece : pieces) {
    std::vector<Vec2> p2;
    p2.reserve(piece.size());
    for (const auto& p : piece) p2.emplace_back(p[ax[0]], p[ax[1]]);
    const size_t budget = std::max<size_t>(6, usable * piece.size() / total);
    const auto dec = detail::decimate_path(p2, budget);
    std::vector<std::pair<double, double>> xy;
    xy.reserve(dec.size());
    for (const auto& q : dec) xy.emplace_back(q.x(), q.y());
    draw_series(out, box, xy, cls, colour, attrs);
  }
}

/// Up to `keep` of the indices 0..n-1, in increasing order: the ones with the smallest hash, a
/// deterministic pseudo-random choice (a fixed stride could alias with how the map stores its
/// points, e.g. always the same keyframe's).
std::vector<size_t> subsample(size_t n, size_t keep) {
  std::vector<size_t> idx(n);
  std::iota(idx.begin(), idx.end(), size_t{0});
  if (n <= keep) return idx;
  std::vector<std::pair<uint64_t, size_t>> keyed(n);
  for (size_t i = 0; i < n; ++i) keyed[i] = {splitmix64(i), i};
  std::nth_element(keyed.begin(), keyed.begin() + static_cast<std::ptrdiff_t>(keep), keyed.end());
  idx.resize(keep);
  for (size_t i = 0; i < keep; ++i) idx[i] = keyed[i].second;
  std::sort(idx.begin(), idx.end());
  return idx;
}

std::string trajectory_view(const ReportInput& in, const std::string& title, const std::array<int, 2>& ax,
                            const std::vector<std::vector<Vec3>>& est, const std::vector<std::vector<Vec3>>& gt,
                            const std::vector<Vec3>& maps) {
  // Range: the trajectories and most map points (they are the surroundings, obstacles included);
  // map points by percentiles, so a few far outliers do not shrink the flight to a dot.
  double lo[2] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  double hi[2] = {-lo[0], -lo[1]};
  size_t used = 0;
  for (const auto* set : {&est, &gt}) {
    for (const auto& piece : *set) {
      for (const auto& p : piece) {
        for (int k = 0; k < 2; ++k) {
          lo[k] = std::min(lo[k], p[ax[static_cast<size_t>(k)]]);
          hi[k] = std::max(hi[k], p[ax[static_cast<size_t>(k)]]);
        }
        ++used;
      }
    }
  }
  if (used == 0 && maps.empty()) return no_data("no positions");
  if (!maps.empty()) {
    for (int k = 0; k < 2; ++k) {
      std::vector<double> v;
      v.reserve(maps.size());
      for (const auto& p : maps) v.push_back(p[ax[static_cast<size_t>(k)]]);
      std::sort(v.begin(), v.end());
      lo[k] = std::min(lo[k], percentile_sorted(v, 0.02));
      hi[k] = std::max(hi[k], percentile_sorted(v, 0.98));
    }
  }
  double rx = hi[0] - lo[0], ry = hi[1] - lo[1];
  if (!finite(rx) || !finite(ry)) return no_data("positions too large to draw");
  double span = std::max(rx, ry);
  if (!(span > 0)) span = 1.0;  // a single point
  const double cx = 0.5 * (lo[0] + hi[0]), cy = 0.5 * (lo[1] + hi[1]);
  rx = std::max(rx, 1e-3 * span) + 0.12 * span;
  ry = std::max(ry, 1e-3 * span) + 0.12 * span;

  // Equal aspect: one scale for both axes; the box height follows the data within limits, and the
  // axis with room to spare is widened.
  constexpr double kW = 530, kLeft = 62, kRight = 16, kTop = 30, kBottom = 46;
  const double w_in = kW - kLeft - kRight;
  const double h_in = std::clamp(w_in * ry / rx, 170.0, 430.0);
  const double s = std::min(w_in / rx, h_in / ry);
  if (!finite(s) || !(s > 0)) return no_data("positions too large to draw");
  PlotBox box;
  box.left = kLeft;
  box.top = kTop;
  box.width = w_in;
  box.height = h_in;
  box.x0 = cx - 0.5 * w_in / s;
  box.x1 = cx + 0.5 * w_in / s;
  box.y0 = cy - 0.5 * h_in / s;
  box.y1 = cy + 0.5 * h_in / s;
  if (!(box.x1 > box.x0) || !(box.y1 > box.y0)) return no_data("positions too large to draw");

  const std::string xn = kAxisName[static_cast<size_t>(ax[0])], yn = kAxisName[static_cast<size_t>(ax[1])];
  std::string out = svg_open(kW, h_in + kTop + kBottom, fmt::format("{} ({}, {})", title, xn, yn));
  auto o = std::back_inserter(out);
  draw_axes(out, box, with_unit(xn, in.position_unit), with_unit(yn, in.position_unit));

  // Map points: faint dots (zero-length round-capped subpaths), at most kMaxMapPoints.
  if (!maps.empty()) {
    std::string d;
    size_t shown = 0;
    for (size_t i : subsample(maps.size(), kMaxMapPoints)) {
      const double x = maps[i][ax[0]], y = maps[i][ax[1]];
      if (!box.contains(x, y)) continue;
      fmt::format_to(std::back_inserter(d), "M{} {}h0", px(box.map_x(x)), px(box.map_y(y)));
      ++shown;
    }
    if (shown > 0) {
      fmt::format_to(o,
                     "<path class=\"mappts\" d=\"{}\" fill=\"none\" stroke=\"{}\" stroke-opacity=\"0.45\" "
                     "stroke-width=\"2.4\" stroke-linecap=\"round\"/>\n",
                     d, kMapColour);
    }
  }
  // The estimate underneath, the ground truth thin and dashed on top: both stay visible where they
  // coincide.
  draw_pieces(out, box, est, ax, "traj-est", kEstColour, "stroke-width=\"2.2\"");
  draw_pieces(out, box, gt, ax, "traj-gt", kGtColour, "stroke-width=\"1.2\" stroke-dasharray=\"5 3\"");
  // Start markers.
  for (const auto& [set, colour] : {std::pair{&gt, kGtColour}, std::pair{&est, kEstColour}}) {
    if (set->empty() || set->front().empty()) continue;
    const Vec3& p = set->front().front();
    fmt::format_to(o, "<circle class=\"start\" cx=\"{}\" cy=\"{}\" r=\"4\" fill=\"#ffffff\" stroke=\"{}\" stroke-width=\"2\"/>\n",
                   px(box.map_x(p[ax[0]])), px(box.map_y(p[ax[1]])), colour);
  }
  std::vector<LegendItem> legend;
  if (!est.empty()) legend.push_back({"estimate", LegendItem::Kind::kLine, kEstColour, ""});
  if (!gt.empty()) legend.push_back({"ground truth", LegendItem::Kind::kLine, kGtColour, "stroke-dasharray=\"5 3\""});
  if (!maps.empty()) legend.push_back({"map points", LegendItem::Kind::kDot, kMapColour, "fill-opacity=\"0.6\""});
  if (!est.empty() || !gt.empty()) {
    legend.push_back({"start", LegendItem::Kind::kDot, "#ffffff", "stroke=\"#4a5262\" stroke-width=\"1.5\""});
  }
  fmt::format_to(o, "<text x=\"{}\" y=\"{}\" font-weight=\"600\" font-size=\"12\">{}</text>\n", px(kLeft), px(17),
                 escape_html(title));
  draw_legend(out, kLeft + 80, 18, legend);
  out += "</svg>\n";
  return out;
}

std::string trajectory_section(const ReportInput& in) {
  std::string out = "<section id=\"trajectory\">\n<h2>Trajectory</h2>\n";
  std::vector<Vec3> est_pts, maps;
  for (const auto& tp : in.trajectory) {
    if (finite(tp.second)) est_pts.push_back(tp.second);
  }
  for (const auto& p : in.map_points) {
    if (finite(p)) maps.push_back(p);
  }
  const auto est = split_pieces(in.trajectory);
  const auto gt = split_pieces(in.ground_truth);
  const bool any_gt = !gt.empty() && !gt.front().empty();
  if (est_pts.empty() && !any_gt && maps.empty()) {
    out += no_data("no trajectory, ground truth or map points");
    out += "</section>\n";
    return out;
  }
  const Views v = choose_views(in, est_pts, maps);
  auto name = [](const std::array<int, 2>& a) {
    return fmt::format("{}-{}", kAxisName[static_cast<size_t>(a[0])], kAxisName[static_cast<size_t>(a[1])]);
  };
  out += fmt::format(
      "<p class=\"note\">{}. Equal scale on both axes; the ring marks the start. Top view {}, side view {}.{}</p>\n",
      any_gt ? "In the ground truth's frame (estimate aligned to it by the run)"
             : "In the map's frame (no ground truth): the top view shows the two axes of largest spread",
      name(v.top), name(v.side),
      maps.size() > kMaxMapPoints ? fmt::format(" Map points: {} of {} shown (a fixed random sample).",
                                                kMaxMapPoints, maps.size())
                                  : std::string());
  out += "<div class=\"views\">\n";
  out += "<div>" + trajectory_view(in, "top view", v.top, est, gt, maps) + "</div>\n";
  out += "<div>" + trajectory_view(in, "side view", v.side, est, gt, maps) + "</div>\n";
  out += "</div>\n</section>\n";
  return out;
}

// ------------------------------------------------------------------------------ distance

std::string warnings_table(const ReportInput& in, const Timebase& tb) {
  if (in.warnings.empty()) return "<p class=\"note\">No warnings were raised.</p>\n";
  std::string out = fmt::format(
      "<table class=\"grid warnings\">\n<tr><th>#</th><th>obstacle id</th><th>start (s)</th><th>end (s)</th>"
      "<th>duration (s)</th><th>lead time (s)</th><th>min distance ({})</th><th>end reason</th></tr>\n",
      escape_html(in.distance_unit));
  int row = 0;
  for (const auto& w : in.warnings) {
    const double s = w.t_start - tb.t0, e = w.t_end - tb.t0;
    std::string lead = w.lead_time == std::numeric_limits<double>::infinity() ? "&infin; (not closing)"
                                                                             : number(w.lead_time);
    fmt::format_to(std::back_inserter(out),
                   "<tr><td>{}</td><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>"
                   "<td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td></tr>\n",
                   ++row, w.obstacle_id, number(s), number(e), number(e - s), lead, number(w.min_distance),
                   escape_html(w.end_reason));
  }
  out += "</table>\n";
  return out;
}

std::string distance_section(const ReportInput& in, const Timebase& tb) {
  std::string out = "<section id=\"distance\">\n<h2>Distance to the nearest obstacle</h2>\n";
  if (!tb.valid) {
    out += no_data("no frames");
    out += warnings_table(in, tb) + "</section>\n";
    return out;
  }
  std::vector<std::pair<double, double>> xy;
  xy.reserve(in.frames.size());
  double dmax = 0.0, dmin = 0.0;
  bool any = false;
  for (size_t i = 0; i < in.frames.size(); ++i) {
    if (!finite(tb.start[i])) continue;
    const auto& d = in.frames[i].nearest_obstacle;
    const double y = d && finite(*d) ? *d : kNaN;
    if (finite(y)) {
      dmax = std::max(dmax, y);
      dmin = std::min(dmin, y);
      any = true;
    }
    xy.emplace_back(tb.start[i], y);
  }
  const bool thresh = in.warning_distance && finite(*in.warning_distance);
  if (thresh) {
    dmax = std::max(dmax, *in.warning_distance);
    dmin = std::min(dmin, *in.warning_distance);
  }
  constexpr double kTop = 30, kH = 210, kBottom = 46;
  PlotBox box = time_box(tb, kTop, kH);
  box.y0 = dmin;
  box.y1 = dmax > dmin ? dmax + 0.08 * (dmax - dmin) : dmin + 1.0;
  if (!finite(box.y1 - box.y0)) {
    box.y0 = 0;
    box.y1 = 1;
  }
  out += svg_open(kTimeW, kTop + kH + kBottom, "distance to the nearest obstacle over time");
  auto o = std::back_inserter(out);
  draw_axes(out, box, time_label(tb), with_unit("distance", in.distance_unit));

  // Warning spans: shaded over the plot's height.
  std::vector<std::pair<double, double>> spans;
  for (const auto& w : in.warnings) {
    if (!finite(w.t_start)) continue;
    const double e = finite(w.t_end) ? w.t_end : tb.t0 + tb.hi;
    spans.emplace_back(box.map_x(w.t_start - tb.t0), box.map_x(e - tb.t0));
  }
  for (const auto& [a, b] : merge_px(spans)) {
    const double l = std::clamp(a, box.left, box.right()), r = std::clamp(b, box.left, box.right());
    fmt::format_to(o, "<rect class=\"warn-span\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\" fill-opacity=\"0.16\"/>\n",
                   px(std::min(l, box.right() - 1)), px(box.top), px(std::max(r - l, 1.0)), px(box.height), kWarnColour);
  }
  // Frames whose warning flag was set: a strip along the top edge.
  std::vector<std::pair<double, double>> flags;
  for (size_t i = 0; i < in.frames.size(); ++i) {
    if (!in.frames[i].warning || !finite(tb.start[i])) continue;
    flags.emplace_back(box.map_x(tb.start[i]), box.map_x(tb.end[i]));
  }
  for (const auto& [a, b] : merge_px(flags)) {
    const double l = std::clamp(a, box.left, box.right()), r = std::clamp(b, box.left, box.right());
    fmt::format_to(o, "<rect class=\"warn-flag\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"5\" fill=\"{}\"/>\n",
                   px(std::min(l, box.right() - 1)), px(box.top), px(std::max(r - l, 1.0)), kWarnColour);
  }
  if (thresh) {
    const double y = box.map_y(*in.warning_distance);
    fmt::format_to(o,
                   "<line class=\"warn-dist\" x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" "
                   "stroke-width=\"1.2\" stroke-dasharray=\"6 4\"/>\n",
                   px(box.left), px(y), px(box.right()), px(y), kWarnColour);
  }
  draw_series(out, box, decimate_min_max(xy, kMaxVertices), "dist", kEstColour, "stroke-width=\"1.5\"");
  if (!any) {
    fmt::format_to(o, "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"14\" fill=\"#6b7280\">no data: no obstacle was seen</text>\n",
                   px(box.left + box.width / 2), px(box.top + box.height / 2));
  }
  std::vector<LegendItem> legend = {{"nearest obstacle", LegendItem::Kind::kLine, kEstColour, ""},
                                    {"warning", LegendItem::Kind::kBox, kWarnColour, "fill-opacity=\"0.16\""},
                                    {"warning flag (per frame)", LegendItem::Kind::kBox, kWarnColour, ""}};
  if (thresh) {
    legend.push_back({fmt::format("warning distance {}", number(*in.warning_distance)), LegendItem::Kind::kLine,
                      kWarnColour, "stroke-dasharray=\"6 4\""});
  }
  draw_legend(out, box.left, 18, legend);
  out += "</svg>\n";
  out += "<p class=\"note\">Gaps: no obstacle seen in those frames. Shaded: warnings from the warning log; "
         "the strip along the top: frames that ended with a warning active.</p>\n";
  out += "<h3>Warnings</h3>\n" + warnings_table(in, tb) + "</section>\n";
  return out;
}

// ------------------------------------------------------------------------------- corners

std::string level_plot(const ReportInput& in, const Timebase& tb, bool found) {
  constexpr double kTop = 30, kH = 180, kBottom = 46;
  PlotBox box = time_box(tb, kTop, kH);
  std::array<std::vector<std::pair<double, double>>, kLevels> series;
  double ymax = 0;
  for (size_t i = 0; i < in.frames.size(); ++i) {
    if (!finite(tb.start[i])) continue;
    const auto& v = found ? in.frames[i].found : in.frames[i].corners;
    for (size_t l = 0; l < kLevels; ++l) {
      series[l].emplace_back(tb.start[i], v[l]);
      ymax = std::max(ymax, static_cast<double>(v[l]));
    }
  }
  box.y0 = 0;
  box.y1 = ymax > 0 ? ymax * 1.08 : 1.0;
  const char* what = found ? "map points found per level" : "FAST corners per level";
  std::string out = svg_open(kTimeW, kTop + kH + kBottom, what);
  draw_axes(out, box, time_label(tb), found ? "points found" : "corners", true);
  std::vector<LegendItem> legend;
  for (size_t l = 0; l < kLevels; ++l) {
    draw_series(out, box, decimate_min_max(series[l], kMaxVertices), fmt::format("{}{}", found ? "f" : "c", l),
                kLevelColour[l], "stroke-width=\"1.4\"");
    legend.push_back({l == 0 ? std::string("level 0 (full resolution)") : fmt::format("level {}", l),
                      LegendItem::Kind::kLine, kLevelColour[l], ""});
  }
  fmt::format_to(std::back_inserter(out), "<text x=\"{}\" y=\"{}\" font-weight=\"600\" font-size=\"12\">{}</text>\n",
                 px(box.left), px(17), found ? "found" : "detected");
  draw_legend(out, box.left + 80, 18, legend);
  out += "</svg>\n";
  return out;
}

std::string corners_section(const ReportInput& in, const Timebase& tb) {
  std::string out = "<section id=\"corners\">\n<h2>FAST corners per level</h2>\n";
  if (!tb.valid || in.frames.empty()) {
    out += no_data("no frames");
  } else {
    out += level_plot(in, tb, false);
    out += level_plot(in, tb, true);
  }
  out += "</section>\n";
  return out;
}

// -------------------------------------------------------------------------------- status

std::string status_section(const ReportInput& in, const Timebase& tb, const Counts& c) {
  std::string out = "<section id=\"status\">\n<h2>Tracking status</h2>\n";
  if (!tb.valid || in.frames.empty()) {
    out += no_data("no frames");
    out += "</section>\n";
    return out;
  }
  constexpr double kTop = 8, kBand = 34, kBottom = 42;
  PlotBox box = time_box(tb, kTop, kBand);
  // Runs of one status, in pixels.
  struct Run {
    StatusKind k;
    double a, b;
  };
  std::vector<Run> runs;
  for (size_t i = 0; i < in.frames.size(); ++i) {
    if (!finite(tb.start[i]) || !(tb.end[i] > tb.start[i])) continue;
    const StatusKind k = status_kind(in.frames[i].status);
    const double a = tb.start[i], b = tb.end[i];
    if (!runs.empty() && runs.back().k == k && a <= runs.back().b + 1e-12) {
      runs.back().b = std::max(runs.back().b, b);
    } else {
      runs.push_back({k, a, b});
    }
  }
  if (runs.size() > kMaxBandRuns) {
    // Too many changes to draw one by one: one colour per pixel column, the most frequent status.
    const auto cols = static_cast<size_t>(box.width);
    std::vector<std::array<size_t, kStatusKinds>> hist(cols);
    for (size_t i = 0; i < in.frames.size(); ++i) {
      if (!finite(tb.start[i])) continue;
      auto col = static_cast<size_t>(std::clamp(tb.start[i] / tb.hi, 0.0, 1.0) * static_cast<double>(cols));
      col = std::min(col, cols - 1);
      ++hist[col][status_kind(in.frames[i].status)];
    }
    runs.clear();
    const double w = tb.hi / static_cast<double>(cols);
    for (size_t col = 0; col < cols; ++col) {
      const auto& h = hist[col];
      const auto best = std::max_element(h.begin(), h.end());
      if (*best == 0) continue;
      const auto k = static_cast<StatusKind>(best - h.begin());
      const double a = static_cast<double>(col) * w, b = a + w;
      if (!runs.empty() && runs.back().k == k && a <= runs.back().b + 1e-9 * tb.hi) {
        runs.back().b = b;
      } else {
        runs.push_back({k, a, b});
      }
    }
  }
  out += svg_open(kTimeW, kTop + kBand + kBottom, "tracking status over time");
  auto o = std::back_inserter(out);
  fmt::format_to(o, "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#ffffff\" stroke=\"#c3cad5\"/>\n",
                 px(box.left), px(box.top), px(box.width), px(box.height));
  for (const auto& r : runs) {
    const double a = box.map_x(r.a), b = box.map_x(r.b);
    if (!(b > a)) continue;
    fmt::format_to(o, "<rect class=\"st-{}\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"/>\n",
                   kStatusName[r.k], px(a), px(box.top), px(b - a), px(box.height), kStatusColour[r.k]);
  }
  double step = 1;
  const auto ticks = detail::nice_ticks(box.x0, box.x1, static_cast<int>(box.width / 90), &step);
  for (double v : ticks) {
    const double x = box.map_x(v);
    fmt::format_to(o, "<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"#4a5262\"/>", px(x),
                   px(box.bottom()), px(box.bottom() + 4));
    fmt::format_to(o, "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" fill=\"#4a5262\">{}</text>", px(x),
                   px(box.bottom() + 15), detail::tick_label(v, step));
  }
  fmt::format_to(o, "\n<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"12\">{}</text>\n",
                 px(box.left + box.width / 2), px(box.bottom() + 33), time_label(tb));
  out += "</svg>\n";

  const double n = static_cast<double>(in.frames.size());
  out += "<table class=\"grid status\">\n<tr><th>status</th><th>frames</th><th>fraction of frames</th></tr>\n";
  for (int k = 0; k < kStatusKinds; ++k) {
    const size_t m = c.status[static_cast<size_t>(k)];
    if (k == kOther && m == 0) continue;
    fmt::format_to(o,
                   "<tr class=\"st-row-{0}\"><td><span class=\"sw\" style=\"background:{1}\"></span>{0}</td>"
                   "<td class=\"num\">{2}</td><td class=\"num\">{3}</td></tr>\n",
                   kStatusName[static_cast<size_t>(k)], kStatusColour[static_cast<size_t>(k)], m,
                   pct(static_cast<double>(m), n));
  }
  out += "</table>\n</section>\n";
  return out;
}

// -------------------------------------------------------------------------------- timing

std::string timing_section(const Counts& c) {
  std::string out = "<section id=\"timing\">\n<h2>Tracking time</h2>\n";
  const auto& v = c.tracking_ms;
  if (v.empty()) {
    out += no_data("no tracking times");
    out += "</section>\n";
    return out;
  }
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  const double median = percentile_sorted(v, 0.5), p95 = percentile_sorted(v, 0.95);
  const double p99 = percentile_sorted(v, 0.99);
  // Bins: about 30 of a nice width from 0 (or the minimum, when far from 0) to the 99th percentile;
  // the slowest 1 % go into one overflow bar so a single stall does not flatten the histogram.
  const double hi_data = std::max(v.size() >= 50 ? p99 : v.back(), std::isfinite(mean) ? mean : v.back());
  // From 0 when the fastest frame is close to it, else from the fastest (no wide empty stretch).
  double lo = v.front() >= 0 && v.front() <= 0.2 * hi_data ? 0.0 : v.front();
  double width = detail::nice_step((hi_data - lo) / 30.0);
  if (!(hi_data - lo > 0)) width = detail::nice_step(std::max(std::fabs(hi_data) * 0.05, 0.01));
  const double start = std::floor(lo / width) * width;
  auto nbins = static_cast<size_t>(std::floor((hi_data - start) / width)) + 1;
  nbins = std::clamp<size_t>(nbins, 1, 200);
  const double end = start + static_cast<double>(nbins) * width;
  std::vector<size_t> counts(nbins, 0);
  size_t overflow = 0, underflow = 0;
  for (double x : v) {
    if (x >= end) {
      ++overflow;
      continue;
    }
    const double k = std::floor((x - start) / width);
    if (k < 0) {
      ++underflow;
      continue;
    }
    counts[std::min(static_cast<size_t>(k), nbins - 1)] += 1;
  }
  const size_t cmax = std::max(*std::max_element(counts.begin(), counts.end()), overflow);

  constexpr double kTop = 30, kH = 200, kBottom = 46;
  PlotBox box = time_box(Timebase{}, kTop, kH);
  box.x0 = start;
  box.x1 = overflow > 0 ? end + 2 * width : end;
  box.y0 = 0;
  box.y1 = static_cast<double>(cmax) * 1.12 + 0.5;
  out += svg_open(kTimeW, kTop + kH + kBottom, "histogram of tracking times");
  auto o = std::back_inserter(out);
  draw_axes(out, box, "tracking time per frame (ms)", "frames", true);
  for (size_t k = 0; k < nbins; ++k) {
    if (counts[k] == 0) continue;
    const double a = box.map_x(start + static_cast<double>(k) * width);
    const double b = box.map_x(start + static_cast<double>(k + 1) * width);
    const double y = box.map_y(static_cast<double>(counts[k]));
    fmt::format_to(o, "<rect class=\"bin\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#5b8fd9\" stroke=\"#ffffff\" stroke-width=\"0.5\"><title>{}</title></rect>\n",
                   px(a), px(y), px(std::max(b - a, 0.5)), px(box.bottom() - y),
                   fmt::format("{} to {} ms: {} frames", value_text(start + static_cast<double>(k) * width, 3),
                               value_text(start + static_cast<double>(k + 1) * width, 3), counts[k]));
  }
  if (overflow > 0) {
    const double a = box.map_x(end + 0.5 * width), b = box.map_x(end + 1.5 * width);
    const double y = box.map_y(static_cast<double>(overflow));
    fmt::format_to(o, "<rect class=\"bin-over\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#9aa5b8\"/>\n", px(a),
                   px(y), px(std::max(b - a, 0.5)), px(box.bottom() - y));
    fmt::format_to(o, "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" fill=\"#4a5262\">&#8805;{}</text>\n",
                   px(0.5 * (a + b)), px(y - 4), detail::tick_label(end, width));
  }
  struct Mark {
    const char* name;
    double x;
    const char* dash;
    const char* colour;
  };
  const Mark marks[] = {{"median", median, "", "#1d2330"}, {"mean", mean, "6 3", "#b23a48"}, {"p95", p95, "2 3", "#7a4fb3"}};
  int row = 0;
  for (const auto& m : marks) {
    if (!finite(m.x)) continue;
    const double x = box.map_x(std::min(m.x, box.x1));
    fmt::format_to(o, "<line class=\"mark\" x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"{3}\" stroke-width=\"1.6\" stroke-dasharray=\"{4}\"/>\n",
                   px(x), px(box.top), px(box.bottom()), m.colour, *m.dash ? m.dash : "none");
    const bool right = x > box.left + 0.8 * box.width;
    fmt::format_to(o, "<text x=\"{}\" y=\"{}\" text-anchor=\"{}\" fill=\"{}\">{} {} ms</text>\n",
                   px(right ? x - 4 : x + 4), px(box.top + 14 + 14 * row), right ? "end" : "start", m.colour, m.name,
                   value_text(m.x, 2));
    ++row;
  }
  out += "</svg>\n";
  out += fmt::format(
      "<p class=\"note\">{} frames; bins of {} ms. Median {} ms, mean {} ms, p95 {} ms, max {} ms.{}</p>\n", v.size(),
      detail::tick_label(width, width), value_text(median, 2), value_text(mean, 2), value_text(p95, 2),
      value_text(v.back(), 2),
      overflow > 0 ? fmt::format(" The {} frames at or above {} ms are in the last bar.", overflow,
                                 detail::tick_label(end, width))
                   : std::string());
  (void)underflow;  // cannot happen: start <= the minimum
  out += "</section>\n";
  return out;
}

constexpr const char* kCss = R"(
:root{color-scheme:light}
*{box-sizing:border-box}
body{margin:0;background:#eef1f5;color:#1d2330;font:14px/1.45 system-ui,-apple-system,"Segoe UI",Roboto,"Helvetica Neue",Arial,sans-serif}
main{max-width:1140px;margin:0 auto;padding:14px 18px 40px}
header h1{font-size:22px;margin:6px 0 0;overflow-wrap:anywhere}
header p{margin:2px 0 8px;color:#5a6372}
nav{font-size:13px;margin-bottom:6px}
nav a{color:#1f5fbf;text-decoration:none;margin-right:14px}
section{background:#fff;border:1px solid #d9dee7;border-radius:6px;padding:12px 16px 14px;margin:12px 0}
h2{font-size:17px;margin:0 0 8px}
h3{font-size:14px;margin:12px 0 6px;color:#394150}
table{border-collapse:collapse;font-size:13px}
th,td{padding:3px 10px;border-bottom:1px solid #e6e9ef;text-align:left;vertical-align:top}
table.kv th{font-weight:500;color:#4a5262;background:none;padding-left:0}
table.grid th{background:#f0f3f7;font-weight:600}
td.num{text-align:right;font-variant-numeric:tabular-nums}
.cols{display:flex;flex-wrap:wrap;gap:8px 48px}
.views{display:flex;flex-wrap:wrap;gap:10px}
svg{display:block;max-width:100%;height:auto}
.note{color:#5a6372;font-size:12.5px;margin:6px 0}
.nodata{border:1px dashed #b9c0cc;border-radius:4px;color:#6b7280;padding:28px;text-align:center;margin:6px 0}
.sw{display:inline-block;width:12px;height:12px;border-radius:2px;margin-right:6px;vertical-align:-1px}
@media print{
  body{background:#fff;font-size:12px}
  main{max-width:none;padding:0}
  nav{display:none}
  section{border:none;padding:0;margin:0 0 14px;break-inside:avoid}
  *{-webkit-print-color-adjust:exact;print-color-adjust:exact}
}
)";

}  // namespace

std::string render_report(const ReportInput& input) {
  const Timebase tb = make_timebase(input);
  const Counts c = count(input);
  const std::string title = escape_html(input.title.empty() ? std::string("AeroPTAM run") : input.title);
  std::string out;
  out.reserve(64 * 1024);
  out += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
         "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  out += "<title>" + title + " &#8212; AeroPTAM report</title>\n<style>" + kCss + "</style>\n</head>\n<body>\n<main>\n";
  out += "<header><h1>" + title + "</h1><p>AeroPTAM run report</p></header>\n";
  out += "<nav><a href=\"#summary\">Summary</a><a href=\"#trajectory\">Trajectory</a>"
         "<a href=\"#distance\">Obstacle distance</a><a href=\"#corners\">FAST corners</a>"
         "<a href=\"#status\">Tracking status</a><a href=\"#timing\">Tracking time</a></nav>\n";
  out += summary_section(input, c, tb);
  out += trajectory_section(input);
  out += distance_section(input, tb);
  out += corners_section(input, tb);
  out += status_section(input, tb, c);
  out += timing_section(c);
  out += "</main>\n</body>\n</html>\n";
  return out;
}

Status write_report(const std::filesystem::path& path, const ReportInput& input) {
  return io::write_text_atomic(path, render_report(input));
}

}  // namespace aeroptam::report
