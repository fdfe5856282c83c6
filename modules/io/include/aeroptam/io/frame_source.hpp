#pragma once
// Camera frames from every kind of input, behind one FrameSource interface.
//
// Responsible for: detecting what an input is, reading its frames in order with timestamps,
// converting them to 8-bit grey, checking them (size against the calibration, time order,
// unreadable or truncated files), decoding ahead on a background thread, and finding the
// calibration and ground truth that belong to an input.
// Not responsible for: undistortion (core::Undistorter), tracking, or any output.
//
// Inputs (open_source detects them in this order):
//   "N" (an integer)           live camera N (OpenCV videoio); timestamps from a steady clock.
//   "scheme://..."             a stream (rtsp://, udp://, http://, tcp://, file://: a drone's video
//                              link) through OpenCV's FFmpeg backend; steady-clock timestamps.
//   folder with frames.txt     sequence folder (../shared/data/README.md): "<t_seconds> <image>".
//   folder with mav0/cam0/data.csv, cam0/data.csv, or data.csv + data/
//                              EuRoC ASL: "<t_ns>,<file>" with the images in data/.
//   folder with rgb.txt        TUM RGB-D: "<t_seconds> <image>".
//   folder with one video file (e.g. a sequence folder holding only calib.yaml + video.mp4)
//                              that video.
//   folder of images           plain folder: image files in natural name order ("f2" < "f10"),
//                              t = i / rate_hz (the rate must be given: options or calibration).
//   a video file               .mp4 .avi .mkv .mov .webm .m4v .mpg .mpeg .ts .flv .wmv and any
//                              other file the FFmpeg backend opens; t = container timestamp
//                              (CAP_PROP_POS_MSEC), or previous + 1/fps where the container gives
//                              none (FFmpeg reports 0 for the last frames of some files).
//   frames.txt / rgb.txt / data.csv given directly   the same as their folder.
//
// Frame checks: a list with no frames, a missing folder, non-increasing timestamps (error names the
// list file and line), an image whose size differs from the calibration (error names the image)
// fail. A frame that cannot be read or decoded, or whose file is truncated (JPEG without an EOI
// marker after the scan, PNG without IEND; OpenCV would silently decode such a file with grey
// fill), is fatal when it is the first one; later it is reported as a SkippedFrame and skipped
// (and more than max_consecutive_skips in a row is fatal). Note: crazyflie_fpv_hallway_91 frame
// 30 is NOT corrupt at the file level (valid JPEG, one scan, EOI, libjpeg decodes it without a
// warning); its picture carries analog-link colour noise like frame 64. io delivers it; judging
// picture quality is for the tracker.
//
// Streams: FFmpeg's own options (e.g. low latency: OPENCV_FFMPEG_CAPTURE_OPTIONS=
// "rtsp_transport;udp|fflags;nobuffer") are set through that environment variable, not here.
//
// Threading: a FrameSource is used from one thread (the caller of next()). open_source wraps the
// decoder in a PrefetchingSource by default: a std::jthread decodes ahead into a bounded queue
// (condition variables, explicit end of stream, stop_token; joined in the destructor). The frame
// sequence is the same with and without prefetching. on_skip is always called on the caller's
// thread, from inside next().
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "aeroptam/core/result.hpp"
#include "aeroptam/io/calibration.hpp"
#include "aeroptam/io/groundtruth.hpp"

namespace aeroptam::io {

/// One camera frame.
struct Frame {
  /// Position in the input (list line order / video frame number, from 0); skipped frames leave
  /// gaps.
  int64_t index = 0;
  /// Timestamp, seconds: from the list, the container, or a steady clock for live input.
  double t_s = 0;
  /// The image as 8-bit grey (CV_8UC1); always set.
  cv::Mat grey;
  /// The image as 8-bit BGR (CV_8UC3) when SourceOptions::keep_colour and the input has colour;
  /// else empty.
  cv::Mat colour;
  /// Where it came from: the image path as listed, or "frame <index>" for video.
  std::string name;
};

/// A frame that was reported and skipped.
struct SkippedFrame {
  int64_t index = 0;
  std::string name;
  /// One line naming the file and what was wrong.
  std::string reason;
};

enum class SourceKind { kSequence, kEuroc, kTum, kImageFolder, kVideo, kCamera, kStream };
/// "sequence", "euroc", "tum", "image-folder", "video", "camera", "stream".
const char* to_string(SourceKind kind);

struct SourceOptions {
  /// Frame rate in Hz for inputs without timestamps (plain image folders; videos without
  /// container timestamps). 0 = not given. Default 0.
  double rate_hz = 0;
  /// Expected frame size (from the calibration); a frame of another size is a fatal error.
  /// Default: not checked (later frames must match the first one or are skipped).
  std::optional<ImageSize> expected_size;
  /// Decode ahead on a background thread. Default true.
  bool prefetch = true;
  /// Frames decoded ahead at most (>= 1). Default 8.
  size_t queue_capacity = 8;
  /// Live input only: when the queue is full, drop the oldest frame (low latency) instead of
  /// blocking the capture. Default true. Files always block (nothing is ever dropped).
  bool live_drop_oldest = true;
  /// Keep the BGR image in Frame::colour. Default false.
  bool keep_colour = false;
  /// Files: more unreadable frames than this in a row is fatal. Live input: more failed reads
  /// than this in a row ends the stream (an error when no frame came at all). Default 10.
  int max_consecutive_skips = 10;
  /// Streams (URLs) only: give up opening after this long, ms (FFmpeg backend). Default 10000.
  int stream_open_timeout_ms = 10000;
  /// Streams only: a read that waits longer than this fails, ms, so a dead link ends the stream
  /// (after max_consecutive_skips failures) instead of blocking forever. Default 5000.
  int stream_read_timeout_ms = 5000;
  /// Called for each skipped frame, on the thread calling next(). May be empty.
  std::function<void(const SkippedFrame&)> on_skip;

  /// Ok, or an Error naming the bad field.
  Status validate() const;
};

/// A stream of frames. Not thread-safe: one consumer thread.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  FrameSource() = default;
  FrameSource(const FrameSource&) = delete;
  FrameSource& operator=(const FrameSource&) = delete;

  /// The next frame; nullopt at the end of the stream (and on every call after it); an Error for a
  /// fatal problem (returned again on later calls). Skipped frames are reported before it returns.
  virtual Result<std::optional<Frame>> next() = 0;
  /// Frames the input lists (list length or container frame count), nullopt when unknown (live).
  virtual std::optional<size_t> size_hint() const = 0;
  /// One line: kind and path, e.g. "sequence /data/tum_fr1_xyz_37 (37 frames)".
  virtual std::string describe() const = 0;
  virtual SourceKind kind() const = 0;
  /// Live input with live_drop_oldest: frames dropped because the consumer was slower than the
  /// camera. 0 for files.
  virtual size_t dropped() const { return 0; }
  /// Safe from any thread (a signal watcher): a next() waiting for a frame returns the end of the
  /// stream at once, and so does every later call (Ctrl-C on a stalled live camera). Sources whose
  /// next() does not wait on another thread ignore it.
  virtual void interrupt() {}

  /// Frames skipped so far, in order.
  const std::vector<SkippedFrame>& skipped() const { return skipped_; }

 protected:
  /// Records a skipped frame and calls the on_skip callback.
  void report_skip(SkippedFrame s);
  std::function<void(const SkippedFrame&)> on_skip_;

 private:
  std::vector<SkippedFrame> skipped_;
};

/// Opens `input` (see the header comment for what it may be). With options.prefetch the source
/// decodes ahead on its own thread.
Result<std::unique_ptr<FrameSource>> open_source(const std::string& input, const SourceOptions& options = {});

/// The calibration file that belongs to `input`: calib.yaml, camera.cfg, sensor.yaml,
/// mav0/cam0/sensor.yaml or cam0/sensor.yaml in the input folder (or the folder of an input file).
/// nullopt for live input or when none is there.
std::optional<std::filesystem::path> find_calibration(const std::string& input);

/// An input opened together with its calibration and ground truth.
struct OpenedInput {
  std::unique_ptr<FrameSource> source;
  std::optional<Calibration> calibration;
  std::optional<GroundTruthFile> groundtruth;
};

/// Opens `input`, loads its calibration (calib_path, else find_calibration(input); a file that
/// needs an image size gets the first frame's), checks the frames against the calibration size,
/// takes a missing frame rate from the calibration, and finds the ground truth. A calibration that
/// does not load is an error; having none is not (calibration is then nullopt).
Result<OpenedInput> open_input(const std::string& input, const std::optional<std::filesystem::path>& calib_path,
                               SourceOptions options = {});

/// Decodes ahead of the consumer on a std::jthread into a bounded queue. Frames come out in the
/// inner source's order; skipped frames are re-reported on the consumer's thread in order.
class PrefetchingSource final : public FrameSource {
 public:
  /// Takes ownership of `inner` and starts decoding. capacity >= 1. drop_oldest: see
  /// SourceOptions::live_drop_oldest. `inner` must not have its own skip callback (it would run on
  /// the decoder thread); on_skip here is called on the consumer's thread instead.
  PrefetchingSource(std::unique_ptr<FrameSource> inner, size_t capacity, bool drop_oldest,
                    std::function<void(const SkippedFrame&)> on_skip);
  /// Stops and joins the decoder thread.
  ~PrefetchingSource() override;

  Result<std::optional<Frame>> next() override;
  std::optional<size_t> size_hint() const override { return size_hint_; }
  std::string describe() const override { return describe_; }
  SourceKind kind() const override { return kind_; }
  size_t dropped() const override;
  /// Ends the stream for the consumer; the decoder thread stops with the source (a read the inner
  /// source is blocked in still has to return first).
  void interrupt() override;

 private:
  struct State;
  std::optional<size_t> size_hint_;
  std::string describe_;
  SourceKind kind_;
  std::unique_ptr<State> state_;
};

}  // namespace aeroptam::io
