#pragma once
// Camera calibration files.
//
// Responsible for: reading a calibration file whose format is detected from its content (not its
// name), converting it to our Camera (pixel centre of the top-left pixel at (0, 0)), validating it
// (through Camera::create, which names the field), and writing the sequence-folder calib.yaml.
// Not responsible for: finding the file next to an input (frame_source.hpp: find_calibration),
// calibrating a camera, or undistorting images (core/camera.hpp).
//
// Formats read (detected in this order):
//   "ptam-cfg"       PTAM's camera.cfg: a line `Camera.Parameters=[ fx/W fy/H cx/W cy/H w ]`.
//                    PTAM normalises by the image size and puts the pixel centre at W*cx_n - 0.5,
//                    so fx = W fx_n, fy = H fy_n, cx = W cx_n - 0.5, cy = H cy_n - 0.5. The file has
//                    no image size: the caller passes it (size_hint, usually the first frame's
//                    size); without it the load fails with a clear error. w > 0 gives PTAM's ATAN
//                    model, w == 0 a plain pinhole.
//   "opencv-json"    A JSON object with CameraMatrix / camera_matrix (3x3 nested arrays or an
//                    opencv-matrix {rows, cols, data}) and DistortionCoefficients /
//                    distortion_coefficients; image_width/image_height when present, else size_hint
//                    (e.g. MonoNav's demo_intrinsics.json).
//   "opencv-xml"     cv::FileStorage XML with camera_matrix, distortion_coefficients, image_width,
//                    image_height (the output of OpenCV's calibration sample).
//   "euroc-yaml"     EuRoC / Kalibr sensor.yaml: intrinsics [fu fv cu cv], resolution [W H],
//                    distortion_model radial-tangential | equidistant | none,
//                    distortion_coefficients, T_BS {rows, cols, data[16]} (p_body = T_BS p_cam),
//                    rate_hz.
//   "opencv-yaml"    cv::FileStorage YAML with camera_matrix (!!opencv-matrix), distortion_coefficients,
//                    image_width, image_height.
//   "sequence-yaml"  The sequence folder's calib.yaml (../shared/data/README.md): camera_model
//                    pinhole, width, height, fx, fy, cx, cy, distortion_model none | radtan (OpenCV
//                    order k1 k2 p1 p2 [k3]) | equidistant (k1..k4) | atan (alias fov: [w]),
//                    distortion_coeffs, rate_hz, optional T_body_cam (T_body_cam0 accepted): 16
//                    numbers, row-major, p_body = T_body_cam p_cam, optional shutter: global |
//                    rolling | unknown (the first word; the rest of the value is a remark).
// Radtan coefficients beyond k3 (OpenCV's rational / thin-prism terms) must be zero.
//
// Errors are one line: "<file>:<line>: <field>: <what was expected>" (line when known).
#include <filesystem>
#include <optional>
#include <string>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/core/lie.hpp"
#include "aeroptam/core/result.hpp"

namespace aeroptam::io {

/// Image size in pixels.
struct ImageSize {
  int width = 0;
  int height = 0;
  bool operator==(const ImageSize&) const = default;
};

/// How the sensor exposes its rows, as the calibration file declares it.
enum class Shutter {
  kUnknown,  ///< not said (every format but calib.yaml's `shutter`)
  kGlobal,   ///< all rows at once
  kRolling,  ///< row after row (tracker.rolling_shutter_readout_s models it)
};
/// "unknown", "global", "rolling".
const char* shutter_name(Shutter s);

/// A loaded calibration.
struct Calibration {
  Camera camera;
  /// Nominal frame rate from the file, Hz; 0 = unknown.
  double rate_hz = 0;
  /// Pose of the camera in the body (IMU) frame, p_body = T_body_cam * p_cam, when the file gives
  /// it (EuRoC T_BS, calib.yaml T_body_cam).
  std::optional<SE3> T_body_cam;
  /// Detected format: one of the names in the header comment.
  std::string format;
  /// The file it came from.
  std::string path;
  Shutter shutter = Shutter::kUnknown;
};

/// Reads a calibration file, detecting its format from the content. size_hint supplies the image
/// size for formats that do not store it (PTAM camera.cfg, OpenCV JSON without image_width); when
/// the file does store a size, the file wins. Errors name the file, line or field.
Result<Calibration> load_calibration(const std::filesystem::path& path,
                                     std::optional<ImageSize> size_hint = std::nullopt);

/// Writes `calib` in the sequence-folder calib.yaml format (values printed to round-trip exactly),
/// with `notes` as leading '#' comment lines (may be empty or multi-line). Written to a temporary
/// file and renamed, so the target is never left half-written.
Status save_calib_yaml(const std::filesystem::path& path, const Calibration& calib,
                       const std::string& notes = "");

/// One line for a human: "radtan 720x480 fx=450.5 fy=449.25 cx=370.75 cy=245.5 k=[...]".
std::string describe(const Camera& camera);

}  // namespace aeroptam::io
