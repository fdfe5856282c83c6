// MAVLink 2 encoding: CRC against published vectors, CRC_EXTRA from the XML definitions, wire
// layout, truncation, sectors, rate limiting, UDP.
#include "aeroptam/perception/mavlink.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>

#include "scenes.hpp"

namespace aeroptam::perception::mavlink {
namespace {

using Bytes = std::vector<uint8_t>;
constexpr double kPi = 3.14159265358979323846;

TEST(MavlinkCrc, Mcrf4xxCheckValue) {
  const std::string s = "123456789";
  EXPECT_EQ(crc16(std::span(reinterpret_cast<const uint8_t*>(s.data()), s.size())), 0x6F91);  // CRC-16/MCRF4XX
}

TEST(MavlinkCrc, PublishedHeartbeatFrames) {
  // MAVLink 1 HEARTBEATs (CRC over everything after 0xFE, then CRC_EXTRA 50), from rust-mavlink's
  // tests and a MAVLink tutorial: the last two bytes are the CRC, little endian.
  for (const Bytes& frame :
       {Bytes{0xFE, 0x09, 0xEF, 0x01, 0x01, 0x00, 0x05, 0x00, 0x00, 0x00, 0x02, 0x03, 0x59, 0x03, 0x03, 0xF1, 0xD7},
        Bytes{0xFE, 0x09, 0x4E, 0x01, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x02, 0x03, 0x51, 0x04, 0x03, 0x1C, 0x7F}}) {
    uint16_t crc = crc16(std::span(frame).subspan(1, frame.size() - 3));
    crc = crc_accumulate(50, crc);
    EXPECT_EQ(crc & 0xFF, frame[frame.size() - 2]);
    EXPECT_EQ(crc >> 8, frame[frame.size() - 1]);
  }
  // MAVLink 2 HEARTBEAT from rust-mavlink's tests: seq 239, sys 1, comp 1, custom_mode 5,
  // type 2, autopilot 3, base_mode 0x59, system_status 3, version 3.
  const Bytes want = {0xFD, 0x09, 0x00, 0x00, 0xEF, 0x01, 0x01, 0x00, 0x00, 0x00, 0x05,
                      0x00, 0x00, 0x00, 0x02, 0x03, 0x59, 0x03, 0x03, 0x10, 0xF0};
  Heartbeat hb;
  hb.custom_mode = 5;
  hb.type = 2;
  hb.autopilot = 3;
  hb.base_mode = 0x59;
  hb.system_status = 3;
  hb.mavlink_version = 3;
  EXPECT_EQ(encode_frame(Heartbeat::kId, Heartbeat::kCrcExtra, hb.payload(), 239, 1, 1), want);
}

TEST(MavlinkCrc, CrcExtraFromTheXmlDefinitions) {
  // Base fields in XML order, as in minimal.xml, common.xml and ardupilotmega.xml.
  const auto hb = wire_order({{"uint8_t", "type"},
                              {"uint8_t", "autopilot"},
                              {"uint8_t", "base_mode"},
                              {"uint32_t", "custom_mode"},
                              {"uint8_t", "system_status"},
                              {"uint8_t", "mavlink_version"}});
  EXPECT_EQ(hb[0].name, "custom_mode");
  EXPECT_EQ(crc_extra("HEARTBEAT", hb), Heartbeat::kCrcExtra);
  const auto od = wire_order({{"uint64_t", "time_usec"},
                              {"uint8_t", "sensor_type"},
                              {"uint16_t", "distances", 72},
                              {"uint8_t", "increment"},
                              {"uint16_t", "min_distance"},
                              {"uint16_t", "max_distance"}});
  const std::vector<std::string_view> od_order = {"time_usec",    "distances",   "min_distance",
                                                  "max_distance", "sensor_type", "increment"};
  for (size_t i = 0; i < od.size(); ++i) EXPECT_EQ(od[i].name, od_order[i]);
  EXPECT_EQ(crc_extra("OBSTACLE_DISTANCE", od), ObstacleDistance::kCrcExtra);
  const auto o3 = wire_order({{"uint32_t", "time_boot_ms"},
                              {"uint8_t", "sensor_type"},
                              {"uint8_t", "frame"},
                              {"uint16_t", "obstacle_id"},
                              {"float", "x"},
                              {"float", "y"},
                              {"float", "z"},
                              {"float", "min_distance"},
                              {"float", "max_distance"}});
  const std::vector<std::string_view> o3_order = {"time_boot_ms", "x",           "y",           "z",    "min_distance",
                                                  "max_distance", "obstacle_id", "sensor_type", "frame"};
  for (size_t i = 0; i < o3.size(); ++i) EXPECT_EQ(o3[i].name, o3_order[i]);
  EXPECT_EQ(crc_extra("OBSTACLE_DISTANCE_3D", o3), ObstacleDistance3d::kCrcExtra);
}

uint16_t u16_at(const Bytes& b, size_t o) { return static_cast<uint16_t>(b[o] | (b[o + 1] << 8)); }
uint32_t u32_at(const Bytes& b, size_t o) {
  return static_cast<uint32_t>(b[o]) | (static_cast<uint32_t>(b[o + 1]) << 8) |
         (static_cast<uint32_t>(b[o + 2]) << 16) | (static_cast<uint32_t>(b[o + 3]) << 24);
}
float f32_at(const Bytes& b, size_t o) {
  const uint32_t u = u32_at(b, o);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

TEST(MavlinkLayout, ObstacleDistanceOffsets) {
  ObstacleDistance m;
  m.time_usec = 0x0102030405060708ull;
  for (int i = 0; i < 72; ++i) m.distances[static_cast<size_t>(i)] = static_cast<uint16_t>(1000 + i);
  m.min_distance = 10;
  m.max_distance = 1000;
  m.sensor_type = 4;
  m.increment = 5;
  m.increment_f = 5.0f;
  m.angle_offset = -2.5f;
  m.frame = kMavFrameBodyFrd;
  const Bytes p = m.payload();
  ASSERT_EQ(p.size(), 167u);
  EXPECT_EQ(p[0], 0x08);
  EXPECT_EQ(p[7], 0x01);
  EXPECT_EQ(u16_at(p, 8), 1000);
  EXPECT_EQ(u16_at(p, 8 + 2 * 71), 1071);
  EXPECT_EQ(u16_at(p, 152), 10);
  EXPECT_EQ(u16_at(p, 154), 1000);
  EXPECT_EQ(p[156], 4);
  EXPECT_EQ(p[157], 5);
  EXPECT_EQ(f32_at(p, 158), 5.0f);
  EXPECT_EQ(f32_at(p, 162), -2.5f);
  EXPECT_EQ(p[166], 12);
  const Bytes f = encode_frame(ObstacleDistance::kId, ObstacleDistance::kCrcExtra, p, 7, 1, 196);
  ASSERT_EQ(f.size(), 10u + 167u + 2u);
  EXPECT_EQ(f[1], 167);
  EXPECT_EQ(f[4], 7);
  EXPECT_EQ(f[6], 196);
  EXPECT_EQ(f[7] | (f[8] << 8) | (f[9] << 16), 330);
}

TEST(MavlinkLayout, ObstacleDistance3dOffsetsAndTruncation) {
  ObstacleDistance3d m;
  m.time_boot_ms = 123456;
  m.x = 1.5f;
  m.y = -0.25f;
  m.z = 0.125f;
  m.min_distance = 0.1f;
  m.max_distance = 10.0f;
  m.obstacle_id = 513;
  m.sensor_type = 4;
  m.frame = 12;
  const Bytes p = m.payload();
  ASSERT_EQ(p.size(), 28u);
  EXPECT_EQ(u32_at(p, 0), 123456u);
  EXPECT_EQ(f32_at(p, 4), 1.5f);
  EXPECT_EQ(f32_at(p, 8), -0.25f);
  EXPECT_EQ(f32_at(p, 12), 0.125f);
  EXPECT_EQ(f32_at(p, 16), 0.1f);
  EXPECT_EQ(f32_at(p, 20), 10.0f);
  EXPECT_EQ(u16_at(p, 24), 513);
  EXPECT_EQ(p[26], 4);
  EXPECT_EQ(p[27], 12);
  EXPECT_EQ(encode_frame(ObstacleDistance3d::kId, ObstacleDistance3d::kCrcExtra, p, 0, 1, 1)[1], 28);
  // Trailing zeros are dropped: id 0, sensor 0, frame 0 -> 24 bytes; an all-zero payload keeps 1.
  m.obstacle_id = 0;
  m.sensor_type = 0;
  m.frame = 0;
  const Bytes t = encode_frame(ObstacleDistance3d::kId, ObstacleDistance3d::kCrcExtra, m.payload(), 0, 1, 1);
  EXPECT_EQ(t[1], 24);
  EXPECT_EQ(t.size(), 10u + 24u + 2u);
  const Bytes z = encode_frame(0, 50, Bytes(9, 0), 0, 1, 1);
  EXPECT_EQ(z[1], 1);
  EXPECT_EQ(z.size(), 13u);
}

PerceptionFrame frame_with_points(const std::vector<Vec3>& pts, double t) {
  PerceptionFrame f;
  f.t = t;
  f.body = level_body_frame(testing_scenes::camera_looking_along_x(Vec3(0, 0, 1)), Vec3::UnitZ(), Vec3(0, 0, 1));
  Obstacle o;
  o.id = 3;
  for (uint32_t i = 0; i < pts.size(); ++i) o.members.push_back(i);
  o.nearest_w = pts[0];
  o.centre_w = pts[0];
  o.distance_nearest = (pts[0] - Vec3(0, 0, 1)).norm();
  o.distance_centre = o.distance_nearest;
  f.obstacles.push_back(o);
  f.metres_per_map_unit = 0.5;
  return f;
}

Vec3 at_bearing(double az_deg, double range, double height) {
  // Camera at (0,0,1) looking along +x; right = -y.
  const double a = az_deg * kPi / 180.0;
  return Vec3(range * std::cos(a), -range * std::sin(a), 1.0 + height);
}

TEST(MavlinkSectors, FilledFromPointsInTheLevelledBodyFrame) {
  // Scale 0.5 m per map unit.
  const std::vector<Vec3> pts = {
      at_bearing(0.0, 4.0, 0.0),     // sector 0: 2 m = 200 cm
      at_bearing(1.0, 3.0, 0.0),     // sector 0 too (within +-2.5 deg): 150 cm wins
      at_bearing(12.4, 2.0, 0.1),    // sector 2 (10 +- 2.5): 100 cm, elevation ~5.7 deg ok
      at_bearing(-90.0, 6.0, 0.0),   // sector 54 (270 deg), outside the FOV: 300 cm
      at_bearing(45.0, 2.0, 1.0),    // elevation 26.6 deg > 15: ignored
      at_bearing(20.0, 30.0, 0.0),   // 15 m > max 10 m: ignored
      at_bearing(-10.0, 0.05, 0.0),  // 2.5 cm -> clamped to min 10 cm, sector 70
  };
  const PerceptionFrame f = frame_with_points(pts, 1.0);
  SectorConfig c;
  const ObstacleDistance m = make_obstacle_distance(f, pts, 0.5, c, kMavDistanceSensorUnknown);
  EXPECT_EQ(m.distances[0], 150);
  EXPECT_EQ(m.distances[2], 100);
  EXPECT_EQ(m.distances[54], 300);
  EXPECT_EQ(m.distances[70], 10);
  EXPECT_EQ(m.distances[9], kUnknownDistance);   // 45 deg: outside the 30 deg FOV, its point ignored
  EXPECT_EQ(m.distances[4], 1001);               // 20 deg: in the FOV, nothing within range -> clear
  EXPECT_EQ(m.distances[6], 1001);               // 30 deg: in the FOV (inclusive)
  EXPECT_EQ(m.distances[7], kUnknownDistance);   // 35 deg: outside, no point -> unknown
  EXPECT_EQ(m.distances[36], kUnknownDistance);  // behind
  EXPECT_EQ(m.distances[66], 1001);              // -30 deg
  EXPECT_EQ(m.time_usec, 1000000u);
  EXPECT_EQ(m.increment, 5);
  EXPECT_EQ(m.increment_f, 5.0f);
  EXPECT_EQ(m.frame, kMavFrameBodyFrd);
  EXPECT_EQ(m.min_distance, 10);
  EXPECT_EQ(m.max_distance, 1000);
  // fov_half_angle_deg = 0: never claim "clear".
  SectorConfig blind = c;
  blind.fov_half_angle_deg = 0.0;
  const ObstacleDistance b = make_obstacle_distance(f, pts, 0.5, blind, kMavDistanceSensorUnknown);
  EXPECT_EQ(b.distances[0], 150);
  EXPECT_EQ(b.distances[1], kUnknownDistance);
  EXPECT_EQ(b.distances[4], kUnknownDistance);

  const ObstacleDistance3d o3 = make_obstacle_distance_3d(f, f.obstacles[0], 0.5, c, 4, false);
  EXPECT_FLOAT_EQ(o3.x, 2.0f);  // forward 4 mu = 2 m
  EXPECT_NEAR(o3.y, 0.0f, 1e-6);
  EXPECT_NEAR(o3.z, 0.0f, 1e-6);
  EXPECT_EQ(o3.obstacle_id, 3);
  EXPECT_FLOAT_EQ(o3.max_distance, 10.0f);
  EXPECT_EQ(o3.time_boot_ms, 1000u);
}

class CaptureTransport final : public Transport {
 public:
  explicit CaptureTransport(std::vector<Bytes>* out) : out_(out) {}
  bool send(std::span<const uint8_t> d) override {
    out_->emplace_back(d.begin(), d.end());
    return true;
  }

 private:
  std::vector<Bytes>* out_;
};

uint32_t msgid_of(const Bytes& f) { return static_cast<uint32_t>(f[7] | (f[8] << 8) | (f[9] << 16)); }

TEST(MavlinkPublisher, TenHertzOnFrameTimeAndNothingWithoutScale) {
  std::vector<Bytes> sent;
  MavlinkConfig c;
  MavlinkPublisher pub(c, std::make_unique<CaptureTransport>(&sent));
  const std::vector<Vec3> pts = {at_bearing(0.0, 4.0, 0.0), at_bearing(3.0, 4.0, 0.0)};
  int od = 0, od3 = 0, hb = 0;
  for (int i = 0; i < 60; ++i) {  // 2 s at 30 Hz
    PerceptionFrame f = frame_with_points(pts, i / 30.0);
    for (const Bytes& b : pub.publish(f, pts)) {
      const uint32_t id = msgid_of(b);
      od += id == 330;
      od3 += id == 11037;
      hb += id == 0;
    }
  }
  EXPECT_EQ(od, 20);
  EXPECT_EQ(od3, 20);
  EXPECT_EQ(hb, 2);
  EXPECT_EQ(sent.size(), 42u);
  EXPECT_EQ(pub.stats().frames_sent, 42u);
  // Sequence numbers increase by one per frame.
  for (size_t i = 0; i < sent.size(); ++i) EXPECT_EQ(sent[i][4], static_cast<uint8_t>(i));
  // Without a scale only the heartbeat goes out.
  std::vector<Bytes> none;
  MavlinkPublisher pub2(c, std::make_unique<CaptureTransport>(&none));
  PerceptionFrame f = frame_with_points(pts, 0.0);
  f.metres_per_map_unit.reset();
  pub2.publish(f, pts);
  ASSERT_EQ(none.size(), 1u);
  EXPECT_EQ(msgid_of(none[0]), 0u);
  EXPECT_EQ(pub2.stats().skipped_no_scale, 1u);
}

TEST(MavlinkUdp, SendsToALocalSocketWithoutBlocking) {
  const int rx = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(rx, 0);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  sa.sin_port = 0;
  ASSERT_EQ(::bind(rx, reinterpret_cast<sockaddr*>(&sa), sizeof(sa)), 0);
  socklen_t len = sizeof(sa);
  ASSERT_EQ(::getsockname(rx, reinterpret_cast<sockaddr*>(&sa), &len), 0);
  MavlinkConfig c;
  c.enabled = true;
  c.port = ntohs(sa.sin_port);
  auto pub = MavlinkPublisher::open_udp(c);
  ASSERT_TRUE(pub.ok()) << pub.error().message;
  const std::vector<Vec3> pts = {at_bearing(0.0, 4.0, 0.0)};
  const auto frames = (*pub)->publish(frame_with_points(pts, 0.0), pts);
  ASSERT_EQ(frames.size(), 3u);  // heartbeat, OBSTACLE_DISTANCE, one OBSTACLE_DISTANCE_3D
  for (const Bytes& want : frames) {
    pollfd pfd{rx, POLLIN, 0};
    ASSERT_EQ(::poll(&pfd, 1, 2000), 1);
    Bytes got(300);
    const ssize_t n = ::recv(rx, got.data(), got.size(), 0);
    ASSERT_GT(n, 0);
    got.resize(static_cast<size_t>(n));
    EXPECT_EQ(got, want);
  }
  ::close(rx);
  EXPECT_FALSE(UdpTransport::open("localhost", 14550).ok());  // numeric only: no blocking lookups
  c.address = "10.0.0.300";
  const auto bad = MavlinkPublisher::open_udp(c);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("mavlink.address"), std::string::npos);
}

}  // namespace
}  // namespace aeroptam::perception::mavlink
