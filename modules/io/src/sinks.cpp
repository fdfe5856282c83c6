#include "aeroptam/io/sinks.hpp"

#include <cerrno>
#include <cstring>
#include <sstream>
#include <system_error>

#include "text.hpp"

namespace aeroptam::io {

namespace detail {
void FileCloser::operator()(std::FILE* f) const {
  if (f != nullptr) std::fclose(f);
}
}  // namespace detail

namespace {

std::string errno_text() { return std::strerror(errno); }

Status ensure_parent(const std::filesystem::path& path) {
  const auto parent = path.parent_path();
  if (parent.empty()) return {};
  std::error_code ec;
  std::filesystem::create_directories(parent, ec);
  if (ec) return make_error(parent.string(), "", "cannot create folder: " + ec.message());
  return {};
}

Result<detail::FilePtr> open_for_writing(const std::filesystem::path& path) {
  if (auto s = ensure_parent(path); !s) return s.error();
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return make_error(path.string(), "", "cannot open for writing: " + errno_text());
  return detail::FilePtr(f);
}

Status put_line(std::FILE* f, const std::filesystem::path& path, const std::string& line) {
  if (std::fwrite(line.data(), 1, line.size(), f) != line.size() || std::fputc('\n', f) == EOF ||
      std::fflush(f) != 0) {
    return make_error(path.string(), "", "write failed: " + errno_text());
  }
  return {};
}

}  // namespace

Status write_text_atomic(const std::filesystem::path& path, const std::string& text) {
  if (auto s = ensure_parent(path); !s) return s;
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  {
    std::FILE* f = std::fopen(tmp.c_str(), "w");
    if (f == nullptr) return make_error(tmp.string(), "", "cannot open for writing: " + errno_text());
    const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    const bool closed = std::fclose(f) == 0;
    if (!ok || !closed) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      return make_error(tmp.string(), "", "write failed: " + errno_text());
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return make_error(path.string(), "", "cannot replace with " + tmp.string() + ": " + ec.message());
  return {};
}

Status write_json_atomic(const std::filesystem::path& path, const nlohmann::json& value) {
  return write_text_atomic(path, value.dump(2) + "\n");
}

// ------------------------------------------------------------------------------------ TUM

Result<std::unique_ptr<TumTrajectoryWriter>> TumTrajectoryWriter::open(const std::filesystem::path& path) {
  auto f = open_for_writing(path);
  if (!f) return f.error();
  std::unique_ptr<TumTrajectoryWriter> w(new TumTrajectoryWriter(path, std::move(*f)));
  if (auto s = put_line(w->file_.get(), path, "# timestamp tx ty tz qx qy qz qw (T_w_c: camera-to-world)"); !s) {
    return s.error();
  }
  return w;
}

Status TumTrajectoryWriter::on_pose(double t, const SE3& T_w_c) {
  const Vec3& p = T_w_c.translation();
  const Eigen::Quaterniond& q = T_w_c.so3().quaternion();
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%.9f %.9f %.9f %.9f %.9f %.9f %.9f %.9f", t, p.x(), p.y(), p.z(), q.x(), q.y(),
                q.z(), q.w());
  if (auto s = put_line(file_.get(), path_, buf); !s) return s;
  ++lines_;
  return {};
}

// ------------------------------------------------------------------------------------ PLY

Status write_ply(const std::filesystem::path& path, const PointCloud& cloud) {
  const size_t n = cloud.xyz.size();
  AEROPTAM_CHECK(cloud.rgb.empty() || cloud.rgb.size() == n, "PointCloud colour count differs from point count");
  for (const auto& p : cloud.properties) {
    AEROPTAM_CHECK(p.values.size() == n, "PointCloud property '" + p.name + "' count differs from point count");
    AEROPTAM_CHECK(!p.name.empty() && p.name.find_first_of(" \t\n") == std::string::npos,
                   "PointCloud property name must be one word");
  }
  std::string out;
  out.reserve(128 + n * 48);
  out += "ply\nformat ascii 1.0\ncomment written by aeroptam\n";
  out += "element vertex " + std::to_string(n) + "\n";
  out += "property float x\nproperty float y\nproperty float z\n";
  if (!cloud.rgb.empty()) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  for (const auto& p : cloud.properties) out += std::string("property ") + (p.is_int ? "int " : "float ") + p.name + "\n";
  out += "end_header\n";
  char buf[64];
  for (size_t i = 0; i < n; ++i) {
    const Vec3& x = cloud.xyz[i];
    std::snprintf(buf, sizeof(buf), "%.7g %.7g %.7g", x.x(), x.y(), x.z());
    out += buf;
    if (!cloud.rgb.empty()) {
      std::snprintf(buf, sizeof(buf), " %u %u %u", cloud.rgb[i][0], cloud.rgb[i][1], cloud.rgb[i][2]);
      out += buf;
    }
    for (const auto& p : cloud.properties) {
      if (p.is_int) {
        std::snprintf(buf, sizeof(buf), " %lld", static_cast<long long>(p.values[i]));
      } else {
        std::snprintf(buf, sizeof(buf), " %.7g", p.values[i]);
      }
      out += buf;
    }
    out += '\n';
  }
  return write_text_atomic(path, out);
}

Result<PointCloud> read_ply(const std::filesystem::path& path) {
  const std::string file = path.string();
  auto text = detail::read_text_file(path);
  if (!text) return text.error();
  const auto lines = detail::split_lines(*text);
  if (lines.empty() || detail::trim(lines[0]) != "ply") return make_error(file, "1", "expected 'ply'");
  size_t i = 1;
  long long count = -1;
  std::vector<std::string> props;
  bool in_vertex = false;
  for (; i < lines.size(); ++i) {
    const auto f = detail::split_fields(lines[i]);
    if (f.empty()) continue;
    const std::string where = detail::line_ref(i + 1);
    if (f[0] == "end_header") break;
    if (f[0] == "format") {
      if (f.size() < 2 || f[1] != "ascii") return make_error(file, where, "expected 'format ascii 1.0'");
    } else if (f[0] == "element") {
      if (f.size() != 3) return make_error(file, where, "expected 'element <name> <count>'");
      in_vertex = f[1] == "vertex" && count < 0;
      if (in_vertex) {
        auto c = detail::parse_int(f[2]);
        if (!c || *c < 0) return make_error(file, where, "expected a vertex count");
        count = *c;
      } else if (count < 0) {
        return make_error(file, where, "expected the vertex element first");
      }
    } else if (f[0] == "property" && in_vertex) {
      if (f.size() != 3) return make_error(file, where, "expected 'property <type> <name>' (no lists)");
      props.emplace_back(f[2]);
    }
  }
  if (i >= lines.size()) return make_error(file, "", "missing end_header");
  if (count < 0) return make_error(file, "", "no vertex element");
  PointCloud cloud;
  int ix = -1, iy = -1, iz = -1, ir = -1, ig = -1, ib = -1;
  for (size_t k = 0; k < props.size(); ++k) {
    const int kk = static_cast<int>(k);
    if (props[k] == "x") ix = kk;
    else if (props[k] == "y") iy = kk;
    else if (props[k] == "z") iz = kk;
    else if (props[k] == "red") ir = kk;
    else if (props[k] == "green") ig = kk;
    else if (props[k] == "blue") ib = kk;
    else cloud.properties.push_back({props[k], false, {}});
  }
  if (ix < 0 || iy < 0 || iz < 0) return make_error(file, "", "vertex has no x y z properties");
  const bool colour = ir >= 0 && ig >= 0 && ib >= 0;
  for (long long v = 0; v < count; ++v) {
    const size_t line_index = i + 1 + static_cast<size_t>(v);
    if (line_index >= lines.size()) {
      return make_error(file, "", "header promises " + std::to_string(count) + " vertices, file has " +
                                      std::to_string(v));
    }
    const auto f = detail::split_fields(lines[line_index]);
    const std::string where = detail::line_ref(line_index + 1);
    if (f.size() != props.size()) {
      return make_error(file, where, "expected " + std::to_string(props.size()) + " values, got " + std::to_string(f.size()));
    }
    std::vector<double> vals;
    for (auto s : f) {
      auto x = detail::parse_double(s);
      if (!x) return make_error(file, where, "expected a number, got '" + std::string(s) + "'");
      vals.push_back(*x);
    }
    cloud.xyz.emplace_back(vals[static_cast<size_t>(ix)], vals[static_cast<size_t>(iy)], vals[static_cast<size_t>(iz)]);
    if (colour) {
      cloud.rgb.push_back({static_cast<uint8_t>(vals[static_cast<size_t>(ir)]),
                           static_cast<uint8_t>(vals[static_cast<size_t>(ig)]),
                           static_cast<uint8_t>(vals[static_cast<size_t>(ib)])});
    }
    size_t extra = 0;
    for (size_t k = 0; k < props.size(); ++k) {
      const int kk = static_cast<int>(k);
      if (kk == ix || kk == iy || kk == iz || kk == ir || kk == ig || kk == ib) continue;
      cloud.properties[extra++].values.push_back(vals[k]);
    }
  }
  return cloud;
}

Status PlyWriter::write(const PointCloud& cloud) {
  auto s = write_ply(path_, cloud);
  if (s) ++snapshots_;
  return s;
}

// ---------------------------------------------------------------------------------- JSONL

Result<std::unique_ptr<JsonlWriter>> JsonlWriter::open(const std::filesystem::path& path) {
  auto f = open_for_writing(path);
  if (!f) return f.error();
  return std::unique_ptr<JsonlWriter>(new JsonlWriter(path, std::move(*f)));
}

Status JsonlWriter::write(const nlohmann::json& value) {
  return put_line(file_.get(), path_, value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
}

// ------------------------------------------------------------------------------------ CSV

namespace {
std::string csv_cell(const CsvValue& v) {
  if (const auto* i = std::get_if<int64_t>(&v)) return std::to_string(*i);
  if (const auto* d = std::get_if<double>(&v)) return detail::shortest(*d);
  const std::string& s = std::get<std::string>(v);
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}
}  // namespace

Result<std::unique_ptr<CsvWriter>> CsvWriter::open(const std::filesystem::path& path,
                                                   std::vector<std::string> columns) {
  AEROPTAM_CHECK(!columns.empty(), "CsvWriter needs at least one column");
  auto f = open_for_writing(path);
  if (!f) return f.error();
  std::unique_ptr<CsvWriter> w(new CsvWriter(path, std::move(*f), std::move(columns)));
  std::string header;
  for (size_t i = 0; i < w->columns_.size(); ++i) {
    if (i) header += ',';
    header += csv_cell(w->columns_[i]);
  }
  if (auto s = put_line(w->file_.get(), path, header); !s) return s.error();
  return w;
}

Status CsvWriter::write_row(const std::vector<CsvValue>& row) {
  AEROPTAM_CHECK(row.size() == columns_.size(), "CSV row has " + std::to_string(row.size()) + " cells, header has " +
                                                    std::to_string(columns_.size()));
  std::string line;
  for (size_t i = 0; i < row.size(); ++i) {
    if (i) line += ',';
    line += csv_cell(row[i]);
  }
  return put_line(file_.get(), path_, line);
}

}  // namespace aeroptam::io
