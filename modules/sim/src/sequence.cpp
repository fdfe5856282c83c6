#include "aeroptam/sim/sequence.hpp"

#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <random>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "aeroptam/core/output_folder.hpp"
#include "aeroptam/sim/truth.hpp"

namespace aeroptam::sim {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

Result<File> open_for_writing(const std::filesystem::path& p) {
  File f(std::fopen(p.string().c_str(), "wb"));
  if (!f) return make_error(p.string(), "", "cannot create the file");
  return f;
}

/// Writes s and checks for errors (disk full and the like).
Status put(std::FILE* f, const std::string& s, const std::filesystem::path& p) {
  if (std::fwrite(s.data(), 1, s.size(), f) != s.size()) return make_error(p.string(), "", "write failed");
  return Status::success();
}

std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

std::string num(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (std::isnan(v)) return "nan";
  return fmt::format("{:.6f}", std::abs(v) < 5e-7 ? 0.0 : v);
}

/// Values that print as zero print as "0.000000", not "-0.000000".
double z6(double v) { return std::abs(v) < 5e-7 ? 0.0 : v; }
double z9(double v) { return std::abs(v) < 5e-10 ? 0.0 : v; }

std::string csv_safe(std::string s) {
  for (char& c : s)
    if (c == ',' || c == '\n' || c == '\r' || c == '"') c = '_';
  return s;
}

/// Quaternion with qw >= 0, so that files do not flip sign between runs or platforms.
Eigen::Quaterniond canonical(const Eigen::Quaterniond& q) {
  return q.w() < 0 ? Eigen::Quaterniond(-q.w(), -q.x(), -q.y(), -q.z()) : q;
}

std::string vec(const Vec3& v) { return fmt::format("[{:.6f}, {:.6f}, {:.6f}]", v.x(), v.y(), v.z()); }

std::string yaml_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

}  // namespace

Result<Camera> default_camera(const std::string& model, int width, int height) {
  if (width < 16 || height < 16 || width > 8192 || height > 8192)
    return make_error("", "size", fmt::format("expected a size between 16x16 and 8192x8192, got {}x{}", width, height));
  const double f = width / 2.0;
  const double cx = (width - 1) / 2.0, cy = (height - 1) / 2.0;
  if (model == "pinhole") return Camera::create(width, height, PinholeParams{f, f, cx, cy});
  if (model == "radtan") return Camera::create(width, height, RadTanParams{f, f, cx, cy, -0.06, 0.01, 0.0, 0.0, 0.0});
  if (model == "atan") return Camera::create(width, height, AtanParams{f, f, cx, cy, 0.5});
  if (model == "equidistant") {
    const double fe = f / 0.8;
    return Camera::create(width, height, EquidistantParams{fe, fe, cx, cy, -0.01, 0.0, 0.0, 0.0});
  }
  return make_error("", "camera-model", "expected pinhole, radtan, atan or equidistant, got '" + model + "'");
}

Status SequenceOptions::validate() const {
  if (!(rate_hz > 0 && rate_hz <= 1000)) return make_error("", "rate", "expected a frame rate in (0, 1000] Hz");
  if (blur_samples < 0 || blur_samples > 64) return make_error("", "blur", "expected 0..64 sub-frames");
  if (!(exposure_time_normal >= 0 && exposure_time_dim >= 0)) return make_error("", "exposure_time", "expected >= 0 s");
  if (!(exposure_jitter >= 0 && exposure_jitter <= 1)) return make_error("", "exposure-jitter", "expected 0..1 (std of log exposure)");
  for (const auto& [start, duration] : blackouts)
    if (!(start >= 0 && duration > 0)) return make_error("", "blackout", "expected START:DURATION with START >= 0 and DURATION > 0 s");
  if (max_frames < 0) return make_error("", "frames", "expected a frame count >= 0");
  if (!(rolling_shutter_readout >= 0 && rolling_shutter_readout < 1.0 / rate_hz))
    return make_error("", "rolling-shutter",
                      fmt::format("expected a readout time in [0, {:.6g}) s (one frame interval), got {}", 1.0 / rate_hz,
                                  rolling_shutter_readout));
  if (rolling_shutter_bands < 2 || rolling_shutter_bands > 1024)
    return make_error("", "rolling_shutter_bands", fmt::format("expected 2..1024 bands of rows, got {}", rolling_shutter_bands));
  return render.validate();
}

Status write_calib_yaml(const std::filesystem::path& path, const Camera& camera, double rate_hz,
                        const std::vector<std::string>& comment, double rolling_shutter_readout) {
  std::string s;
  for (const auto& c : comment) s += "# " + c + "\n";
  s += "camera_model: pinhole\n";
  s += fmt::format("width: {}\nheight: {}\n", camera.width(), camera.height());
  s += fmt::format("fx: {:.9f}\nfy: {:.9f}\ncx: {:.9f}\ncy: {:.9f}\n", camera.fx(), camera.fy(), camera.cx(), camera.cy());
  const auto& p = camera.params();
  if (std::holds_alternative<PinholeParams>(p)) {
    s += "distortion_model: none\ndistortion_coeffs: []\n";
  } else if (const auto* r = std::get_if<RadTanParams>(&p)) {
    s += "distortion_model: radtan          # OpenCV plumb_bob order k1 k2 p1 p2 k3\n";
    s += fmt::format("distortion_coeffs: [{:.9f}, {:.9f}, {:.9f}, {:.9f}, {:.9f}]\n", r->k1, r->k2, r->p1, r->p2, r->k3);
  } else if (const auto* a = std::get_if<AtanParams>(&p)) {
    s += "distortion_model: atan            # PTAM ATAN / FOV model (Devernay-Faugeras), coefficient w\n";
    s += fmt::format("distortion_coeffs: [{:.9f}]\n", a->w);
  } else if (const auto* e = std::get_if<EquidistantParams>(&p)) {
    s += "distortion_model: equidistant     # Kannala-Brandt, OpenCV fisheye order k1 k2 k3 k4\n";
    s += fmt::format("distortion_coeffs: [{:.9f}, {:.9f}, {:.9f}, {:.9f}]\n", e->k1, e->k2, e->k3, e->k4);
  }
  s += fmt::format("rate_hz: {}\n", rate_hz);
  s += "color: mono8\n";
  s += rolling_shutter_readout > 0 ? fmt::format("shutter: rolling                  # simulated, readout {} s\n", rolling_shutter_readout)
                                   : std::string("shutter: global                   # simulated\n");
  auto f = open_for_writing(path);
  if (!f) return f.error();
  return put(f->get(), s, path);
}

Status write_obstacles_yaml(const std::filesystem::path& path, const Scene& scene) {
  std::string s;
  s += "# Scene geometry of the simulator, world frame (z up, metres, floor at z = 0).\n";
  s += "# id = index used in truth.csv. obstacle: whether obstacle truth counts the object\n";
  s += "# (floor and ceiling do not). Box: centre, full size along its own axes, yaw (degrees, about z).\n";
  s += "# Cylinder: upright, base = centre of the bottom cap, radius, height.\n";
  s += "scene: " + yaml_string(scene.name) + "\n";
  s += "objects:\n";
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const Object& o = scene.objects[i];
    s += fmt::format("  - id: {}\n    name: {}\n    type: {}\n    obstacle: {}\n", i, yaml_string(o.name), yaml_string(o.type),
                     o.obstacle ? "true" : "false");
    s += "    bounds: {min: " + vec(o.bounds.min) + ", max: " + vec(o.bounds.max) + "}\n";
    s += "    parts:\n";
    for (const Part& p : o.parts) {
      if (const auto* b = std::get_if<Box>(&p.shape)) {
        s += "      - box: {centre: " + vec(b->centre) + ", size: " + vec(b->size) + fmt::format(", yaw: {:.6f}}}\n", b->yaw * kRadToDeg);
      } else {
        const auto& c = std::get<Cylinder>(p.shape);
        s += "      - cylinder: {base: " + vec(c.base) + fmt::format(", radius: {:.6f}, height: {:.6f}}}\n", c.radius, c.height);
      }
    }
  }
  auto f = open_for_writing(path);
  if (!f) return f.error();
  return put(f->get(), s, path);
}

RenderOutput render_frame(Renderer& renderer, const Flight& flight, double t, const SequenceOptions& options,
                          const FrameSettings& settings) {
  const double exposure_time = options.light == LightMode::kDim ? options.exposure_time_dim : options.exposure_time_normal;
  // The image exposed around time t_exp (with motion blur across the exposure).
  auto render_at = [&](double t_exp) {
    if (options.blur_samples > 1 && exposure_time > 0) {
      std::vector<SE3> poses;
      for (int j = 0; j < options.blur_samples; ++j) {
        const double dt = exposure_time * ((j + 0.5) / options.blur_samples - 0.5);
        poses.push_back(flight.camera_pose(t_exp + dt));
      }
      return renderer.render_blurred(poses, settings);
    }
    return renderer.render(flight.camera_pose(t_exp), settings);
  };
  if (!(options.rolling_shutter_readout > 0)) return render_at(t);
  // Each band of rows from the pose of its middle row's time, with the same sensor noise.
  const int h = renderer.camera().height();
  const int bands = std::min(h, options.rolling_shutter_bands);
  RenderOutput frame;
  frame.image = cv::Mat(h, renderer.camera().width(), CV_8UC1);
  for (int b = 0; b < bands; ++b) {
    const int r0 = b * h / bands, r1 = (b + 1) * h / bands;
    const double v_mid = 0.5 * (r0 + r1 - 1);
    const RenderOutput part = render_at(t + options.rolling_shutter_readout * (v_mid - 0.5 * (h - 1)) / h);
    part.image.rowRange(r0, r1).copyTo(frame.image.rowRange(r0, r1));
  }
  return frame;
}

Result<SequenceSummary> write_sequence(const Scene& scene, const Flight& flight, const Camera& camera,
                                       const SequenceOptions& options, const std::filesystem::path& out_dir) {
  if (const Status s = options.validate(); !s.ok()) return s.error();
  namespace fs = std::filesystem;
  std::error_code ec;
  if (const Status s = prepare_output_folder(out_dir, "sim.yaml", "simulate"); !s.ok()) return s.error();
  fs::create_directories(out_dir / "images", ec);
  if (ec) return make_error(out_dir.string(), "", "cannot create the output folder: " + ec.message());

  auto renderer = Renderer::create(scene, camera, options.render);
  if (!renderer) return renderer.error();

  int total = static_cast<int>(std::floor(flight.duration() * options.rate_hz + 1e-9)) + 1;
  if (options.max_frames > 0) total = std::min(total, options.max_frames);

  const std::string light = to_string(options.light);
  const std::string model = camera.model_name();
  // sim.yaml: the effective settings.
  {
    std::string s = "# aeroptam simulate: effective settings of this sequence\n";
    s += "scene: " + yaml_string(options.scene_label.empty() ? scene.name : options.scene_label) + "\n";
    s += "scene_name: " + yaml_string(scene.name) + "\n";
    s += "flight: " + yaml_string(flight.name()) + "\n";
    s += "light: " + light + "\n";
    s += fmt::format("seed: {}\nrate_hz: {}\nwidth: {}\nheight: {}\ncamera_model: {}\n", options.seed, options.rate_hz,
                     camera.width(), camera.height(), model);
    s += fmt::format("frames: {}\nduration_s: {:.6f}\nblur_samples: {}\nexposure_time_normal_s: {}\nexposure_time_dim_s: {}\n",
                     total, (total - 1) / options.rate_hz, options.blur_samples, options.exposure_time_normal,
                     options.exposure_time_dim);
    s += fmt::format("exposure_jitter: {}\nsupersample: {}\n", options.exposure_jitter, options.render.supersample);
    s += fmt::format("rolling_shutter_readout_s: {}\nrolling_shutter_bands: {}\n", options.rolling_shutter_readout,
                     options.rolling_shutter_bands);
    s += "blackouts: [";
    for (std::size_t i = 0; i < options.blackouts.size(); ++i)
      s += fmt::format("{}[{}, {}]", i ? ", " : "", options.blackouts[i].first, options.blackouts[i].second);
    s += "]\n";
    const SE3 T_b_c = flight.drone().T_b_c();
    const auto q = canonical(T_b_c.so3().quaternion());
    s += "# camera in the body frame (FLU: x forward, y left, z up), T_b_c = [tx, ty, tz, qx, qy, qz, qw]\n";
    s += fmt::format("T_b_c: [{:.9f}, {:.9f}, {:.9f}, {:.9f}, {:.9f}, {:.9f}, {:.9f}]\n", T_b_c.translation().x(),
                     T_b_c.translation().y(), T_b_c.translation().z(), q.x(), q.y(), q.z(), q.w());
    auto f = open_for_writing(out_dir / "sim.yaml");
    if (!f) return f.error();
    if (const Status st = put(f->get(), s, out_dir / "sim.yaml"); !st.ok()) return st.error();
  }
  if (const Status s = write_calib_yaml(out_dir / "calib.yaml", camera, options.rate_hz,
                                        {"Simulated AR.Drone 2.0-like front camera (aeroptam simulate), model " + model,
                                         "scene " + scene.name + ", flight " + flight.name() + ", light " + light,
                                         "Pixel centre convention: the top-left pixel's centre is (0, 0) (OpenCV)."},
                                        options.rolling_shutter_readout);
      !s.ok())
    return s.error();
  if (const Status s = write_obstacles_yaml(out_dir / "obstacles.yaml", scene); !s.ok()) return s.error();

  auto frames_f = open_for_writing(out_dir / "frames.txt");
  if (!frames_f) return frames_f.error();
  auto gt_f = open_for_writing(out_dir / "groundtruth.txt");
  if (!gt_f) return gt_f.error();
  auto truth_f = open_for_writing(out_dir / "truth.csv");
  if (!truth_f) return truth_f.error();
  auto flight_f = open_for_writing(out_dir / "flight.csv");
  if (!flight_f) return flight_f.error();

  std::string head = fmt::format("# aeroptam simulate: scene {}, flight {}, light {}, seed {}\n# timestamp_seconds image_path\n",
                                 scene.name, flight.name(), light, options.seed);
  if (auto s = put(frames_f->get(), head, out_dir / "frames.txt"); !s.ok()) return s.error();
  head = "# simulator ground truth: pose of the camera in the world (T_w_c), TUM convention\n"
         "# world: z up, metres, floor at z = 0; camera: x right, y down, z forward\n"
         "# timestamp tx ty tz qx qy qz qw\n";
  if (auto s = put(gt_f->get(), head, out_dir / "groundtruth.txt"); !s.ok()) return s.error();
  head = "frame,t,nearest_id,nearest_name,distance,horizontal_speed,speed,closing_speed,ttc,ttc_id,blackout\n";
  if (auto s = put(truth_f->get(), head, out_dir / "truth.csv"); !s.ok()) return s.error();
  head = "frame,t,phase,x,y,z,qx,qy,qz,qw,vx,vy,vz,v_forward,v_left,v_up,ax,ay,az,yaw_deg,yaw_rate_deg_s\n";
  if (auto s = put(flight_f->get(), head, out_dir / "flight.csv"); !s.ok()) return s.error();

  SequenceSummary summary;
  summary.min_distance = std::numeric_limits<double>::infinity();
  std::mt19937_64 jitter_rng(mix(options.seed ^ 0x1D872B41ULL));
  std::normal_distribution<double> gauss(0.0, 1.0);
  double log_exposure = 0.0;
  std::vector<int> compression{cv::IMWRITE_PNG_COMPRESSION, 3, cv::IMWRITE_PNG_STRATEGY, cv::IMWRITE_PNG_STRATEGY_DEFAULT};

  for (int k = 0; k < total; ++k) {
    const double t = k / options.rate_hz;
    // Exposure jitter: a smooth AR(1) walk of the log exposure.
    if (options.exposure_jitter > 0) {
      const double a = 0.85;
      log_exposure = a * log_exposure + std::sqrt(1 - a * a) * options.exposure_jitter * gauss(jitter_rng);
    }
    bool blackout = false;
    for (const auto& [start, duration] : options.blackouts)
      if (t >= start && t < start + duration) blackout = true;
    FrameSettings fs;
    fs.light = options.light;
    fs.noise_seed = mix(options.seed * 1000003ULL + static_cast<std::uint64_t>(k));
    fs.exposure_scale = std::exp(log_exposure);
    fs.blackout = blackout;
    fs.want_depth = false;
    const SE3 T_w_c = flight.camera_pose(t);
    const RenderOutput frame = render_frame(*renderer, flight, t, options, fs);
    const std::string name = fmt::format("{:06d}.png", k);
    const fs::path image_path = out_dir / "images" / name;
    try {
      if (!cv::imwrite(image_path.string(), frame.image, compression))
        return make_error(image_path.string(), "", "cannot write the image");
    } catch (const cv::Exception& e) {
      return make_error(image_path.string(), "", std::string("cannot write the image: ") + e.what());
    }
    // Text rows.
    const auto q = canonical(T_w_c.so3().quaternion());
    const Vec3& p = T_w_c.translation();
    std::string row = fmt::format("{:.6f} images/{}\n", t, name);
    if (auto s = put(frames_f->get(), row, out_dir / "frames.txt"); !s.ok()) return s.error();
    row = fmt::format("{:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f}\n", t, z9(p.x()), z9(p.y()), z9(p.z()), z9(q.x()),
                      z9(q.y()), z9(q.z()), z9(q.w()));
    if (auto s = put(gt_f->get(), row, out_dir / "groundtruth.txt"); !s.ok()) return s.error();
    const FrameTruth tr = compute_truth(scene, flight, t, k);
    const std::string nearest_name =
        tr.nearest_id >= 0 ? csv_safe(scene.objects[static_cast<std::size_t>(tr.nearest_id)].name) : std::string();
    row = fmt::format("{},{:.6f},{},{},{},{},{},{},{},{},{}\n", k, t, tr.nearest_id, nearest_name, num(tr.distance),
                      num(tr.horizontal_speed), num(tr.speed), num(tr.closing_speed), num(tr.ttc), tr.ttc_id, blackout ? 1 : 0);
    if (auto s = put(truth_f->get(), row, out_dir / "truth.csv"); !s.ok()) return s.error();
    const FlightState st = flight.state(t);
    const auto qb = canonical(st.T_w_b.so3().quaternion());
    const Vec3 vb = st.T_w_b.rotation().transpose() * st.v_w;
    row = fmt::format("{},{:.6f},{},{:.6f},{:.6f},{:.6f},{:.9f},{:.9f},{:.9f},{:.9f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},"
                      "{:.6f},{:.6f},{:.6f},{:.6f},{:.6f}\n",
                      k, t, csv_safe(flight.phases()[static_cast<std::size_t>(st.phase)]), z6(st.T_w_b.translation().x()),
                      z6(st.T_w_b.translation().y()), z6(st.T_w_b.translation().z()), z9(qb.x()), z9(qb.y()), z9(qb.z()), z9(qb.w()),
                      z6(st.v_w.x()), z6(st.v_w.y()), z6(st.v_w.z()), z6(vb.x()), z6(vb.y()), z6(vb.z()), z6(st.a_w.x()),
                      z6(st.a_w.y()), z6(st.a_w.z()), z6(st.yaw * kRadToDeg), z6(st.yaw_rate * kRadToDeg));
    if (auto s = put(flight_f->get(), row, out_dir / "flight.csv"); !s.ok()) return s.error();
    for (std::FILE* f : {frames_f->get(), gt_f->get(), truth_f->get(), flight_f->get()}) std::fflush(f);

    summary.frames = k + 1;
    summary.duration = t;
    if (tr.distance < summary.min_distance) {
      summary.min_distance = tr.distance;
      summary.min_distance_frame = k;
      summary.min_distance_id = tr.nearest_id;
    }
    summary.max_horizontal_speed = std::max(summary.max_horizontal_speed, tr.horizontal_speed);
    if (blackout) ++summary.blackout_frames;
    if (options.progress) options.progress(k + 1, total);
  }
  return summary;
}

}  // namespace aeroptam::sim
