#pragma once
// Writing a simulated flight as a sequence folder, in the layout of ../shared/data (README there):
//   images/000000.png ...  8-bit grey PNG, one per frame
//   frames.txt             "<t> images/<file>" per frame, seconds from the start
//   groundtruth.txt        TUM "t tx ty tz qx qy qz qw" of T_w_c (camera to world), %.9f
//   calib.yaml             camera_model, width, height, fx, fy, cx, cy, distortion_model,
//                          distortion_coeffs, rate_hz, with comments
// plus the simulator's own truth:
//   obstacles.yaml         every object's id, name, type, obstacle flag, bounds and parts (world)
//   truth.csv              per frame: nearest obstacle, distance, speeds, closing speed, TTC
//   flight.csv             per frame: body pose (FLU), world and body velocity, acceleration, phase
//   sim.yaml               the effective simulation settings
// Text files are written and flushed frame by frame, so an interrupted run leaves valid files.
//
// Responsible for: the frame loop (flight -> renderer -> files), the default camera, and the
// writers of those files. Not responsible for: reading them back (io).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/core/result.hpp"
#include "aeroptam/sim/flight.hpp"
#include "aeroptam/sim/renderer.hpp"
#include "aeroptam/sim/scene.hpp"

namespace aeroptam::sim {

/// The default front camera, like an AR.Drone 2.0's: 90 degrees horizontal field of view
/// (fx = fy = width / 2), principal point at the image centre, square pixels. Models:
///   "pinhole"      no distortion
///   "radtan"       slight barrel: k1 = -0.06, k2 = 0.01 (OpenCV order k1 k2 p1 p2 k3)   [default]
///   "atan"         PTAM's FOV model with w = 0.5 (a similar slight barrel)
///   "equidistant"  Kannala-Brandt, fx = width / 2 / 0.8 (about 92 degrees), k1 = -0.01
Result<Camera> default_camera(const std::string& model, int width = 640, int height = 360);

/// Settings of one simulated sequence (defaults in brackets).
struct SequenceOptions {
  std::string scene_label;           // how sim.yaml names the scene (name or file) [""]
  LightMode light = LightMode::kDim; // [dim]
  std::uint64_t seed = 1;            // wobble, sensor noise, exposure jitter [1]
  double rate_hz = 30.0;             // frame rate [30]
  int blur_samples = 0;              // motion blur sub-frames; 0 or 1 = off [0]
  double exposure_time_normal = 0.008;  // shutter time in normal light (s), spread of the blur [8 ms]
  double exposure_time_dim = 0.030;     // in dim light: longer, so more blur [30 ms]
  double exposure_jitter = 0.0;      // std of the log exposure (smooth AR(1) per frame) [0 = off]
  /// Rolling shutter: the rows are exposed one after the other, row v at t + readout (v - (h - 1)
  /// / 2) / h (s, below one frame interval; the tracker's rolling_shutter_readout_s model, the
  /// first row to the last taking readout (h - 1) / h), so the middle row is at the frame's time
  /// and pose [0 = global shutter]. Rendered in bands of rows, each from its middle row's pose
  /// (rolling_shutter_bands full renders per frame; odd, so that the middle band is at t).
  double rolling_shutter_readout = 0.0;
  int rolling_shutter_bands = 15;    // [15]
  std::vector<std::pair<double, double>> blackouts;  // (start, duration) in s: frames are black
  int max_frames = 0;                // stop after this many frames; 0 = the whole flight [0]
  RenderOptions render;
  /// Called after each frame with (frames done, total frames).
  std::function<void(int, int)> progress;
  Status validate() const;
};

/// What was written.
struct SequenceSummary {
  int frames = 0;
  double duration = 0.0;             // s, last frame's time
  double min_distance = 0.0;         // m, over frames
  int min_distance_frame = 0;
  int min_distance_id = -1;          // obstacle id at that frame
  double max_horizontal_speed = 0.0; // m/s
  int blackout_frames = 0;
};

/// One frame at time t as write_sequence renders it: motion blur across the exposure
/// (blur_samples) and, with a rolling shutter, each band of rows from its own time; the depth only
/// without a rolling shutter.
RenderOutput render_frame(Renderer& renderer, const Flight& flight, double t, const SequenceOptions& options,
                          const FrameSettings& settings);

/// Renders the flight and writes the sequence folder `out_dir` (created; existing files of the
/// same names are replaced). Byte-identical output for identical inputs.
Result<SequenceSummary> write_sequence(const Scene& scene, const Flight& flight, const Camera& camera,
                                       const SequenceOptions& options, const std::filesystem::path& out_dir);

/// calib.yaml in the shared-data format. `comment` lines are written as "# ..." at the top.
/// `rolling_shutter_readout` > 0 declares a rolling shutter (its readout in a remark).
Status write_calib_yaml(const std::filesystem::path& path, const Camera& camera, double rate_hz,
                        const std::vector<std::string>& comment, double rolling_shutter_readout = 0.0);
/// obstacles.yaml: every scene object with its id (index), name, type, obstacle flag, bounds and
/// parts (box: centre, size, yaw in degrees; cylinder: base, radius, height), world frame.
Status write_obstacles_yaml(const std::filesystem::path& path, const Scene& scene);

}  // namespace aeroptam::sim
