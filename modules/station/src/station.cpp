#include "aeroptam/station/station.hpp"

#include <httplib.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

namespace aeroptam::station {
namespace {

bool is_loopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

// Content types of the files the page is made of; anything else under the root is not served.
const char* content_type(const std::filesystem::path& p) {
  const std::string ext = p.extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".png") return "image/png";
  if (ext == ".ico") return "image/x-icon";
  if (ext == ".json" || ext == ".map") return "application/json";
  if (ext == ".wav") return "audio/wav";
  return nullptr;
}

// True when `p` is `root` or inside it (both canonical).
bool inside(const std::filesystem::path& root, const std::filesystem::path& p) {
  auto r = root.begin(), q = p.begin();
  for (; r != root.end(); ++r, ++q) {
    if (q == p.end() || *r != *q) return false;
  }
  return true;
}

void json_error(httplib::Response& res, int status, const std::string& what) {
  res.status = status;
  res.set_content(nlohmann::json{{"error", what}}.dump(), "application/json");
}

constexpr const char* kInitialState =
    R"({"seq":0,"frame":-1,"t":null,"status":"initialising","message":"waiting for the first frame",)"
    R"("finished":false,"live":false,"paused":false,"speed":1.0,"fps":0,"latency_ms":null,"tracking_ms":null,)"
    R"("image":null,"corners":[0,0,0,0],"thresholds":[0,0,0,0],"attempted":[0,0,0,0],"found":[0,0,0,0],)"
    R"("points":[],"pose":null,"keyframes":0,"map_points":0,"map_version":0,"units":"map units",)"
    R"("obstacles":[],"warnings":[],"recent_warnings":[],"warning_thresh":null,"horizontal_speed":null})";

/// The state before the first frame: the playback's flags, nothing tracked yet.
std::string initial_state(const PlaybackState& pb, std::uint64_t seq, bool finished) {
  auto j = nlohmann::json::parse(kInitialState);
  j["seq"] = seq;
  j["paused"] = pb.paused;
  j["speed"] = pb.speed;
  j["live"] = pb.live;
  j["finished"] = finished;
  return j.dump();
}

}  // namespace

Status StationConfig::validate() const {
  const std::string f = "station";
  if (host.empty()) return make_error("", f + ".host", "expected an address to listen on, e.g. 127.0.0.1");
  if (port < 0 || port > 65535) return make_error("", f + ".port", fmt::format("expected 0..65535, got {}", port));
  if (!is_loopback(host) && !allow_remote)
    return make_error("", f + ".host",
                      fmt::format("{} is not a loopback address: the station would show the map and the camera to the "
                                  "network; ask for it explicitly with --allow-remote",
                                  host));
  if (!(publish_hz > 0 && publish_hz <= 60)) return make_error("", f + ".publish_hz", "expected (0, 60] updates per second");
  if (!(map_hz > 0 && map_hz <= 30)) return make_error("", f + ".map_hz", "expected (0, 30] map updates per second");
  if (max_stream_clients < 1 || max_stream_clients > 256) return make_error("", f + ".max_stream_clients", "expected 1..256");
  if (jpeg_quality < 10 || jpeg_quality > 100) return make_error("", f + ".jpeg_quality", "expected 10..100");
  if (!(warning_hold_s >= 0 && warning_hold_s <= 60))
    return make_error("", f + ".warning_hold_s", "expected 0..60 seconds of input time");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(web_root / "index.html", ec))
    return make_error(web_root.string(), "", "no index.html in the station's web root (built by the aeroptam_web target)");
  return {};
}

Status parse_listen_address(const std::string& text, StationConfig& config) {
  auto bad = [&](const std::string& why) {
    return make_error("", "--serve " + text, why + " (expected HOST:PORT, HOST, :PORT or [IPv6]:PORT)");
  };
  std::string host = config.host, port_text;
  if (text.empty()) return Status::success();
  if (text.front() == '[') {
    const auto close = text.find(']');
    if (close == std::string::npos) return bad("unclosed '['");
    host = text.substr(1, close - 1);
    if (close + 1 < text.size()) {
      if (text[close + 1] != ':') return bad("expected ':' after ']'");
      port_text = text.substr(close + 2);
    }
  } else {
    const auto colon = text.rfind(':');
    if (colon == std::string::npos) {
      host = text;
    } else {
      if (text.find(':') != colon) return bad("an IPv6 address needs brackets");
      if (colon > 0) host = text.substr(0, colon);
      port_text = text.substr(colon + 1);
    }
  }
  if (host.empty()) return bad("empty host");
  if (!text.empty() && text.find(':') != std::string::npos && port_text.empty() && text.front() != '[')
    return bad("empty port");
  if (!port_text.empty()) {
    if (port_text.size() > 5 || port_text.find_first_not_of("0123456789") != std::string::npos) return bad("the port is not a number");
    const int port = std::stoi(port_text);
    if (port > 65535) return bad("the port is above 65535");
    config.port = port;
  }
  config.host = host;
  return Status::success();
}

Result<std::filesystem::path> default_web_root() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return make_error("/proc/self/exe", "", "cannot find the running executable to locate the web root; pass --web-root");
  const auto root = exe.parent_path().parent_path() / "share" / "aeroptam" / "web";
  if (!std::filesystem::is_regular_file(root / "index.html", ec))
    return make_error(root.string(), "", "no index.html: the station's web page was not built (target aeroptam_web); pass --web-root");
  return root;
}

Station::Station(const StationConfig& config, const system::System& system, Playback& playback)
    : config_(config),
      system_(system),
      playback_(playback),
      warning_log_(config.warning_hold_s, system.config().perception.warning.distance) {
  // Already paused (aeroptam run --paused) before a frame came: the page must say so.
  pub_.state = initial_state(playback.state(), 0, false);
}

Result<std::unique_ptr<Station>> Station::start(const StationConfig& config, const system::System& system,
                                                Playback& playback) {
  if (auto st = config.validate(); !st) return st.error();
  std::unique_ptr<Station> s(new Station(config, system, playback));
  std::error_code ec;
  s->web_root_ = std::filesystem::canonical(config.web_root, ec);
  if (ec) return make_error(config.web_root.string(), "", "cannot resolve the web root: " + ec.message());
  s->server_ = std::make_unique<httplib::Server>();
  s->setup_routes();
  auto& svr = *s->server_;
  if (config.port == 0) {
    s->port_ = svr.bind_to_any_port(config.host);
  } else {
    s->port_ = svr.bind_to_port(config.host, config.port) ? config.port : -1;
  }
  if (s->port_ <= 0)
    return make_error("", fmt::format("--serve {}:{}", config.host, config.port),
                      "cannot listen there (port in use, or not an address of this machine)");
  s->http_thread_ = std::thread([p = s.get()] {
    p->server_->listen_after_bind();
    p->listen_returned_ = true;
  });
  // stop() must not race the listen loop's start: wait until it runs (or ended at once).
  for (int i = 0; i < 500 && !s->listen_loop_started(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  s->publisher_ = std::jthread([p = s.get()](std::stop_token st) { p->publisher_loop(st); });
  return s;
}

Station::~Station() { stop(); }

bool Station::listen_loop_started() const { return server_->is_running() || listen_returned_; }

void Station::stop() {
  if (stopped_.exchange(true)) return;
  {
    std::lock_guard lock(pub_mutex_);
    stopping_ = true;
  }
  pub_cv_.notify_all();
  if (server_) {
    // The listen loop may still be starting (stop() before it runs would be lost), or may have
    // ended on its own (an accept failure): then there is nothing to stop and join returns.
    while (http_thread_.joinable() && !listen_loop_started()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    if (!listen_returned_) server_->stop();
  }
  if (http_thread_.joinable()) http_thread_.join();
  if (publisher_.joinable()) {
    publisher_.request_stop();
    slot_cv_.notify_all();
    publisher_.join();
  }
}

std::string Station::url() const {
  const bool v6 = config_.host.find(':') != std::string::npos;
  return fmt::format("http://{}{}{}:{}/", v6 ? "[" : "", config_.host, v6 ? "]" : "", port_);
}

std::uint64_t Station::published() const {
  std::lock_guard lock(pub_mutex_);
  return pub_.seq;
}

void Station::setup_routes() {
  auto& svr = *server_;
  const size_t threads = static_cast<size_t>(config_.max_stream_clients) + 8;
  svr.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  // SO_REUSEADDR only: httplib's default also sets SO_REUSEPORT, which lets a second process
  // listen on the same port unnoticed (and share our clients).
  svr.set_socket_options([](socket_t sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  svr.set_payload_max_length(64 * 1024);
  svr.set_read_timeout(5, 0);
  svr.set_write_timeout(5, 0);
  svr.set_keep_alive_max_count(100);
  svr.set_keep_alive_timeout(1);  // idle keep-alive connections must not hold up stop()
  svr.set_default_headers({{"X-Content-Type-Options", "nosniff"},
                           {"Referrer-Policy", "no-referrer"},
                           {"X-Frame-Options", "DENY"},
                           {"Cache-Control", "no-store"}});
  // Refused before any route: paths that try to leave the root, whatever their encoding (the
  // path is already percent-decoded here), and absurdly long ones.
  svr.set_pre_routing_handler([](const httplib::Request& req, httplib::Response& res) {
    const std::string& p = req.path;
    if (p.empty() || p.front() != '/' || p.size() > 512 || p.find("..") != std::string::npos ||
        p.find('\\') != std::string::npos || p.find('\0') != std::string::npos || p.find("//") != std::string::npos) {
      res.status = 400;
      res.set_content("bad path\n", "text/plain");
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });

  svr.Get("/api/state", [this](const httplib::Request&, httplib::Response& res) {
    std::lock_guard lock(pub_mutex_);
    res.set_content(pub_.state, "application/json");
  });
  svr.Get("/api/map", [this](const httplib::Request&, httplib::Response& res) {
    std::lock_guard lock(pub_mutex_);
    res.set_content(pub_.map, "application/json");
  });
  svr.Get("/api/frame.jpg", [this](const httplib::Request&, httplib::Response& res) {
    std::lock_guard lock(pub_mutex_);
    if (pub_.jpeg.empty()) {
      res.status = 404;
      res.set_content("no frame yet\n", "text/plain");
      return;
    }
    res.set_content(pub_.jpeg, "image/jpeg");
  });
  svr.Get("/api/events", [this](const httplib::Request&, httplib::Response& res) {
    {
      std::lock_guard lock(pub_mutex_);
      if (stream_clients_ >= config_.max_stream_clients || stopping_) {
        res.status = 503;
        res.set_content("too many viewers\n", "text/plain");
        return;
      }
      ++stream_clients_;
    }
    const auto period = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::duration<double>(1.0 / config_.publish_hz));
    auto last = std::make_shared<std::uint64_t>(~std::uint64_t{0});
    res.set_chunked_content_provider(
        "text/event-stream",
        [this, last, period](size_t, httplib::DataSink& sink) {
          std::string msg;
          {
            std::unique_lock lock(pub_mutex_);
            pub_cv_.wait_for(lock, std::chrono::seconds(1), [&] { return stopping_ || pub_.seq != *last; });
            if (stopping_) {
              lock.unlock();
              sink.done();
              return true;
            }
            if (pub_.seq != *last) {
              *last = pub_.seq;
              msg = "event: state\ndata: " + pub_.state + "\n\n";
            } else {
              msg = ": keep-alive\n\n";
            }
          }
          if (!sink.write(msg.data(), msg.size())) return false;
          // At most publish_hz states per client: the newest one is taken at the next call.
          std::unique_lock lock(pub_mutex_);
          pub_cv_.wait_for(lock, period, [&] { return stopping_; });
          return true;
        },
        [this](bool) {
          std::lock_guard lock(pub_mutex_);
          --stream_clients_;
        });
  });
  svr.Post("/api/control", [this](const httplib::Request& req, httplib::Response& res) {
    nlohmann::json body;
    try {
      body = nlohmann::json::parse(req.body);
    } catch (const nlohmann::json::exception&) {
      return json_error(res, 400, "the body is not JSON; expected {\"action\": \"pause\"|\"resume\"|\"step\"|\"speed\"}");
    }
    if (!body.is_object() || !body.contains("action") || !body["action"].is_string())
      return json_error(res, 400, "expected {\"action\": \"pause\"|\"resume\"|\"step\"|\"speed\", \"value\": number}");
    const std::string action = body["action"];
    Result<PlaybackState> r = Error{"unknown action"};
    if (action == "pause") {
      r = playback_.pause();
    } else if (action == "resume") {
      r = playback_.resume();
    } else if (action == "step") {
      r = playback_.step();
    } else if (action == "speed") {
      if (!body.contains("value") || !body["value"].is_number())
        return json_error(res, 400, "speed: expected a number \"value\" (x real time, 0 = as fast as possible)");
      r = playback_.set_speed(body["value"].get<double>());
    } else {
      return json_error(res, 400, "unknown action '" + action + "'; expected pause, resume, step or speed");
    }
    if (!r) return json_error(res, playback_.state().live ? 409 : 400, r.error().message);
    republish();
    res.set_content(nlohmann::json{{"paused", r->paused}, {"speed", r->speed}}.dump(), "application/json");
  });
  // The page: regular files under the web root with a known type, nothing else.
  svr.Get(R"(/.*)", [this](const httplib::Request& req, httplib::Response& res) {
    std::string rel = req.path.substr(1);
    if (rel.empty()) rel = "index.html";
    std::error_code ec;
    const auto p = std::filesystem::weakly_canonical(web_root_ / rel, ec);
    const char* type = content_type(p);
    if (ec || !type || !inside(web_root_, p) || !std::filesystem::is_regular_file(p, ec)) {
      res.status = 404;
      res.set_content("not found\n", "text/plain");
      return;
    }
    std::ifstream in(p, std::ios::binary);
    std::ostringstream data;
    data << in.rdbuf();
    res.set_header("Cache-Control", "no-cache");
    res.set_content(data.str(), type);
  });
}

void Station::begin_frame() { frame_start_ = Clock::now(); }

void Station::on_perception(const perception::PerceptionFrame& frame) {
  warning_log_.add(frame);
  if (frame.tracked) {
    // One copy per tracked frame, shared by this frame's capture and the stale carry-over.
    pending_perception_ = std::make_shared<const perception::PerceptionFrame>(frame);
    last_tracked_perception_ = pending_perception_;
  } else {
    // "tracking-lost" end events: the warnings carried over while lost are over.
    last_tracked_perception_.reset();
  }
}

void Station::on_frame(const tracking::FrameResult& result, const map::FrameFeatures& features) {
  // Every frame goes into the slot (the newest wins); the publisher thread decides what to send
  // and when, and reads the map counts itself. The tracker's thread only copies the result; the
  // image is shared (a frame's pyramid is never written after it was built).
  const auto now = Clock::now();
  recent_frames_.push_back(now);
  std::erase_if(recent_frames_, [&](const Clock::time_point& t) { return now - t > std::chrono::seconds(1); });
  const double fps = recent_frames_.size() > 1
                         ? (recent_frames_.size() - 1) / std::max(1e-6, std::chrono::duration<double>(now - recent_frames_.front()).count())
                         : 0.0;
  FrameCapture cap;
  cap.result = result;
  if (pending_perception_) {
    cap.perception = std::move(pending_perception_);
  } else if (!result.T_c_w && last_tracked_perception_ && !last_tracked_perception_->active_warnings.empty()) {
    // Lost for less than the perception's tracking_lost_timeout_s: the warnings are still active
    // (shown as stale, from the last tracked frame) rather than flickering off.
    cap.perception = last_tracked_perception_;
    cap.perception_stale = true;
  }
  pending_perception_.reset();
  cap.recent_warnings = warning_log_.recent(result.t);
  cap.tracking_ms = tracking_ms_;
  {
    std::lock_guard lock(slot_mutex_);
    if (result.T_c_w) slot_.trajectory.emplace_back(result.t, result.T_c_w->inverse().translation());
    slot_.capture = std::move(cap);
    if (!features.pyramid.empty()) slot_.image = features.pyramid.level(0);
    slot_.frame_start = frame_start_ == Clock::time_point{} ? now : frame_start_;
    slot_.fps = fps;
    slot_.fresh = true;
  }
  slot_cv_.notify_all();
}

void Station::set_finished(const std::vector<perception::WarningEvent>& final_events) {
  if (!final_events.empty()) {
    perception::PerceptionFrame end;
    end.tracked = false;
    end.t = final_events.front().t;
    end.events = final_events;
    warning_log_.add(end);
  }
  {
    std::lock_guard lock(slot_mutex_);
    slot_.finished = true;
    slot_.republish = true;
    if (!final_events.empty()) {
      // The last frame's warnings are over: not active on the final state, ended in its recent ones.
      FrameCapture& c = slot_.capture;
      c.recent_warnings = warning_log_.recent(c.result.t);
      if (c.perception && !c.perception->active_warnings.empty()) {
        auto pf = std::make_shared<perception::PerceptionFrame>(*c.perception);
        pf->active_warnings.clear();
        for (auto& o : pf->obstacles) o.warning = false;
        c.perception = std::move(pf);
      }
      slot_.recaptured = true;
    }
  }
  slot_cv_.notify_all();
}

void Station::republish() {
  {
    std::lock_guard lock(slot_mutex_);
    slot_.republish = true;
  }
  slot_cv_.notify_all();
}

void Station::publisher_loop(std::stop_token stop) {
  bool warned = false;
  while (!stop.stop_requested()) {
    try {
      publish_until_stopped(stop);
      return;
    } catch (const std::exception& e) {
      if (!warned) std::fprintf(stderr, "aeroptam: warning: ground station: %s (publishing goes on)\n", e.what());
      warned = true;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
}

void Station::publish_until_stopped(std::stop_token stop) {
  std::optional<FrameCapture> last;
  std::vector<std::pair<double, Vec3>> trajectory;  // the publisher's copy of slot_.trajectory
  double last_fps = 0.0, last_latency_ms = 0.0;
  const std::vector<int> jpeg_params = {cv::IMWRITE_JPEG_QUALITY, config_.jpeg_quality};
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / config_.publish_hz));
  const auto map_period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / config_.map_hz));
  Clock::time_point last_publish{};
  std::uint64_t published_map_version = 0;
  bool published_final_map = false;
  while (!stop.stop_requested()) {
    bool fresh = false, finished = false, republish = false;
    cv::Mat image;
    {
      std::unique_lock lock(slot_mutex_);
      // Wake for new frames, control changes, the end; and now and then for a map that changed
      // while no frame came (paused playback: the mapper still works).
      slot_cv_.wait_for(lock, stop, map_period, [&] { return slot_.fresh || slot_.republish; });
      if (stop.stop_requested()) break;
      fresh = slot_.fresh;
      republish = slot_.republish;
      finished = slot_.finished;
      slot_.fresh = slot_.republish = false;
      if (slot_.recaptured && !fresh) last = slot_.capture;  // no new frame: rates and latency stay
      slot_.recaptured = false;
      if (fresh) {
        last = slot_.capture;
        image = slot_.image;  // shared, read-only
        last_fps = slot_.fps;
        last_latency_ms = std::chrono::duration<double, std::milli>(Clock::now() - slot_.frame_start).count();
      }
      if (finished) last_fps = 0.0;
    }
    const auto snap = system_.map_snapshot();
    const bool map_changed = snap->version != published_map_version || (finished && !published_final_map);
    if (!fresh && !republish && !map_changed) continue;
    std::string jpeg;
    if (!image.empty()) {
      std::vector<uchar> buf;
      if (cv::imencode(".jpg", image, buf, jpeg_params)) jpeg.assign(buf.begin(), buf.end());
    }
    // The map: when it changed, at most map_hz times a second (at once at the end).
    std::string map_doc;
    const auto now = Clock::now();
    if (map_changed && (finished || now - last_map_ >= map_period)) {
      {
        // Only the entries added since the last map: the tracker's thread waits for this lock
        // (an hour at 30 Hz is 100 000 entries; copying them all each time would stall it).
        std::lock_guard lock(slot_mutex_);
        const auto& all = slot_.trajectory;
        if (all.size() < trajectory.size()) trajectory.clear();
        trajectory.insert(trajectory.end(), all.begin() + static_cast<std::ptrdiff_t>(trajectory.size()), all.end());
      }
      map_doc = map_json(*snap, trajectory).dump();
      last_map_ = now;
      published_map_version = snap->version;
      if (finished) published_final_map = true;
    }
    StationTelemetry tel;
    tel.fps = last_fps;
    tel.finished = finished;
    tel.latency_ms = last_latency_ms;
    {
      std::lock_guard lock(pub_mutex_);
      tel.seq = pub_.seq + 1;
    }
    std::string state;
    if (last) {
      FrameCapture c = *last;
      // The map counts as of now (the mapper may have moved on while paused or after the end).
      c.distance_mode = system_.config().perception.warning.distance;
      c.keyframes = static_cast<int>(snap->keyframes.size());
      c.map_points = static_cast<int>(snap->points.size());
      c.map_version = snap->version;
      state = state_json(c, system_.camera(), playback_.state(), tel).dump();
    } else {
      state = initial_state(playback_.state(), tel.seq, finished);
    }
    {
      std::lock_guard lock(pub_mutex_);
      pub_.seq = tel.seq;
      pub_.state = std::move(state);
      if (!jpeg.empty()) pub_.jpeg = std::move(jpeg);
      if (!map_doc.empty()) {
        pub_.map = std::move(map_doc);
        pub_.map_version = snap->version;
      }
    }
    pub_cv_.notify_all();
    // At most publish_hz states: frames arriving meanwhile overwrite the slot, the newest is
    // taken after the pause. Control changes and the end are not held back.
    last_publish = Clock::now();
    std::unique_lock lock(slot_mutex_);
    slot_cv_.wait_until(lock, stop, last_publish + period, [&] { return slot_.republish; });
  }
}

}  // namespace aeroptam::station
