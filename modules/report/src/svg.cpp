#include "svg.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>

#include <fmt/format.h>

#include "aeroptam/report/report.hpp"

namespace aeroptam::report {

// ------------------------------------------------------------------------------- escaping

namespace {

constexpr std::string_view kReplacement = "\xEF\xBF\xBD";  // U+FFFD

bool is_cont(unsigned char c) { return (c & 0xC0) == 0x80; }

/// Length of the valid UTF-8 sequence starting at s[i], or 0 when it is not valid (overlong,
/// surrogate, above U+10FFFF, truncated).
size_t utf8_length(std::string_view s, size_t i) {
  const auto c = static_cast<unsigned char>(s[i]);
  auto at = [&](size_t k) { return i + k < s.size() ? static_cast<unsigned char>(s[i + k]) : 0; };
  if (c >= 0xC2 && c <= 0xDF) return is_cont(at(1)) ? 2 : 0;
  if (c >= 0xE0 && c <= 0xEF) {
    const unsigned char c1 = at(1);
    if (!is_cont(c1) || !is_cont(at(2))) return 0;
    if (c == 0xE0 && c1 < 0xA0) return 0;  // overlong
    if (c == 0xED && c1 >= 0xA0) return 0;  // surrogate
    return 3;
  }
  if (c >= 0xF0 && c <= 0xF4) {
    const unsigned char c1 = at(1);
    if (!is_cont(c1) || !is_cont(at(2)) || !is_cont(at(3))) return 0;
    if (c == 0xF0 && c1 < 0x90) return 0;  // overlong
    if (c == 0xF4 && c1 >= 0x90) return 0;  // above U+10FFFF
    return 4;
  }
  return 0;
}

}  // namespace

std::string escape_html(std::string_view text) {
  std::string out;
  out.reserve(text.size() + text.size() / 8 + 8);
  size_t i = 0;
  while (i < text.size()) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      switch (c) {
        case '&': out += "&amp;"; break;
        case '<': out += "&lt;"; break;
        case '>': out += "&gt;"; break;
        case '"': out += "&quot;"; break;
        case '\'': out += "&#39;"; break;
        default:
          if ((c < 0x20 && c != '\t' && c != '\n') || c == 0x7F) {
            out += kReplacement;
          } else {
            out += static_cast<char>(c);
          }
      }
      ++i;
      continue;
    }
    const size_t n = utf8_length(text, i);
    if (n == 0) {
      out += kReplacement;
      ++i;
    } else {
      out.append(text.substr(i, n));
      i += n;
    }
  }
  return out;
}

// ----------------------------------------------------------------------------- decimation

std::vector<std::pair<double, double>> decimate_min_max(const std::vector<std::pair<double, double>>& xy,
                                                        size_t max_vertices) {
  const double kNaN = std::numeric_limits<double>::quiet_NaN();
  max_vertices = std::max<size_t>(max_vertices, 2);
  std::vector<std::pair<double, double>> in;
  in.reserve(xy.size());
  size_t finite = 0;
  for (const auto& p : xy) {
    if (!std::isfinite(p.first)) continue;
    in.push_back(p);
    if (std::isfinite(p.second)) ++finite;
  }

  std::vector<std::pair<double, double>> out;
  auto gap = [&](double x) {
    if (!out.empty() && std::isfinite(out.back().second)) out.emplace_back(x, kNaN);
  };
  if (finite <= max_vertices) {
    out.reserve(in.size());
    for (const auto& p : in) {
      if (std::isfinite(p.second)) {
        out.push_back(p);
      } else {
        gap(p.first);
      }
    }
  } else {
    const size_t n = in.size();
    const size_t buckets = max_vertices / 2;
    out.reserve(max_vertices + buckets);
    for (size_t b = 0; b < buckets; ++b) {
      const size_t begin = b * n / buckets;
      const size_t end = (b + 1) * n / buckets;
      if (begin >= end) continue;
      size_t imin = end, imax = end;
      for (size_t i = begin; i < end; ++i) {
        const double y = in[i].second;
        if (!std::isfinite(y)) continue;
        if (imin == end || y < in[imin].second) imin = i;
        if (imax == end || y > in[imax].second) imax = i;
      }
      if (imin == end) {  // all gap
        gap(in[begin].first);
        continue;
      }
      if (!std::isfinite(in[begin].second)) gap(in[begin].first);
      const size_t first = std::min(imin, imax), second = std::max(imin, imax);
      out.push_back(in[first]);
      if (second != first) out.push_back(in[second]);
      if (!std::isfinite(in[end - 1].second)) gap(in[end - 1].first);
    }
  }
  if (!out.empty() && !std::isfinite(out.back().second)) out.pop_back();
  return out;
}

namespace detail {

std::vector<Vec2> decimate_path(const std::vector<Vec2>& path, size_t max_vertices) {
  max_vertices = std::max<size_t>(max_vertices, 6);
  if (path.size() <= max_vertices) return path;
  const size_t n = path.size();
  const size_t buckets = (max_vertices - 2) / 4;
  std::vector<size_t> keep;
  keep.reserve(max_vertices);
  keep.push_back(0);
  for (size_t b = 0; b < buckets; ++b) {
    const size_t begin = b * n / buckets;
    const size_t end = (b + 1) * n / buckets;
    if (begin >= end) continue;
    size_t idx[4] = {begin, begin, begin, begin};  // min x, max x, min y, max y
    for (size_t i = begin; i < end; ++i) {
      if (path[i].x() < path[idx[0]].x()) idx[0] = i;
      if (path[i].x() > path[idx[1]].x()) idx[1] = i;
      if (path[i].y() < path[idx[2]].y()) idx[2] = i;
      if (path[i].y() > path[idx[3]].y()) idx[3] = i;
    }
    std::sort(std::begin(idx), std::end(idx));
    for (size_t i : idx) {
      if (keep.back() != i) keep.push_back(i);
    }
  }
  if (keep.back() != n - 1) keep.push_back(n - 1);
  std::vector<Vec2> out;
  out.reserve(keep.size());
  for (size_t i : keep) out.push_back(path[i]);
  return out;
}

// ------------------------------------------------------------------------------- numbers

std::string px(double v) {
  if (!std::isfinite(v)) v = 0.0;
  if (std::fabs(v) < 0.05) v = 0.0;  // no "-0.0"
  return fmt::format("{:.1f}", v);
}

std::string value_text(double v, int decimals) {
  if (!std::isfinite(v)) return "n/a";
  const double scale = std::pow(10.0, decimals);
  if (std::fabs(v) * scale < 0.5) v = 0.0;  // no "-0.00"
  return fmt::format("{:.{}f}", v, decimals);
}

double nice_step(double raw) {
  if (!std::isfinite(raw) || raw <= 0.0) return 1.0;
  const double e = std::floor(std::log10(raw));
  const double base = std::pow(10.0, e);
  const double f = raw / base;
  const double nf = f <= 1.0 ? 1.0 : f <= 2.0 ? 2.0 : f <= 2.5 ? 2.5 : f <= 5.0 ? 5.0 : 10.0;
  return nf * base;
}

std::vector<double> nice_ticks(double lo, double hi, int target, double* step_out) {
  std::vector<double> ticks;
  double step = 1.0;
  if (std::isfinite(lo) && std::isfinite(hi) && hi > lo) {
    step = nice_step((hi - lo) / std::max(target, 1));
    const double first = std::ceil(lo / step - 1e-9);
    for (int k = 0; k < 60; ++k) {
      double v = (first + k) * step;
      if (v > hi + step * 1e-9) break;
      if (std::fabs(v) < step * 1e-9) v = 0.0;
      ticks.push_back(v);
    }
  }
  if (step_out != nullptr) *step_out = step;
  return ticks;
}

std::string tick_label(double v, double step) {
  if (!std::isfinite(v)) return "";
  if (std::fabs(v) >= 1e6 || (step > 0 && step < 1e-5)) return fmt::format("{:g}", v);
  int decimals = 0;
  for (; decimals < 6; ++decimals) {
    const double s = step * std::pow(10.0, decimals);
    if (std::fabs(s - std::round(s)) < 1e-6 * std::max(1.0, s)) break;
  }
  return value_text(v, decimals);
}

double percentile_sorted(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  q = std::clamp(q, 0.0, 1.0);
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const auto i = static_cast<size_t>(std::floor(pos));
  const size_t j = std::min(i + 1, sorted.size() - 1);
  const double f = pos - static_cast<double>(i);
  return sorted[i] + (sorted[j] - sorted[i]) * f;
}

// -------------------------------------------------------------------------------- drawing

double PlotBox::map_x(double x) const {
  const double span = x1 - x0;
  double p = left + (span > 0 ? (x - x0) / span : 0.5) * width;
  if (!std::isfinite(p)) p = left;
  return std::clamp(p, left, left + width);
}

double PlotBox::map_y(double y) const {
  const double span = y1 - y0;
  double p = top + (span > 0 ? (y1 - y) / span : 0.5) * height;
  if (!std::isfinite(p)) p = top + height;
  return std::clamp(p, top, top + height);
}

std::string svg_open(double w, double h, std::string_view label) {
  return fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {0} {1}\" width=\"{0}\" height=\"{1}\" "
      "role=\"img\" aria-label=\"{2}\" font-size=\"11\" fill=\"#1d2330\">\n",
      px(w), px(h), escape_html(label));
}

void draw_axes(std::string& out, const PlotBox& box, std::string_view x_label, std::string_view y_label,
               bool integer_y) {
  auto o = std::back_inserter(out);
  fmt::format_to(o, "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#fbfcfd\" stroke=\"#c3cad5\"/>\n",
                 px(box.left), px(box.top), px(box.width), px(box.height));
  const int x_target = std::max(2, static_cast<int>(box.width / 90));
  const int y_target = std::max(2, static_cast<int>(box.height / 45));
  double xs = 1.0, ys = 1.0;
  const auto xt = nice_ticks(box.x0, box.x1, x_target, &xs);
  auto yt = nice_ticks(box.y0, box.y1, y_target, &ys);
  if (integer_y && ys < 1.0) {
    yt.clear();
    ys = 1.0;
    for (double v = std::ceil(box.y0); v <= box.y1 && yt.size() < 60; v += 1.0) yt.push_back(v);
  }
  out += "<g stroke=\"#e3e7ee\" stroke-width=\"1\">";
  for (double v : xt) {
    const double x = box.map_x(v);
    fmt::format_to(o, "<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\"/>", px(x), px(box.top), px(box.bottom()));
  }
  for (double v : yt) {
    const double y = box.map_y(v);
    fmt::format_to(o, "<line x1=\"{1}\" y1=\"{0}\" x2=\"{2}\" y2=\"{0}\"/>", px(y), px(box.left), px(box.right()));
  }
  out += "</g>\n<g fill=\"#4a5262\">";
  for (double v : xt) {
    fmt::format_to(o, "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>", px(box.map_x(v)),
                   px(box.bottom() + 14), tick_label(v, xs));
  }
  for (double v : yt) {
    fmt::format_to(o, "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>", px(box.left - 5),
                   px(box.map_y(v) + 4), tick_label(v, ys));
  }
  out += "</g>\n";
  fmt::format_to(o, "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"12\">{}</text>\n",
                 px(box.left + box.width / 2), px(box.bottom() + 31), escape_html(x_label));
  const double yx = 14, yy = box.top + box.height / 2;
  fmt::format_to(o,
                 "<text x=\"{0}\" y=\"{1}\" transform=\"rotate(-90 {0} {1})\" text-anchor=\"middle\" "
                 "font-size=\"12\">{2}</text>\n",
                 px(yx), px(yy), escape_html(y_label));
}

void draw_series(std::string& out, const PlotBox& box, const std::vector<std::pair<double, double>>& xy,
                 std::string_view cls, std::string_view colour, std::string_view attrs) {
  auto o = std::back_inserter(out);
  size_t i = 0;
  while (i < xy.size()) {
    while (i < xy.size() && !(std::isfinite(xy[i].first) && std::isfinite(xy[i].second))) ++i;
    size_t j = i;
    while (j < xy.size() && std::isfinite(xy[j].first) && std::isfinite(xy[j].second)) ++j;
    if (j == i) break;
    if (j - i == 1) {
      fmt::format_to(o, "<circle class=\"{}\" cx=\"{}\" cy=\"{}\" r=\"2\" fill=\"{}\"/>\n", cls,
                     px(box.map_x(xy[i].first)), px(box.map_y(xy[i].second)), colour);
    } else {
      fmt::format_to(o, "<polyline class=\"{}\" fill=\"none\" stroke=\"{}\" stroke-linejoin=\"round\" {} points=\"", cls,
                     colour, attrs);
      for (size_t k = i; k < j; ++k) {
        if (k > i) out += ' ';
        fmt::format_to(o, "{},{}", px(box.map_x(xy[k].first)), px(box.map_y(xy[k].second)));
      }
      out += "\"/>\n";
    }
    i = j;
  }
}

double draw_legend(std::string& out, double x, double y, const std::vector<LegendItem>& items) {
  auto o = std::back_inserter(out);
  for (const auto& it : items) {
    switch (it.kind) {
      case LegendItem::Kind::kLine:
        fmt::format_to(o, "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"2\" {}/>", px(x),
                       px(y - 4), px(x + 18), px(y - 4), it.colour, it.extra);
        break;
      case LegendItem::Kind::kBox:
        fmt::format_to(o, "<rect x=\"{}\" y=\"{}\" width=\"18\" height=\"10\" fill=\"{}\" {}/>", px(x), px(y - 9),
                       it.colour, it.extra);
        break;
      case LegendItem::Kind::kDot:
        fmt::format_to(o, "<circle cx=\"{}\" cy=\"{}\" r=\"3\" fill=\"{}\" {}/>", px(x + 9), px(y - 4), it.colour,
                       it.extra);
        break;
    }
    fmt::format_to(o, "<text x=\"{}\" y=\"{}\">{}</text>\n", px(x + 23), px(y), escape_html(it.label));
    x += 23 + 6.3 * static_cast<double>(it.label.size()) + 16;
  }
  return x;
}

std::string no_data(std::string_view why) {
  return fmt::format("<div class=\"nodata\">no data: {}</div>\n", escape_html(why));
}

}  // namespace detail
}  // namespace aeroptam::report
