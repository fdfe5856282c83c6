#include "aeroptam/io/frame_source.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <fstream>
#include <mutex>
#include <stop_token>
#include <system_error>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "text.hpp"

namespace fs = std::filesystem;

namespace aeroptam::io {

const char* to_string(SourceKind kind) {
  switch (kind) {
    case SourceKind::kSequence: return "sequence";
    case SourceKind::kEuroc: return "euroc";
    case SourceKind::kTum: return "tum";
    case SourceKind::kImageFolder: return "image-folder";
    case SourceKind::kVideo: return "video";
    case SourceKind::kCamera: return "camera";
    case SourceKind::kStream: return "stream";
  }
  return "unknown";
}

Status SourceOptions::validate() const {
  if (!std::isfinite(rate_hz) || rate_hz < 0) return make_error("", "rate_hz", "expected a frame rate >= 0 Hz (0 = not given)");
  if (queue_capacity < 1) return make_error("", "queue_capacity", "expected at least 1");
  if (max_consecutive_skips < 0) return make_error("", "max_consecutive_skips", "expected >= 0");
  if (stream_open_timeout_ms <= 0) return make_error("", "stream_open_timeout_ms", "expected a positive time in ms");
  if (stream_read_timeout_ms <= 0) return make_error("", "stream_read_timeout_ms", "expected a positive time in ms");
  if (expected_size && (expected_size->width <= 0 || expected_size->height <= 0)) {
    return make_error("", "expected_size", "expected a positive width and height");
  }
  return {};
}

void FrameSource::report_skip(SkippedFrame s) {
  skipped_.push_back(s);
  if (on_skip_) on_skip_(skipped_.back());
}

namespace {

// ------------------------------------------------------------------------------ image files

bool has_extension(const fs::path& p, std::initializer_list<const char*> exts) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return std::any_of(exts.begin(), exts.end(), [&](const char* x) { return e == x; });
}
bool is_image_file(const fs::path& p) {
  return has_extension(p, {".png", ".jpg", ".jpeg", ".pgm", ".ppm", ".pnm", ".bmp", ".tif", ".tiff", ".webp"});
}
bool is_video_file(const fs::path& p) {
  return has_extension(p, {".mp4", ".avi", ".mkv", ".mov", ".webm", ".m4v", ".mpg", ".mpeg", ".ts", ".flv", ".wmv"});
}

/// Empty when the JPEG is structurally complete, else what is wrong. Walks the marker segments up
/// to the first start-of-scan (so an EXIF thumbnail's own markers are skipped), then requires an
/// EOI marker after it: a truncated file (an interrupted copy or capture) has none, and OpenCV
/// would decode it without complaint, filling the missing part with grey.
std::string jpeg_problem(const std::vector<uchar>& b) {
  if (b.size() < 4 || b[0] != 0xFF || b[1] != 0xD8) return "not a JPEG (no SOI marker)";
  size_t i = 2;
  size_t sos = 0;
  while (i + 4 <= b.size()) {
    if (b[i] != 0xFF) return "corrupt JPEG header (expected a marker at byte " + std::to_string(i) + ")";
    const uchar m = b[i + 1];
    if (m == 0xFF) {  // fill byte
      ++i;
      continue;
    }
    if (m == 0xD8 || m == 0x01 || (m >= 0xD0 && m <= 0xD7)) {
      i += 2;
      continue;
    }
    const size_t len = (static_cast<size_t>(b[i + 2]) << 8) | b[i + 3];
    if (len < 2) return "corrupt JPEG header (bad segment length)";
    if (m == 0xDA) {
      sos = i;
      break;
    }
    i += 2 + len;
  }
  if (sos == 0) return "truncated JPEG (no image data)";
  for (size_t k = b.size() - 1; k > sos + 1; --k) {
    if (b[k] == 0xD9 && b[k - 1] == 0xFF) return {};
  }
  return "truncated JPEG (no EOI marker after the image data)";
}

std::string png_problem(const std::vector<uchar>& b) {
  static const uchar sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (b.size() < 8 + 12 || !std::equal(sig, sig + 8, b.begin())) return "not a PNG (bad signature)";
  const size_t from = b.size() > 64 ? b.size() - 64 : 8;
  const uchar iend[4] = {'I', 'E', 'N', 'D'};
  if (std::search(b.begin() + static_cast<std::ptrdiff_t>(from), b.end(), iend, iend + 4) == b.end()) {
    return "truncated PNG (no IEND chunk)";
  }
  return {};
}

/// Reads and decodes an 8-bit image (grey or BGR). The error is the reason, naming the file.
Result<cv::Mat> load_image(const fs::path& path) {
  const std::string file = path.string();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return make_error(file, "", "image file not found");
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(file, "", "cannot open image for reading");
  std::vector<uchar> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.empty()) return make_error(file, "", "empty image file");
  std::string problem;
  if (has_extension(path, {".jpg", ".jpeg"}) || (bytes.size() > 2 && bytes[0] == 0xFF && bytes[1] == 0xD8)) {
    problem = jpeg_problem(bytes);
  } else if (has_extension(path, {".png"})) {
    problem = png_problem(bytes);
  }
  if (!problem.empty()) return make_error(file, "", problem);
  cv::Mat img;
  try {
    img = cv::imdecode(bytes, cv::IMREAD_ANYCOLOR);
  } catch (const cv::Exception& e) {
    return make_error(file, "", std::string("cannot decode image: ") + e.err);
  }
  if (img.empty()) return make_error(file, "", "cannot decode image (corrupt or unsupported format)");
  if (img.depth() != CV_8U) return make_error(file, "", "expected an 8-bit image");
  return img;
}

/// grey (and colour when asked) from a decoded 8-bit image with 1, 3 or 4 channels.
Status to_frame_images(const cv::Mat& img, bool keep_colour, const std::string& name, Frame& frame) {
  switch (img.channels()) {
    case 1:
      frame.grey = img;
      break;
    case 3:
      cv::cvtColor(img, frame.grey, cv::COLOR_BGR2GRAY);
      if (keep_colour) frame.colour = img;
      break;
    case 4:
      cv::cvtColor(img, frame.grey, cv::COLOR_BGRA2GRAY);
      if (keep_colour) cv::cvtColor(img, frame.colour, cv::COLOR_BGRA2BGR);
      break;
    default:
      return make_error(name, "", "expected 1, 3 or 4 channels, got " + std::to_string(img.channels()));
  }
  return {};
}

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

/// Natural order: digit runs compare by value ("f2" < "f10"), the rest by character.
bool natural_less(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      std::string_view da(a.data() + i, i2 - i), db(b.data() + j, j2 - j);
      while (da.size() > 1 && da.front() == '0') da.remove_prefix(1);
      while (db.size() > 1 && db.front() == '0') db.remove_prefix(1);
      if (da.size() != db.size()) return da.size() < db.size();
      if (da != db) return da < db;
      if (i2 - i != j2 - j) return (i2 - i) < (j2 - j);
      i = i2, j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i, ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

// ------------------------------------------------------------------------------ input spec

struct Entry {
  double t = 0;
  fs::path path;     // absolute or relative to the working folder, as opened
  std::string name;  // as listed
};

/// What an input is, before anything is decoded.
struct InputSpec {
  SourceKind kind = SourceKind::kSequence;
  std::string input;
  fs::path list_file;          // list kinds except the image folder
  std::vector<Entry> entries;  // list kinds
  std::string video;           // video / stream: path or URL
  int camera_index = -1;
};

/// Parses "<t_seconds> <image path>" lines (frames.txt, rgb.txt).
Status parse_time_list(const fs::path& list, const fs::path& base, InputSpec& spec) {
  const std::string file = list.string();
  auto text = detail::read_text_file(list);
  if (!text) return text.error();
  const auto lines = detail::split_lines(*text);
  size_t prev_line = 0;
  for (size_t i = 0; i < lines.size(); ++i) {
    const auto line = detail::trim(lines[i]);
    if (line.empty() || line.front() == '#') continue;
    const std::string where = detail::line_ref(i + 1);
    const auto sp = line.find_first_of(" \t");
    if (sp == std::string_view::npos) return make_error(file, where, "expected '<t_seconds> <image path>'");
    const auto t = detail::parse_double(line.substr(0, sp));
    if (!t) {
      return make_error(file, where, "expected a timestamp in seconds, got '" + std::string(line.substr(0, sp)) + "'");
    }
    const std::string name(detail::trim(line.substr(sp)));
    if (!spec.entries.empty() && !(*t > spec.entries.back().t)) {
      return make_error(file, where, "timestamp " + detail::shortest(*t) + " is not after the previous one (" +
                                         detail::shortest(spec.entries.back().t) + " at line " +
                                         std::to_string(prev_line) + "); expected increasing times");
    }
    prev_line = i + 1;
    spec.entries.push_back({*t, base / name, name});
  }
  if (spec.entries.empty()) return make_error(file, "", "no frames listed, expected lines '<t_seconds> <image path>'");
  return {};
}

/// Parses EuRoC's "<t_ns>,<file>" data.csv; images in <cam>/data/.
Status parse_euroc_csv(const fs::path& csv, const fs::path& root, InputSpec& spec) {
  const std::string file = csv.string();
  auto text = detail::read_text_file(csv);
  if (!text) return text.error();
  const auto lines = detail::split_lines(*text);
  const fs::path cam = csv.parent_path();
  int64_t prev_ns = 0;
  size_t prev_line = 0;
  for (size_t i = 0; i < lines.size(); ++i) {
    const auto line = detail::trim(lines[i]);
    if (line.empty() || line.front() == '#') continue;
    const std::string where = detail::line_ref(i + 1);
    const auto comma = line.find(',');
    if (comma == std::string_view::npos) return make_error(file, where, "expected '<t_ns>,<file name>'");
    const auto ns = detail::parse_int(line.substr(0, comma));
    if (!ns) {
      return make_error(file, where, "expected a timestamp in integer nanoseconds, got '" +
                                         std::string(line.substr(0, comma)) + "'");
    }
    const std::string name(detail::trim(line.substr(comma + 1)));
    if (name.empty()) return make_error(file, where, "expected '<t_ns>,<file name>'");
    if (!spec.entries.empty() && !(*ns > prev_ns)) {
      return make_error(file, where, "timestamp " + std::to_string(*ns) + " is not after the previous one (line " +
                                         std::to_string(prev_line) + "); expected increasing times");
    }
    prev_ns = *ns;
    prev_line = i + 1;
    const fs::path p = cam / "data" / name;
    spec.entries.push_back({static_cast<double>(*ns) * 1e-9, p, p.lexically_relative(root).string()});
  }
  if (spec.entries.empty()) return make_error(file, "", "no frames listed, expected lines '<t_ns>,<file name>'");
  return {};
}

bool is_integer(const std::string& s) {
  return !s.empty() && s.size() < 6 && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
}

std::optional<fs::path> euroc_csv_in(const fs::path& dir) {
  std::error_code ec;
  for (const auto& rel : {"mav0/cam0/data.csv", "cam0/data.csv"}) {
    if (fs::is_regular_file(dir / rel, ec)) return dir / rel;
  }
  if (fs::is_regular_file(dir / "data.csv", ec) && fs::is_directory(dir / "data", ec)) return dir / "data.csv";
  return std::nullopt;
}

Result<InputSpec> detect(const std::string& input) {
  InputSpec spec;
  spec.input = input;
  if (input.empty()) return make_error("", "input", "empty; expected a folder, video file, camera index or URL");
  if (is_integer(input)) {
    spec.kind = SourceKind::kCamera;
    spec.camera_index = std::stoi(input);
    return spec;
  }
  if (input.find("://") != std::string::npos) {
    spec.kind = SourceKind::kStream;
    spec.video = input;
    return spec;
  }
  const fs::path path(input);
  std::error_code ec;
  if (!fs::exists(path, ec)) return make_error(input, "", "no such file or folder");
  if (fs::is_regular_file(path, ec)) {
    const auto fname = path.filename().string();
    const fs::path dir = path.parent_path().empty() ? fs::path(".") : path.parent_path();
    if (fname == "frames.txt" || fname == "rgb.txt") {
      spec.kind = fname == "frames.txt" ? SourceKind::kSequence : SourceKind::kTum;
      spec.list_file = path;
      if (auto s = parse_time_list(path, dir, spec); !s) return s.error();
      return spec;
    }
    if (fname == "data.csv") {
      spec.kind = SourceKind::kEuroc;
      spec.list_file = path;
      if (auto s = parse_euroc_csv(path, dir, spec); !s) return s.error();
      return spec;
    }
    if (is_image_file(path)) {
      return make_error(input, "", "a single image is not an input; expected a folder, video file, camera index or URL");
    }
    spec.kind = SourceKind::kVideo;  // any other file: let the FFmpeg backend try
    spec.video = input;
    return spec;
  }
  if (!fs::is_directory(path, ec)) return make_error(input, "", "not a file or folder");
  if (fs::is_regular_file(path / "frames.txt", ec)) {
    spec.kind = SourceKind::kSequence;
    spec.list_file = path / "frames.txt";
    if (auto s = parse_time_list(spec.list_file, path, spec); !s) return s.error();
    return spec;
  }
  if (auto csv = euroc_csv_in(path)) {
    spec.kind = SourceKind::kEuroc;
    spec.list_file = *csv;
    if (auto s = parse_euroc_csv(*csv, path, spec); !s) return s.error();
    return spec;
  }
  if (fs::is_regular_file(path / "rgb.txt", ec)) {
    spec.kind = SourceKind::kTum;
    spec.list_file = path / "rgb.txt";
    if (auto s = parse_time_list(spec.list_file, path, spec); !s) return s.error();
    return spec;
  }
  std::vector<std::string> videos, images;
  for (const auto& de : fs::directory_iterator(path, ec)) {
    if (!de.is_regular_file(ec)) continue;
    if (is_video_file(de.path())) videos.push_back(de.path().filename().string());
    if (is_image_file(de.path())) images.push_back(de.path().filename().string());
  }
  if (ec) return make_error(input, "", "cannot list folder: " + ec.message());
  if (videos.size() == 1 || (!videos.empty() && images.empty())) {
    if (videos.size() > 1) {
      return make_error(input, "", "folder holds " + std::to_string(videos.size()) +
                                       " videos and no frame list; give one video file");
    }
    spec.kind = SourceKind::kVideo;
    spec.video = (path / videos.front()).string();
    return spec;
  }
  if (images.empty()) {
    return make_error(input, "",
                      "no frames.txt, EuRoC data.csv, rgb.txt, video or images in this folder; expected one of them");
  }
  std::sort(images.begin(), images.end(), natural_less);
  spec.kind = SourceKind::kImageFolder;
  spec.list_file = path;
  for (size_t i = 0; i < images.size(); ++i) {
    spec.entries.push_back({static_cast<double>(i), path / images[i], images[i]});
  }
  return spec;
}

// ------------------------------------------------------------------------------ decoders

/// The concrete decoders, with the set-up steps open_input needs before decoding starts.
class DecoderSource : public FrameSource {
 public:
  /// Frame size as known before decoding (first image / container), nullopt when unknown.
  virtual std::optional<ImageSize> probe_size() = 0;
  /// Checks that the source can start (e.g. a rate for a plain folder); called once before use.
  virtual Status ready() { return {}; }
  void set_expected_size(ImageSize size, std::string origin) {
    options_.expected_size = size;
    size_origin_ = std::move(origin);
  }
  void set_rate_if_missing(double rate_hz) {
    if (options_.rate_hz <= 0) options_.rate_hz = rate_hz;
  }
  void set_on_skip(std::function<void(const SkippedFrame&)> f) { on_skip_ = std::move(f); }

 protected:
  explicit DecoderSource(SourceOptions options) : options_(std::move(options)) { on_skip_ = options_.on_skip; }

  /// Size check shared by the decoders; the error names the frame.
  Status check_size(const cv::Mat& grey, const std::string& name) {
    if (options_.expected_size &&
        (grey.cols != options_.expected_size->width || grey.rows != options_.expected_size->height)) {
      return make_error(name, "", "image is " + size_text(grey.cols, grey.rows) + ", expected " +
                                      size_text(options_.expected_size->width, options_.expected_size->height) +
                                      " (the size in " + (size_origin_.empty() ? "the calibration" : size_origin_) + ")");
    }
    return {};
  }

  SourceOptions options_;
  std::string size_origin_;
};

class ListSource final : public DecoderSource {
 public:
  ListSource(InputSpec spec, SourceOptions options) : DecoderSource(std::move(options)), spec_(std::move(spec)) {}

  std::optional<ImageSize> probe_size() override {
    if (spec_.entries.empty()) return std::nullopt;
    auto img = load_image(spec_.entries.front().path);
    if (!img) return std::nullopt;
    return ImageSize{img->cols, img->rows};
  }

  Status ready() override {
    if (spec_.kind == SourceKind::kImageFolder && !(options_.rate_hz > 0)) {
      return make_error(spec_.input, "", "a plain image folder has no timestamps; give the frame rate (--rate HZ, "
                                         "or rate_hz in the calibration)");
    }
    return {};
  }

  Result<std::optional<Frame>> next() override {
    if (error_) return *error_;
    while (cursor_ < spec_.entries.size()) {
      const Entry& e = spec_.entries[cursor_];
      const auto index = static_cast<int64_t>(cursor_++);
      auto img = load_image(e.path);
      Frame frame;
      Status st;
      if (img) st = to_frame_images(*img, options_.keep_colour, e.path.string(), frame);
      const std::string reason = !img ? img.error().message : (!st ? st.error().message : std::string());
      if (reason.empty() && first_size_ && (frame.grey.cols != first_size_->width || frame.grey.rows != first_size_->height) &&
          !options_.expected_size) {
        // Without a calibration a frame whose size changes mid-sequence is treated as corrupt.
        report_skip({index, e.name, make_error(e.path.string(), "", "image is " + size_text(frame.grey.cols, frame.grey.rows) +
                                                                         ", the first frame is " + size_text(first_size_->width, first_size_->height)).message});
        if (auto s = count_skip(); !s) return fail(s.error());
        continue;
      }
      if (!reason.empty()) {
        if (delivered_ == 0) return fail(Error{reason + " (the first frame must be readable)"});
        report_skip({index, e.name, reason});
        if (auto s = count_skip(); !s) return fail(s.error());
        continue;
      }
      if (auto s = check_size(frame.grey, e.path.string()); !s) {
        // The first frame tells whether the calibration fits the images; a later frame of another
        // size is a corrupt one.
        if (delivered_ == 0) return fail(s.error());
        report_skip({index, e.name, s.error().message});
        if (auto c = count_skip(); !c) return fail(c.error());
        continue;
      }
      consecutive_skips_ = 0;
      ++delivered_;
      if (!first_size_) first_size_ = ImageSize{frame.grey.cols, frame.grey.rows};
      frame.index = index;
      frame.t_s = spec_.kind == SourceKind::kImageFolder ? static_cast<double>(index) / options_.rate_hz : e.t;
      frame.name = e.name;
      return std::optional<Frame>(std::move(frame));
    }
    return std::optional<Frame>();
  }

  std::optional<size_t> size_hint() const override { return spec_.entries.size(); }
  std::string describe() const override {
    return std::string(to_string(spec_.kind)) + " " + spec_.input + " (" + std::to_string(spec_.entries.size()) + " frames)";
  }
  SourceKind kind() const override { return spec_.kind; }

 private:
  Status count_skip() {
    if (++consecutive_skips_ > options_.max_consecutive_skips) {
      return make_error(spec_.list_file.string(), "", std::to_string(consecutive_skips_) +
                                                          " unreadable frames in a row (last: " + skipped().back().name +
                                                          "); giving up");
    }
    return {};
  }
  Error fail(Error e) {
    error_ = e;
    return e;
  }

  InputSpec spec_;
  size_t cursor_ = 0;
  size_t delivered_ = 0;
  int consecutive_skips_ = 0;
  std::optional<ImageSize> first_size_;
  std::optional<Error> error_;
};

class VideoSource final : public DecoderSource {
 public:
  static Result<std::unique_ptr<VideoSource>> open(const InputSpec& spec, const SourceOptions& options) {
    std::unique_ptr<VideoSource> s(new VideoSource(spec, options));
    try {
      if (spec.kind == SourceKind::kCamera) {
#ifdef __linux__
        // V4L2 directly: USB video receivers and webcams are UVC devices; probing every backend
        // (CAP_ANY) also walks FireWire/USB buses through libdc1394 and prints GStreamer noise.
        s->cap_.open(spec.camera_index, cv::CAP_V4L2);
#else
        s->cap_.open(spec.camera_index, cv::CAP_ANY);
#endif
      } else if (spec.kind == SourceKind::kStream) {
        s->cap_.open(spec.video, cv::CAP_FFMPEG,
                     {cv::CAP_PROP_OPEN_TIMEOUT_MSEC, options.stream_open_timeout_ms, cv::CAP_PROP_READ_TIMEOUT_MSEC,
                      options.stream_read_timeout_ms});
      } else {
        s->cap_.open(spec.video, cv::CAP_FFMPEG);
      }
    } catch (const cv::Exception& e) {
      return make_error(s->label(), "", std::string("cannot open: ") + e.err);
    }
    if (!s->cap_.isOpened()) {
      if (spec.kind == SourceKind::kCamera) return make_error(s->label(), "", "cannot open the camera device");
      return make_error(s->label(), "", "cannot open as a video (OpenCV FFmpeg backend)");
    }
    s->fps_ = s->cap_.get(cv::CAP_PROP_FPS);
    if (spec.kind == SourceKind::kVideo) {
      const double n = s->cap_.get(cv::CAP_PROP_FRAME_COUNT);
      if (n > 0 && std::isfinite(n)) s->count_ = static_cast<size_t>(n);
    }
    s->opened_at_ = std::chrono::steady_clock::now();
    return s;
  }

  std::optional<ImageSize> probe_size() override {
    const int w = static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_WIDTH));
    const int h = static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_HEIGHT));
    if (w <= 0 || h <= 0) return std::nullopt;
    return ImageSize{w, h};
  }

  Result<std::optional<Frame>> next() override {
    if (error_) return *error_;
    if (ended_) return std::optional<Frame>();
    const bool live = spec_.kind != SourceKind::kVideo;
    while (true) {
      cv::Mat img;
      bool ok = false;
      try {
        ok = cap_.read(img);
      } catch (const cv::Exception& e) {
        return fail(make_error(label(), "frame " + std::to_string(index_), std::string("decode failed: ") + e.err));
      }
      if (!ok || img.empty()) {
        if (!live) {
          if (delivered_ == 0) return fail(make_error(label(), "", "no frame could be decoded"));
          ended_ = true;
          return std::optional<Frame>();
        }
        // Live input: a read can fail transiently (a dropped packet, a read timeout); it is retried,
        // and a run of more than max_consecutive_skips failures ends the stream. Failed reads are
        // not frames, so they are not reported as skipped.
        if (++consecutive_failures_ > options_.max_consecutive_skips) {
          if (delivered_ == 0) return fail(make_error(label(), "", "no frames received"));
          ended_ = true;
          return std::optional<Frame>();
        }
        continue;
      }
      consecutive_failures_ = 0;
      Frame frame;
      const std::string name = "frame " + std::to_string(index_);
      if (auto s = to_frame_images(img, options_.keep_colour, label(), frame); !s) return fail(s.error());
      if (auto s = check_size(frame.grey, label() + " " + name); !s) return fail(s.error());
      auto t = timestamp();
      if (!t) return fail(t.error());
      frame.index = index_++;
      frame.t_s = *t;
      frame.name = name;
      ++delivered_;
      return std::optional<Frame>(std::move(frame));
    }
  }

  std::optional<size_t> size_hint() const override { return count_; }
  std::string describe() const override {
    std::string s = std::string(to_string(spec_.kind)) + " " + label();
    if (count_) s += " (" + std::to_string(*count_) + " frames)";
    return s;
  }
  SourceKind kind() const override { return spec_.kind; }

 private:
  VideoSource(InputSpec spec, SourceOptions options) : DecoderSource(std::move(options)), spec_(std::move(spec)) {}

  std::string label() const {
    return spec_.kind == SourceKind::kCamera ? "camera " + std::to_string(spec_.camera_index) : spec_.video;
  }

  /// Files: the container's timestamp when it increases, else previous + 1/rate (FFmpeg reports 0
  /// for the last frames of some files). Live: seconds on a steady clock since the source opened.
  Result<double> timestamp() {
    double t = 0;
    if (spec_.kind == SourceKind::kVideo) {
      const double pos = cap_.get(cv::CAP_PROP_POS_MSEC) * 1e-3;
      const double rate = options_.rate_hz > 0 ? options_.rate_hz : fps_;
      const bool valid = std::isfinite(pos) && (delivered_ == 0 ? pos >= 0 : pos > last_t_);
      if (valid) {
        t = pos;
      } else if (rate > 0 && std::isfinite(rate)) {
        t = delivered_ == 0 ? 0.0 : last_t_ + 1.0 / rate;
      } else {
        return make_error(label(), "frame " + std::to_string(index_),
                          "the container gives no timestamp and no frame rate; give the rate (--rate HZ)");
      }
    } else {
      t = std::chrono::duration<double>(std::chrono::steady_clock::now() - opened_at_).count();
      if (delivered_ > 0 && t <= last_t_) t = last_t_ + 1e-6;
    }
    last_t_ = t;
    return t;
  }
  Error fail(Error e) {
    error_ = e;
    return e;
  }

  InputSpec spec_;
  cv::VideoCapture cap_;
  double fps_ = 0;
  std::optional<size_t> count_;
  std::chrono::steady_clock::time_point opened_at_;
  int64_t index_ = 0;
  size_t delivered_ = 0;
  int consecutive_failures_ = 0;
  double last_t_ = 0;
  bool ended_ = false;
  std::optional<Error> error_;
};

Result<std::unique_ptr<DecoderSource>> build(const InputSpec& spec, const SourceOptions& options) {
  if (spec.kind == SourceKind::kVideo || spec.kind == SourceKind::kCamera || spec.kind == SourceKind::kStream) {
    auto v = VideoSource::open(spec, options);
    if (!v) return v.error();
    return std::unique_ptr<DecoderSource>(std::move(*v));
  }
  return std::unique_ptr<DecoderSource>(new ListSource(spec, options));
}

std::unique_ptr<FrameSource> finish(std::unique_ptr<DecoderSource> src, const SourceOptions& options) {
  if (!options.prefetch) return src;
  const bool live = src->kind() == SourceKind::kCamera || src->kind() == SourceKind::kStream;
  src->set_on_skip(nullptr);  // the wrapper reports skips on the consumer's thread
  return std::make_unique<PrefetchingSource>(std::move(src), options.queue_capacity, live && options.live_drop_oldest,
                                             options.on_skip);
}

}  // namespace

// ------------------------------------------------------------------------------ public API

Result<std::unique_ptr<FrameSource>> open_source(const std::string& input, const SourceOptions& options) {
  if (auto s = options.validate(); !s) return s.error();
  auto spec = detect(input);
  if (!spec) return spec.error();
  auto src = build(*spec, options);
  if (!src) return src.error();
  if (auto s = (*src)->ready(); !s) return s.error();
  return finish(std::move(*src), options);
}

std::optional<fs::path> find_calibration(const std::string& input) {
  if (input.empty() || is_integer(input) || input.find("://") != std::string::npos) return std::nullopt;
  std::error_code ec;
  fs::path dir(input);
  if (!fs::is_directory(dir, ec)) dir = dir.parent_path();
  if (dir.empty()) dir = ".";
  for (const auto& rel : {"calib.yaml", "camera.cfg", "mav0/cam0/sensor.yaml", "cam0/sensor.yaml", "sensor.yaml"}) {
    if (fs::is_regular_file(dir / rel, ec)) return dir / rel;
  }
  return std::nullopt;
}

Result<OpenedInput> open_input(const std::string& input, const std::optional<fs::path>& calib_path,
                               SourceOptions options) {
  if (auto s = options.validate(); !s) return s.error();
  auto spec = detect(input);
  if (!spec) return spec.error();
  auto src = build(*spec, options);
  if (!src) return src.error();
  OpenedInput out;
  const std::optional<fs::path> cpath = calib_path ? calib_path : find_calibration(input);
  if (cpath) {
    auto calib = load_calibration(*cpath, (*src)->probe_size());
    if (!calib) return calib.error();
    (*src)->set_expected_size({calib->camera.width(), calib->camera.height()}, cpath->string());
    if (calib->rate_hz > 0 && spec->kind == SourceKind::kImageFolder) (*src)->set_rate_if_missing(calib->rate_hz);
    out.calibration = std::move(*calib);
  }
  if (auto s = (*src)->ready(); !s) return s.error();
  if (spec->kind != SourceKind::kCamera && spec->kind != SourceKind::kStream) out.groundtruth = find_groundtruth(input);
  out.source = finish(std::move(*src), options);
  return out;
}

// ------------------------------------------------------------------------------ prefetching

struct PrefetchingSource::State {
  struct Item {
    enum class Kind { kFrame, kSkip, kEnd, kError } kind = Kind::kEnd;
    Frame frame;
    SkippedFrame skip;
    Error error;
  };

  std::unique_ptr<FrameSource> inner;  // used by the worker thread only once it runs
  size_t capacity = 1;
  bool drop_oldest = false;

  // Shared between the worker (producer) and the consumer; guarded by m.
  std::mutex m;
  std::condition_variable_any not_full;   // worker waits: frames_queued < capacity
  std::condition_variable_any not_empty;  // consumer waits: queue not empty
  std::deque<Item> queue;
  size_t frames_queued = 0;
  size_t dropped = 0;
  bool interrupted = false;  // interrupt(): the consumer gets the end of the stream

  // Consumer-thread only.
  bool ended = false;
  std::optional<Error> error;

  std::jthread worker;  // last: destroyed (stopped and joined) before the members above

  void run(std::stop_token st) {
    size_t skips_seen = 0;
    while (!st.stop_requested()) {
      Item item;
      std::vector<SkippedFrame> skips;
      try {
        auto r = inner->next();
        const auto& all = inner->skipped();
        for (; skips_seen < all.size(); ++skips_seen) skips.push_back(all[skips_seen]);
        if (!r.ok()) {
          item.kind = Item::Kind::kError;
          item.error = r.error();
        } else if (!r->has_value()) {
          item.kind = Item::Kind::kEnd;
        } else {
          item.kind = Item::Kind::kFrame;
          item.frame = std::move(**r);
        }
      } catch (const std::exception& e) {
        item.kind = Item::Kind::kError;
        item.error = make_error("", "", std::string("frame decoding failed: ") + e.what());
      }
      std::unique_lock lk(m);
      for (auto& s : skips) {
        Item si;
        si.kind = Item::Kind::kSkip;
        si.skip = std::move(s);
        queue.push_back(std::move(si));
      }
      const bool last = item.kind != Item::Kind::kFrame;
      if (!last) {
        if (frames_queued >= capacity && drop_oldest) {
          const auto it = std::find_if(queue.begin(), queue.end(),
                                       [](const Item& i) { return i.kind == Item::Kind::kFrame; });
          queue.erase(it);
          --frames_queued;
          ++dropped;
        }
        not_full.wait(lk, st, [&] { return frames_queued < capacity; });
        if (st.stop_requested()) return;
        ++frames_queued;
      }
      queue.push_back(std::move(item));
      lk.unlock();
      not_empty.notify_one();
      if (last) return;
    }
  }
};

PrefetchingSource::PrefetchingSource(std::unique_ptr<FrameSource> inner, size_t capacity, bool drop_oldest,
                                     std::function<void(const SkippedFrame&)> on_skip)
    : size_hint_(inner->size_hint()), describe_(inner->describe()), kind_(inner->kind()), state_(new State) {
  AEROPTAM_CHECK(capacity >= 1, "PrefetchingSource capacity must be >= 1");
  on_skip_ = std::move(on_skip);
  state_->inner = std::move(inner);
  state_->capacity = capacity;
  state_->drop_oldest = drop_oldest;
  State* s = state_.get();
  s->worker = std::jthread([s](std::stop_token st) { s->run(std::move(st)); });
}

PrefetchingSource::~PrefetchingSource() {
  state_->worker.request_stop();
  if (state_->worker.joinable()) state_->worker.join();
}

size_t PrefetchingSource::dropped() const {
  std::lock_guard lk(state_->m);
  return state_->dropped;
}

void PrefetchingSource::interrupt() {
  {
    std::lock_guard lk(state_->m);
    state_->interrupted = true;
  }
  state_->not_empty.notify_all();
}

Result<std::optional<Frame>> PrefetchingSource::next() {
  State& s = *state_;
  if (s.error) return *s.error;
  if (s.ended) return std::optional<Frame>();
  std::unique_lock lk(s.m);
  while (true) {
    s.not_empty.wait(lk, [&] { return !s.queue.empty() || s.interrupted; });
    if (s.interrupted) {
      s.ended = true;
      return std::optional<Frame>();
    }
    State::Item item = std::move(s.queue.front());
    s.queue.pop_front();
    switch (item.kind) {
      case State::Item::Kind::kSkip:
        lk.unlock();
        report_skip(std::move(item.skip));
        lk.lock();
        continue;
      case State::Item::Kind::kFrame:
        --s.frames_queued;
        lk.unlock();
        s.not_full.notify_one();
        return std::optional<Frame>(std::move(item.frame));
      case State::Item::Kind::kEnd:
        s.ended = true;
        return std::optional<Frame>();
      case State::Item::Kind::kError:
        s.error = item.error;
        return item.error;
    }
  }
}

}  // namespace aeroptam::io
