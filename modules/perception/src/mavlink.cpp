#include "aeroptam/perception/mavlink.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

namespace aeroptam::perception::mavlink {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

class Writer {
 public:
  explicit Writer(size_t n) { bytes_.reserve(n); }
  void u8(uint8_t v) { bytes_.push_back(v); }
  void u16(uint16_t v) {
    u8(static_cast<uint8_t>(v & 0xFF));
    u8(static_cast<uint8_t>(v >> 8));
  }
  void u32(uint32_t v) {
    for (int i = 0; i < 4; ++i) u8(static_cast<uint8_t>((v >> (8 * i)) & 0xFF));
  }
  void u64(uint64_t v) {
    for (int i = 0; i < 8; ++i) u8(static_cast<uint8_t>((v >> (8 * i)) & 0xFF));
  }
  void f32(float v) {
    uint32_t u = 0;
    static_assert(sizeof(u) == sizeof(v));
    std::memcpy(&u, &v, sizeof(u));
    u32(u);
  }
  std::vector<uint8_t> take() { return std::move(bytes_); }

 private:
  std::vector<uint8_t> bytes_;
};

size_t type_size(std::string_view type) {
  if (type == "uint64_t" || type == "int64_t" || type == "double") return 8;
  if (type == "uint32_t" || type == "int32_t" || type == "float") return 4;
  if (type == "uint16_t" || type == "int16_t") return 2;
  return 1;  // uint8_t, int8_t, char
}

double wrap_180(double deg) {
  double a = std::fmod(deg + 180.0, 360.0);
  if (a < 0.0) a += 360.0;
  return a - 180.0;
}

Error field_error(const std::string& field, const std::string& what) {
  return make_error("", "mavlink." + field, what);
}

}  // namespace

uint16_t crc_accumulate(uint8_t byte, uint16_t crc) {
  uint8_t tmp = static_cast<uint8_t>(byte ^ static_cast<uint8_t>(crc & 0xFF));
  tmp = static_cast<uint8_t>(tmp ^ static_cast<uint8_t>(tmp << 4));
  return static_cast<uint16_t>((crc >> 8) ^ (static_cast<uint16_t>(tmp) << 8) ^ (static_cast<uint16_t>(tmp) << 3) ^
                               (tmp >> 4));
}

uint16_t crc16(std::span<const uint8_t> bytes, uint16_t crc) {
  for (uint8_t b : bytes) crc = crc_accumulate(b, crc);
  return crc;
}

std::vector<FieldDef> wire_order(std::vector<FieldDef> fields) {
  std::stable_sort(fields.begin(), fields.end(),
                   [](const FieldDef& a, const FieldDef& b) { return type_size(a.type) > type_size(b.type); });
  return fields;
}

uint8_t crc_extra(std::string_view message_name, std::span<const FieldDef> fields) {
  uint16_t crc = 0xFFFF;
  auto add = [&](std::string_view s) {
    for (char c : s) crc = crc_accumulate(static_cast<uint8_t>(c), crc);
    crc = crc_accumulate(static_cast<uint8_t>(' '), crc);
  };
  add(message_name);
  for (const FieldDef& f : fields) {
    add(f.type);
    add(f.name);
    if (f.array_length > 0) crc = crc_accumulate(f.array_length, crc);
  }
  return static_cast<uint8_t>((crc & 0xFF) ^ (crc >> 8));
}

std::vector<uint8_t> encode_frame(uint32_t msgid, uint8_t extra, std::span<const uint8_t> payload, uint8_t seq,
                                  uint8_t sysid, uint8_t compid) {
  AEROPTAM_CHECK(payload.size() <= 255, "MAVLink payload longer than 255 bytes");
  AEROPTAM_CHECK(msgid < (1u << 24), "MAVLink message id needs more than 24 bits");
  size_t len = payload.size();
  while (len > 1 && payload[len - 1] == 0) --len;  // MAVLink 2 truncation; the first byte stays
  if (payload.empty()) len = 0;
  std::vector<uint8_t> f;
  f.reserve(10 + len + 2);
  f.push_back(kMagicV2);
  f.push_back(static_cast<uint8_t>(len));
  f.push_back(0);  // incompat flags: unsigned
  f.push_back(0);  // compat flags
  f.push_back(seq);
  f.push_back(sysid);
  f.push_back(compid);
  f.push_back(static_cast<uint8_t>(msgid & 0xFF));
  f.push_back(static_cast<uint8_t>((msgid >> 8) & 0xFF));
  f.push_back(static_cast<uint8_t>((msgid >> 16) & 0xFF));
  f.insert(f.end(), payload.begin(), payload.begin() + static_cast<std::ptrdiff_t>(len));
  uint16_t crc = crc16(std::span<const uint8_t>(f).subspan(1));
  crc = crc_accumulate(extra, crc);
  f.push_back(static_cast<uint8_t>(crc & 0xFF));
  f.push_back(static_cast<uint8_t>(crc >> 8));
  return f;
}

std::vector<uint8_t> Heartbeat::payload() const {
  Writer w(9);
  w.u32(custom_mode);
  w.u8(type);
  w.u8(autopilot);
  w.u8(base_mode);
  w.u8(system_status);
  w.u8(mavlink_version);
  return w.take();
}

std::vector<uint8_t> ObstacleDistance::payload() const {
  Writer w(167);
  w.u64(time_usec);
  for (uint16_t d : distances) w.u16(d);
  w.u16(min_distance);
  w.u16(max_distance);
  w.u8(sensor_type);
  w.u8(increment);
  w.f32(increment_f);  // extensions, in XML order
  w.f32(angle_offset);
  w.u8(frame);
  return w.take();
}

std::vector<uint8_t> ObstacleDistance3d::payload() const {
  Writer w(28);
  w.u32(time_boot_ms);
  w.f32(x);
  w.f32(y);
  w.f32(z);
  w.f32(min_distance);
  w.f32(max_distance);
  w.u16(obstacle_id);
  w.u8(sensor_type);
  w.u8(frame);
  return w.take();
}

// ---------------------------------------------------------------------------------------------
Status SectorConfig::validate() const {
  if (!(increment_deg > 0.0) || std::abs(increment_deg * ObstacleDistance::kSectors - 360.0) > 1e-9)
    return field_error("sectors.increment_deg", "expected 5 (72 sectors must cover 360 degrees)");
  if (!std::isfinite(angle_offset_deg)) return field_error("sectors.angle_offset_deg", "expected a finite angle");
  if (max_distance_cm <= min_distance_cm || max_distance_cm >= kUnknownDistance - 1)
    return field_error("sectors.max_distance_cm", "expected min_distance_cm < max_distance_cm < 65534");
  if (!(fov_half_angle_deg >= 0.0 && fov_half_angle_deg <= 180.0))
    return field_error("sectors.fov_half_angle_deg", "expected in [0, 180]");
  if (!(max_elevation_deg > 0.0 && max_elevation_deg <= 90.0))
    return field_error("sectors.max_elevation_deg", "expected in (0, 90]");
  return {};
}

ObstacleDistance make_obstacle_distance(const PerceptionFrame& frame, std::span<const Vec3> points_w,
                                        double metres_per_map_unit, const SectorConfig& c, uint8_t sensor_type) {
  AEROPTAM_CHECK(metres_per_map_unit > 0.0, "OBSTACLE_DISTANCE needs a metric scale");
  ObstacleDistance m;
  m.time_usec = frame.t > 0.0 ? static_cast<uint64_t>(std::llround(frame.t * 1e6)) : 0;
  m.min_distance = c.min_distance_cm;
  m.max_distance = c.max_distance_cm;
  m.sensor_type = sensor_type;
  m.increment = static_cast<uint8_t>(std::lround(c.increment_deg));
  m.increment_f = static_cast<float>(c.increment_deg);
  m.angle_offset = static_cast<float>(c.angle_offset_deg);
  m.frame = kMavFrameBodyFrd;
  for (int i = 0; i < ObstacleDistance::kSectors; ++i) {
    const double centre = wrap_180(c.angle_offset_deg + i * c.increment_deg);
    const bool seen = c.fov_half_angle_deg > 0.0 && std::abs(centre) <= c.fov_half_angle_deg;
    m.distances[static_cast<size_t>(i)] = seen ? static_cast<uint16_t>(c.max_distance_cm + 1) : kUnknownDistance;
  }
  const double max_elev = c.max_elevation_deg;
  auto add_point = [&](const Vec3& p_w) {
    const Vec3 p_b = frame.body.to_body(p_w);
    const double r_mu = std::hypot(p_b.x(), p_b.y());
    if (std::abs(std::atan2(-p_b.z(), r_mu) * kRadToDeg) > max_elev) return;
    const double cm = r_mu * metres_per_map_unit * 100.0;
    if (!(cm <= c.max_distance_cm)) return;
    const double az = azimuth_of(p_b) * kRadToDeg;
    double rel = std::fmod(az - c.angle_offset_deg + 0.5 * c.increment_deg, 360.0);
    if (rel < 0.0) rel += 360.0;
    const auto i = static_cast<size_t>(std::floor(rel / c.increment_deg)) % ObstacleDistance::kSectors;
    const auto v = static_cast<uint16_t>(std::max<double>(c.min_distance_cm, std::round(cm)));
    uint16_t& slot = m.distances[i];
    if (slot > c.max_distance_cm || v < slot) slot = v;  // clear/unknown replaced, else keep the minimum
  };
  if (c.all_points) {
    for (const Vec3& p : points_w) add_point(p);
  } else {
    for (const Obstacle& o : frame.obstacles)
      for (uint32_t i : o.members)
        if (i < points_w.size()) add_point(points_w[i]);
  }
  return m;
}

ObstacleDistance3d make_obstacle_distance_3d(const PerceptionFrame& frame, const Obstacle& o,
                                             double metres_per_map_unit, const SectorConfig& c, uint8_t sensor_type,
                                             bool use_centre) {
  ObstacleDistance3d m;
  m.time_boot_ms =
      frame.t > 0.0 ? static_cast<uint32_t>(static_cast<uint64_t>(std::llround(frame.t * 1e3)) & 0xFFFFFFFFu) : 0;
  const Vec3 p_b = frame.body.to_body(use_centre ? o.centre_w : o.nearest_w) * metres_per_map_unit;
  m.x = static_cast<float>(p_b.x());
  m.y = static_cast<float>(p_b.y());
  m.z = static_cast<float>(p_b.z());
  m.min_distance = static_cast<float>(c.min_distance_cm / 100.0);
  m.max_distance = static_cast<float>(c.max_distance_cm / 100.0);
  m.obstacle_id = o.id >= 0 ? static_cast<uint16_t>(o.id % 0xFFFF) : 0xFFFF;
  m.sensor_type = sensor_type;
  m.frame = kMavFrameBodyFrd;
  return m;
}

// ---------------------------------------------------------------------------------------------
Result<std::unique_ptr<UdpTransport>> UdpTransport::open(const std::string& address, uint16_t port) {
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(port);
  if (inet_pton(AF_INET, address.c_str(), &sa.sin_addr) != 1)
    return make_error("", "mavlink.address", "expected a numeric IPv4 address, got \"" + address + "\"");
  if (port == 0) return make_error("", "mavlink.port", "expected 1..65535");
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) return make_error("", "mavlink", std::string("cannot open a UDP socket: ") + std::strerror(errno));
  return std::unique_ptr<UdpTransport>(new UdpTransport(fd, &sa, sizeof(sa)));
}

UdpTransport::UdpTransport(int fd, const void* addr, size_t addr_len) : fd_(fd), addr_len_(addr_len) {
  AEROPTAM_CHECK(addr_len <= addr_.size(), "socket address too long");
  std::memcpy(addr_.data(), addr, addr_len);
}

UdpTransport::~UdpTransport() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpTransport::send(std::span<const uint8_t> datagram) {
  sockaddr_in sa{};
  std::memcpy(&sa, addr_.data(), sizeof(sa));
  const ssize_t n = ::sendto(fd_, datagram.data(), datagram.size(), MSG_DONTWAIT | MSG_NOSIGNAL,
                             reinterpret_cast<const sockaddr*>(&sa), static_cast<socklen_t>(addr_len_));
  return n == static_cast<ssize_t>(datagram.size());
}

// ---------------------------------------------------------------------------------------------
Status MavlinkConfig::validate() const {
  if (!(rate_hz > 0.0 && rate_hz <= 100.0)) return field_error("rate_hz", "expected in (0, 100]");
  if (enabled && port == 0) return field_error("port", "expected 1..65535");
  in_addr a{};
  if (enabled && inet_pton(AF_INET, address.c_str(), &a) != 1)
    return field_error("address", "expected a numeric IPv4 address");
  return sectors.validate();
}

MavlinkPublisher::MavlinkPublisher(MavlinkConfig config, std::unique_ptr<Transport> transport)
    : config_(std::move(config)), transport_(std::move(transport)) {
  const Status s = config_.sectors.validate();
  AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
  AEROPTAM_CHECK(transport_ != nullptr, "MavlinkPublisher needs a transport");
}

Result<std::unique_ptr<MavlinkPublisher>> MavlinkPublisher::open_udp(const MavlinkConfig& config) {
  if (Status s = config.validate(); !s) return s.error();
  auto t = UdpTransport::open(config.address, config.port);
  if (!t) return t.error();
  return std::make_unique<MavlinkPublisher>(config, std::move(t).value());
}

void MavlinkPublisher::emit(uint32_t msgid, uint8_t extra, const std::vector<uint8_t>& payload,
                            std::vector<std::vector<uint8_t>>& out) {
  std::vector<uint8_t> f = encode_frame(msgid, extra, payload, seq_++, config_.system_id, config_.component_id);
  if (transport_->send(f)) {
    ++stats_.frames_sent;
  } else {
    ++stats_.frames_dropped;
  }
  out.push_back(std::move(f));
}

std::vector<std::vector<uint8_t>> MavlinkPublisher::publish(const PerceptionFrame& frame,
                                                            std::span<const Vec3> points_w) {
  std::vector<std::vector<uint8_t>> out;
  // Periods on frame timestamps; 1 us slack absorbs rounding of 10 Hz multiples.
  auto due = [&](std::optional<double>& last, double period) {
    if (last && frame.t < *last) last.reset();  // time went backwards: a new run
    if (last && frame.t - *last < period - 1e-6) return false;
    last = frame.t;
    return true;
  };
  if (config_.send_heartbeat && due(last_heartbeat_t_, 1.0))
    emit(Heartbeat::kId, Heartbeat::kCrcExtra, Heartbeat{}.payload(), out);
  if (!(config_.send_obstacle_distance || config_.send_obstacle_distance_3d)) return out;
  if (!due(last_obstacles_t_, 1.0 / config_.rate_hz)) return out;
  if (!frame.metres_per_map_unit || !(*frame.metres_per_map_unit > 0.0)) {
    ++stats_.skipped_no_scale;
    return out;
  }
  const double s = *frame.metres_per_map_unit;
  if (config_.send_obstacle_distance) {
    const ObstacleDistance m = make_obstacle_distance(frame, points_w, s, config_.sectors, config_.sensor_type);
    emit(ObstacleDistance::kId, ObstacleDistance::kCrcExtra, m.payload(), out);
  }
  if (config_.send_obstacle_distance_3d) {
    const double max_m = config_.sectors.max_distance_cm / 100.0;
    for (const Obstacle& o : frame.obstacles) {
      const double d = (config_.obstacle_3d_use_centre ? o.distance_centre : o.distance_nearest) * s;
      if (!(d <= max_m)) continue;
      const ObstacleDistance3d m =
          make_obstacle_distance_3d(frame, o, s, config_.sectors, config_.sensor_type, config_.obstacle_3d_use_centre);
      emit(ObstacleDistance3d::kId, ObstacleDistance3d::kCrcExtra, m.payload(), out);
    }
  }
  return out;
}

}  // namespace aeroptam::perception::mavlink
