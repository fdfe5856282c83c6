// Writes the MAVLink 2 frames AeroPTAM's perception module sends, for an independent decoder
// (decode_check.mjs, npm node-mavlink) to check field by field.
//
// Usage: aeroptam_mavlink_write_frames <out_dir> [udp_port]
//   <out_dir>/frames.bin      the frames, back to back
//   <out_dir>/expected.json   [{"msgid","name","seq","sysid","compid","payload_length",
//                              "fields":{<XML field name>: value}}] in frame order; uint64 values
//                              as decimal strings, floats as the exact float value
//   udp_port                  also sends every frame, one datagram each, to 127.0.0.1:<port>
//                             through the module's non-blocking UdpTransport
// The frames come from a scripted flight (a box ahead, a wall to the right) through
// Perception and make_obstacle_distance[_3d], plus hand-made edge cases (64-bit time, negative
// coordinates, an all-zero tail that MAVLink 2 truncates).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "aeroptam/perception/mavlink.hpp"
#include "aeroptam/perception/perception.hpp"

namespace perc = aeroptam::perception;
namespace mav = aeroptam::perception::mavlink;
using aeroptam::Vec3;
using nlohmann::json;

namespace {

struct Out {
  std::vector<std::vector<uint8_t>> frames;
  json expected = json::array();
  uint8_t seq = 0;
  void add(uint32_t msgid, uint8_t extra, const char* name, const std::vector<uint8_t>& payload, json fields) {
    const uint8_t sysid = 1;
    const uint8_t compid = mav::kMavCompIdObstacleAvoidance;
    std::vector<uint8_t> f = mav::encode_frame(msgid, extra, payload, seq, sysid, compid);
    expected.push_back({{"msgid", msgid},
                        {"name", name},
                        {"seq", seq},
                        {"sysid", sysid},
                        {"compid", compid},
                        {"payload_length", f[1]},
                        {"fields", std::move(fields)}});
    frames.push_back(std::move(f));
    ++seq;
  }
  void add(const mav::Heartbeat& m) {
    add(mav::Heartbeat::kId, mav::Heartbeat::kCrcExtra, "HEARTBEAT", m.payload(),
        {{"custom_mode", m.custom_mode},
         {"type", m.type},
         {"autopilot", m.autopilot},
         {"base_mode", m.base_mode},
         {"system_status", m.system_status},
         {"mavlink_version", m.mavlink_version}});
  }
  void add(const mav::ObstacleDistance& m) {
    add(mav::ObstacleDistance::kId, mav::ObstacleDistance::kCrcExtra, "OBSTACLE_DISTANCE", m.payload(),
        {{"time_usec", std::to_string(m.time_usec)},
         {"sensor_type", m.sensor_type},
         {"distances", m.distances},
         {"increment", m.increment},
         {"min_distance", m.min_distance},
         {"max_distance", m.max_distance},
         {"increment_f", static_cast<double>(m.increment_f)},
         {"angle_offset", static_cast<double>(m.angle_offset)},
         {"frame", m.frame}});
  }
  void add(const mav::ObstacleDistance3d& m) {
    add(mav::ObstacleDistance3d::kId, mav::ObstacleDistance3d::kCrcExtra, "OBSTACLE_DISTANCE_3D", m.payload(),
        {{"time_boot_ms", m.time_boot_ms},
         {"sensor_type", m.sensor_type},
         {"frame", m.frame},
         {"obstacle_id", m.obstacle_id},
         {"x", static_cast<double>(m.x)},
         {"y", static_cast<double>(m.y)},
         {"z", static_cast<double>(m.z)},
         {"min_distance", static_cast<double>(m.min_distance)},
         {"max_distance", static_cast<double>(m.max_distance)}});
  }
};

aeroptam::SE3 camera_along_x(const Vec3& p) {
  aeroptam::Mat3 R;
  R.col(0) = Vec3(0, -1, 0);
  R.col(1) = Vec3(0, 0, -1);
  R.col(2) = Vec3(1, 0, 0);
  return aeroptam::SE3(aeroptam::SO3::from_matrix(R), p);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: %s <out_dir> [udp_port]\n", argv[0]);
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);

  // A scripted flight: a box 4 units ahead, a wall 3 units to the right; 0.25 m per map unit.
  std::vector<Vec3> pts;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 300; ++i) pts.push_back(Vec3(4.0, 0.0, 1.0) + Vec3(0.3 * u(rng), 0.3 * u(rng), 0.4 * u(rng)));
  for (int i = 0; i < 400; ++i) pts.push_back(Vec3(2.0 + 2.0 * u(rng), -3.0, 1.0 + 0.5 * u(rng)));
  perc::PerceptionConfig cfg;
  cfg.detector.kind = perc::DetectorKind::kEuclidean;
  cfg.detector.euclidean.tolerance = 0.5;
  cfg.scale.metres_per_map_unit = 0.25;
  perc::Perception perception(cfg);
  perc::PerceptionFrame frame;
  for (int i = 0; i < 5; ++i) {
    perc::PerceptionInput in;
    in.t = 12.5 + i / 30.0;
    in.frame_index = i;
    in.points_w = pts;
    in.T_w_c = camera_along_x(Vec3(0.02 * i, 0, 1));
    frame = perception.process(in);
  }
  if (frame.obstacles.size() < 2) {
    std::fprintf(stderr, "scene produced %zu obstacles, expected 2\n", frame.obstacles.size());
    return 1;
  }

  Out out;
  out.add(mav::Heartbeat{});
  mav::SectorConfig sectors;
  sectors.fov_half_angle_deg = 60.0;
  out.add(mav::make_obstacle_distance(frame, pts, 0.25, sectors, mav::kMavDistanceSensorUnknown));
  for (const perc::Obstacle& o : frame.obstacles) {
    out.add(mav::make_obstacle_distance_3d(frame, o, 0.25, sectors, mav::kMavDistanceSensorUnknown, false));
    out.add(mav::make_obstacle_distance_3d(frame, o, 0.25, sectors, mav::kMavDistanceSensorUnknown, true));
  }
  // Edge cases.
  mav::Heartbeat hb;
  hb.custom_mode = 0xDEADBEEF;
  hb.base_mode = 0x81;
  out.add(hb);
  mav::ObstacleDistance od;
  od.time_usec = (uint64_t{1} << 60) + 12345;  // beyond 2^53: checks 64-bit handling
  od.distances.fill(mav::kUnknownDistance);
  od.distances[0] = 0;
  od.distances[35] = 1234;
  od.distances[71] = 65534;
  od.min_distance = 20;
  od.max_distance = 65533;
  od.sensor_type = 0;
  od.increment = 5;
  od.increment_f = 5.0f;
  od.angle_offset = -2.5f;
  out.add(od);
  mav::ObstacleDistance od_tail = od;  // extensions zero: the frame is truncated to 158 bytes or less
  od_tail.increment_f = 0.0f;
  od_tail.angle_offset = 0.0f;
  od_tail.frame = 0;
  od_tail.increment = 0;
  od_tail.sensor_type = 0;
  out.add(od_tail);
  mav::ObstacleDistance3d o3;
  o3.time_boot_ms = 4294967295u;
  o3.x = -1.25f;
  o3.y = 3.0e-3f;
  o3.z = -0.5f;
  o3.min_distance = 0.1f;
  o3.max_distance = 10.0f;
  o3.obstacle_id = 0;
  o3.sensor_type = 0;
  o3.frame = 0;  // trailing zeros truncated
  out.add(o3);

  {
    std::ofstream f(dir / "frames.bin", std::ios::binary);
    for (const auto& fr : out.frames)
      f.write(reinterpret_cast<const char*>(fr.data()), static_cast<std::streamsize>(fr.size()));
    if (!f) {
      std::fprintf(stderr, "%s: cannot write\n", (dir / "frames.bin").c_str());
      return 1;
    }
  }
  {
    std::ofstream f(dir / "expected.json");
    f << out.expected.dump(1) << "\n";
    if (!f) {
      std::fprintf(stderr, "%s: cannot write\n", (dir / "expected.json").c_str());
      return 1;
    }
  }
  if (argc == 3) {
    auto udp = mav::UdpTransport::open("127.0.0.1", static_cast<uint16_t>(std::stoi(argv[2])));
    if (!udp) {
      std::fprintf(stderr, "%s\n", udp.error().message.c_str());
      return 1;
    }
    for (const auto& fr : out.frames)
      if (!(*udp)->send(fr)) {
        std::fprintf(stderr, "UDP send dropped a frame\n");
        return 1;
      }
  }
  std::printf("%zu frames\n", out.frames.size());
  return 0;
}
