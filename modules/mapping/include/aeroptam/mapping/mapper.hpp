#pragma once
// The Mapper (PTAM's MapMaker): the only writer of map structure. It builds the initial map from
// the tracker's two-view proposal, inserts keyframes, adds points by epipolar search, runs local
// and global bundle adjustment (interrupted when a keyframe arrives), refines data association
// and removes bad points in idle time.
//
// Threads: in threaded mode the work runs on the Mapper's own std::jthread; the tracker's thread
// only calls submit_*() / queue_full() / status(), which touch the inbox (one mutex). In
// deterministic mode there is no thread: submit_*() does the work inline, in order, so results are
// bit-identical run to run. Either way readers see the map only through Map::snapshot().
#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include "aeroptam/core/result.hpp"
#include "aeroptam/map/inbox.hpp"
#include "aeroptam/map/map.hpp"
#include "aeroptam/map/point_finder.hpp"

namespace aeroptam::mapping {

using map::InitialMapProposal;
using map::InitState;
using map::KeyFrameProposal;

struct MapperConfig {
  /// Length of the first baseline in map units (PTAM: 0.1). All map distances are relative to it.
  double initial_baseline = 0.1;
  /// Fewest points the initial map must keep after bundle adjustment, else it is refused.
  int min_initial_points = 40;
  /// Keyframes the inbox holds at most; the tracker does not propose while it is full (PTAM: 3).
  int max_queue = 3;
  /// Local BA optimises the newest keyframe and this many nearest ones (PTAM: 4).
  int local_ba_neighbours = 4;
  int local_ba_iterations = 15;
  int global_ba_iterations = 20;
  /// Run a global BA after every n-th keyframe (threaded mode: when the mapper is idle then).
  int global_ba_every = 4;
  /// Epipolar search: largest distance of a corner from the epipolar curve, level pixels.
  double epipolar_max_distance_px = 2.0;
  /// Epipolar search: depth range is mean +- this many standard deviations of the source
  /// keyframe's depths, at least [min_depth_ratio, max_depth_ratio] x mean.
  double epipolar_depth_sigmas = 2.0;
  double min_depth_ratio = 0.25;
  double max_depth_ratio = 4.0;
  /// Candidates closer than this many level pixels to an existing measurement of the same or the
  /// next coarser level in the keyframe are not used for new points (PTAM: 10).
  double candidate_thinning_px = 10.0;
  /// Best epipolar match must score below this ZMSSD (PTAM: 500 per pixel).
  int epipolar_max_zmssd = 500 * 64;
  /// New points need at least this angle between the two rays (degrees).
  double min_parallax_deg = 0.5;
  /// Direction noise of a measurement, level pixels, for each point's depth uncertainty, which
  /// the tracker's pose update then uses (set_depth_axes, PoseMeasurement::depth_axis_w; 0 = off:
  /// every point exact, as PTAM). Measured (README, session 14; tracker seeds 1-6): the desk pass
  /// holds one map through its turn on the spot on five seeds (0.10-0.36 %; before 0.07-2.52 %),
  /// the pillars pass 0.20-0.79 % (0.45-1.04 %); the hallway clip 0.21-0.27 m (0.15-0.17 m).
  double point_depth_sigma_px = 0.3;
  /// With the depth uncertainty on, a keyframe of normal contrast (where the tracker weighs it)
  /// takes new points down to this parallax (degrees): their depths are uncertain and known to be.
  /// A turn on the spot's keyframes then map the new view from the lever arm's baseline
  /// (the corridor corner's side corridor; README, session 14).
  double uncertain_min_parallax_deg = 0.2;
  /// Data-association refinement search radius, level-0 pixels (PTAM: 4).
  double refind_radius_px = 4.0;
  /// A measurement whose BA residual exceeds this many sigma is an outlier (BA uses Tukey's loss
  /// with a robust sigma estimate, minimum 0.4 px, as PTAM).
  double ba_outlier_sigma = 3.0;
  /// A point with more than this many outlier measurements and more outliers than inliers is
  /// removed (PTAM: 20); points left with fewer than 2 inlier measurements are removed too.
  int max_outliers = 20;
  Status validate() const;
};

/// Each good point's uncertainty along its source keyframe's ray (MapPoint::depth_axis_w), from
/// the keyframes' measurements of it: the widest angle a between the source ray and another
/// measurement's ray makes the standard deviation  distance x noise / sin(a), noise being
/// noise_rad (the direction noise of a level-0 measurement, radians) times the source level's
/// scale; sin(a) is at least 1e-3 (a point only its source measures). A point triangulated
/// during a turn on the spot (the lever arm's few centimetres against metres of depth) gets a
/// long axis, a point seen from across the room a short one. Outlier measurements do not count.
void set_depth_axes(std::vector<map::MapPoint>& points, const std::vector<map::KeyFrame>& keyframes, double noise_rad);

/// The mapper's priorities as one policy (PTAM's MapMaker::run loop): what to do next.
enum class MapperTask { kIdle, kInitialise, kAddKeyFrame, kLocalBA, kRefindNewPoints, kGlobalBA, kRetryOutliers };
struct MapperWork {
  bool initialise_queued = false;
  int keyframes_queued = 0;
  bool local_ba_due = false;        ///< a keyframe was added since the last local BA
  bool refind_due = false;          ///< new points not yet searched for in older keyframes
  bool global_ba_due = false;       ///< global BA has not converged since the last change
  bool retry_due = false;           ///< outlier measurements to retry
};
MapperTask next_mapper_task(const MapperWork& work);
const char* to_string(MapperTask task);

struct MapperStats {
  int keyframes = 0;
  int points = 0;
  int local_ba_runs = 0;
  int global_ba_runs = 0;
  int ba_aborted = 0;
  int points_removed = 0;
  /// Epipolar search per pyramid level: candidates tried and points made.
  std::array<int, map::kLevels> epipolar_tried{};
  std::array<int, map::kLevels> epipolar_added{};
  /// Points found again in other keyframes by data-association refinement.
  int refound = 0;
  std::string last_failure;
  /// Set when the mapping thread stopped on an unexpected exception (its message): the map stays
  /// as it was, later proposals are refused. Empty otherwise.
  std::string thread_error;
  /// How the mapper on its thread keeps up with the input (threaded mode only: deterministic mode
  /// adds each keyframe inline, with no queue, and leaves these at zero / empty):
  int max_queue = 0;  ///< most keyframes waiting at once, the one being added included
  /// Per keyframe taken in from the queue: seconds (steady clock) from its submission until it
  /// was in the map with its new points, before the bundle adjustment it makes due.
  std::vector<double> keyframe_latency_s;
  int keyframes_dropped = 0;  ///< queued keyframes dropped by request_new_map, never taken in
  /// Time spent on tasks in the run loop (keyframes, bundle adjustment, refinement), not waiting
  /// for work; the final global bundle adjustment after the input ended is not in it.
  double busy_s = 0;
};

class Mapper final : public map::MapperInbox {
 public:
  Mapper(map::Map& map, MapperConfig config, bool deterministic);
  ~Mapper() override;
  Mapper(const Mapper&) = delete;
  Mapper& operator=(const Mapper&) = delete;

  // map::MapperInbox (tracker thread).
  void submit_initialisation(InitialMapProposal proposal) override;
  bool submit_keyframe(KeyFrameProposal proposal) override;
  bool queue_full() const override;
  InitState init_state() const override;
  std::string init_failure() const override;
  void acknowledge_init_failure() override;
  void request_new_map() override;
  bool cancel_new_map() override;
  /// End of stream: processes everything queued, runs a final global BA, and stops the thread.
  /// Idempotent.
  void finish();
  /// Threaded mode: blocks until every queued message (initialisation, keyframes) has been taken
  /// into the map and the work it made due (bundle adjustment, re-finding new points) is done:
  /// the map a machine fast enough for the input's frame rate would have. Returns at once in
  /// deterministic mode.
  void wait_until_drained();
  MapperStats stats() const;

 private:
  struct QueuedKeyFrame {
    KeyFrameProposal proposal;
    std::chrono::steady_clock::time_point submitted;
  };
  using Message = std::variant<InitialMapProposal, QueuedKeyFrame>;
  /// The mapping thread: run_loop, and stop_on_error when it throws.
  void run(std::stop_token stop);
  void run_loop(std::stop_token stop);
  void stop_on_error(const std::string& what);
  void process(Message msg);
  void do_initialise(InitialMapProposal p);
  void do_add_keyframe(KeyFrameProposal p);
  bool do_bundle_adjustment(bool local);
  void do_refind_new_points();
  int add_points_epipolar(map::KeyFrameId src, map::KeyFrameId tgt, int level, double min_parallax_deg);
  int refind_in_keyframe(map::KeyFrameId kf, double radius_px, map::PointId first_point);
  map::KeyFrameId nearest_keyframe(map::KeyFrameId kf) const;
  void remove_bad_points();
  /// Every point's depth uncertainty from its measurements (point_depth_sigma_px), then publish.
  void publish();
  void set_failure(const std::string& why);

  map::Map& map_;
  MapperConfig config_;
  bool deterministic_;

  // Mapping-thread (or caller in deterministic mode) state.
  MapperWork work_;
  map::PointId refind_from_ = 0;  // first point id not yet searched for in older keyframes
  int keyframes_since_global_ = 0;

  // Inbox, guarded by inbox_mutex_: the tracker's thread queues messages and the mapping thread
  // takes them; stats are written by both (the queue's length on submission, the mapper's work).
  struct Inbox {
    std::deque<Message> messages;
    int keyframes = 0;
    InitState init = InitState::kNone;
    std::string init_failure;
    bool finishing = false;
    bool idle = true;   ///< the mapping thread has nothing due (no message, no BA, no refind)
    bool stopped = false;  ///< the mapping thread ended on an exception (stats.thread_error)
    MapperStats stats;
  };
  mutable std::mutex inbox_mutex_;
  std::condition_variable_any inbox_cv_;
  std::condition_variable drained_cv_;  ///< notified when the mapper goes idle
  Inbox inbox_;
  /// Set by the tracker's thread when work arrives; bundle adjustment polls it to abort.
  std::atomic<bool> abort_ba_{false};
  std::jthread thread_;  // last member: joined first
};

}  // namespace aeroptam::mapping
