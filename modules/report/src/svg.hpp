#pragma once
// Internal drawing helpers of the report: number formatting, axis ticks, plot boxes that map data
// to pixels, and SVG fragments (axes, polylines with gaps, legends). Every coordinate written
// goes through PlotBox (clamped to the plot area) and px() (finite, one decimal), so the page
// never holds NaN or a point outside its viewBox.
#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "aeroptam/core/types.hpp"

namespace aeroptam::report::detail {

/// A pixel coordinate or length for an SVG attribute: one decimal; a non-finite value is a bug
/// upstream and is written as 0 rather than "nan".
std::string px(double v);
/// A value for text on the page with `decimals` decimals; "n/a" when not finite.
std::string value_text(double v, int decimals);

/// A "nice" step (1, 2, 2.5 or 5 times a power of ten) close to `raw` (> 0).
double nice_step(double raw);
/// Tick positions covering [lo, hi] with about `target` intervals (multiples of the step).
std::vector<double> nice_ticks(double lo, double hi, int target, double* step = nullptr);
/// A tick label with just enough decimals for `step`.
std::string tick_label(double v, double step);

/// Linear-interpolated percentile (q in [0, 1]) of finite values; `values` is sorted in place.
double percentile_sorted(const std::vector<double>& sorted, double q);

/// A rectangular plot area inside an SVG canvas and the data range it shows.
struct PlotBox {
  double left = 0, top = 0, width = 1, height = 1;  ///< pixels within the canvas
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;            ///< data range (x1 > x0, y1 > y0)

  /// Pixel x of data x, clamped to the plot area.
  double map_x(double x) const;
  /// Pixel y of data y (y up), clamped to the plot area.
  double map_y(double y) const;
  double right() const { return left + width; }
  double bottom() const { return top + height; }
  bool contains(double x, double y) const { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }
};

/// `<svg ...>` opening tag of a canvas `w` x `h` pixels with an accessible label.
std::string svg_open(double w, double h, std::string_view label);

/// Frame, grid, ticks and axis labels of `box`.
void draw_axes(std::string& out, const PlotBox& box, std::string_view x_label, std::string_view y_label,
               bool integer_y = false);

/// Draws a series with gaps (a non-finite coordinate = break) as polylines of class `cls` and
/// colour `colour`; a lone vertex becomes a small dot. `attrs` are extra presentation attributes
/// (stroke width, dash).
void draw_series(std::string& out, const PlotBox& box, const std::vector<std::pair<double, double>>& xy,
                 std::string_view cls, std::string_view colour, std::string_view attrs);

/// One legend entry: a swatch and its label.
struct LegendItem {
  enum class Kind { kLine, kBox, kDot };
  std::string label;   ///< plain text (escaped when drawn)
  Kind kind = Kind::kLine;
  std::string colour;  ///< CSS colour
  std::string extra;   ///< extra presentation attributes, e.g. stroke-dasharray="4 3"
};
/// A legend row with its first swatch at x and text baseline y, entries side by side; returns the
/// x after the last entry.
double draw_legend(std::string& out, double x, double y, const std::vector<LegendItem>& items);

/// Reduces a 2-D path to at most `max_vertices` vertices keeping, per bucket, the vertices with
/// the smallest and largest x and y (so the path's extent survives), plus the first and the last.
std::vector<Vec2> decimate_path(const std::vector<Vec2>& path, size_t max_vertices);

/// A centred "no data" message box (HTML), `why` says what is missing.
std::string no_data(std::string_view why);

}  // namespace aeroptam::report::detail
