#include "aeroptam/io/groundtruth.hpp"

#include <cmath>
#include <system_error>

#include "text.hpp"

namespace aeroptam::io {
namespace {

Result<SO3> rotation_from(const std::string& file, const std::string& where, double qw, double qx, double qy,
                          double qz) {
  const double n = std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
  if (!(n > 1e-6)) return make_error(file, where, "quaternion has zero length");
  return SO3(Eigen::Quaterniond(qw, qx, qy, qz));
}

}  // namespace

Result<std::vector<StampedPose>> load_tum_trajectory(const std::filesystem::path& path) {
  const std::string file = path.string();
  auto text = detail::read_text_file(path);
  if (!text) return text.error();
  std::vector<StampedPose> poses;
  const auto lines = detail::split_lines(*text);
  for (size_t i = 0; i < lines.size(); ++i) {
    const auto line = detail::trim(lines[i]);
    if (line.empty() || line.front() == '#') continue;
    const std::string where = detail::line_ref(i + 1);
    const auto f = detail::split_fields(line, true);
    if (f.size() != 8) {
      return make_error(file, where, "expected 8 numbers 't tx ty tz qx qy qz qw', got " + std::to_string(f.size()) +
                                         " fields");
    }
    double v[8];
    for (size_t k = 0; k < 8; ++k) {
      auto x = detail::parse_double(f[k]);
      if (!x) return make_error(file, where, "field " + std::to_string(k + 1) + ": expected a finite number, got '" +
                                                 std::string(f[k]) + "'");
      v[k] = *x;
    }
    if (!poses.empty() && v[0] < poses.back().t) {
      return make_error(file, where, "timestamp " + detail::shortest(v[0]) + " is before the previous one (" +
                                         detail::shortest(poses.back().t) + "); expected time order");
    }
    auto R = rotation_from(file, where, v[7], v[4], v[5], v[6]);
    if (!R) return R.error();
    poses.push_back({v[0], SE3(*R, Vec3(v[1], v[2], v[3]))});
  }
  if (poses.empty()) return make_error(file, "", "no poses, expected lines 't tx ty tz qx qy qz qw'");
  return poses;
}

Result<std::vector<StampedPose>> load_euroc_groundtruth(const std::filesystem::path& csv,
                                                        const std::optional<SE3>& T_body_cam) {
  const std::string file = csv.string();
  auto text = detail::read_text_file(csv);
  if (!text) return text.error();
  std::vector<StampedPose> poses;
  const auto lines = detail::split_lines(*text);
  int64_t last_ns = 0;
  for (size_t i = 0; i < lines.size(); ++i) {
    const auto line = detail::trim(lines[i]);
    if (line.empty() || line.front() == '#') continue;
    const std::string where = detail::line_ref(i + 1);
    const auto f = detail::split_fields(line, true);
    if (f.size() < 8) {
      return make_error(file, where, "expected >= 8 comma-separated values 'ns, px, py, pz, qw, qx, qy, qz, ...', got " +
                                         std::to_string(f.size()));
    }
    auto ns = detail::parse_int(f[0]);
    if (!ns) return make_error(file, where, "expected a timestamp in integer nanoseconds, got '" + std::string(f[0]) + "'");
    double v[7];
    for (size_t k = 0; k < 7; ++k) {
      auto x = detail::parse_double(f[k + 1]);
      if (!x) return make_error(file, where, "field " + std::to_string(k + 2) + ": expected a finite number, got '" +
                                                 std::string(f[k + 1]) + "'");
      v[k] = *x;
    }
    if (!poses.empty() && *ns < last_ns) {
      return make_error(file, where, "timestamp " + std::to_string(*ns) + " is before the previous one; expected time order");
    }
    last_ns = *ns;
    auto R = rotation_from(file, where, v[3], v[4], v[5], v[6]);
    if (!R) return R.error();
    const SE3 T_w_b(*R, Vec3(v[0], v[1], v[2]));
    poses.push_back({static_cast<double>(*ns) * 1e-9, T_body_cam ? T_w_b * *T_body_cam : T_w_b});
  }
  if (poses.empty()) return make_error(file, "", "no poses");
  return poses;
}

std::optional<GroundTruthFile> find_groundtruth(const std::filesystem::path& input) {
  std::error_code ec;
  std::filesystem::path dir = input;
  if (!std::filesystem::is_directory(dir, ec)) dir = input.parent_path();
  if (dir.empty()) dir = ".";
  const auto exists = [&](const std::filesystem::path& p) { return std::filesystem::is_regular_file(p, ec); };
  if (exists(dir / "groundtruth.txt")) return GroundTruthFile{dir / "groundtruth.txt", GroundTruthFile::Format::kTum};
  for (const auto& rel : {"mav0/state_groundtruth_estimate0/data.csv", "state_groundtruth_estimate0/data.csv",
                          "../state_groundtruth_estimate0/data.csv"}) {
    if (exists(dir / rel)) {
      return GroundTruthFile{(dir / rel).lexically_normal(), GroundTruthFile::Format::kEuroc};
    }
  }
  return std::nullopt;
}

Result<std::vector<StampedPose>> load_groundtruth(const GroundTruthFile& file, const std::optional<SE3>& T_body_cam) {
  if (file.format == GroundTruthFile::Format::kEuroc) return load_euroc_groundtruth(file.path, T_body_cam);
  return load_tum_trajectory(file.path);
}

}  // namespace aeroptam::io
