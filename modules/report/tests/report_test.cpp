// The run report: a self-contained page (no script, no external resource), every section present,
// SVG coordinates finite and inside their viewBox, values on the page equal to the input's,
// bounded plot sizes, robustness to empty and non-finite input, atomic writing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "aeroptam/report/report.hpp"

namespace aeroptam::report {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ------------------------------------------------------------------------------ fixtures

/// 100 frames at 10 Hz (t = 0 .. 9.9 s): status 10 initialising, 40 good, 20 dodgy, 10 lost,
/// 20 good; a warning 2..3 s (flags set on those frames) and one 6..6.5 s that was not closing;
/// a circle of radius 2 m at height 1 m as trajectory and ground truth.
ReportInput make_input() {
  ReportInput in;
  in.title = "Flight <A> & \"B\" 'c'";
  in.summary = {{"input", "sim/approach"}, {"note", "<b>bold?</b>"}};
  in.position_unit = "m";
  in.distance_unit = "m";
  in.warning_distance = 1.1;
  for (int i = 0; i < 100; ++i) {
    FrameRow f;
    f.t = 0.1 * i;
    f.status = i < 10 ? "initialising" : i < 50 ? "good" : i < 70 ? "dodgy" : i < 80 ? "lost" : "good";
    f.tracking_ms = 3.0 + 0.5 * (i % 10);
    f.corners = {400 - i, 200, 100 + i, 50};
    f.found = {100, 60, 30, 10};
    if (i >= 10 && i < 90) f.nearest_obstacle = 0.5 + std::fabs(f.t - 2.5);
    f.warning = i >= 20 && i < 30;
    in.frames.push_back(f);
    const double a = 2 * kPi * i / 100.0;
    in.trajectory.emplace_back(f.t, Vec3(2 * std::cos(a), 2 * std::sin(a), 1.0));
    in.ground_truth.emplace_back(f.t, Vec3(2.02 * std::cos(a), 2.02 * std::sin(a), 1.0 + 0.05 * std::sin(a)));
  }
  for (int k = 0; k < 300; ++k) {
    const double a = 2 * kPi * k / 300.0;
    in.map_points.emplace_back(3 * std::cos(a), 3 * std::sin(a), 0.5 + 0.001 * k);
  }
  in.warnings.push_back({7, 2.0, 3.0, 1.5, 0.8, "clear"});
  in.warnings.push_back({9, 6.0, 6.5, kInf, 1.25, "lost"});
  return in;
}

// ------------------------------------------------------------------------------- parsing

struct Svg {
  double w = 0, h = 0;
  std::string text;   ///< the whole <svg ...>...</svg>
  std::string label;  ///< aria-label
};

std::vector<Svg> svgs(const std::string& html) {
  std::vector<Svg> out;
  size_t pos = 0;
  while ((pos = html.find("<svg", pos)) != std::string::npos) {
    const size_t end = html.find("</svg>", pos);
    if (end == std::string::npos) {
      ADD_FAILURE() << "unterminated <svg>";
      break;
    }
    Svg s;
    s.text = html.substr(pos, end + 6 - pos);
    const std::string open = s.text.substr(0, s.text.find('>'));
    // Plain scanning (GCC 12's <regex> trips -Wmaybe-uninitialized under ASan at -O2).
    const auto vb = open.find("viewBox=\"0 0 ");
    if (vb != std::string::npos) {
      std::istringstream in(open.substr(vb + 13));
      in >> s.w >> s.h;
      if (!in) ADD_FAILURE() << "svg with a bad viewBox";
    } else {
      ADD_FAILURE() << "svg without viewBox";
    }
    const auto lab = open.find("aria-label=\"");
    if (lab != std::string::npos) {
      const auto q = open.find('"', lab + 12);
      if (q != std::string::npos) s.label = open.substr(lab + 12, q - lab - 12);
    }
    out.push_back(std::move(s));
    pos = end;
  }
  return out;
}

const Svg* find_svg(const std::vector<Svg>& all, const std::string& label_prefix) {
  for (const auto& s : all) {
    if (s.label.rfind(label_prefix, 0) == 0) return &s;
  }
  return nullptr;
}

/// Strict number parse: the whole string is one finite decimal number.
bool parse_number(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(*v);
}

std::vector<std::pair<double, double>> parse_points(const std::string& points) {
  std::vector<std::pair<double, double>> out;
  std::istringstream is(points);
  std::string pair;
  while (is >> pair) {
    const size_t comma = pair.find(',');
    double x = kNaN, y = kNaN;
    EXPECT_NE(comma, std::string::npos) << pair;
    if (comma == std::string::npos) continue;
    EXPECT_TRUE(parse_number(pair.substr(0, comma), &x)) << pair;
    EXPECT_TRUE(parse_number(pair.substr(comma + 1), &y)) << pair;
    out.emplace_back(x, y);
  }
  return out;
}

/// Attributes name="value" of a text, in order (a plain scanner: std::regex recurses per
/// character and overflows the stack on long path data).
std::vector<std::pair<std::string, std::string>> attributes(const std::string& text) {
  std::vector<std::pair<std::string, std::string>> out;
  size_t pos = 0;
  while ((pos = text.find("=\"", pos)) != std::string::npos) {
    size_t b = pos;
    while (b > 0 && (std::isalnum(static_cast<unsigned char>(text[b - 1])) || text[b - 1] == '-')) --b;
    const size_t end = text.find('"', pos + 2);
    if (end == std::string::npos) break;
    if (b < pos && b > 0 && std::isspace(static_cast<unsigned char>(text[b - 1]))) {
      out.emplace_back(text.substr(b, pos - b), text.substr(pos + 2, end - pos - 2));
    }
    pos = end + 1;
  }
  return out;
}

/// Whether `text` holds nan or inf as a word (any case), e.g. "nan", "-inf", ">NaN<".
bool has_non_finite_word(const std::string& text, std::string* where = nullptr) {
  std::string lower = text;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  for (const char* word : {"nan", "inf"}) {
    for (size_t p = lower.find(word); p != std::string::npos; p = lower.find(word, p + 1)) {
      const bool before = p > 0 && std::isalpha(static_cast<unsigned char>(lower[p - 1]));
      const bool after = p + 3 < lower.size() && std::isalpha(static_cast<unsigned char>(lower[p + 3]));
      if (!before && !after) {
        if (where != nullptr) *where = text.substr(p > 20 ? p - 20 : 0, 40);
        return true;
      }
    }
  }
  return false;
}

/// Every coordinate-like attribute, polyline vertex and path vertex of `s` is a finite number
/// inside the viewBox, and no attribute value reads nan/inf.
void expect_geometry_valid(const Svg& s) {
  SCOPED_TRACE(s.label);
  ASSERT_GT(s.w, 0);
  ASSERT_GT(s.h, 0);
  size_t checked = 0;
  for (const auto& [name, value] : attributes(s.text)) {
    std::string where;
    EXPECT_FALSE(has_non_finite_word(value, &where)) << name << ": " << where;
    double v = 0;
    if (name == "x" || name == "x1" || name == "x2" || name == "cx" || name == "width") {
      ASSERT_TRUE(parse_number(value, &v)) << name << "=" << value;
      EXPECT_GE(v, 0) << name;
      EXPECT_LE(v, s.w) << name;
      ++checked;
    } else if (name == "y" || name == "y1" || name == "y2" || name == "cy" || name == "height") {
      ASSERT_TRUE(parse_number(value, &v)) << name << "=" << value;
      EXPECT_GE(v, 0) << name;
      EXPECT_LE(v, s.h) << name;
      ++checked;
    } else if (name == "r" || name == "stroke-width") {
      ASSERT_TRUE(parse_number(value, &v)) << name << "=" << value;
      EXPECT_GT(v, 0);
      EXPECT_LT(v, 10);
    } else if (name == "points") {
      const auto pts = parse_points(value);
      EXPECT_GE(pts.size(), 2u);
      for (const auto& [x, y] : pts) {
        EXPECT_GE(x, 0);
        EXPECT_LE(x, s.w);
        EXPECT_GE(y, 0);
        EXPECT_LE(y, s.h);
      }
      checked += pts.size();
    } else if (name == "d") {
      // Map-point paths: "M<x> <y>h0" repeated, nothing else.
      size_t p = 0;
      while (p < value.size()) {
        ASSERT_EQ(value[p], 'M') << value.substr(p, 40);
        const size_t sp = value.find(' ', p);
        const size_t h = value.find("h0", p);
        ASSERT_TRUE(sp != std::string::npos && h != std::string::npos && sp < h) << value.substr(p, 40);
        double x = 0, y = 0;
        ASSERT_TRUE(parse_number(value.substr(p + 1, sp - p - 1), &x)) << value.substr(p, 40);
        ASSERT_TRUE(parse_number(value.substr(sp + 1, h - sp - 1), &y)) << value.substr(p, 40);
        EXPECT_TRUE(x >= 0 && x <= s.w && y >= 0 && y <= s.h) << x << "," << y;
        ++checked;
        p = h + 2;
      }
    }
  }
  EXPECT_GT(checked, 0u);
}

/// Elements `<tag ... class="cls" ...>` of an SVG, as their attribute text.
std::vector<std::string> elements(const std::string& text, const std::string& tag, const std::string& cls) {
  std::vector<std::string> out;
  const std::string open = "<" + tag + " class=\"" + cls + "\"";
  size_t pos = 0;
  while ((pos = text.find(open, pos)) != std::string::npos) {
    const size_t end = text.find('>', pos);
    out.push_back(text.substr(pos, end - pos));
    pos = end;
  }
  return out;
}

double attribute(const std::string& element, const std::string& name) {
  for (const auto& [n, value] : attributes(element)) {
    double v = kNaN;
    if (n == name) return parse_number(value, &v) ? v : kNaN;
  }
  return kNaN;
}

/// All polyline vertices of class `cls` (summed over the pieces of a series).
std::vector<std::pair<double, double>> series_vertices(const Svg& s, const std::string& cls) {
  std::vector<std::pair<double, double>> out;
  for (const auto& e : elements(s.text, "polyline", cls)) {
    const size_t p = e.find("points=\"");
    const auto pts = parse_points(e.substr(p + 8, e.find('"', p + 8) - p - 8));
    out.insert(out.end(), pts.begin(), pts.end());
  }
  return out;
}

size_t count_of(const std::string& hay, const std::string& needle) {
  size_t n = 0;
  for (size_t p = hay.find(needle); p != std::string::npos; p = hay.find(needle, p + 1)) ++n;
  return n;
}

const char* const kHeadings[] = {"<h2>Summary</h2>",
                                 "<h2>Trajectory</h2>",
                                 "<h2>Distance to the nearest obstacle</h2>",
                                 "<h2>FAST corners per level</h2>",
                                 "<h2>Tracking status</h2>",
                                 "<h2>Tracking time</h2>"};

void expect_valid_page(const std::string& html) {
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("<meta charset=\"utf-8\">"), std::string::npos);
  EXPECT_EQ(html.substr(html.size() - 8), "</html>\n");
  for (const char* h : kHeadings) EXPECT_NE(html.find(h), std::string::npos) << h;
  for (const auto& s : svgs(html)) expect_geometry_valid(s);
  // No number on the page is written as nan/inf.
  std::string where;
  EXPECT_FALSE(has_non_finite_word(html, &where)) << where;
}

// --------------------------------------------------------------------------------- tests

TEST(Report, SelfContainedNoScriptNoExternalReference) {
  const std::string html = render_report(make_input());
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("<img"), std::string::npos);
  EXPECT_EQ(html.find("<iframe"), std::string::npos);
  EXPECT_EQ(html.find("@import"), std::string::npos);
  EXPECT_EQ(html.find("url("), std::string::npos);
  EXPECT_EQ(html.find("src="), std::string::npos);
  // The only URL is the SVG namespace name (an identifier, never fetched).
  std::string stripped = html;
  const std::string ns = "xmlns=\"http://www.w3.org/2000/svg\"";
  EXPECT_GT(count_of(stripped, ns), 0u);
  for (size_t p; (p = stripped.find(ns)) != std::string::npos;) stripped.erase(p, ns.size());
  EXPECT_EQ(stripped.find("http:"), std::string::npos);
  EXPECT_EQ(stripped.find("https:"), std::string::npos);
  EXPECT_EQ(stripped.find("//"), std::string::npos);
  // Links only to anchors on the page, and every anchor exists.
  size_t links = 0;
  for (const auto& [name, target] : attributes(html)) {
    if (name != "href") continue;
    ASSERT_FALSE(target.empty());
    EXPECT_EQ(target[0], '#') << target;
    EXPECT_NE(html.find("id=\"" + target.substr(1) + "\""), std::string::npos) << target;
    ++links;
  }
  EXPECT_EQ(links, 6u);
}

TEST(Report, EverySectionAndValidGeometry) {
  const std::string html = render_report(make_input());
  expect_valid_page(html);
  const auto all = svgs(html);
  // top view, side view, distance, corners, found, status band, histogram
  EXPECT_EQ(all.size(), 7u);
  EXPECT_EQ(count_of(html, "no data"), 0u);
  for (const char* label : {"top view", "side view", "distance", "FAST corners", "map points found",
                            "tracking status", "histogram"}) {
    EXPECT_NE(find_svg(all, label), nullptr) << label;
  }
  // FAST corners: one line per level, drawn with one vertex per frame (100 < the vertex cap).
  const Svg* corners = find_svg(all, "FAST corners");
  ASSERT_NE(corners, nullptr);
  for (int l = 0; l < kLevels; ++l) {
    EXPECT_EQ(series_vertices(*corners, "c" + std::to_string(l)).size(), 100u) << l;
  }
  EXPECT_NE(corners->text.find("level 3"), std::string::npos);
  // Level 0 falls (400 - i), level 2 rises (100 + i): pixel y (down) goes the other way.
  const auto c0 = series_vertices(*corners, "c0"), c2 = series_vertices(*corners, "c2");
  EXPECT_LT(c0.front().second, c0.back().second);
  EXPECT_GT(c2.front().second, c2.back().second);
}

TEST(Report, SummaryHasCallerRowsAndComputedValues) {
  const std::string html = render_report(make_input());
  EXPECT_NE(html.find("<th>input</th><td>sim/approach</td>"), std::string::npos);
  EXPECT_NE(html.find("<th>note</th><td>&lt;b&gt;bold?&lt;/b&gt;</td>"), std::string::npos);
  EXPECT_NE(html.find("<th>frames</th><td>100</td>"), std::string::npos);
  // good 60 + dodgy 20 of 100.
  EXPECT_NE(html.find("<th>tracked (good or dodgy)</th><td>80.0 % (80 of 100 frames)</td>"), std::string::npos);
  EXPECT_NE(html.find("<th>good frames</th><td>60 (60.0 %)</td>"), std::string::npos);
  EXPECT_NE(html.find("<th>dodgy frames</th><td>20 (20.0 %)</td>"), std::string::npos);
  EXPECT_NE(html.find("<th>lost frames</th><td>10 (10.0 %)</td>"), std::string::npos);
  EXPECT_NE(html.find("<th>warnings</th><td>2</td>"), std::string::npos);
  EXPECT_NE(html.find("<th>frames with a warning active</th><td>10</td>"), std::string::npos);
  // tracking_ms = 3.0 .. 7.5 in steps of 0.5, ten each: median 5.25, p95 7.5, max 7.5.
  EXPECT_NE(html.find("<td>5.25 / 7.50 / 7.50 ms</td>"), std::string::npos);
  // nearest distance 0.5 + |t - 2.5| is smallest (0.5) at t = 2.5.
  EXPECT_NE(html.find("<th>nearest obstacle distance (min)</th><td>0.500 m</td>"), std::string::npos);
}

TEST(Report, TitleIsEscaped) {
  const std::string html = render_report(make_input());
  const std::string escaped = "Flight &lt;A&gt; &amp; &quot;B&quot; &#39;c&#39;";
  EXPECT_NE(html.find("<h1>" + escaped + "</h1>"), std::string::npos);
  EXPECT_NE(html.find("<title>" + escaped), std::string::npos);
  EXPECT_EQ(html.find("<A>"), std::string::npos);
  EXPECT_EQ(html.find("\"B\""), std::string::npos);

  EXPECT_EQ(escape_html("a<b>&\"c\"'"), "a&lt;b&gt;&amp;&quot;c&quot;&#39;");
  EXPECT_EQ(escape_html("Z\xC3\xBCrich \xE2\x86\x92 \xF0\x9F\x9A\x81"), "Z\xC3\xBCrich \xE2\x86\x92 \xF0\x9F\x9A\x81");
  // Invalid UTF-8 (lone continuation, overlong, truncated) and control characters become U+FFFD.
  EXPECT_EQ(escape_html("a\x80" "b"), "a\xEF\xBF\xBD" "b");
  EXPECT_EQ(escape_html("\xC0\xAF"), "\xEF\xBF\xBD\xEF\xBF\xBD");
  EXPECT_EQ(escape_html("x\xE2\x86"), "x\xEF\xBF\xBD\xEF\xBF\xBD");
  EXPECT_EQ(escape_html(std::string("a\0b", 3)), "a\xEF\xBF\xBD" "b");
  EXPECT_EQ(escape_html("tab\tnew\nline"), "tab\tnew\nline");
}

TEST(Report, StatusBandFractionsMatchInput) {
  const std::string html = render_report(make_input());
  const auto all = svgs(html);
  const Svg* band = find_svg(all, "tracking status");
  ASSERT_NE(band, nullptr);
  std::map<std::string, double> width;
  double total = 0;
  for (const char* s : {"initialising", "good", "dodgy", "lost"}) {
    for (const auto& e : elements(band->text, "rect", std::string("st-") + s)) {
      const double w = attribute(e, "width");
      ASSERT_TRUE(std::isfinite(w)) << e;
      width[s] += w;
      total += w;
    }
  }
  ASSERT_GT(total, 0);
  // Frames are evenly spaced, so time fractions equal frame fractions.
  EXPECT_NEAR(width["initialising"] / total, 0.10, 1e-3);
  EXPECT_NEAR(width["good"] / total, 0.60, 1e-3);
  EXPECT_NEAR(width["dodgy"] / total, 0.20, 1e-3);
  EXPECT_NEAR(width["lost"] / total, 0.10, 1e-3);
  // Good is two runs (frames 10..49 and 80..99), the others one each.
  EXPECT_EQ(elements(band->text, "rect", "st-good").size(), 2u);
  EXPECT_EQ(elements(band->text, "rect", "st-lost").size(), 1u);
  // The table states the same fractions.
  EXPECT_NE(html.find("initialising</td><td class=\"num\">10</td><td class=\"num\">10.0 %</td>"), std::string::npos);
  EXPECT_NE(html.find("good</td><td class=\"num\">60</td><td class=\"num\">60.0 %</td>"), std::string::npos);
  EXPECT_NE(html.find("dodgy</td><td class=\"num\">20</td><td class=\"num\">20.0 %</td>"), std::string::npos);
  EXPECT_NE(html.find("lost</td><td class=\"num\">10</td><td class=\"num\">10.0 %</td>"), std::string::npos);
}

TEST(Report, WarningsTableAndShading) {
  const std::string html = render_report(make_input());
  EXPECT_NE(html.find("<tr><td>1</td><td>7</td><td class=\"num\">2.000</td><td class=\"num\">3.000</td>"
                      "<td class=\"num\">1.000</td><td class=\"num\">1.500</td><td class=\"num\">0.800</td>"
                      "<td>clear</td></tr>"),
            std::string::npos);
  EXPECT_NE(html.find("<tr><td>2</td><td>9</td><td class=\"num\">6.000</td><td class=\"num\">6.500</td>"
                      "<td class=\"num\">0.500</td><td class=\"num\">&infin; (not closing)</td>"
                      "<td class=\"num\">1.250</td><td>lost</td></tr>"),
            std::string::npos);
  EXPECT_NE(html.find("<th>min distance (m)</th>"), std::string::npos);

  const auto all = svgs(html);
  const Svg* dist = find_svg(all, "distance");
  ASSERT_NE(dist, nullptr);
  // The plot frame is the first rect; time runs 0 .. 10 s across it.
  const size_t r = dist->text.find("<rect");
  const std::string frame = dist->text.substr(r, dist->text.find('>', r) - r);
  const double left = attribute(frame, "x"), width = attribute(frame, "width");
  ASSERT_GT(width, 0);
  auto t_of = [&](double x) { return (x - left) / width * 10.0; };
  const auto spans = elements(dist->text, "rect", "warn-span");
  ASSERT_EQ(spans.size(), 2u);
  EXPECT_NEAR(t_of(attribute(spans[0], "x")), 2.0, 0.01);
  EXPECT_NEAR(t_of(attribute(spans[0], "x") + attribute(spans[0], "width")), 3.0, 0.01);
  EXPECT_NEAR(t_of(attribute(spans[1], "x")), 6.0, 0.01);
  EXPECT_NEAR(t_of(attribute(spans[1], "x") + attribute(spans[1], "width")), 6.5, 0.01);
  // The per-frame flags (frames 20..29, each lasting 0.1 s) make one strip over 2..3 s.
  const auto flags = elements(dist->text, "rect", "warn-flag");
  ASSERT_EQ(flags.size(), 1u);
  EXPECT_NEAR(t_of(attribute(flags[0], "x")), 2.0, 0.01);
  EXPECT_NEAR(t_of(attribute(flags[0], "x") + attribute(flags[0], "width")), 3.0, 0.01);
  // The distance line is one piece over the frames that saw an obstacle (10..89).
  const auto line = series_vertices(*dist, "dist");
  EXPECT_EQ(line.size(), 80u);
  EXPECT_EQ(elements(dist->text, "polyline", "dist").size(), 1u);
  EXPECT_NEAR(t_of(line.front().first), 1.0, 0.01);
  EXPECT_NEAR(t_of(line.back().first), 8.9, 0.01);
  // The lowest point (smallest distance, largest pixel y) is at t = 2.5 s.
  const auto lowest = std::max_element(line.begin(), line.end(),
                                       [](const auto& a, const auto& b) { return a.second < b.second; });
  EXPECT_NEAR(t_of(lowest->first), 2.5, 0.01);
  EXPECT_EQ(elements(dist->text, "line", "warn-dist").size(), 1u);
}

TEST(Report, TimingHistogramCountsEveryFrameAndMarksStatistics) {
  const std::string html = render_report(make_input());
  const auto all = svgs(html);
  const Svg* hist = find_svg(all, "histogram");
  ASSERT_NE(hist, nullptr);
  // Each bin's <title>...: N frames</title>.
  size_t total = 0, bins = 0;
  for (size_t pos = hist->text.find("<title>"); pos != std::string::npos; pos = hist->text.find("<title>", pos + 1)) {
    const auto end = hist->text.find("</title>", pos);
    if (end == std::string::npos) break;
    const std::string t = hist->text.substr(pos + 7, end - pos - 7);
    const auto colon = t.rfind(": ");
    if (colon == std::string::npos || t.size() < 7 || t.compare(t.size() - 7, 7, " frames") != 0) continue;
    const std::string n = t.substr(colon + 2, t.size() - 7 - colon - 2);
    if (n.empty() || n.find_first_not_of("0123456789") != std::string::npos) continue;
    total += std::stoul(n);
    ++bins;
  }
  EXPECT_EQ(total, 100u);
  EXPECT_EQ(bins, 10u);  // ten distinct values, each in its own bin
  EXPECT_NE(hist->text.find("median 5.25 ms"), std::string::npos);
  EXPECT_NE(hist->text.find("mean 5.25 ms"), std::string::npos);
  EXPECT_NE(hist->text.find("p95 7.50 ms"), std::string::npos);
  EXPECT_EQ(elements(hist->text, "line", "mark").size(), 3u);
}

TEST(Report, TrajectoryViewsUseGroundTruthAxesWithEqualScale) {
  const std::string html = render_report(make_input());
  const auto all = svgs(html);
  const Svg* top = find_svg(all, "top view (x, y)");
  const Svg* side = find_svg(all, "side view (x, z)");
  ASSERT_NE(top, nullptr);
  ASSERT_NE(side, nullptr);
  EXPECT_NE(top->text.find(">x (m)</text>"), std::string::npos);
  EXPECT_NE(top->text.find(">y (m)</text>"), std::string::npos);
  EXPECT_NE(top->text.find(">ground truth</text>"), std::string::npos);
  EXPECT_NE(top->text.find(">estimate</text>"), std::string::npos);
  // The circle is as wide as it is tall on screen (same scale on both axes).
  const auto est = series_vertices(*top, "traj-est");
  ASSERT_EQ(est.size(), 100u);
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  for (const auto& [x, y] : est) {
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  }
  EXPECT_GT(x1 - x0, 100);
  EXPECT_NEAR((x1 - x0) / (y1 - y0), 1.0, 0.01);
  EXPECT_FALSE(series_vertices(*top, "traj-gt").empty());
  // Map points drawn as dots underneath.
  EXPECT_EQ(top->text.find("class=\"mappts\"") < top->text.find("class=\"traj-est\""), true);
  // The view covers the map points too (they surround the flight): nearly all are drawn.
  EXPECT_GE(count_of(top->text, "h0"), 280u);
  EXPECT_LE(count_of(top->text, "h0"), 300u);
}

TEST(Report, TrajectoryViewsWithoutGroundTruthFollowTheSpread) {
  ReportInput in;
  in.title = "spread";
  // Spread: x 10, z 4, y 1 -> top view x against z, side view x against y.
  for (int i = 0; i < 50; ++i) {
    const double s = i / 49.0;
    in.trajectory.emplace_back(0.1 * i, Vec3(10 * s, std::sin(7.0 * s) * 0.5, 4 * s * s));
  }
  const std::string html = render_report(in);
  expect_valid_page(html);
  const auto all = svgs(html);
  EXPECT_NE(find_svg(all, "top view (x, z)"), nullptr);
  EXPECT_NE(find_svg(all, "side view (x, y)"), nullptr);
  EXPECT_NE(html.find(">z (map units)</text>"), std::string::npos);
}

TEST(Report, TrajectoryGapBreaksTheLine) {
  ReportInput in = make_input();
  // Tracking lost between 4 and 6 s: no poses there.
  std::erase_if(in.trajectory, [](const auto& tp) { return tp.first > 4.0 && tp.first < 6.0; });
  const auto all = svgs(render_report(in));
  const Svg* top = find_svg(all, "top view");
  ASSERT_NE(top, nullptr);
  EXPECT_EQ(elements(top->text, "polyline", "traj-est").size(), 2u);
  EXPECT_EQ(elements(top->text, "polyline", "traj-gt").size(), 1u);
}

TEST(Report, EmptyInputSaysNoData) {
  const std::string html = render_report(ReportInput{});
  expect_valid_page(html);
  EXPECT_NE(html.find("<h1>AeroPTAM run</h1>"), std::string::npos);
  EXPECT_EQ(svgs(html).size(), 0u);
  // trajectory, distance, corners, status, timing
  EXPECT_EQ(count_of(html, "class=\"nodata\">no data"), 5u);
  EXPECT_NE(html.find("<th>frames</th><td>0</td>"), std::string::npos);
  EXPECT_NE(html.find("No warnings were raised."), std::string::npos);
}

TEST(Report, NonFiniteInputNeverReachesTheSvg) {
  ReportInput in;
  in.title = "bad numbers";
  in.warning_distance = kNaN;
  for (int i = 0; i < 20; ++i) {
    FrameRow f;
    f.t = i == 3 ? kNaN : 0.05 * i;
    f.status = i % 2 ? "good" : "lost";
    f.tracking_ms = i % 3 == 0 ? kNaN : kInf;
    f.nearest_obstacle = i % 2 ? kNaN : kInf;
    f.warning = i == 5;
    in.frames.push_back(f);
    in.trajectory.emplace_back(f.t, Vec3(kNaN, 0, 0));
    in.ground_truth.emplace_back(f.t, Vec3(0, kInf, 0));
  }
  in.map_points = {Vec3(kNaN, 1, 2), Vec3(kInf, -kInf, 0)};
  in.warnings.push_back({1, kNaN, kInf, kNaN, kNaN, "finish"});
  const std::string html = render_report(in);
  expect_valid_page(html);
  EXPECT_NE(html.find("no data: no trajectory, ground truth or map points"), std::string::npos);
  EXPECT_NE(html.find("no data: no obstacle was seen"), std::string::npos);
  EXPECT_NE(html.find("no data: no tracking times"), std::string::npos);
  EXPECT_NE(html.find("<td class=\"num\">n/a</td>"), std::string::npos);  // the NaN warning's values
}

TEST(Report, AllTimestampsNonFinite) {
  ReportInput in;
  for (int i = 0; i < 5; ++i) {
    FrameRow f;
    f.t = kNaN;
    f.status = "good";
    f.tracking_ms = 2.0 + i;
    in.frames.push_back(f);
  }
  const std::string html = render_report(in);
  expect_valid_page(html);
  EXPECT_EQ(count_of(html, "no data: no frames"), 3u);  // distance, corners, status
  EXPECT_NE(find_svg(svgs(html), "histogram"), nullptr);  // times do not need timestamps
}

TEST(Report, HugeCoordinatesStayInsideTheViewBox) {
  ReportInput in;
  in.trajectory = {{0.0, Vec3(1e308, -1e308, 0)}, {1.0, Vec3(-1e308, 1e308, 1)}};
  in.map_points = {Vec3(1e300, 0, 0)};
  const std::string html = render_report(in);
  expect_valid_page(html);  // either drawn or "no data", never NaN
  EXPECT_NE(html.find("no data: positions too large to draw"), std::string::npos);
}

TEST(Report, SingleFrame) {
  ReportInput in;
  FrameRow f;
  f.t = 1403636579.763555;  // absolute timestamps: the page counts from the first frame
  f.status = "good";
  f.tracking_ms = 4.0;
  f.corners = {300, 150, 80, 40};
  f.nearest_obstacle = 2.0;
  in.frames.push_back(f);
  in.trajectory.emplace_back(f.t, Vec3(1, 2, 3));
  const std::string html = render_report(in);
  expect_valid_page(html);
  const auto all = svgs(html);
  const Svg* band = find_svg(all, "tracking status");
  ASSERT_NE(band, nullptr);
  EXPECT_EQ(elements(band->text, "rect", "st-good").size(), 1u);
  const Svg* dist = find_svg(all, "distance");
  ASSERT_NE(dist, nullptr);
  EXPECT_EQ(elements(dist->text, "circle", "dist").size(), 1u);  // a lone sample is a dot
  EXPECT_NE(html.find("time since the first frame (s)"), std::string::npos);
  EXPECT_NE(html.find("1403636579.763555"), std::string::npos);
  EXPECT_NE(find_svg(all, "top view"), nullptr);
  EXPECT_NE(html.find("good</td><td class=\"num\">1</td><td class=\"num\">100.0 %</td>"), std::string::npos);
}

TEST(Report, LongRunPlotsStayBounded) {
  ReportInput in;
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 0.3);
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    FrameRow f;
    f.t = 0.01 * i;
    f.status = (i / 7) % 3 == 0 ? "dodgy" : (i % 5 == 0 ? "lost" : "good");  // flickers: > 2000 runs
    f.tracking_ms = 3.0 + std::fabs(noise(rng));
    if (i == 777) f.tracking_ms = 500.0;  // one stall
    for (int l = 0; l < kLevels; ++l) f.corners[static_cast<size_t>(l)] = 100 + (i * (l + 1)) % 97;
    if (i % 1000 < 900) f.nearest_obstacle = 5.0 + noise(rng);
    f.warning = i % 50 == 0;
    in.frames.push_back(f);
    const double a = 1e-4 * i;
    in.trajectory.emplace_back(f.t, Vec3(std::cos(a) * 5, std::sin(a) * 5, 0.1 * noise(rng)));
  }
  for (int k = 0; k < 200000; ++k) in.map_points.emplace_back(noise(rng) * 5, noise(rng) * 5, noise(rng));
  const std::string html = render_report(in);
  expect_valid_page(html);
  EXPECT_LT(html.size(), 3u * 1024 * 1024);
  const auto all = svgs(html);
  for (const char* label : {"top view", "side view"}) {
    const Svg* v = find_svg(all, label);
    ASSERT_NE(v, nullptr);
    EXPECT_LE(series_vertices(*v, "traj-est").size(), 2000u);
    EXPECT_LE(count_of(v->text, "h0"), 5000u);
  }
  const Svg* dist = find_svg(all, "distance");
  ASSERT_NE(dist, nullptr);
  const auto d = series_vertices(*dist, "dist");
  EXPECT_LE(d.size(), 2000u);
  EXPECT_GT(d.size(), 500u);
  EXPECT_GE(elements(dist->text, "polyline", "dist").size(), 50u);  // the 100 gaps still show
  const Svg* corners = find_svg(all, "FAST corners");
  ASSERT_NE(corners, nullptr);
  for (int l = 0; l < kLevels; ++l) EXPECT_LE(series_vertices(*corners, "c" + std::to_string(l)).size(), 2000u);
  const Svg* band = find_svg(all, "tracking status");
  ASSERT_NE(band, nullptr);
  EXPECT_LE(count_of(band->text, "<rect class=\"st-"), 2000u);
  // The stall lands in the overflow bar, not in a 500 ms wide axis of empty bins.
  const Svg* hist = find_svg(all, "histogram");
  ASSERT_NE(hist, nullptr);
  EXPECT_EQ(elements(hist->text, "rect", "bin-over").size(), 1u);
}

TEST(Decimate, KeepsMinAndMaxAndBoundsVertices) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<std::pair<double, double>> xy;
  for (int i = 0; i < 100000; ++i) xy.emplace_back(0.001 * i, u(rng));
  xy[12345].second = 9.5;   // a spike
  xy[67890].second = -7.25; // a dip
  const auto dec = decimate_min_max(xy, 2000);
  EXPECT_LE(dec.size(), 2000u);
  EXPECT_GE(dec.size(), 1900u);
  double lo = 1e9, hi = -1e9;
  for (size_t i = 0; i < dec.size(); ++i) {
    ASSERT_TRUE(std::isfinite(dec[i].second));
    lo = std::min(lo, dec[i].second);
    hi = std::max(hi, dec[i].second);
    if (i > 0) {
      EXPECT_GT(dec[i].first, dec[i - 1].first);  // original order kept
    }
  }
  EXPECT_EQ(hi, 9.5);
  EXPECT_EQ(lo, -7.25);
  // Every kept sample is an input sample.
  for (const auto& p : dec) {
    const auto i = static_cast<size_t>(std::lround(p.first / 0.001));
    EXPECT_EQ(xy[i].second, p.second);
  }
  // Each bucket's extremes: the largest value in the first 1 % of samples survives.
  const double first_max = std::max_element(xy.begin(), xy.begin() + 1000, [](auto& a, auto& b) {
                             return a.second < b.second;
                           })->second;
  EXPECT_NE(std::find_if(dec.begin(), dec.end(), [&](auto& p) { return p.second == first_max; }), dec.end());
}

TEST(Decimate, GapsBecomeSingleSeparators) {
  std::vector<std::pair<double, double>> xy;
  for (int i = 0; i < 30000; ++i) {
    const bool gap = i < 100 || (i >= 10000 && i < 12000) || i >= 29900;
    xy.emplace_back(i, gap ? kNaN : std::sin(0.01 * i));
  }
  xy.emplace_back(kNaN, 1.0);  // non-finite x: ignored
  const auto dec = decimate_min_max(xy, 1000);
  size_t finite = 0, separators = 0;
  ASSERT_FALSE(dec.empty());
  EXPECT_TRUE(std::isfinite(dec.front().second));
  EXPECT_TRUE(std::isfinite(dec.back().second));
  for (size_t i = 0; i < dec.size(); ++i) {
    EXPECT_TRUE(std::isfinite(dec[i].first));
    if (std::isfinite(dec[i].second)) {
      ++finite;
    } else {
      ++separators;
      EXPECT_TRUE(std::isfinite(dec[i - 1].second));  // never two in a row, never first
      // The separator sits in the gap 10000..12000, between the samples around it.
      EXPECT_LT(dec[i - 1].first, 10000.0);
      EXPECT_GE(dec[i + 1].first, 12000.0);
    }
  }
  EXPECT_LE(finite, 1000u);
  EXPECT_EQ(separators, 1u);
  // Short series: unchanged (apart from the gap marker).
  const std::vector<std::pair<double, double>> small = {{0, 1}, {1, kNaN}, {2, kNaN}, {3, 4}, {4, 5}};
  const auto same = decimate_min_max(small, 2000);
  ASSERT_EQ(same.size(), 4u);
  EXPECT_EQ(same[0], (std::pair<double, double>(0, 1)));
  EXPECT_TRUE(std::isnan(same[1].second));
  EXPECT_EQ(same[2], (std::pair<double, double>(3, 4)));
  EXPECT_EQ(same[3], (std::pair<double, double>(4, 5)));
}

TEST(WriteReport, WritesAtomicallyAndReportsUnwritablePaths) {
  const auto dir = std::filesystem::path(::testing::TempDir()) / "aeroptam_report_test";
  std::filesystem::remove_all(dir);
  const auto path = dir / "run" / "report.html";
  const ReportInput in = make_input();
  ASSERT_TRUE(write_report(path, in).ok());
  std::ifstream f(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, render_report(in));
  EXPECT_FALSE(std::filesystem::exists(dir / "run" / "report.html.tmp"));
  // A second write replaces the file.
  ReportInput other = in;
  other.title = "second";
  ASSERT_TRUE(write_report(path, other).ok());
  std::ifstream g(path, std::ios::binary);
  const std::string text2((std::istreambuf_iterator<char>(g)), std::istreambuf_iterator<char>());
  EXPECT_NE(text2.find("<h1>second</h1>"), std::string::npos);

  // A path under a regular file cannot be created: an error value naming it, no throw.
  const auto file = dir / "plain_file";
  std::ofstream(file) << "x";
  const auto bad = file / "report.html";
  Status s;
  EXPECT_NO_THROW(s = write_report(bad, in));
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("plain_file"), std::string::npos) << s.error().message;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace aeroptam::report
