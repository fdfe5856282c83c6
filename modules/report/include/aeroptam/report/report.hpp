#pragma once
// The run report: one self-contained HTML file (inline CSS and SVG, no script, no external
// resource) that an operator opens after a flight.
//
// Responsible for: laying out and drawing what a run produced. Not responsible for: running
// anything, aligning trajectories (the caller passes aligned positions), reading files.
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "aeroptam/core/lie.hpp"
#include "aeroptam/core/result.hpp"

namespace aeroptam::report {

inline constexpr int kLevels = 4;

/// One processed frame.
struct FrameRow {
  double t = 0.0;                      ///< s
  std::string status;                  ///< "initialising", "good", "dodgy", "lost"
  double tracking_ms = 0.0;            ///< time to prepare and track the frame
  std::array<int, kLevels> corners{};  ///< FAST corners per pyramid level
  std::array<int, kLevels> found{};    ///< map points found per level
  /// Distance to the nearest obstacle (the warning rule's distance), when one was seen.
  std::optional<double> nearest_obstacle;
  bool warning = false;  ///< a warning was active after this frame
};

/// One warning, from its start to its end.
struct WarningSpan {
  int obstacle_id = -1;
  double t_start = 0.0;
  double t_end = 0.0;
  double lead_time = 0.0;     ///< predicted TTC at the start, s (may be +inf)
  double min_distance = 0.0;  ///< smallest rule distance during the warning
  std::string end_reason;     ///< "clear", "lost", "finish"
};

struct ReportInput {
  std::string title;                                      ///< e.g. the input's name
  std::vector<std::pair<std::string, std::string>> summary;  ///< key/value rows, in order
  std::vector<FrameRow> frames;                           ///< in time order
  /// Estimated camera positions (t, p). In the ground truth's frame and units when
  /// `ground_truth` is given (aligned by the caller), else in map units.
  std::vector<std::pair<double, Vec3>> trajectory;
  std::vector<std::pair<double, Vec3>> ground_truth;  ///< empty when none
  /// Map points (for the trajectory views' background), same frame as `trajectory`.
  std::vector<Vec3> map_points;
  std::vector<WarningSpan> warnings;
  std::string distance_unit = "map units";  ///< "m" when the scale is known
  std::string position_unit = "map units";
  /// The warning rule's distance threshold (perception's `warning_thresh`, in distance_unit);
  /// drawn as a dashed line on the distance plot when given.
  std::optional<double> warning_distance;
};

/// The HTML text: a complete page, UTF-8. Never fails: a section without data says "no data"; values
/// that are not finite are left out of the plots (a gap) and shown as "n/a" in tables. Times on
/// the page are seconds since the first frame. Pure function of `input`.
std::string render_report(const ReportInput& input);
/// Writes render_report(input) atomically ("<path>.tmp" + rename, parent folders created). An
/// unwritable path comes back as an error naming the file.
Status write_report(const std::filesystem::path& path, const ReportInput& input);

/// `text` safe for HTML element content and attribute values: & < > " ' become entities, control
/// characters (except tab and newline) and invalid UTF-8 bytes become U+FFFD.
std::string escape_html(std::string_view text);

/// Reduces a series of (x, y) samples in x order to at most `max_vertices` (>= 2) finite vertices
/// for drawing: the samples are cut into equal-count buckets and each bucket keeps its smallest and
/// largest y, in their original order, so peaks survive. A non-finite y is a gap: the result holds
/// one (x, NaN) separator where a gap starts (none leading or trailing, never two in a row); gaps
/// shorter than a bucket are dropped. Samples with a non-finite x are ignored. A series with at
/// most `max_vertices` finite samples is returned unchanged apart from that.
std::vector<std::pair<double, double>> decimate_min_max(const std::vector<std::pair<double, double>>& xy,
                                                        size_t max_vertices);

}  // namespace aeroptam::report
