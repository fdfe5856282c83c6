#pragma once
// The simulator's image renderer: a scene seen by a calibrated camera, as an 8-bit grey frame with
// sensor effects, plus the true depth of every pixel.
//
// Responsible for: rasterising the scene's faces (boxes -> 6 quads, cylinders -> prisms with caps)
// into a 2x2 multisampled z-buffer; shading each pixel once (per covered face at edges) with
// perspective-correct surface coordinates, trilinear mip-mapped procedural textures and baked
// lightmaps (lamps with shadows, ambient with occlusion); rendering a pinhole image wide enough
// for the camera and remapping it through the camera model (distortion); motion blur by averaging
// sub-frame poses; and the camera's response (exposure, vignetting, shot and read noise, ISP
// denoise, sRGB gamma, 8-bit quantisation).
// Not responsible for: trajectories (flight.hpp) or writing files (sequence.hpp).
//
// Frames: T_w_c maps camera coordinates (x right, y down, z forward) to the world (z up).
// Thread: a Renderer holds scratch buffers; use one Renderer per thread. Output is deterministic:
// the same scene, camera, pose, light and noise seed give identical bytes.
#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/core/lie.hpp"
#include "aeroptam/core/result.hpp"
#include "aeroptam/sim/scene.hpp"

namespace aeroptam::sim {

/// Renderer settings (defaults in brackets).
struct RenderOptions {
  int supersample = 2;           // multisample grid per axis: 1 = no edge anti-aliasing [2]
  double near = 0.02;            // near clipping distance (m) [0.02]
  double max_half_fov_deg = 75;  // the intermediate pinhole covers at most this off-axis angle [75]
  double lightmap_cell = 0.12;   // lightmap sample spacing (m) [0.12]
  bool ambient_occlusion = true; // darken ambient light in corners and under furniture [true]
  Status validate() const;
};

/// What one frame needs besides the pose.
struct FrameSettings {
  LightMode light = LightMode::kNormal;
  std::uint64_t noise_seed = 0;  // sensor noise of this frame
  double exposure_scale = 1.0;   // multiplies the exposure (auto-exposure jitter) [1]
  bool blackout = false;         // no light reaches the sensor (lens covered): noise only
  bool want_depth = true;        // also return the depth image
};

struct RenderOutput {
  cv::Mat image;  // CV_8UC1, camera size: the grey frame
  cv::Mat depth;  // CV_32FC1, camera size: z of the surface seen through each pixel centre
                  // (camera frame, metres), 0 where nothing is seen; empty unless want_depth
};

class Renderer {
 public:
  /// Builds the renderer: generates textures, bakes lightmaps for both lighting conditions,
  /// builds the distortion maps. Takes a copy of what it needs from the scene.
  static Result<Renderer> create(const Scene& scene, const Camera& camera, const RenderOptions& options = {});
  ~Renderer();
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;

  /// Renders one frame at pose T_w_c.
  RenderOutput render(const SE3& T_w_c, const FrameSettings& settings);
  /// Motion blur: averages the radiance seen from several poses across the exposure (at least
  /// one); the depth is that of the middle pose.
  RenderOutput render_blurred(const std::vector<SE3>& T_w_c_samples, const FrameSettings& settings);
  /// Linear scene radiance in the output camera (CV_32FC1, before exposure and noise), for tests.
  cv::Mat radiance(const SE3& T_w_c, LightMode light);

  const Camera& camera() const;
  /// The exposure used for a light mode (linear value per unit radiance, including gain).
  double exposure(LightMode light) const;
  /// Number of faces drawn (after splitting primitives), for diagnostics.
  std::size_t face_count() const;

 private:
  struct Impl;
  explicit Renderer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace aeroptam::sim
