#pragma once
// Ground-truth and trajectory readers.
//
// Responsible for: reading TUM trajectories ("t tx ty tz qx qy qz qw", camera-to-world) and EuRoC
// state_groundtruth_estimate0/data.csv (body-to-world, moved to the camera with T_body_cam), and
// finding the ground truth of an input folder.
// Not responsible for: associating poses with frames, alignment or error metrics (eval).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "aeroptam/core/lie.hpp"
#include "aeroptam/core/result.hpp"

namespace aeroptam::io {

/// A timestamped camera pose.
struct StampedPose {
  double t = 0;  // seconds
  SE3 T_w_c;     // camera-to-world: p_w = T_w_c * p_c
};

/// TUM format: '#' comments and blank lines skipped, 8 numbers per line, timestamps
/// non-decreasing; the quaternion is normalised (a zero one is an error). Errors name the line.
Result<std::vector<StampedPose>> load_tum_trajectory(const std::filesystem::path& path);

/// EuRoC state_groundtruth_estimate0/data.csv: "#timestamp [ns], p_RS_R_x, y, z, q_RS_w, x, y, z,
/// ..." (>= 8 comma-separated columns). Each row is T_w_b; with T_body_cam (the camera's
/// sensor.yaml T_BS) the result is T_w_c = T_w_b * T_body_cam, else T_w_b itself.
Result<std::vector<StampedPose>> load_euroc_groundtruth(const std::filesystem::path& csv,
                                                        const std::optional<SE3>& T_body_cam = std::nullopt);

/// A ground-truth file found next to an input.
struct GroundTruthFile {
  enum class Format { kTum, kEuroc };
  std::filesystem::path path;
  Format format = Format::kTum;
};

/// Looks for ground truth belonging to `input` (a folder, or a file inside one): groundtruth.txt
/// (sequence and TUM folders), mav0/state_groundtruth_estimate0/data.csv or
/// state_groundtruth_estimate0/data.csv (EuRoC). nullopt when there is none.
std::optional<GroundTruthFile> find_groundtruth(const std::filesystem::path& input);

/// Loads a found file with the right reader (T_body_cam used for EuRoC only).
Result<std::vector<StampedPose>> load_groundtruth(const GroundTruthFile& file,
                                                  const std::optional<SE3>& T_body_cam = std::nullopt);

}  // namespace aeroptam::io
