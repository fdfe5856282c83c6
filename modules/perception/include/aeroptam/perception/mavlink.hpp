#pragma once
// MAVLink 2 output of the obstacles, for autopilots (PX4 collision prevention, ArduPilot
// AP_Proximity), over UDP. A hand-written encoder for the three messages we send; no generated
// MAVLink headers are needed.
//
// Responsible for: the MAVLink 2 frame (unsigned), CRC-16/MCRF4XX with CRC_EXTRA, the payloads of
// HEARTBEAT (0), OBSTACLE_DISTANCE (330, common.xml) and OBSTACLE_DISTANCE_3D (11037,
// ardupilotmega.xml), filling the 72 sectors from a PerceptionFrame, rate limiting, and a
// non-blocking UDP sender. Not responsible for: receiving or parsing MAVLink, signing, MAVLink 1.
// The system core never includes this header (STYLE.md: MAVLink subscribes to the outputs).
//
// Frame layout (MAVLink 2): 0xFD, payload length, incompat flags (0), compat flags (0), seq,
// sysid, compid, msgid (3 bytes, little endian), payload, CRC (2 bytes, little endian). The CRC
// runs over every byte after 0xFD up to the end of the payload, then over the message's
// CRC_EXTRA byte. Trailing zero bytes of the payload are dropped (the first byte always stays);
// the receiver pads them back with zeros.
//
// Wire order of the fields (the XML order is not the wire order): the base fields sorted by the
// size of their type, largest first (stable; arrays sort by their element type), then the
// extension fields in XML order, unsorted. CRC_EXTRA is the CRC-16/MCRF4XX of "NAME " followed by
// "type name " for each base field in wire order (plus one byte with the array length for
// arrays), folded to one byte as (crc & 0xFF) ^ (crc >> 8). crc_extra() computes it from a field
// list and the tests check it against the values below.
//   HEARTBEAT (0), CRC_EXTRA 50, 9 bytes:
//     uint32 custom_mode, uint8 type, uint8 autopilot, uint8 base_mode, uint8 system_status,
//     uint8 mavlink_version.
//   OBSTACLE_DISTANCE (330), CRC_EXTRA 23, 158 base + 9 extension bytes = 167:
//     @0 uint64 time_usec, @8 uint16 distances[72], @152 uint16 min_distance,
//     @154 uint16 max_distance, @156 uint8 sensor_type, @157 uint8 increment,
//     extensions: @158 float increment_f, @162 float angle_offset, @166 uint8 frame.
//   OBSTACLE_DISTANCE_3D (11037), CRC_EXTRA 130, 28 bytes:
//     @0 uint32 time_boot_ms, @4 float x, @8 float y, @12 float z, @16 float min_distance,
//     @20 float max_distance, @24 uint16 obstacle_id, @26 uint8 sensor_type, @27 uint8 frame.
//   (XML order of 11037: time_boot_ms, sensor_type, frame, obstacle_id, x, y, z, min_distance,
//    max_distance.)
//
// Sectors (OBSTACLE_DISTANCE, MAV_FRAME_BODY_FRD): element i covers the heading
// angle_offset + i * increment (degrees, 0 = forward, clockwise positive) +- increment / 2, in the
// levelled body frame (types.hpp). A point counts when its elevation is within
// max_elevation_deg of the horizontal plane and its horizontal range is within max_distance;
// the element holds the smallest range in centimetres (clamped up to min_distance). An element
// without such a point is "clear" (max_distance + 1) if it lies within the camera's horizontal
// field of view (fov_half_angle_deg), else unknown (UINT16_MAX). Caveat: a monocular map has
// no points on textureless surfaces, so "clear" means "no mapped structure"; set
// fov_half_angle_deg = 0 to never claim clear. Distances need a metric scale: without one
// (PerceptionFrame::metres_per_map_unit empty) no obstacle message is sent (the heartbeat still
// is) and skipped_no_scale counts it.
//
// Thread: a publisher is used by one thread; send() never blocks (non-blocking socket; a full
// socket buffer drops the datagram and counts it).
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "aeroptam/core/result.hpp"
#include "aeroptam/perception/perception.hpp"

namespace aeroptam::perception::mavlink {

constexpr uint8_t kMagicV2 = 0xFD;
constexpr uint8_t kMavFrameBodyFrd = 12;              // MAV_FRAME_BODY_FRD
constexpr uint8_t kMavDistanceSensorUnknown = 4;      // MAV_DISTANCE_SENSOR_UNKNOWN
constexpr uint8_t kMavTypeOnboardController = 18;     // MAV_TYPE_ONBOARD_CONTROLLER
constexpr uint8_t kMavAutopilotInvalid = 8;           // MAV_AUTOPILOT_INVALID
constexpr uint8_t kMavStateActive = 4;                // MAV_STATE_ACTIVE
constexpr uint8_t kMavCompIdObstacleAvoidance = 196;  // MAV_COMP_ID_OBSTACLE_AVOIDANCE
constexpr uint16_t kUnknownDistance = 0xFFFF;         // UINT16_MAX: unknown / not used

/// One step of CRC-16/MCRF4XX (MAVLink's "X.25" CRC: reflected poly 0x1021, init 0xFFFF, no xorout).
uint16_t crc_accumulate(uint8_t byte, uint16_t crc);
uint16_t crc16(std::span<const uint8_t> bytes, uint16_t crc = 0xFFFF);

/// A base (non-extension) field as written in the XML, for crc_extra().
struct FieldDef {
  std::string_view type;  ///< XML type without array suffix, e.g. "uint16_t" ("uint8_t_mavlink_version" is "uint8_t")
  std::string_view name;
  uint8_t array_length = 0;  ///< 0 for scalars
};
/// Sorts the fields into wire order (stable, by type size, largest first).
std::vector<FieldDef> wire_order(std::vector<FieldDef> xml_order_base_fields);
/// CRC_EXTRA from the message name and its base fields in wire order.
uint8_t crc_extra(std::string_view message_name, std::span<const FieldDef> wire_order_fields);

/// A complete MAVLink 2 frame (trailing zeros of the payload truncated, at least one byte kept).
std::vector<uint8_t> encode_frame(uint32_t msgid, uint8_t crc_extra, std::span<const uint8_t> payload, uint8_t seq,
                                  uint8_t sysid, uint8_t compid);

struct Heartbeat {
  static constexpr uint32_t kId = 0;
  static constexpr uint8_t kCrcExtra = 50;
  uint32_t custom_mode = 0;
  uint8_t type = kMavTypeOnboardController;
  uint8_t autopilot = kMavAutopilotInvalid;
  uint8_t base_mode = 0;
  uint8_t system_status = kMavStateActive;
  uint8_t mavlink_version = 3;
  std::vector<uint8_t> payload() const;  ///< 9 bytes, wire order
};

struct ObstacleDistance {
  static constexpr uint32_t kId = 330;
  static constexpr uint8_t kCrcExtra = 23;
  static constexpr int kSectors = 72;
  uint64_t time_usec = 0;
  std::array<uint16_t, kSectors> distances{};  ///< cm; see the header comment
  uint16_t min_distance = 0;                   ///< cm
  uint16_t max_distance = 0;                   ///< cm
  uint8_t sensor_type = kMavDistanceSensorUnknown;
  uint8_t increment = 0;      ///< degrees (ignored by receivers when increment_f != 0)
  float increment_f = 0.0f;   ///< degrees
  float angle_offset = 0.0f;  ///< degrees, heading of element 0
  uint8_t frame = kMavFrameBodyFrd;
  std::vector<uint8_t> payload() const;  ///< 167 bytes, wire order (before truncation)
};

struct ObstacleDistance3d {
  static constexpr uint32_t kId = 11037;
  static constexpr uint8_t kCrcExtra = 130;
  uint32_t time_boot_ms = 0;
  float x = 0.0f, y = 0.0f, z = 0.0f;  ///< m, in `frame` (FRD: forward, right, down)
  float min_distance = 0.0f;           ///< m
  float max_distance = 0.0f;           ///< m
  uint16_t obstacle_id = 0xFFFF;
  uint8_t sensor_type = kMavDistanceSensorUnknown;
  uint8_t frame = kMavFrameBodyFrd;
  std::vector<uint8_t> payload() const;  ///< 28 bytes, wire order
};

struct SectorConfig {
  double increment_deg = 5.0;     ///< 72 x 5 = 360 degrees
  double angle_offset_deg = 0.0;  ///< element 0 centred on forward
  uint16_t min_distance_cm = 10;
  uint16_t max_distance_cm = 1000;
  double fov_half_angle_deg = 30.0;
  double max_elevation_deg = 15.0;
  /// false: only points of the frame's obstacles; true: every map point.
  bool all_points = false;
  Status validate() const;
};

/// Fills OBSTACLE_DISTANCE from a frame (see the header comment); metres_per_map_unit > 0.
ObstacleDistance make_obstacle_distance(const PerceptionFrame& frame, std::span<const Vec3> points_w,
                                        double metres_per_map_unit, const SectorConfig& config, uint8_t sensor_type);
/// One OBSTACLE_DISTANCE_3D for an obstacle: its nearest point (use_centre = false) or centre in the
/// levelled FRD body frame, in metres.
ObstacleDistance3d make_obstacle_distance_3d(const PerceptionFrame& frame, const Obstacle& obstacle,
                                             double metres_per_map_unit, const SectorConfig& config,
                                             uint8_t sensor_type, bool use_centre);

/// Where frames go. send() must not block.
class Transport {
 public:
  virtual ~Transport() = default;
  /// false when the datagram was dropped (buffer full, no route...).
  virtual bool send(std::span<const uint8_t> datagram) = 0;
};

/// Non-blocking UDP to a numeric IPv4 address (no name lookup, which could block).
class UdpTransport final : public Transport {
 public:
  static Result<std::unique_ptr<UdpTransport>> open(const std::string& address, uint16_t port);
  ~UdpTransport() override;
  UdpTransport(const UdpTransport&) = delete;
  UdpTransport& operator=(const UdpTransport&) = delete;
  bool send(std::span<const uint8_t> datagram) override;

 private:
  UdpTransport(int fd, const void* addr, size_t addr_len);
  int fd_ = -1;
  std::array<uint8_t, 32> addr_{};
  size_t addr_len_ = 0;
};

struct MavlinkConfig {
  bool enabled = false;  ///< off by default
  std::string address = "127.0.0.1";
  uint16_t port = 14550;
  uint8_t system_id = 1;
  uint8_t component_id = kMavCompIdObstacleAvoidance;
  double rate_hz = 10.0;       ///< OBSTACLE_DISTANCE (and the 3D batch) rate, on frame timestamps
  bool send_heartbeat = true;  ///< 1 Hz HEARTBEAT so that routers and GCSs see the component
  bool send_obstacle_distance = true;
  bool send_obstacle_distance_3d = true;
  bool obstacle_3d_use_centre = false;  ///< false: the cluster's nearest point (safer for big objects)
  uint8_t sensor_type = kMavDistanceSensorUnknown;
  SectorConfig sectors{};
  Status validate() const;
};

struct MavlinkStats {
  size_t frames_sent = 0;
  size_t frames_dropped = 0;
  size_t skipped_no_scale = 0;  ///< publish periods skipped because no metric scale was known
};

/// Turns perception frames into MAVLink frames at the configured rate (frame timestamps, so
/// replays are deterministic). Owns its transport.
class MavlinkPublisher {
 public:
  MavlinkPublisher(MavlinkConfig config, std::unique_ptr<Transport> transport);
  /// A publisher on UdpTransport::open(config.address, config.port).
  static Result<std::unique_ptr<MavlinkPublisher>> open_udp(const MavlinkConfig& config);
  /// Sends what is due at frame.t; points_w: the snapshot the frame was computed from.
  /// Returns the encoded frames sent this call (for tests and logs).
  std::vector<std::vector<uint8_t>> publish(const PerceptionFrame& frame, std::span<const Vec3> points_w);
  const MavlinkStats& stats() const { return stats_; }

 private:
  void emit(uint32_t msgid, uint8_t crc_extra, const std::vector<uint8_t>& payload,
            std::vector<std::vector<uint8_t>>& out);
  MavlinkConfig config_;
  std::unique_ptr<Transport> transport_;
  MavlinkStats stats_;
  uint8_t seq_ = 0;
  std::optional<double> last_obstacles_t_;
  std::optional<double> last_heartbeat_t_;
};

}  // namespace aeroptam::perception::mavlink
