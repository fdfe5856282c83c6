#pragma once
// Output files of a run, behind small sink interfaces (STYLE.md "Outputs leave the core through
// sink interfaces").
//
// Responsible for: writing the trajectory (TUM), the map point cloud (ASCII PLY), event logs
// (JSON Lines), per-frame tables (CSV) and the run summary (JSON), so that a killed run leaves
// valid, readable files: line-oriented files are flushed after every line; whole-file outputs
// (PLY, JSON, YAML) are written to "<path>.tmp" and renamed over the target, so a reader only ever
// sees a complete old or a complete new version.
// Not responsible for: deciding what to write or when (the system and apps do), the UI stream.
//
// Threading: one writer object is used from one thread at a time (no internal locking).
// Errors (cannot open, write failed, disk full) come back as Status naming the file.
#include <array>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "aeroptam/core/lie.hpp"
#include "aeroptam/core/result.hpp"

namespace aeroptam::io {

/// Writes `text` to `path` via "<path>.tmp" + rename (atomic on POSIX file systems). Creates
/// missing parent folders.
Status write_text_atomic(const std::filesystem::path& path, const std::string& text);
/// Pretty-printed JSON (2-space indent, trailing newline), written atomically.
Status write_json_atomic(const std::filesystem::path& path, const nlohmann::json& value);

namespace detail {
struct FileCloser {
  void operator()(std::FILE* f) const;
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;
}  // namespace detail

/// Receives camera poses as the run goes.
class TrajectorySink {
 public:
  virtual ~TrajectorySink() = default;
  /// t: seconds (the frame's timestamp); T_w_c: camera-to-world.
  virtual Status on_pose(double t, const SE3& T_w_c) = 0;
};

/// TUM trajectory file: one line "t tx ty tz qx qy qz qw" per pose (%.9f), after a '#' header
/// line, flushed per line. Readable by load_tum_trajectory and by evo.
class TumTrajectoryWriter final : public TrajectorySink {
 public:
  /// Creates (truncates) the file and writes the header line.
  static Result<std::unique_ptr<TumTrajectoryWriter>> open(const std::filesystem::path& path);
  Status on_pose(double t, const SE3& T_w_c) override;
  const std::filesystem::path& path() const { return path_; }
  size_t lines_written() const { return lines_; }

 private:
  TumTrajectoryWriter(std::filesystem::path path, detail::FilePtr f) : path_(std::move(path)), file_(std::move(f)) {}
  std::filesystem::path path_;
  detail::FilePtr file_;
  size_t lines_ = 0;
};

/// A point cloud for PLY output: positions plus optional per-point colour and scalar properties
/// (e.g. "level" as int, "score" as float). Every property has one value per point.
struct PointCloud {
  struct Property {
    std::string name;
    bool is_int = false;  // PLY "int" when true, else "float"
    std::vector<double> values;
  };
  std::vector<Vec3> xyz;                            // metres or map units, world frame
  std::vector<std::array<uint8_t, 3>> rgb;          // empty, or one per point (PLY red green blue)
  std::vector<Property> properties;
};

/// Writes an ASCII PLY (x y z [red green blue] [properties...]) atomically. A cloud whose colour or
/// property lengths differ from xyz is a bug (AEROPTAM_CHECK).
Status write_ply(const std::filesystem::path& path, const PointCloud& cloud);
/// Reads an ASCII PLY written by write_ply (or any ASCII PLY whose first element is "vertex" with
/// scalar properties). Errors name the file and line.
Result<PointCloud> read_ply(const std::filesystem::path& path);

/// Map snapshots: each write() replaces the file atomically, so a killed run leaves the last
/// complete snapshot.
class PlyWriter {
 public:
  explicit PlyWriter(std::filesystem::path path) : path_(std::move(path)) {}
  Status write(const PointCloud& cloud);
  const std::filesystem::path& path() const { return path_; }
  size_t snapshots_written() const { return snapshots_; }

 private:
  std::filesystem::path path_;
  size_t snapshots_ = 0;
};

/// Event sink: receives one JSON object per event.
class EventSink {
 public:
  virtual ~EventSink() = default;
  virtual Status on_event(const nlohmann::json& event) = 0;
};

/// JSON Lines: one compact JSON value per line, flushed per line.
class JsonlWriter final : public EventSink {
 public:
  static Result<std::unique_ptr<JsonlWriter>> open(const std::filesystem::path& path);
  Status on_event(const nlohmann::json& event) override { return write(event); }
  Status write(const nlohmann::json& value);
  const std::filesystem::path& path() const { return path_; }

 private:
  JsonlWriter(std::filesystem::path path, detail::FilePtr f) : path_(std::move(path)), file_(std::move(f)) {}
  std::filesystem::path path_;
  detail::FilePtr file_;
};

/// One CSV cell: integers print exactly, doubles in the shortest form that reads back to the same
/// value (timestamps keep their digits), strings quoted when they contain a comma, quote or newline.
using CsvValue = std::variant<int64_t, double, std::string>;

/// CSV with a header line, one flushed line per row. A row with the wrong number of cells is a bug.
class CsvWriter {
 public:
  static Result<std::unique_ptr<CsvWriter>> open(const std::filesystem::path& path,
                                                 std::vector<std::string> columns);
  Status write_row(const std::vector<CsvValue>& row);
  const std::vector<std::string>& columns() const { return columns_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  CsvWriter(std::filesystem::path path, detail::FilePtr f, std::vector<std::string> columns)
      : path_(std::move(path)), file_(std::move(f)), columns_(std::move(columns)) {}
  std::filesystem::path path_;
  detail::FilePtr file_;
  std::vector<std::string> columns_;
};

}  // namespace aeroptam::io
