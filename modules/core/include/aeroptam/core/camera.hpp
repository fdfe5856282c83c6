#pragma once
// Camera models as small copyable value types (STYLE.md "Camera models and geometry").
//
// Responsible for: projecting camera-frame points to pixels (with the 2x3 Jacobian), unprojecting
// pixels to unit bearings, validity, and building undistortion maps once.
// Not responsible for: reading calibration files (io), image pyramids (image).
//
// Pixel convention: the centre of the top-left pixel is (0, 0) (OpenCV's). PTAM's own files put
// the centre at W*cx_n - 0.5; io converts when it reads camera.cfg, the models here never do.
// Camera frame: x right, y down, z forward. Points behind the camera (z <= kMinDepth) do not
// project.
//
// Every model is "linear part after distortion": with n = (x/z, y/z) the normalised point and
// d = distort(n), the pixel is u = fx d.x + cx, v = fy d.y + cy.
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <variant>

#include "aeroptam/core/result.hpp"
#include "aeroptam/core/types.hpp"

namespace cv {
class Mat;
}

namespace aeroptam {

/// Ideal pinhole: u = fx x/z + cx, v = fy y/z + cy. Focal lengths and centre in pixels.
struct PinholeParams {
  double fx = 0, fy = 0, cx = 0, cy = 0;
};
/// Pinhole with radial-tangential distortion, OpenCV order (k1, k2, p1, p2, k3), the model of
/// cv::projectPoints with five coefficients: with s = |n|^2,
///   d = n (1 + k1 s + k2 s^2 + k3 s^3) + (2 p1 x y + p2 (s + 2 x^2), p1 (s + 2 y^2) + 2 p2 x y).
/// Valid only where the radial part is monotonic: d(r (1 + k1 r^2 + ...))/dr > 0.
struct RadTanParams {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
};
/// PTAM's ATAN / FOV model (Devernay & Faugeras 2001): r_d = atan(2 r tan(w/2)) / w with
/// r = |n|, d = n r_d / r; w is the field-of-view parameter in radians, 0 < w < pi. fx, fy, cx,
/// cy are pixels in our convention (already converted from PTAM's normalised values by io).
struct AtanParams {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double w = 0;
};
/// Equidistant (Kannala-Brandt) fisheye, OpenCV fisheye order (k1..k4), the model of
/// cv::fisheye::projectPoints: theta = atan(|n|),
///   theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8), d = n theta_d / |n|.
/// Valid only where theta_d is increasing in theta.
struct EquidistantParams {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double k1 = 0, k2 = 0, k3 = 0, k4 = 0;
};

using CameraParams = std::variant<PinholeParams, RadTanParams, AtanParams, EquidistantParams>;

/// A calibrated camera: image size plus one of the models above. Pure value type (a few
/// doubles; cheap to copy); all methods are const and thread-safe.
class Camera {
 public:
  static constexpr double kMinDepth = 1e-6;

  /// An empty 0x0 camera (all-zero pinhole) so that Camera can be a member; only create() makes a
  /// usable one.
  Camera() = default;
  /// Validates the size (positive), every parameter (finite), the focal lengths (positive) and
  /// ATAN's w (0 < w < pi). The error names the field, e.g.
  /// "fx: expected a finite positive focal length, got nan".
  static Result<Camera> create(int width, int height, const CameraParams& params);

  int width() const { return width_; }
  int height() const { return height_; }
  const CameraParams& params() const { return params_; }
  /// "pinhole", "radtan", "atan" or "equidistant".
  std::string model_name() const;
  double fx() const;
  double fy() const;
  double cx() const;
  double cy() const;
  /// Intrinsic matrix of the linear part: [fx 0 cx; 0 fy cy; 0 0 1].
  Mat3 K() const;
  /// The same camera without distortion (pinhole with the same size, fx, fy, cx, cy).
  Camera linear() const;

  /// Projects p_c (camera frame, any unit) to pixels. nullopt when the point is behind the camera
  /// (z <= kMinDepth, or not finite) or outside the region where the model is monotonic (radtan:
  /// radial derivative <= 0 or a folded distortion Jacobian; equidistant: d(theta_d)/d(theta)
  /// <= 0). J, when given and the result is valid, receives d(uv)/d(p_c) (pixels per unit).
  std::optional<Vec2> project(const Vec3& p_c, Mat23* J = nullptr) const;
  /// Unit-length bearing in the camera frame whose projection is uv. Closed form for pinhole and
  /// ATAN; Newton on the distortion for radtan (2D) and equidistant (1D on theta), converged to
  /// 1e-12 in normalised coordinates. A pixel that no valid point projects to (beyond the edge of
  /// the model's monotonic region or field of view) gets the best bearing found at that edge;
  /// callers that care check project(unproject(uv)).
  Vec3 unproject(const Vec2& uv) const;
  /// True when uv lies within the pixel centres, `border` pixels in from the outermost ones:
  /// border <= u <= width-1-border and border <= v <= height-1-border (so a bilinear sample at uv
  /// with a patch of half-size `border` stays inside the image).
  bool in_image(const Vec2& uv, double border = 0.0) const;

 private:
  Camera(int width, int height, const CameraParams& params, double max_s)
      : width_(width), height_(height), params_(params), max_s_(max_s) {}
  int width_ = 0;
  int height_ = 0;
  CameraParams params_ = PinholeParams{};
  /// Edge of the monotonic region, derived once from params_ in create() and never changed:
  /// the smallest r^2 (radtan) or theta^2 (equidistant) where the radial derivative reaches 0;
  /// +inf when there is none. Unused by pinhole and ATAN.
  double max_s_ = std::numeric_limits<double>::infinity();
};

/// Remaps images from a source camera into a target camera (usually src.linear()). The maps are
/// built once in the constructor (for each target pixel: unproject in dst, project in src) and
/// stored in OpenCV's fixed-point form (CV_16SC2 + CV_16UC1 via cv::convertMaps): cv::remap's
/// 8-bit bilinear path interpolates at 1/32 pixel even from float maps, so nothing is lost and
/// apply() skips the conversion. Target pixels with no valid source become 0. apply() is cheap
/// and thread-safe. Move-only.
class Undistorter {
 public:
  Undistorter(const Camera& src, const Camera& dst);
  ~Undistorter();
  Undistorter(Undistorter&&) noexcept;
  Undistorter& operator=(Undistorter&&) noexcept;
  /// Bilinear remap (cv::remap, constant border 0) of an 8-bit grey or colour image of the
  /// source size into the target camera; dst is (re)allocated to the target size. A source of the
  /// wrong size is a bug.
  void apply(const cv::Mat& src, cv::Mat& dst) const;
  const Camera& source() const { return src_; }
  const Camera& target() const { return dst_; }

 private:
  struct Maps;
  Camera src_;
  Camera dst_;
  std::unique_ptr<Maps> maps_;
};

}  // namespace aeroptam
