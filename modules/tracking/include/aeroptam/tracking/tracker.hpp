#pragma once
// The Tracker (PTAM's Tracker): one frame in, one pose out, on the caller's thread.
//
// Responsible for: building the frame's features (pyramid, FAST corners through the threshold
// policy, small blurry image), automatic initialisation (tracked corners, two-view geometry:
// proposed to the mapper), the motion model, the coarse-to-fine patch search and robust pose
// update, the tracking quality, keyframe proposals, tracking from relocalisation candidates and
// the rolling shutter's readout estimate (rolling_shutter_estimate).
// Not responsible for: changing the map (it only proposes, through map::MapperInbox), finding
// relocalisation candidates (the Relocaliser), or outputs.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/core/lie.hpp"
#include "aeroptam/fast/policy.hpp"
#include "aeroptam/image/fast_detector.hpp"
#include "aeroptam/image/small_blurry_image.hpp"
#include "aeroptam/map/inbox.hpp"
#include "aeroptam/map/map.hpp"
#include "aeroptam/map/point_finder.hpp"
#include "aeroptam/tracking/initialiser.hpp"
#include "aeroptam/tracking/pose_update.hpp"

namespace aeroptam::tracking {

enum class TrackingStatus { kInitialising, kGood, kDodgy, kLost };
const char* to_string(TrackingStatus s);

struct TrackerConfig {
  image::PyramidConfig pyramid;
  image::FastConfig fast;
  /// How FAST thresholds are chosen (default: the paper's adaptive policy). The adaptive
  /// policy's corner targets are for 640x480 and are scaled to the camera's image area.
  fast::FastPolicyConfig corner_policy;
  image::SbiConfig sbi;
  InitialiserConfig initialiser;
  /// Rolling shutter: seconds from the exposure of the image's first row to its last (0: global
  /// shutter, PTAM's model). With it, each match is seen from the pose moved on by its row's time
  /// at the motion since the previous tracked frame (update_pose's rolling-shutter form), on
  /// frames that follow a tracked one.
  double rolling_shutter_readout_s = 0.0;
  /// The readout estimated online (ReadoutEstimator) from every GOOD frame's residuals, the pose
  /// left free, and from the initialisation's backfilled frames (posed twice: again with the
  /// estimate), starting from rolling_shutter_readout_s. kAuto is for the caller to resolve from
  /// the calibration (aeroptam run: on for a declared rolling shutter); the tracker treats it as off.
  enum class ReadoutEstimation { kOff, kOn, kAuto };
  ReadoutEstimation rolling_shutter_estimate = ReadoutEstimation::kAuto;
  /// The starting readout's weight, in the observations' units (a GOOD 640x480 frame of TUM fr1
  /// brings 3e4..7e5).
  double rolling_shutter_prior_information = 1e5;
  /// Motion model: v <- decay (0.5 delta + 0.5 v) per frame (PTAM: 0.9).
  double velocity_decay = 0.9;
  /// PTAM's rotation estimator (Tracker.UseRotationEstimator, on in PTAM): the rotation of the
  /// prediction is the one that aligns the previous frame's small blurry image with this one's
  /// (ESM, rotation_iterations steps), and the prediction's sideways translation is dropped.
  /// Off by default: measured on our sequences it helps the sideways hallway flight (3.5 % ->
  /// 0.2 % of the path) but loses the real office clip (137 -> 15 frames; README).
  bool rotation_estimator = false;
  int rotation_iterations = 6;
  /// Coarse stage when the predicted motion per frame is fast: translation / mean scene depth
  /// plus rotation (rad) above this (PTAM: 0.006, in its map units).
  double coarse_speed_threshold = 0.006;
  int coarse_min_points = 20;   ///< fewer usable coarse points: skip the coarse stage
  int coarse_max_points = 60;   ///< PTAM: 20..60 (the paper says 50)
  double coarse_radius_px = 30; ///< level-0 pixels (doubled after a relocalisation)
  /// The coarse pose is used only when the median shift of the coarse matches from their
  /// predicted positions is at least this (level-0 px); below it the prediction is better.
  double coarse_min_correction_px = 3;
  int fine_max_points = 1000;
  double fine_radius_px = 10;               ///< level-0 pixels
  double fine_radius_after_coarse_px = 5;   ///< PTAM: 5 once the coarse stage has corrected the pose
  /// PTAM's template reuse (MakeTemplateCoarseCont: 0.07): a point's warped template is kept from
  /// search to search (stages, frames) until a column of its sampling matrix moved by more than
  /// this (source pixels per template pixel); a second search of the point in the same frame then
  /// scores only corners the first did not (map::PointSearchCache). 0 (default): every search
  /// warps its template exactly. PTAM's 0.07 tracks TUM fr1 in 3.4-3.5 instead of 4.3-4.4 ms,
  /// but the normal-light flights meet their target in 31 of 42 runs instead of 42 (tracker
  /// seeds 1-6; README, tracking time).
  double template_refresh_limit = 0.0;
  PoseUpdateConfig pose;
  /// The tracker's search: with the energy gate (max_zmssd_per_energy 0.7, README: tracker study).
  /// find.max_zmssd_per_energy applies to a frame when the corner policy chose a level-0 FAST
  /// threshold of at least this, dim_max_zmssd_per_energy below it: in low contrast (the dim
  /// flights: 3-4; normal light 5-10, the real clips 10) image noise is most of a right match's
  /// ZMSSD and 0.7 refuses the right matches (the dim chair approach lost 200 of its 584 frames).
  int energy_gate_min_fast_threshold = 5;
  /// The gate's ratio on the frames below energy_gate_min_fast_threshold (low contrast, dim
  /// light), looser than find.max_zmssd_per_energy because noise is a larger part of a right
  /// match's ZMSSD there; 0 = PTAM's absolute maximum alone on those frames.
  double dim_max_zmssd_per_energy = 1.0;
  map::FindConfig find = [] {
    map::FindConfig f;
    f.max_zmssd_per_energy = 0.7;
    return f;
  }();
  /// With find.keep_unrefined, still leave out the matches whose refinement ran away (moved more
  /// than find.subpix.max_shift_px): on the simulated flights their median reprojection error
  /// after the pose update is 4-7 px against 0.2-0.8 px for converged ones, so most are wrong
  /// matches. The coarse stage drops them; the fine stage solves without them and falls back to
  /// all matches on frames that are not GOOD without them. Off by default: far more accurate on
  /// the normal-light simulated flights, but the real office clip loses tracking in 2 of 3
  /// sampling seeds (README, tracker study).
  bool drop_diverged = false;
  /// Quality: GOOD when found/attempted > good_ratio; BAD when the found fraction of the two
  /// coarsest levels < lost_ratio (with more than min_coarse_attempted attempted); DODGY between.
  double good_ratio = 0.3;
  double lost_ratio = 0.13;
  int min_coarse_attempted = 10;
  /// When the fine stage after a coarse stage is not GOOD, it runs again from the motion model's
  /// prediction (full fine radius) and that attempt is kept if its quality is better (PTAM: the
  /// coarse pose only). The coarse pose rests on the few matches of the coarse levels: braking
  /// close to a chair they find 2 of 27 points and the fine stage from there loses the frame
  /// (simulated chair approach 469-475 -> 545-551 of 584 frames, pillars pass 754 of 754; README).
  /// Not on low-contrast frames (energy_gate_min_fast_threshold): there it cost the dim pillars
  /// pass 654 -> 431 frames.
  bool retry_without_coarse = true;
  /// When the fine stage from the coarse pose is GOOD, the fine stage from the prediction runs too
  /// and its pose is kept when it is GOOD and more of its matches fit (keyframe_measurement_max_error):
  /// a coarse pose from few coarse-level matches can be wrong and still GOOD. Only at video rate:
  /// at most coarse_compare_max_interval_s after the last tracked frame (not after a bad frame or
  /// a relocalisation; 0 = never). At the drone clips' 5-6.4 Hz the constant-velocity prediction
  /// is a weak guess and the coarse stage is what PTAM made it for. 0.08 s takes 30 Hz with a
  /// dropped frame and 15 Hz, not TUM fr2's 10 Hz. Measured (README, session 16): simulated
  /// flights meeting the target on 83 of 84 runs over tracker seeds 1-12 (72 without); on the
  /// office clip at every rate it cost frames (>= 120 on 6 of 12 seeds, 11 without).
  bool coarse_compare_prediction = true;
  double coarse_compare_max_interval_s = 0.08;
  /// A keyframe that measured fewer map points than this gets weak mapper candidates too
  /// (fast.candidate_min_count): it is the one that needs new points. The busy views keep PTAM's
  /// rule (simulated hallway corridor with weak candidates in every keyframe: 644-700 of 706
  /// frames; with this rule 706). Not on low-contrast frames, where noise is much of a weak
  /// corner's score (dim corridor corner 6.1 -> 7.6 % with them).
  int weak_candidates_below_measurements = 120;
  /// Consecutive BAD frames before the tracker declares itself lost (PTAM: 3).
  int lost_after_bad_frames = 3;
  /// Lost and not relocalised for this long (seconds of input time): initialise a new map from
  /// the coming views (0 = never; PTAM waits for relocalisation). Relocalisation into the old map
  /// is still tried until the new initial map is proposed; the new map is joined to the old one
  /// (System, map_junction.hpp). 1 s: the real hallway flight, lost in its turn, 46 -> 81 frames
  /// with a pose (README).
  double new_map_after_lost_s = 1.0;
  /// Fewest inliers of the pose update for a frame to count as tracked at all.
  int min_inliers = 12;
  /// This many inliers make a frame GOOD whatever the ratios (occlusion near an obstacle).
  int good_min_inliers = 80;
  /// Consistent matches: a frame whose pose update kept at least consistent_min_inliers inliers,
  /// and at least consistent_min_fraction of the matches found, is not BAD whatever the coarse
  /// levels' ratio (0 = off; PTAM: the ratio decides). Turning next to an obstacle the coarse
  /// levels find 3-12 % of their points while 60-80 fine-level matches agree with the pose (a wrong
  /// pose leaves most matches outliers: the office clip's lost frames keep 40-50 %). Simulated chair
  /// approach: 551 -> 582-584 of 584 frames with coarse_min_previous_ratio (README, tracker study).
  int consistent_min_inliers = 50;
  double consistent_min_fraction = 0.75;
  /// The coarse stage is skipped when the last tracked frame's coarse levels found fewer than
  /// coarse_min_previous_ratio of their attempts and the motion is slower than
  /// coarse_blind_max_speed (the units of coarse_speed_threshold: rotation in rad per frame plus
  /// translation over the scene depth per frame), 0 = off. A coarse stage on levels that do not
  /// see the map rests on a handful of matches and its pose loses the frame (the chair approach's
  /// turn 0.4 m from the chair back); at the real office clip's 6.4 Hz the motion per frame is
  /// 0.03-0.08 and the coarse stage is needed whatever its levels find (without the speed limit
  /// 119-123 -> 102-123 of 147 frames over three tracker seeds).
  double coarse_min_previous_ratio = 0.2;
  double coarse_blind_max_speed = 0.02;
  /// Keyframes: tracking GOOD, at least this many frames since the last keyframe (PTAM 20,
  /// tum_ardrone 10), mapper queue below its limit, and distance to the nearest keyframe / mean
  /// depth above keyframe_distance_ratio.
  int keyframe_min_frames = 8;
  double keyframe_distance_ratio = 0.08;
  /// Force a keyframe (if GOOD) when the found fraction of map points falls below this, even if
  /// the distance rule is not met (the view is leaving the map).
  double keyframe_low_overlap_ratio = 0.5;
  /// Also a keyframe when the optical axis has turned by more than this many degrees from that of
  /// every keyframe within the distance rule (PTAM: none; 0 = off). Turning into an unmapped part
  /// of the room gives no baseline for new points, but the keyframe measures the points the view
  /// still has, and the keyframes after it, once the camera moves, find new points against it
  /// (hallway corner turn: 683 -> 706 of 706 frames, ATE 2.0 -> 0.27 % of the path; README).
  double keyframe_turn_deg = 20.0;
  /// Measurements given to the mapper with a keyframe must fit the pose within this many sigma.
  double keyframe_measurement_max_error = 2.5;
  /// A DODGY frame with at least this many inliers may still become a keyframe.
  int keyframe_min_inliers_dodgy = 60;
  /// The first frame after initialisation is predicted both from a static camera (PTAM) and
  /// from the mean motion per frame over the last initial_velocity_frames posed initialisation
  /// frames before the second view (0 = static only). Default: static first, the motion only when
  /// the static prediction does not track GOOD (TUM fr2: 12.6 -> 4.7 mm; the office clip, GOOD
  /// from the static start, unchanged). initial_velocity_first: the motion first and both always
  /// tried (measured: it costs the office clip, README).
  int initial_velocity_frames = 3;
  bool initial_velocity_first = false;
  std::uint32_t seed = 1;
  Status validate() const;
};

/// "off", "on", "auto" (TrackerConfig::rolling_shutter_estimate); "false" and "true" are read as
/// off and on (YAML 1.1 tools read an unquoted on/off as a boolean).
Result<TrackerConfig::ReadoutEstimation> parse_readout_estimation(const std::string& text);
const char* to_string(TrackerConfig::ReadoutEstimation e);
/// Resolves rolling_shutter_estimate's kAuto from the calibration: on when it declares a rolling
/// shutter, else off (kOn and kOff stay).
void resolve_readout_estimation(TrackerConfig& config, bool rolling_shutter_declared);

/// Per-frame outcome, for outputs and tests.
struct FrameResult {
  std::int64_t index = 0;
  double t = 0;
  TrackingStatus status = TrackingStatus::kInitialising;
  std::optional<SE3> T_c_w;                   ///< when tracked (GOOD or DODGY)
  std::array<int, map::kLevels> attempted{};  ///< points searched per level
  std::array<int, map::kLevels> found{};      ///< points found per level
  std::array<int, map::kLevels> corners{};    ///< FAST corners per level
  std::array<int, map::kLevels> thresholds{}; ///< FAST thresholds used per level
  int inliers = 0;
  /// The map points found in this frame (inliers of the final pose update), level-0 pixels.
  std::vector<map::Measurement> measurements;
  bool coarse_stage = false;
  bool keyframe_proposed = false;
  /// A keyframe was due but the mapper's queue was full (MapperInbox::queue_full: it is not
  /// keeping up with the input), so the tracker asks again on the next frames.
  bool keyframe_deferred = false;
  bool relocalised = false;
  bool initialised_here = false;  ///< the map was created with this frame as the second keyframe
  /// Which map the pose is in: 0 for the first, +1 for each new map built after the tracker gave
  /// one up (new_map_after_lost_s); new_map is set on the frame that gave it up.
  int map_id = 0;
  bool new_map = false;
  double median_depth = 0;  ///< of the pose update's inliers, map units (tracked frames)
  /// The energy gate checked this frame's matches (with either ratio: max_zmssd_per_energy, or
  /// dim_max_zmssd_per_energy below energy_gate_min_fast_threshold).
  bool energy_gated = false;
  /// The rolling shutter's readout time after this frame, s (the estimate with
  /// rolling_shutter_estimate, else rolling_shutter_readout_s).
  double readout_s = 0.0;
  /// The pose's map frame in the first map's frame (set by System: identity for map 0, for a later
  /// map the junction with the one before, see System::process).
  Sim3 S_w0_w;
  /// Set on the frame where the map became available: poses of the earlier frames of the
  /// initialisation (its reference, then the frames between it and the second view), oldest
  /// first, from their trails against the new map (see Tracker::backfill); in threaded mode,
  /// where the map appears some frames after the second view, the second view's own pose too.
  std::vector<std::pair<double, SE3>> backfilled;
  std::string message;            ///< what the tracker is waiting for, in words
};

class Tracker {
 public:
  /// `inbox` (the mapper) and `map` must outlive the tracker. `config` must be valid (checked).
  Tracker(const Camera& camera, TrackerConfig config, const map::Map& map, map::MapperInbox& inbox);

  /// Builds the features of one 8-bit grey frame of the camera's size (checked by the caller).
  std::shared_ptr<map::FrameFeatures> prepare(const cv::Mat& grey, double t);

  /// Tracks one prepared frame. When lost, `relocalisation_poses` are tried in order (the first
  /// that tracks GOOD wins).
  FrameResult track(const std::shared_ptr<map::FrameFeatures>& frame,
                    const std::vector<SE3>& relocalisation_poses = {});

  bool lost() const { return lost_; }
  /// How many new maps replaced the first one (new_map_after_lost_s).
  int map_epoch() const { return map_epoch_; }
  /// Initialising a new map after giving the old one up; relocalisation poses in the old map are
  /// still tried until a new initial map is proposed.
  bool seeking_new_map() const { return seeking_new_map_; }
  bool initialised() const { return initialised_; }
  /// Current pose estimate (last tracked frame).
  const SE3& pose() const { return T_c_w_; }
  /// Forgets the map-relative state (after the map was reset).
  void reset();

  const fast::CornerDetector& detector() const { return detector_; }

 private:
  /// Rolling shutter: a pixel's row time (PoseMeasurement::row_time) for a frame at t whose pose
  /// update runs against the pose of t_previous; zero everywhere for a global shutter.
  struct RowTimes {
    double per_px = 0.0;
    double per_px_per_readout = 0.0;  // per_px / readout: d row_time / d readout per row
    double mid_row = 0.0;
    bool rolling() const { return per_px > 0.0; }
    double of(const Vec2& uv) const { return (uv.y() - mid_row) * per_px; }
  };
  RowTimes row_times(double t, double t_previous, double readout) const;
  /// The readout's observation from a pose update's measurements and final weights at T_c_w,
  /// its motion from T_c_w_previous (readout_observation with these rows' times).
  ReadoutObservation observe_readout(const RowTimes& rows, const SE3& T_c_w, const SE3& T_c_w_previous,
                                     const std::vector<PoseMeasurement>& ms, const std::vector<double>& weights,
                                     double readout) const;
  struct Attempt {
    SE3 T_c_w;
    std::array<int, map::kLevels> attempted{};
    std::array<int, map::kLevels> found{};
    std::vector<map::Measurement> measurements;  // inliers of the final pose update
    int inliers = 0;
    bool coarse = false;
    TrackingStatus quality = TrackingStatus::kLost;
    double median_depth = 1.0;
    // The final pose update's measurements, weights and row times, kept while estimating the
    // readout: observed once, for the attempt the frame keeps.
    std::vector<PoseMeasurement> pose_ms;
    std::vector<double> pose_weights;
    RowTimes rows;
  };
  Attempt track_from(const map::MapSnapshot& snap, const map::FrameFeatures& f, const SE3& T_pred,
                     bool after_recovery);
  TrackingStatus assess(const Attempt& a, bool strict) const;
  /// Found / attempted on the two coarsest levels; 1 when they attempted min_coarse_attempted or fewer.
  double coarse_ratio(const Attempt& a) const;
  /// The energy gate's ratio for this frame's matches (energy_gate_min_fast_threshold chooses
  /// between find.max_zmssd_per_energy and dim_max_zmssd_per_energy; 0 = no gate).
  double energy_gate(const map::FrameFeatures& f) const;
  /// Below energy_gate_min_fast_threshold: low contrast (dim light), where noise is much of the
  /// fine levels' matches and of a weak corner's score.
  bool low_contrast(const map::FrameFeatures& f) const;
  /// Tries the poses in order; fills r and returns true for the first that tracks GOOD.
  bool relocalise(const map::MapSnapshot& snap, const map::FrameFeatures& frame, const std::vector<SE3>& poses,
                  FrameResult& r);
  enum class KeyframeWish { kNo, kYes, kMapperBusy };
  KeyframeWish want_keyframe(const map::MapSnapshot& snap, const map::FrameFeatures& f, const Attempt& a) const;
  void make_candidates(map::FrameFeatures& f, bool with_weak = false);
  /// With `readout` as the rolling shutter's; each posed frame's ReadoutObservation and interval
  /// go to `observations` when given.
  std::vector<std::pair<double, SE3>> backfill(const map::MapSnapshot& snap, const TrailHistory& h, bool with_second_view,
                                               double readout,
                                               std::vector<std::pair<ReadoutObservation, double>>* observations) const;
  bool estimating_readout() const {
    return config_.rolling_shutter_estimate == TrackerConfig::ReadoutEstimation::kOn;
  }

  Camera camera_;
  TrackerConfig config_;
  const map::Map& map_;
  map::MapperInbox& inbox_;
  fast::CornerDetector detector_;
  Initialiser initialiser_;
  TrailHistory init_history_;  // of the proposal the mapper is building
  std::optional<Vec6> init_motion_;  // the first frame's other prediction (see track())
  std::mt19937 rng_;

  bool initialised_ = false;
  bool lost_ = false;
  double lost_since_t_ = 0;  // input time of the frame that declared the tracker lost
  int map_epoch_ = 0;        // maps built so far, minus one
  bool seeking_new_map_ = false;
  int bad_frames_ = 0;
  std::int64_t frame_index_ = -1;
  /// Per map point id (ids are indices): its template and last search; cleared with every new map.
  std::vector<map::PointSearchCache> search_cache_;
  std::int64_t last_keyframe_frame_ = 0;
  SE3 T_c_w_;
  /// Time of T_c_w_ when it is a tracked pose (not a prediction kept through a bad frame).
  std::optional<double> pose_t_;
  /// The rolling shutter's readout (a camera property: kept across map resets).
  ReadoutEstimator readout_;
  image::SmallBlurryImage previous_sbi_;  // the last frame's thumbnail (rotation estimator)
  Vec6 velocity_ = Vec6::Zero();  // log(T_k T_{k-1}^-1), decayed
  double previous_coarse_ratio_ = 1.0;  // the last tracked frame's coarse_ratio()
};

}  // namespace aeroptam::tracking
