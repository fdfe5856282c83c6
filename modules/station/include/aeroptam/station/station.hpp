#pragma once
// The ground control station (000_c343fcac66caaa4b.txt III.B, V): a web server inside aeroptam
// that shows the flight live (docs/station-protocol.md). A SystemObserver: the tracker's thread
// only copies the newest frame's results into a slot, at most publish_hz times a second; the
// station's own thread encodes the state, the image and the map; the HTTP threads serve them.
// Tracking never waits on a client: a slow client gets the newest state and misses the others
// (each state carries the warnings of the last warning_hold_s, so a short one is not missed).
//
// Responsible for: serving web/ and the API, playback commands. Not responsible for: running the
// system (the caller does), the page itself (web/).
#include <atomic>
#include <optional>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/core/result.hpp"
#include "aeroptam/station/playback.hpp"
#include "aeroptam/station/state.hpp"
#include "aeroptam/system/system.hpp"

namespace httplib {
class Server;
}

namespace aeroptam::station {

struct StationConfig {
  std::string host = "127.0.0.1";
  int port = 8080;  ///< 0: any free port (see Station::port())
  /// A host other than loopback serves the map to the network: it must be asked for.
  bool allow_remote = false;
  double publish_hz = 10.0;  ///< state updates per second, per client at most
  double map_hz = 2.0;       ///< map documents rebuilt per second at most
  int max_stream_clients = 16;
  std::filesystem::path web_root;  ///< folder with index.html
  int jpeg_quality = 75;
  /// Seconds of input time an ended warning stays in the state's recent_warnings (and on the
  /// page's banner, as ended): a client that misses the states of a short warning still shows it.
  double warning_hold_s = 2.0;
  Status validate() const;
};

/// "HOST:PORT", "HOST" or ":PORT" into config.host/port. Errors name the text and what was expected.
Status parse_listen_address(const std::string& text, StationConfig& config);
/// The web root next to the running executable (../share/aeroptam/web), or an error saying where
/// it was looked for.
Result<std::filesystem::path> default_web_root();

class Station final : public system::SystemObserver {
 public:
  /// Binds and starts serving. `system` and `playback` must outlive the station.
  static Result<std::unique_ptr<Station>> start(const StationConfig& config, const system::System& system,
                                                Playback& playback);
  ~Station() override;
  Station(const Station&) = delete;
  Station& operator=(const Station&) = delete;

  /// Run loop: call just before System::process (the latency clock starts here).
  void begin_frame();
  /// Tracking time of the frame being processed (shown on the page).
  void set_tracking_ms(double ms) { tracking_ms_ = ms; }
  // system::SystemObserver (tracker thread).
  void on_perception(const perception::PerceptionFrame& frame) override;
  void on_frame(const tracking::FrameResult& result, const map::FrameFeatures& features) override;
  /// The input ended: publishes the final state and map; serving goes on until stop(). The
  /// warnings still active then end with it (`final_events`, System::finish's "finish" ends; the
  /// run loop's thread, as on_frame).
  void set_finished(const std::vector<perception::WarningEvent>& final_events = {});
  /// Stops serving (idempotent; also done by the destructor).
  void stop();

  int port() const { return port_; }
  std::string url() const;
  /// Published states so far (for tests).
  std::uint64_t published() const;

 private:
  Station(const StationConfig& config, const system::System& system, Playback& playback);
  void setup_routes();
  /// The HTTP thread's listen loop runs, or already ended on its own.
  bool listen_loop_started() const;
  /// The publisher thread: publish_until_stopped, restarted after an unexpected exception (a
  /// failed encoding) so that the station goes on and the process is not terminated.
  void publisher_loop(std::stop_token stop);
  void publish_until_stopped(std::stop_token stop);
  void republish();

  StationConfig config_;
  const system::System& system_;
  Playback& playback_;
  std::filesystem::path web_root_;  // canonical
  std::unique_ptr<httplib::Server> server_;
  int port_ = 0;

  // Tracker thread only.
  using Clock = std::chrono::steady_clock;
  Clock::time_point frame_start_{};
  double tracking_ms_ = 0.0;
  std::shared_ptr<const perception::PerceptionFrame> pending_perception_;
  std::shared_ptr<const perception::PerceptionFrame> last_tracked_perception_;
  std::vector<Clock::time_point> recent_frames_;  // for the frame rate
  WarningLog warning_log_;

  // Tracker thread -> publisher thread.
  struct Slot {
    bool fresh = false;
    FrameCapture capture;
    cv::Mat image;
    Clock::time_point frame_start{};
    double fps = 0.0;
    bool finished = false;
    bool republish = false;  // playback state changed: publish the last capture again
    bool recaptured = false;  // the capture changed without a new frame (the end's warnings)
    std::vector<std::pair<double, Vec3>> trajectory;  // every tracked frame's camera centre
  };
  std::mutex slot_mutex_;
  std::condition_variable_any slot_cv_;
  Slot slot_;

  // Publisher thread -> HTTP threads.
  struct Published {
    std::uint64_t seq = 0;
    std::string state = "{}";
    std::string jpeg;
    std::string map = R"({"version":0,"units":"map units","points":[],"keyframes":[],"trajectory":[]})";
    std::uint64_t map_version = 0;
  };
  mutable std::mutex pub_mutex_;
  std::condition_variable pub_cv_;
  Published pub_;
  bool stopping_ = false;  // guarded by pub_mutex_
  int stream_clients_ = 0;  // guarded by pub_mutex_
  Clock::time_point last_map_{};  // publisher thread

  std::thread http_thread_;
  std::atomic<bool> listen_returned_{false};  // set by http_thread_ when the listen loop ends
  std::jthread publisher_;
  std::atomic<bool> stopped_{false};
};

}  // namespace aeroptam::station
