#include "aeroptam/io/frame_source.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <future>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "aeroptam/testing/data.hpp"

namespace aeroptam::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr int kW = 64;
constexpr int kH = 48;

/// A frame whose content identifies it: constant grey level 10 + 5 * id plus a small gradient.
cv::Mat pattern(int id, int w = kW, int h = kH) {
  cv::Mat m(h, w, CV_8UC1);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) m.at<uchar>(r, c) = static_cast<uchar>(10 + 5 * id + (c % 4));
  return m;
}
/// Inverts pattern() from the mean (robust to JPEG's small errors).
int id_of(const cv::Mat& grey) { return static_cast<int>(std::lround((cv::mean(grey)[0] - 11.5) / 5.0)); }

void write_image(const fs::path& p, const cv::Mat& m) {
  fs::create_directories(p.parent_path());
  ASSERT_TRUE(cv::imwrite(p.string(), m)) << p;
}

void write_text(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

/// Sequence folder with n PNG frames at t = 100 + 0.1 i.
fs::path make_sequence(const fs::path& dir, int n, const std::string& ext = ".png") {
  std::string list = "# timestamp_seconds image_path\n\n";
  for (int i = 0; i < n; ++i) {
    char name[64];
    std::snprintf(name, sizeof(name), "images/f%03d%s", i, ext.c_str());
    write_image(dir / name, pattern(i));
    char line[128];
    std::snprintf(line, sizeof(line), "%.6f %s\n", 100.0 + 0.1 * i, name);
    list += line;
  }
  write_text(dir / "frames.txt", list);
  return dir;
}

std::string calib_yaml(int w, int h, double rate = 0) {
  return "camera_model: pinhole\nwidth: " + std::to_string(w) + "\nheight: " + std::to_string(h) +
         "\nfx: 50\nfy: 50\ncx: 32\ncy: 24\ndistortion_model: none\nrate_hz: " + std::to_string(rate) + "\n";
}

struct ReadAll {
  std::vector<Frame> frames;
  std::optional<Error> error;
};
ReadAll read_all(FrameSource& src) {
  ReadAll out;
  for (int guard = 0; guard < 100000; ++guard) {
    auto r = src.next();
    if (!r.ok()) {
      out.error = r.error();
      return out;
    }
    if (!r->has_value()) return out;
    out.frames.push_back(std::move(**r));
  }
  ADD_FAILURE() << "source never ended";
  return out;
}

std::unique_ptr<FrameSource> open_ok(const std::string& input, const SourceOptions& o = {}) {
  auto s = open_source(input, o);
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  if (!s.ok()) return nullptr;
  return std::move(*s);
}

// ------------------------------------------------------------------------------- detection

TEST(FrameSource, SequenceFolderWithAndWithoutPrefetchIsIdentical) {
  const auto dir = make_sequence(testing::temp_dir(), 12);
  for (bool prefetch : {false, true}) {
    SourceOptions o;
    o.prefetch = prefetch;
    o.queue_capacity = 2;
    auto src = open_ok(dir.string(), o);
    ASSERT_TRUE(src);
    EXPECT_EQ(src->kind(), SourceKind::kSequence);
    EXPECT_EQ(src->size_hint(), std::optional<size_t>(12));
    EXPECT_THAT(src->describe(), HasSubstr("sequence"));
    const auto all = read_all(*src);
    ASSERT_FALSE(all.error) << all.error->message;
    ASSERT_EQ(all.frames.size(), 12u);
    for (int i = 0; i < 12; ++i) {
      const Frame& f = all.frames[static_cast<size_t>(i)];
      EXPECT_EQ(f.index, i);
      EXPECT_DOUBLE_EQ(f.t_s, 100.0 + 0.1 * i);
      EXPECT_EQ(f.grey.type(), CV_8UC1);
      EXPECT_EQ(f.grey.cols, kW);
      EXPECT_EQ(id_of(f.grey), i);
      EXPECT_TRUE(f.colour.empty());
      char name[32];
      std::snprintf(name, sizeof(name), "images/f%03d.png", i);
      EXPECT_EQ(f.name, name);
    }
    // End of stream is sticky.
    auto again = src->next();
    ASSERT_TRUE(again.ok());
    EXPECT_FALSE(again->has_value());
    EXPECT_TRUE(src->skipped().empty());
  }
}

TEST(FrameSource, ListFileGivenDirectly) {
  const auto dir = make_sequence(testing::temp_dir(), 3);
  auto src = open_ok((dir / "frames.txt").string());
  ASSERT_TRUE(src);
  EXPECT_EQ(read_all(*src).frames.size(), 3u);
}

TEST(FrameSource, ColourKeptWhenAskedAndGreyIsTheSame) {
  const auto dir = testing::temp_dir();
  cv::Mat bgr(kH, kW, CV_8UC3, cv::Scalar(30, 120, 200));
  write_image(dir / "images/a.png", bgr);
  write_text(dir / "frames.txt", "1.0 images/a.png\n");
  SourceOptions o;
  o.keep_colour = true;
  auto with = read_all(*open_ok(dir.string(), o));
  auto without = read_all(*open_ok(dir.string()));
  ASSERT_EQ(with.frames.size(), 1u);
  ASSERT_EQ(without.frames.size(), 1u);
  EXPECT_EQ(with.frames[0].colour.type(), CV_8UC3);
  EXPECT_EQ(cv::norm(with.frames[0].colour, bgr, cv::NORM_INF), 0);
  EXPECT_TRUE(without.frames[0].colour.empty());
  EXPECT_EQ(cv::norm(with.frames[0].grey, without.frames[0].grey, cv::NORM_INF), 0);
  // BGR2GRAY of (30, 120, 200): 0.114*30 + 0.587*120 + 0.299*200 = 133.6
  EXPECT_NEAR(with.frames[0].grey.at<uchar>(0, 0), 134, 1);
}

TEST(FrameSource, EurocAslLayouts) {
  const auto root = testing::temp_dir();
  for (const std::string& layout : {std::string("mav0/cam0"), std::string("cam0"), std::string(".")}) {
    const fs::path dir = root / (layout == "." ? "flat" : layout == "cam0" ? "short" : "full");
    const fs::path cam = layout == "." ? dir : dir / layout;
    std::string csv = "#timestamp [ns],filename\n";
    for (int i = 0; i < 4; ++i) {
      const std::string ns = std::to_string(1400000273262142976LL + 50000000LL * i);
      write_image(cam / "data" / (ns + ".png"), pattern(i));
      csv += ns + "," + ns + ".png\n";
    }
    write_text(cam / "data.csv", csv);
    write_text(cam / "sensor.yaml", "rate_hz: 20\nresolution: [64, 48]\nintrinsics: [50, 50, 32, 24]\n");
    auto src = open_ok(dir.string());
    ASSERT_TRUE(src) << layout;
    EXPECT_EQ(src->kind(), SourceKind::kEuroc);
    const auto all = read_all(*src);
    ASSERT_EQ(all.frames.size(), 4u) << layout;
    EXPECT_NEAR(all.frames[0].t_s, 1400000273.262142976, 1e-6);
    EXPECT_NEAR(all.frames[3].t_s - all.frames[0].t_s, 0.15, 1e-6);
    EXPECT_EQ(id_of(all.frames[2].grey), 2);
    EXPECT_EQ(find_calibration(dir.string()), std::optional<fs::path>(cam / "sensor.yaml"));
    auto opened = open_input(dir.string(), std::nullopt);
    ASSERT_TRUE(opened.ok()) << opened.error().message;
    ASSERT_TRUE(opened->calibration);
    EXPECT_EQ(opened->calibration->format, "euroc-yaml");
  }
}

TEST(FrameSource, TumRgbTxt) {
  const auto dir = testing::temp_dir();
  std::string list = "# color images\n# file: 'x.bag'\n# timestamp filename\n";
  for (int i = 0; i < 3; ++i) {
    const std::string t = std::to_string(1300000102.175304 + 0.033 * i);
    write_image(dir / "rgb" / (t + ".png"), pattern(i));
    list += t + " rgb/" + t + ".png\n";
  }
  write_text(dir / "rgb.txt", list);
  write_text(dir / "groundtruth.txt", "1300000102.1 0 0 0 0 0 0 1\n");
  auto src = open_ok(dir.string());
  ASSERT_TRUE(src);
  EXPECT_EQ(src->kind(), SourceKind::kTum);
  const auto all = read_all(*src);
  ASSERT_EQ(all.frames.size(), 3u);
  EXPECT_NEAR(all.frames[2].t_s, 1300000102.175304 + 0.066, 1e-6);
  auto opened = open_input(dir.string(), std::nullopt);
  ASSERT_TRUE(opened.ok());
  ASSERT_TRUE(opened->groundtruth);
  EXPECT_EQ(opened->groundtruth->format, GroundTruthFile::Format::kTum);
}

TEST(FrameSource, PlainFolderNaturalOrderNeedsRate) {
  const auto dir = testing::temp_dir();
  for (int i : {10, 2, 1, 0}) write_image(dir / ("img" + std::to_string(i) + ".png"), pattern(i));
  write_text(dir / "notes.txt", "not an image");
  auto no_rate = open_source(dir.string());
  ASSERT_FALSE(no_rate.ok());
  EXPECT_THAT(no_rate.error().message, HasSubstr(dir.string()));
  EXPECT_THAT(no_rate.error().message, HasSubstr("frame rate"));

  SourceOptions o;
  o.rate_hz = 4;
  auto src = open_ok(dir.string(), o);
  ASSERT_TRUE(src);
  EXPECT_EQ(src->kind(), SourceKind::kImageFolder);
  const auto all = read_all(*src);
  ASSERT_EQ(all.frames.size(), 4u);
  const int expect[] = {0, 1, 2, 10};
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(id_of(all.frames[i].grey), expect[i]);
    EXPECT_DOUBLE_EQ(all.frames[i].t_s, static_cast<double>(i) / 4.0);
  }
  // The rate can come from the calibration instead.
  write_text(dir / "calib.yaml", calib_yaml(kW, kH, 8));
  auto opened = open_input(dir.string(), std::nullopt);
  ASSERT_TRUE(opened.ok()) << opened.error().message;
  const auto again = read_all(*opened->source);
  ASSERT_EQ(again.frames.size(), 4u);
  EXPECT_DOUBLE_EQ(again.frames[3].t_s, 3.0 / 8.0);
}

/// Writes an MJPG AVI of n frames at `fps`; false when this OpenCV cannot write one.
bool write_video(const fs::path& p, int n, double fps) {
  cv::VideoWriter w(p.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, cv::Size(kW, kH),
                    true);
  if (!w.isOpened()) return false;
  for (int i = 0; i < n; ++i) {
    cv::Mat bgr;
    cv::cvtColor(pattern(i), bgr, cv::COLOR_GRAY2BGR);
    w.write(bgr);
  }
  return true;
}

TEST(FrameSource, VideoFileAndFolderHoldingOnlyAVideo) {
  const auto dir = testing::temp_dir();
  if (!write_video(dir / "clip.avi", 6, 10.0)) GTEST_SKIP() << "this OpenCV cannot write MJPG AVI";
  write_text(dir / "calib.yaml", calib_yaml(kW, kH, 10));
  for (const std::string& input : {(dir / "clip.avi").string(), dir.string()}) {
    for (bool prefetch : {false, true}) {
      SourceOptions o;
      o.prefetch = prefetch;
      auto src = open_ok(input, o);
      ASSERT_TRUE(src);
      EXPECT_EQ(src->kind(), SourceKind::kVideo);
      EXPECT_EQ(src->size_hint(), std::optional<size_t>(6));
      const auto all = read_all(*src);
      ASSERT_FALSE(all.error) << all.error->message;
      ASSERT_EQ(all.frames.size(), 6u);
      for (int i = 0; i < 6; ++i) {
        const Frame& f = all.frames[static_cast<size_t>(i)];
        EXPECT_EQ(f.index, i);
        EXPECT_NEAR(f.t_s, 0.1 * i, 1e-6);
        EXPECT_EQ(f.grey.type(), CV_8UC1);
        EXPECT_NEAR(cv::mean(f.grey)[0], cv::mean(pattern(i))[0], 3.0);  // MJPG is lossy
      }
    }
  }
  EXPECT_EQ(find_calibration((dir / "clip.avi").string()), std::optional<fs::path>(dir / "calib.yaml"));
}

TEST(FrameSource, StreamUrlUsesSteadyClock) {
  const auto dir = testing::temp_dir();
  if (!write_video(dir / "clip.avi", 4, 10.0)) GTEST_SKIP() << "this OpenCV cannot write MJPG AVI";
  auto src = open_ok("file://" + (dir / "clip.avi").string());
  ASSERT_TRUE(src);
  EXPECT_EQ(src->kind(), SourceKind::kStream);
  EXPECT_FALSE(src->size_hint().has_value());
  const auto all = read_all(*src);
  ASSERT_FALSE(all.error) << all.error->message;
  ASSERT_EQ(all.frames.size(), 4u);
  for (size_t i = 1; i < all.frames.size(); ++i) EXPECT_GT(all.frames[i].t_s, all.frames[i - 1].t_s);
  EXPECT_EQ(id_of(all.frames[3].grey), 3);
  EXPECT_TRUE(src->skipped().empty());  // the end of the stream is not a run of skipped frames
  EXPECT_FALSE(find_calibration("file:///x/clip.avi").has_value());
}

TEST(FrameSource, MissingCameraIsAClearError) {
  auto s = open_source("57");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().message, "camera 57: cannot open the camera device");
}

// ------------------------------------------------------------------------------- bad input

TEST(FrameSource, MissingEmptyAndUnknownInputs) {
  const auto dir = testing::temp_dir();
  auto missing = open_source((dir / "nope").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().message, (dir / "nope").string() + ": no such file or folder");

  write_text(dir / "empty/frames.txt", "# only a comment\n\n");
  auto empty = open_source((dir / "empty").string());
  ASSERT_FALSE(empty.ok());
  EXPECT_THAT(empty.error().message, HasSubstr((dir / "empty/frames.txt").string() + ": no frames listed"));

  fs::create_directories(dir / "nothing");
  write_text(dir / "nothing/readme.md", "hi");
  auto nothing = open_source((dir / "nothing").string());
  ASSERT_FALSE(nothing.ok());
  EXPECT_THAT(nothing.error().message, HasSubstr("no frames.txt"));

  write_text(dir / "not_a_video.bin", "garbage garbage garbage");
  auto garbage = open_source((dir / "not_a_video.bin").string());
  ASSERT_FALSE(garbage.ok());
  EXPECT_THAT(garbage.error().message, HasSubstr("not_a_video.bin: cannot open as a video"));

  SourceOptions bad;
  bad.queue_capacity = 0;
  auto invalid = open_source(dir.string(), bad);
  ASSERT_FALSE(invalid.ok());
  EXPECT_THAT(invalid.error().message, HasSubstr("queue_capacity"));
}

TEST(FrameSource, BadListLinesNameFileAndLine) {
  const auto dir = testing::temp_dir();
  write_image(dir / "images/a.png", pattern(0));
  write_image(dir / "images/b.png", pattern(1));
  struct Case {
    std::string list, expect;
  };
  const std::vector<Case> cases = {
      {"# c\n1.0 images/a.png\n1.0 images/b.png\n", "frames.txt:3: timestamp 1 is not after the previous one (1 at line 2)"},
      {"2.0 images/a.png\n1.5 images/b.png\n", "frames.txt:2: timestamp 1.5 is not after the previous one"},
      {"abc images/a.png\n", "frames.txt:1: expected a timestamp in seconds, got 'abc'"},
      {"nan images/a.png\n", "frames.txt:1: expected a timestamp in seconds, got 'nan'"},
      {"1.0\n", "frames.txt:1: expected '<t_seconds> <image path>'"},
  };
  for (const auto& c : cases) {
    write_text(dir / "frames.txt", c.list);
    auto s = open_source(dir.string());
    ASSERT_FALSE(s.ok()) << c.list;
    EXPECT_THAT(s.error().message, HasSubstr((dir / c.expect).string())) << c.list;
  }
  write_text(dir / "data.csv", "#timestamp [ns],filename\n200,a.png\n100,b.png\n");
  fs::create_directories(dir / "data");
  auto euroc = open_source((dir / "data.csv").string());
  ASSERT_FALSE(euroc.ok());
  EXPECT_THAT(euroc.error().message, HasSubstr("data.csv:3: timestamp 100 is not after the previous one (line 2)"));
}

/// Writes the first half of `src`'s bytes to `dst` (a truncated transfer).
void truncate_copy(const fs::path& src, const fs::path& dst) {
  std::ifstream in(src, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream out(dst, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
}

TEST(FrameSource, CorruptFramesMidSequenceAreReportedAndSkipped) {
  const auto dir = make_sequence(testing::temp_dir(), 8, ".jpg");
  // Frame 3: truncated JPEG (OpenCV alone would decode it with grey fill). Frame 5: not an image.
  // Frame 6: missing file.
  truncate_copy(dir / "images/f003.jpg", dir / "images/cut.jpg");
  fs::rename(dir / "images/cut.jpg", dir / "images/f003.jpg");
  write_text(dir / "images/f005.jpg", "this is not a jpeg");
  fs::remove(dir / "images/f006.jpg");
  {
    cv::Mat decoded = cv::imread((dir / "images/f003.jpg").string());
    EXPECT_FALSE(decoded.empty()) << "premise: OpenCV decodes a truncated JPEG without an error";
  }
  for (bool prefetch : {false, true}) {
    SourceOptions o;
    o.prefetch = prefetch;
    std::vector<SkippedFrame> seen;
    const auto consumer = std::this_thread::get_id();
    bool callback_on_consumer = true;
    o.on_skip = [&](const SkippedFrame& s) {
      seen.push_back(s);
      callback_on_consumer = callback_on_consumer && std::this_thread::get_id() == consumer;
    };
    auto src = open_ok(dir.string(), o);
    ASSERT_TRUE(src);
    const auto all = read_all(*src);
    ASSERT_FALSE(all.error) << all.error->message;
    std::vector<int64_t> indices;
    for (const auto& f : all.frames) {
      indices.push_back(f.index);
      EXPECT_EQ(id_of(f.grey), f.index);
    }
    EXPECT_EQ(indices, (std::vector<int64_t>{0, 1, 2, 4, 7}));
    ASSERT_EQ(src->skipped().size(), 3u);
    EXPECT_EQ(src->skipped()[0].index, 3);
    EXPECT_EQ(src->skipped()[0].name, "images/f003.jpg");
    EXPECT_THAT(src->skipped()[0].reason, HasSubstr((dir / "images/f003.jpg").string() + ": truncated JPEG"));
    EXPECT_THAT(src->skipped()[1].reason, HasSubstr("f005.jpg: not a JPEG"));
    EXPECT_THAT(src->skipped()[2].reason, HasSubstr("f006.jpg: image file not found"));
    ASSERT_EQ(seen.size(), 3u);
    EXPECT_EQ(seen[1].index, 5);
    EXPECT_TRUE(callback_on_consumer);
  }
}

TEST(FrameSource, UnreadableFirstFrameIsFatal) {
  const auto dir = make_sequence(testing::temp_dir(), 3);
  write_text(dir / "images/f000.png", "garbage");
  for (bool prefetch : {false, true}) {
    SourceOptions o;
    o.prefetch = prefetch;
    auto src = open_ok(dir.string(), o);
    ASSERT_TRUE(src);
    const auto all = read_all(*src);
    ASSERT_TRUE(all.error);
    EXPECT_TRUE(all.frames.empty());
    EXPECT_THAT(all.error->message, HasSubstr((dir / "images/f000.png").string() + ": not a PNG"));
    EXPECT_THAT(all.error->message, HasSubstr("first frame"));
    auto again = src->next();  // the error is sticky
    ASSERT_FALSE(again.ok());
    EXPECT_EQ(again.error().message, all.error->message);
  }
}

TEST(FrameSource, TooManyUnreadableFramesInARowIsFatal) {
  const auto dir = make_sequence(testing::temp_dir(), 6);
  for (int i = 1; i < 5; ++i) write_text(dir / ("images/f00" + std::to_string(i) + ".png"), "x");
  SourceOptions o;
  o.max_consecutive_skips = 2;
  auto src = open_ok(dir.string(), o);
  ASSERT_TRUE(src);
  const auto all = read_all(*src);
  ASSERT_TRUE(all.error);
  EXPECT_EQ(all.frames.size(), 1u);
  EXPECT_THAT(all.error->message, HasSubstr("frames.txt: 3 unreadable frames in a row"));
}

TEST(FrameSource, SizeChecks) {
  const auto dir = make_sequence(testing::temp_dir(), 4);
  // Against the calibration: fatal, naming the image and the calibration file.
  write_text(dir / "calib.yaml", calib_yaml(80, 60));
  auto opened = open_input(dir.string(), std::nullopt);
  ASSERT_TRUE(opened.ok()) << opened.error().message;
  const auto all = read_all(*opened->source);
  ASSERT_TRUE(all.error);
  EXPECT_TRUE(all.frames.empty());
  EXPECT_EQ(all.error->message, (dir / "images/f000.png").string() + ": image is 64x48, expected 80x60 (the size in " +
                                    (dir / "calib.yaml").string() + ")");
  // When the first frame fits the calibration, a later frame of another size is skipped as corrupt.
  write_text(dir / "calib.yaml", calib_yaml(kW, kH));
  write_image(dir / "images/f002.png", pattern(2, 32, 24));
  auto fits = open_input(dir.string(), std::nullopt);
  ASSERT_TRUE(fits.ok()) << fits.error().message;
  const auto kept = read_all(*fits->source);
  ASSERT_FALSE(kept.error) << kept.error->message;
  EXPECT_EQ(kept.frames.size(), 3u);
  ASSERT_EQ(fits->source->skipped().size(), 1u);
  EXPECT_THAT(fits->source->skipped()[0].reason, HasSubstr("image is 32x24, expected 64x48"));
  // Without a calibration, a frame whose size changes mid-sequence is skipped.
  fs::remove(dir / "calib.yaml");
  write_image(dir / "images/f002.png", pattern(2, 32, 24));
  auto src = open_ok(dir.string());
  ASSERT_TRUE(src);
  const auto rest = read_all(*src);
  ASSERT_FALSE(rest.error);
  EXPECT_EQ(rest.frames.size(), 3u);
  ASSERT_EQ(src->skipped().size(), 1u);
  EXPECT_THAT(src->skipped()[0].reason, HasSubstr("image is 32x24, the first frame is 64x48"));
}

TEST(FrameSource, OpenInputTakesImageSizeForPtamCfgFromFirstFrame) {
  const auto dir = make_sequence(testing::temp_dir(), 2);
  write_text(dir / "camera.cfg", "Camera.Parameters=[ 0.8 1.0 0.5 0.5 0.9 ]\n");
  auto opened = open_input(dir.string(), std::nullopt);
  ASSERT_TRUE(opened.ok()) << opened.error().message;
  ASSERT_TRUE(opened->calibration);
  EXPECT_EQ(opened->calibration->format, "ptam-cfg");
  EXPECT_EQ(opened->calibration->camera.width(), kW);
  EXPECT_DOUBLE_EQ(opened->calibration->camera.fx(), 0.8 * kW);
  EXPECT_DOUBLE_EQ(opened->calibration->camera.cx(), 0.5 * kW - 0.5);
  EXPECT_EQ(read_all(*opened->source).frames.size(), 2u);
  EXPECT_FALSE(opened->groundtruth.has_value());
  // An explicit calibration that does not load is an error naming it.
  write_text(dir / "broken.yaml", "fx: 1\n");
  auto broken = open_input(dir.string(), dir / "broken.yaml");
  ASSERT_FALSE(broken.ok());
  EXPECT_THAT(broken.error().message, HasSubstr("broken.yaml"));
}

// ------------------------------------------------------------------------------- prefetching

/// Produces n frames (ids 0..n-1), then the end; signals when it returned the end.
class CountingSource final : public FrameSource {
 public:
  explicit CountingSource(int n, int fail_at = -1) : n_(n), fail_at_(fail_at) {}
  Result<std::optional<Frame>> next() override {
    if (i_ == fail_at_) return make_error("counting", "", "boom");
    if (i_ >= n_) {
      if (!signalled_) {
        signalled_ = true;
        end_.set_value();
      }
      return std::optional<Frame>();
    }
    Frame f;
    f.index = i_;
    f.t_s = i_;
    f.grey = pattern(i_ % 40);
    ++i_;
    return std::optional<Frame>(std::move(f));
  }
  std::optional<size_t> size_hint() const override { return static_cast<size_t>(n_); }
  std::string describe() const override { return "counting"; }
  SourceKind kind() const override { return SourceKind::kCamera; }
  std::future<void> end_future() { return end_.get_future(); }

 private:
  int n_;
  int fail_at_;
  int i_ = 0;
  bool signalled_ = false;
  std::promise<void> end_;
};

TEST(PrefetchingSource, KeepsOrderForEveryCapacity) {
  for (size_t cap : {1u, 2u, 7u, 64u}) {
    PrefetchingSource src(std::make_unique<CountingSource>(100), cap, false, nullptr);
    EXPECT_EQ(src.size_hint(), std::optional<size_t>(100));
    EXPECT_EQ(src.describe(), "counting");
    const auto all = read_all(src);
    ASSERT_FALSE(all.error);
    ASSERT_EQ(all.frames.size(), 100u);
    for (int i = 0; i < 100; ++i) EXPECT_EQ(all.frames[static_cast<size_t>(i)].index, i);
    for (int k = 0; k < 3; ++k) {
      auto r = src.next();
      ASSERT_TRUE(r.ok());
      EXPECT_FALSE(r->has_value());
    }
    EXPECT_EQ(src.dropped(), 0u);
  }
}

TEST(PrefetchingSource, ErrorArrivesAfterTheFramesBeforeIt) {
  PrefetchingSource src(std::make_unique<CountingSource>(10, 4), 3, false, nullptr);
  const auto all = read_all(src);
  ASSERT_TRUE(all.error);
  EXPECT_EQ(all.error->message, "counting: boom");
  EXPECT_EQ(all.frames.size(), 4u);
  auto again = src.next();
  ASSERT_FALSE(again.ok());
}

TEST(PrefetchingSource, DropOldestKeepsTheNewestFrames) {
  auto inner = std::make_unique<CountingSource>(10);
  auto ended = inner->end_future();
  PrefetchingSource src(std::move(inner), 3, true, nullptr);
  ended.wait();  // the decoder has queued every frame it will queue
  const auto all = read_all(src);
  ASSERT_EQ(all.frames.size(), 3u);
  EXPECT_EQ(all.frames[0].index, 7);
  EXPECT_EQ(all.frames[2].index, 9);
  EXPECT_EQ(src.dropped(), 7u);
}

TEST(PrefetchingSource, DestroyedMidStreamJoinsCleanly) {
  for (int k = 0; k < 20; ++k) {
    PrefetchingSource src(std::make_unique<CountingSource>(1000), 2, false, nullptr);
    auto r = src.next();
    ASSERT_TRUE(r.ok());
    ASSERT_TRUE(r->has_value());
  }  // destructor must stop the blocked decoder thread and join it
}

// A live camera that delivers `frames` frames, then stalls in next() until released.
class StallingSource final : public FrameSource {
 public:
  StallingSource(int frames, std::shared_future<void> release) : frames_(frames), release_(std::move(release)) {}
  Result<std::optional<Frame>> next() override {
    if (i_ == frames_) {
      release_.wait();
      return std::optional<Frame>();
    }
    Frame f;
    f.index = i_;
    f.t_s = i_;
    f.grey = cv::Mat(4, 4, CV_8UC1, cv::Scalar(i_));
    ++i_;
    return std::optional<Frame>(std::move(f));
  }
  std::optional<size_t> size_hint() const override { return std::nullopt; }
  std::string describe() const override { return "stalling"; }
  SourceKind kind() const override { return SourceKind::kCamera; }

 private:
  int frames_;
  std::shared_future<void> release_;
  int i_ = 0;
};

TEST(PrefetchingSource, InterruptEndsTheStreamOfAStalledCamera) {
  // Ctrl-C while the camera has stopped delivering: the consumer waiting in next() gets the end
  // of the stream (the run then writes its outputs) instead of waiting for a frame for good.
  std::promise<void> release;
  PrefetchingSource src(std::make_unique<StallingSource>(2, release.get_future().share()), 4, true, nullptr);
  for (int i = 0; i < 2; ++i) {
    auto r = src.next();
    ASSERT_TRUE(r.ok());
    ASSERT_TRUE(r->has_value());
    EXPECT_EQ((*r)->index, i);
  }
  std::jthread watcher([&src] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    src.interrupt();
  });
  auto r = src.next();  // the decoder is stalled: only interrupt() can end this wait
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->has_value());
  auto again = src.next();
  ASSERT_TRUE(again.ok());
  EXPECT_FALSE(again->has_value());
  watcher.join();
  release.set_value();  // the decoder's read returns, so the destructor can join it
}

}  // namespace
}  // namespace aeroptam::io
