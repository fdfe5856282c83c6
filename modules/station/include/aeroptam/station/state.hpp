#pragma once
// The ground station's JSON documents (docs/station-protocol.md): the live state of one frame
// and the map. Pure functions of plain data, so they are tested without a server.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/core/lie.hpp"
#include "aeroptam/map/map.hpp"
#include "aeroptam/perception/perception.hpp"
#include "aeroptam/perception/warning.hpp"
#include "aeroptam/station/playback.hpp"
#include "aeroptam/tracking/tracker.hpp"

namespace aeroptam::station {

/// One warning from its start to its end (or still active), as the station remembers it.
struct WarningEpisode {
  int obstacle_id = -1;
  double t_start = 0.0;
  std::optional<double> t_end;  ///< nullopt while active
  std::string end_reason;       ///< the end event's reason ("clear", "lost", ...); empty while active
  // Map units of the map it was seen in; ttc in s (+inf when not closing).
  double distance = 0.0;      ///< the rule's distance at the last frame seen (at the end, once ended)
  double min_distance = 0.0;  ///< the smallest rule distance so far
  double ttc = 0.0;           ///< at the last frame seen
  double metres_per_map_unit = 0.0;  ///< of that map; 0 when unknown
};

/// The warnings of the last hold_s seconds of input time: a client that receives only the
/// newest state (a slow page, a loaded machine) still sees a warning that started and ended
/// between two of its updates, as ended. Fed every PerceptionFrame in input order (tracker's
/// thread); pure, so it is tested without a server.
class WarningLog {
 public:
  WarningLog(double hold_s, perception::DistanceMode mode) : hold_s_(hold_s), mode_(mode) {}
  void add(const perception::PerceptionFrame& frame);
  /// Active episodes and those that ended at most hold_s before t, by start time.
  std::vector<WarningEpisode> recent(double t) const;

 private:
  double hold_s_;
  perception::DistanceMode mode_;
  std::vector<WarningEpisode> episodes_;
};

/// What the station keeps of one processed frame (copied on the tracker's thread).
struct FrameCapture {
  tracking::FrameResult result;
  /// Shared, not copied: the tracker's thread makes one PerceptionFrame per tracked frame.
  std::shared_ptr<const perception::PerceptionFrame> perception;
  /// `perception` is the last tracked frame's, carried while tracking is lost (its warnings are
  /// still active until the perception's tracking_lost_timeout_s).
  bool perception_stale = false;
  double tracking_ms = 0.0;
  int keyframes = 0;
  int map_points = 0;
  std::uint64_t map_version = 0;
  /// The warning rule's distance (perception config), for the active warnings' "distance".
  perception::DistanceMode distance_mode = perception::DistanceMode::kCentre;
  /// WarningLog::recent at this frame (the state's "recent_warnings").
  std::vector<WarningEpisode> recent_warnings;
};

/// Rates and flags measured by the station itself.
struct StationTelemetry {
  std::uint64_t seq = 0;
  double fps = 0.0;
  double latency_ms = 0.0;
  bool finished = false;
};

/// The bounding box, in level-0 pixels and clipped to the image, of the projection of the
/// world-frame box [box_min_w, box_max_w] seen from T_c_w; nullopt when a corner is behind the
/// camera or the box is outside the image.
std::optional<std::array<double, 4>> project_box(const Camera& camera, const SE3& T_c_w, const Vec3& box_min_w,
                                                 const Vec3& box_max_w);

/// The state document (protocol "State JSON"). Non-finite numbers become null.
nlohmann::json state_json(const FrameCapture& capture, const Camera& camera, const PlaybackState& playback,
                          const StationTelemetry& telemetry);

/// The map document: points with their source level, keyframes (T_w_c row-major) and the
/// trajectory (t, camera centre), world frame, map units.
nlohmann::json map_json(const map::MapSnapshot& snapshot, const std::vector<std::pair<double, Vec3>>& trajectory);

}  // namespace aeroptam::station
