// The station's HTTP server on loopback: the page's files and nothing else, the API documents,
// the event stream at a bounded rate, playback control, refusal of malformed requests.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "aeroptam/station/station.hpp"
#include "aeroptam/testing/data.hpp"
// After Eigen: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen's headers.
#include <httplib.h>

namespace aeroptam::station {
namespace {

// Sends `request` byte for byte (no client-side normalisation of the path) and returns the
// status code of the answer (0 when none came).
int raw_status(int port, const std::string& request, std::string* body = nullptr) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return 0;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  timeval tv{5, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return 0;
  }
  (void)!::write(fd, request.data(), request.size());
  // Read the head and the Content-Length body (the server may keep the connection open).
  std::string answer;
  char buf[4096];
  ssize_t n;
  while ((n = ::read(fd, buf, sizeof buf)) > 0) {
    answer.append(buf, static_cast<size_t>(n));
    const auto head_end = answer.find("\r\n\r\n");
    if (head_end == std::string::npos) continue;
    size_t length = 0;
    const auto cl = answer.find("Content-Length: ");
    if (cl != std::string::npos && cl < head_end) length = std::stoul(answer.substr(cl + 16));
    if (answer.size() >= head_end + 4 + length) break;
  }
  ::close(fd);
  if (body) *body = answer;
  if (answer.rfind("HTTP/1.1 ", 0) != 0) return 0;
  return std::stoi(answer.substr(9, 3));
}

std::string get(const std::string& path) {
  return "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
}

class StationServer : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::temp_dir();
    root_ = dir_ / "web";
    std::filesystem::create_directories(root_ / "vendor");
    std::ofstream(root_ / "index.html") << "<!doctype html><title>station</title>";
    std::ofstream(root_ / "app.js") << "console.log('hi');";
    std::ofstream(root_ / "vendor" / "lib.js") << "export const x = 1;";
    std::ofstream(root_ / "notes.txt") << "not a page file";
    std::ofstream(dir_ / "secret.txt") << "root:secret";
    std::filesystem::create_symlink(dir_ / "secret.txt", root_ / "leak.js");
    auto cam = Camera::create(64, 48, PinholeParams{50, 50, 31.5, 23.5});
    ASSERT_TRUE(cam.ok());
    system::SystemConfig sc;
    sc.deterministic = true;
    auto sys = system::System::create(*cam, sc);
    ASSERT_TRUE(sys.ok()) << sys.error().message;
    system_ = std::move(*sys);
  }
  std::unique_ptr<Station> start(Playback& pb, double hz = 10.0) {
    StationConfig c;
    c.port = 0;
    c.web_root = root_;
    c.publish_hz = hz;
    auto s = Station::start(c, *system_, pb);
    EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
    return s.ok() ? std::move(*s) : nullptr;
  }
  void feed(Station& s, int index) {
    tracking::FrameResult r;
    r.index = index;
    r.t = index / 30.0;
    r.status = tracking::TrackingStatus::kGood;
    r.T_c_w = SE3();
    map::FrameFeatures f;
    s.begin_frame();
    s.on_frame(r, f);
  }
  std::filesystem::path dir_, root_;
  std::unique_ptr<system::System> system_;
};

TEST_F(StationServer, ServesThePageFilesAndNothingElse) {
  Playback pb(0.0, false);
  auto s = start(pb);
  ASSERT_TRUE(s);
  const int port = s->port();
  httplib::Client cli("127.0.0.1", port);
  auto index = cli.Get("/");
  ASSERT_TRUE(index);
  EXPECT_EQ(index->status, 200);
  EXPECT_NE(index->body.find("<title>station</title>"), std::string::npos);
  EXPECT_EQ(index->get_header_value("Content-Type"), "text/html; charset=utf-8");
  auto js = cli.Get("/vendor/lib.js");
  ASSERT_TRUE(js);
  EXPECT_EQ(js->status, 200);
  EXPECT_EQ(js->get_header_value("Content-Type"), "text/javascript; charset=utf-8");
  EXPECT_EQ(cli.Get("/missing.js")->status, 404);
  EXPECT_EQ(cli.Get("/notes.txt")->status, 404);  // not a page file type
  EXPECT_EQ(cli.Get("/leak.js")->status, 404);    // a symlink out of the root
  // Traversal in every spelling, sent raw so that no client normalises it.
  for (const std::string path : {"/../secret.txt", "/%2e%2e/secret.txt", "/vendor/../../secret.txt", "/..%2fsecret.txt",
                                 "/vendor/%2E%2E/%2E%2E/secret.txt", "/..\\secret.txt", "//etc/passwd"}) {
    std::string answer;
    const int status = raw_status(port, get(path), &answer);
    EXPECT_TRUE(status == 400 || status == 404) << path << " -> " << status;
    EXPECT_EQ(answer.find("root:secret"), std::string::npos) << path;
  }
  // Malformed requests.
  EXPECT_EQ(raw_status(port, "GARBAGE\r\n\r\n"), 400);
  EXPECT_EQ(raw_status(port, "GET nohost HTTP/1.1\r\n\r\n"), 400);
  s->stop();
}

TEST_F(StationServer, ControlChangesPlaybackAndRefusesMalformedBodies) {
  Playback pb(1.0, false);
  auto s = start(pb);
  ASSERT_TRUE(s);
  httplib::Client cli("127.0.0.1", s->port());
  auto bad = cli.Post("/api/control", "{not json", "application/json");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  EXPECT_EQ(cli.Post("/api/control", R"({"action":"fly"})", "application/json")->status, 400);
  EXPECT_EQ(cli.Post("/api/control", R"({"action":"speed","value":"fast"})", "application/json")->status, 400);
  EXPECT_EQ(cli.Post("/api/control", R"({"action":"step"})", "application/json")->status, 400);  // not paused
  auto pause = cli.Post("/api/control", R"({"action":"pause"})", "application/json");
  ASSERT_TRUE(pause);
  EXPECT_EQ(pause->status, 200);
  EXPECT_EQ(nlohmann::json::parse(pause->body)["paused"], true);
  EXPECT_TRUE(pb.state().paused);
  EXPECT_EQ(cli.Post("/api/control", R"({"action":"speed","value":3})", "application/json")->status, 200);
  EXPECT_DOUBLE_EQ(pb.state().speed, 3.0);
  // The state says so (republished without a new frame).
  bool paused_seen = false;
  for (int i = 0; i < 200 && !paused_seen; ++i) {
    auto st = cli.Get("/api/state");
    paused_seen = st && nlohmann::json::parse(st->body)["paused"] == true;
    if (!paused_seen) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(paused_seen);
  s->stop();
  Playback live(1.0, true);
  auto s2 = start(live);
  ASSERT_TRUE(s2);
  httplib::Client cli2("127.0.0.1", s2->port());
  EXPECT_EQ(cli2.Post("/api/control", R"({"action":"pause"})", "application/json")->status, 409);
}

TEST_F(StationServer, TheEndOfTheInputEndsTheWarningsStillActiveOnTheFinalState) {
  Playback pb(0.0, false);
  auto s = start(pb);
  ASSERT_TRUE(s);
  // A tracked frame with an active warning for obstacle 4, started at this frame.
  perception::PerceptionFrame pf;
  pf.t = 2.0;
  perception::Obstacle o;
  o.id = 4;
  o.distance_centre = 0.9;
  o.warning = true;
  pf.obstacles.push_back(o);
  pf.active_warnings = {4};
  perception::WarningEvent start_ev;
  start_ev.obstacle_id = 4;
  start_ev.t = start_ev.t_start = 2.0;
  start_ev.distance = start_ev.min_distance = 0.9;
  start_ev.reason = "threshold";
  pf.events.push_back(start_ev);
  s->on_perception(pf);
  feed(*s, 60);  // t = 2 s
  perception::WarningEvent end_ev = start_ev;
  end_ev.kind = perception::WarningEvent::Kind::kEnd;
  end_ev.reason = "finish";
  s->set_finished({end_ev});
  httplib::Client cli("127.0.0.1", s->port());
  nlohmann::json state;
  for (int i = 0; i < 200; ++i) {
    auto st = cli.Get("/api/state");
    if (st) state = nlohmann::json::parse(st->body);
    if (state.value("finished", false)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(state["finished"], true) << state.dump();
  EXPECT_TRUE(state["warnings"].empty()) << state.dump();
  ASSERT_EQ(state["obstacles"].size(), 1u);
  EXPECT_EQ(state["obstacles"][0]["warning"], false);
  ASSERT_EQ(state["recent_warnings"].size(), 1u) << state.dump();
  EXPECT_EQ(state["recent_warnings"][0]["obstacle_id"], 4);
  EXPECT_EQ(state["recent_warnings"][0]["active"], false);
  EXPECT_EQ(state["recent_warnings"][0]["reason"], "finish");
}

TEST_F(StationServer, StreamsTheNewestStateAtABoundedRateToSeveralClients) {
  Playback pb(0.0, false);
  auto s = start(pb, 10.0);
  ASSERT_TRUE(s);
  const int port = s->port();
  // Two viewers at once, each with its own count of states and the newest frame it saw.
  struct Viewer {
    std::atomic<int> events{0};
    std::atomic<long long> last_frame{-1};
    std::string buffer;
    std::thread thread;
  };
  std::array<Viewer, 2> viewers;
  for (auto& v : viewers) {
    v.thread = std::thread([&v, port] {
      httplib::Client cli("127.0.0.1", port);
      cli.set_read_timeout(5, 0);
      cli.Get("/api/events", [&](const char* data, size_t n) {
        v.buffer.append(data, n);
        size_t end;
        while ((end = v.buffer.find("\n\n")) != std::string::npos) {
          const std::string msg = v.buffer.substr(0, end);
          v.buffer.erase(0, end + 2);
          const auto d = msg.find("data: ");
          if (msg.rfind("event: state", 0) == 0 && d != std::string::npos) {
            const auto j = nlohmann::json::parse(msg.substr(d + 6));
            v.last_frame = j["frame"].get<long long>();
            ++v.events;
          }
        }
        return true;
      });
    });
  }
  // 1.5 s of frames at 200 Hz: far more than the 10 Hz the station publishes.
  const auto t0 = std::chrono::steady_clock::now();
  int i = 0;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(1500)) {
    feed(*s, i++);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  s->set_finished();
  // Wait (bounded) until both viewers have the final state.
  for (int k = 0; k < 500; ++k) {
    if (viewers[0].last_frame.load() == i - 1 && viewers[1].last_frame.load() == i - 1) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (auto& v : viewers) {
    const int n = v.events.load();
    EXPECT_GE(n, 5);
    EXPECT_LE(n, 40);  // at most 10 Hz over 1.5 s + the wait, with slack
    // The final state is the last frame fed (the newest always wins the slot), not a backlog.
    EXPECT_EQ(v.last_frame.load(), i - 1);
  }
  // The finished state is republished by the publisher thread at its next tick (rate-limited),
  // which may come after the viewers saw the last frame: wait (bounded) for it.
  nlohmann::json j;
  httplib::Client state_cli("127.0.0.1", port);
  for (int k = 0; k < 300; ++k) {
    auto st = state_cli.Get("/api/state");
    ASSERT_TRUE(st);
    j = nlohmann::json::parse(st->body);
    if (j["finished"] == true) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(j["finished"], true);
  EXPECT_EQ(j["frame"], i - 1);
  s->stop();  // ends the streams: the clients return
  for (auto& v : viewers) v.thread.join();
}

TEST_F(StationServer, RefusesAPortInUseWithOneLine) {
  Playback pb(0.0, false);
  auto s = start(pb);
  ASSERT_TRUE(s);
  StationConfig c;
  c.port = s->port();
  c.web_root = root_;
  auto again = Station::start(c, *system_, pb);
  ASSERT_FALSE(again.ok());
  EXPECT_NE(again.error().message.find("cannot listen"), std::string::npos) << again.error().message;
}

}  // namespace
}  // namespace aeroptam::station
