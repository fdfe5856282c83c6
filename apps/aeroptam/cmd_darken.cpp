// aeroptam darken INPUT --out DIR: a darker, noisier copy of a recording, for the dim-light study
// (issue 5, bench/fast_study.sh). Real clips recorded in good light stand in for a dim room.
//
// The transform, per pixel of the 8-bit grey frame (io delivers every input as grey):
//   out = clamp(round(255 * (exposure * in / 255)^gamma + n), 0, 255),   n ~ N(0, noise^2)
// exposure scales the light reaching the sensor (0.25 = two stops darker), gamma > 1 crushes the
// shadows further (lower contrast in the dark parts, as a dim scene through a camera's tone curve),
// and n is additive Gaussian sensor noise in grey levels. The noise of frame k comes from its own
// generator, std::mt19937_64 seeded with splitmix64(seed ^ splitmix64(k)) and Box-Muller, so the
// output is byte-identical for a seed and does not depend on which frames were written before.
//
// Writes a sequence folder (../shared/data/README.md): images/NNNNNN.png (grey PNG, NNNNNN = the
// frame's index in the input), frames.txt "<t> images/<file>" with the input's timestamps,
// calib.yaml (the input's calib.yaml copied byte for byte, else the loaded calibration written by
// io::save_calib_yaml), groundtruth.txt (copied when the input has a TUM groundtruth.txt; EuRoC
// ground truth is converted to the camera frame in TUM format), and darken.yaml (input and
// parameters).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "aeroptam/core/hash.hpp"
#include "aeroptam/core/output_folder.hpp"
#include "aeroptam/io/calibration.hpp"
#include "aeroptam/io/frame_source.hpp"
#include "aeroptam/io/groundtruth.hpp"
#include "aeroptam/io/sinks.hpp"
#include "commands.hpp"

namespace aeroptam::app {
namespace {

namespace fs = std::filesystem;

struct DarkenArgs {
  std::string input;
  std::string out;
  std::string calib;
  // Numbers are taken as text and parsed here, so a bad value ends with our one error line.
  std::string exposure = "0.25";
  std::string gamma = "1.6";
  std::string noise = "4.0";
  std::string seed = "1";
  bool quiet = false;
};

/// The transform's parameters, validated.
struct DarkenParams {
  double exposure = 0.25;  ///< (0, 1]: scale of the linear light
  double gamma = 1.6;      ///< (0, 10]: exponent on the scaled, normalised intensity
  double noise = 4.0;      ///< [0, 64]: std of the additive Gaussian noise, grey levels
  std::uint64_t seed = 1;
};

int fail(const std::string& msg) {
  std::fprintf(stderr, "aeroptam: error: %s\n", msg.c_str());
  return 1;
}

Result<double> parse_number(const std::string& flag, const std::string& text, double lo, bool lo_open, double hi,
                            const std::string& expected) {
  const char* s = text.c_str();
  char* end = nullptr;
  const double v = std::strtod(s, &end);
  const bool number = !text.empty() && end && *end == '\0' && std::isfinite(v);
  if (!number || (lo_open ? v <= lo : v < lo) || v > hi)
    return make_error("", flag, "expected " + expected + ", got '" + text + "'");
  return v;
}

Result<DarkenParams> parse_params(const DarkenArgs& a) {
  DarkenParams p;
  auto e = parse_number("--exposure", a.exposure, 0.0, true, 1.0, "a number in (0, 1] (scale of the light)");
  if (!e) return e.error();
  auto g = parse_number("--gamma", a.gamma, 0.0, true, 10.0, "a number in (0, 10] (exponent of the tone curve)");
  if (!g) return g.error();
  auto n = parse_number("--noise", a.noise, 0.0, false, 64.0, "a number in [0, 64] (noise std, grey levels)");
  if (!n) return n.error();
  char* end = nullptr;
  const unsigned long long seed = std::strtoull(a.seed.c_str(), &end, 10);
  if (a.seed.empty() || a.seed[0] == '-' || !end || *end != '\0')
    return make_error("", "--seed", "expected a non-negative integer, got '" + a.seed + "'");
  p.exposure = *e;
  p.gamma = *g;
  p.noise = *n;
  p.seed = seed;
  return p;
}

/// Standard normal samples from a fully specified engine (std::normal_distribution is not
/// specified across standard libraries; Box-Muller on mt19937_64 is).
class Gaussian {
 public:
  explicit Gaussian(std::uint64_t seed) : rng_(seed) {}
  double next() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    constexpr double kScale = 1.0 / 9007199254740992.0;  // 2^-53
    const double u1 = (static_cast<double>(rng_() >> 11) + 0.5) * kScale;  // (0, 1)
    const double u2 = static_cast<double>(rng_() >> 11) * kScale;          // [0, 1)
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double phi = 2.0 * std::numbers::pi * u2;
    spare_ = r * std::sin(phi);
    has_spare_ = true;
    return r * std::cos(phi);
  }

 private:
  std::mt19937_64 rng_;
  double spare_ = 0;
  bool has_spare_ = false;
};

/// out = clamp(round(255 (exposure in/255)^gamma + n), 0, 255) on one grey frame.
cv::Mat darken(const cv::Mat& grey, const DarkenParams& p, std::int64_t frame_index) {
  std::array<double, 256> curve{};
  for (int v = 0; v < 256; ++v) curve[static_cast<size_t>(v)] = 255.0 * std::pow(p.exposure * v / 255.0, p.gamma);
  Gaussian noise(splitmix64(p.seed ^ splitmix64(static_cast<std::uint64_t>(frame_index))));
  cv::Mat out(grey.size(), CV_8UC1);
  for (int y = 0; y < grey.rows; ++y) {
    const std::uint8_t* in = grey.ptr<std::uint8_t>(y);
    std::uint8_t* o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < grey.cols; ++x) {
      double v = curve[in[x]];
      if (p.noise > 0) v += p.noise * noise.next();
      o[x] = static_cast<std::uint8_t>(std::clamp(std::floor(v + 0.5), 0.0, 255.0));
    }
  }
  return out;
}

Status copy_into(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
  if (ec) return make_error(to.string(), "", "cannot copy " + from.string() + ": " + ec.message());
  return {};
}

Status write_groundtruth(const io::GroundTruthFile& gt, const std::optional<io::Calibration>& calib, const fs::path& to) {
  if (gt.format == io::GroundTruthFile::Format::kTum) return copy_into(gt.path, to);
  auto poses = io::load_groundtruth(gt, calib ? calib->T_body_cam : std::nullopt);
  if (!poses) return poses.error();
  std::string text = "# converted by aeroptam darken from " + gt.path.string() + " (camera-to-world T_w_c, TUM)\n";
  for (const auto& s : *poses) {
    const auto& t = s.T_w_c.translation();
    const auto& q = s.T_w_c.so3().quaternion();
    text += fmt::format("{:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f}\n", s.t, t.x(), t.y(), t.z(), q.x(), q.y(),
                        q.z(), q.w());
  }
  return io::write_text_atomic(to, text);
}

int run_darken(const DarkenArgs& a) {
  auto params = parse_params(a);
  if (!params) return fail(params.error().message);
  if (a.out.empty()) return fail("--out: expected the output folder (--out DIR)");
  std::optional<fs::path> calib_path;
  if (!a.calib.empty()) calib_path = a.calib;
  io::SourceOptions so;
  so.on_skip = [&](const io::SkippedFrame& s) {
    std::fprintf(stderr, "aeroptam: warning: skipped frame %lld (%s): %s\n", static_cast<long long>(s.index), s.name.c_str(),
                 s.reason.c_str());
  };
  auto opened = io::open_input(a.input, calib_path, so);
  if (!opened) return fail(opened.error().message);
  if (!opened->calibration)
    return fail(a.input + ": no calibration found next to the input; expected calib.yaml or sensor.yaml, or --calib FILE");
  const auto kind = opened->source->kind();
  if (kind == io::SourceKind::kCamera || kind == io::SourceKind::kStream)
    return fail(a.input + ": darken reads recordings, not live input");

  const fs::path out(a.out);
  std::error_code ec;
  const fs::path input_dir = fs::is_directory(a.input, ec) ? fs::path(a.input) : fs::path(a.input).parent_path();
  if (fs::exists(out, ec) && fs::equivalent(out, input_dir.empty() ? fs::path(".") : input_dir, ec))
    return fail(out.string() + ": --out is the input's own folder; give another folder");
  if (const Status s = prepare_output_folder(out, "darken.yaml", "darken"); !s.ok()) return fail(s.error().message);
  fs::create_directories(out / "images", ec);
  if (ec) return fail(out.string() + ": cannot create the output folder: " + ec.message());

  const DarkenParams& p = *params;
  std::string frames_txt = fmt::format(
      "# aeroptam darken of {}: out = clamp(round(255 * (exposure * in/255)^gamma + N(0, noise^2)), 0, 255), exposure {}, "
      "gamma {}, noise {}, seed {}\n# timestamp_seconds image_path\n",
      a.input, p.exposure, p.gamma, p.noise, p.seed);
  const std::vector<int> png = {cv::IMWRITE_PNG_COMPRESSION, 1};
  long frames = 0;
  double sum_in = 0, sum_out = 0, pixels = 0;
  while (true) {
    auto next = opened->source->next();
    if (!next) return fail(next.error().message);
    if (!next->has_value()) break;
    const io::Frame& f = **next;
    const cv::Mat dark = darken(f.grey, p, f.index);
    const std::string name = fmt::format("{:06d}.png", f.index);
    const fs::path image_path = out / "images" / name;
    try {
      if (!cv::imwrite(image_path.string(), dark, png)) return fail(image_path.string() + ": cannot write the image");
    } catch (const cv::Exception& e) {
      return fail(image_path.string() + ": cannot write the image: " + e.what());
    }
    frames_txt += fmt::format("{:.6f} images/{}\n", f.t_s, name);
    sum_in += cv::sum(f.grey)[0];
    sum_out += cv::sum(dark)[0];
    pixels += static_cast<double>(f.grey.total());
    ++frames;
  }
  if (auto st = io::write_text_atomic(out / "frames.txt", frames_txt); !st) return fail(st.error().message);

  const io::Calibration& calib = *opened->calibration;
  if (fs::path(calib.path).filename() == "calib.yaml") {
    if (auto st = copy_into(calib.path, out / "calib.yaml"); !st) return fail(st.error().message);
  } else if (auto st = io::save_calib_yaml(out / "calib.yaml", calib, "converted by aeroptam darken from " + calib.path);
             !st) {
    return fail(st.error().message);
  }
  if (opened->groundtruth)
    if (auto st = write_groundtruth(*opened->groundtruth, opened->calibration, out / "groundtruth.txt"); !st)
      return fail(st.error().message);
  const double mean_in = pixels > 0 ? sum_in / pixels : 0, mean_out = pixels > 0 ? sum_out / pixels : 0;
  const std::string meta = fmt::format(
      "# aeroptam darken: out = clamp(round(255 * (exposure * in/255)^gamma + N(0, noise^2)), 0, 255) on 8-bit grey\n"
      "input: \"{}\"\nexposure: {}\ngamma: {}\nnoise: {}\nseed: {}\nframes: {}\nmean_in: {:.3f}\nmean_out: {:.3f}\n",
      a.input, p.exposure, p.gamma, p.noise, p.seed, frames, mean_in, mean_out);
  if (auto st = io::write_text_atomic(out / "darken.yaml", meta); !st) return fail(st.error().message);
  if (!a.quiet)
    std::cout << fmt::format("wrote   {} ({} frames)\n", out.string(), frames)
              << fmt::format("mean    {:.1f} -> {:.1f} grey levels (x{:.3f})\n", mean_in, mean_out,
                             mean_in > 0 ? mean_out / mean_in : 0.0);
  return 0;
}

}  // namespace

void register_darken(CLI::App& app, Action& action) {
  auto args = std::make_shared<DarkenArgs>();
  auto* cmd = app.add_subcommand(
      "darken",
      "Write a darker, noisier copy of a recording as a sequence folder (images/, frames.txt, calib.yaml, groundtruth.txt "
      "when the input has one, darken.yaml). Per pixel of the 8-bit grey frame: out = clamp(round(255 * (exposure * "
      "in/255)^gamma + N(0, noise^2)), 0, 255); the noise of frame k is seeded from (seed, k), so the output is identical "
      "for a seed");
  cmd->add_option("INPUT", args->input, "sequence folder, EuRoC or TUM folder, image folder or video file")->required();
  cmd->add_option("--out", args->out, "output sequence folder (created)")->required();
  cmd->add_option("--calib", args->calib, "calibration file (default: found next to the input)");
  cmd->add_option("--exposure", args->exposure, "scale of the light, (0, 1]: 0.25 = two stops darker")
      ->type_name("FLOAT")
      ->capture_default_str();
  cmd->add_option("--gamma", args->gamma, "exponent of the tone curve, (0, 10]: > 1 crushes the shadows")
      ->type_name("FLOAT")
      ->capture_default_str();
  cmd->add_option("--noise", args->noise, "std of the additive Gaussian sensor noise, grey levels, [0, 64]")
      ->type_name("FLOAT")
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "seed of the noise")->type_name("UINT")->capture_default_str();
  cmd->add_flag("--quiet", args->quiet, "no summary on stdout");
  cmd->callback([args, &action] { action = [args] { return run_darken(*args); }; });
}

}  // namespace aeroptam::app
