#pragma once
// Automatic map initialisation with no key presses (replaces PTAM's two space-bar presses).
//
// The first usable frame becomes the reference: its best Shi-Tomasi corners (OpenCV's
// goodFeaturesToTrack) start "trails" that are followed frame to frame with pyramidal
// Lucas-Kanade (OpenCV) and a forward-backward check (PTAM's trails, with KLT instead of patch
// search). When the median trail length shows enough image motion, two-view geometry is tried
// (homography and essential matrix scored, the better one decomposed, cheirality checked, points
// triangulated: geometry/two_view.hpp). Pure rotation and a static camera are refused by the
// parallax test, so the tracker keeps waiting and says why. Too few surviving trails restart the
// reference on the current frame.
#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/geometry/two_view.hpp"
#include "aeroptam/map/inbox.hpp"
#include "aeroptam/map/map.hpp"

namespace aeroptam::tracking {

struct InitialiserConfig {
  int max_corners = 1000;           ///< PTAM: up to 1000 level-0 corners
  double corner_quality = 0.005;    ///< goodFeaturesToTrack quality level (relative to the best)
  double corner_min_distance = 7;   ///< pixels between corners
  int min_trails = 60;              ///< fewer surviving trails: restart on the current frame
  double min_median_motion_px = 12; ///< median trail length before two-view is tried
  double retry_motion_step_px = 4;  ///< after a refusal, wait for this much more motion
  double max_fb_error_px = 1.414;   ///< forward-backward check (PTAM: sqrt 2)
  int klt_window = 21;
  int klt_levels = 3;
  /// Restart the reference after this many refused two-view attempts (the reference is
  /// probably bad: motion blur, a moving object).
  int max_attempts_per_reference = 12;
  /// After a refusal, restart the reference when fewer than this fraction of its trails are left:
  /// in forward flight the trails with parallax leave the image first and the survivors near
  /// the focus of expansion will not gain any (0 = never).
  double restart_surviving_fraction = 0.5;
  TwoViewConfig two_view;
  /// A two-view solution with less median parallax than this is not taken yet while the trails
  /// last (at least defer_min_surviving_fraction of the reference's still followed) and the
  /// reference is younger than defer_max_s seconds: the next attempt waits for retry_motion_step_px
  /// more motion, or comes at once when waiting is over. A map triangulated from a tiny baseline is distorted in depth, and the tracker
  /// and bundle adjustment keep that distortion as rotation drift (TUM fr1/xyz: initialised at
  /// frame 3 with ~1 degree, the camera rotation is 15 degrees off after 1.2 s; at frame 15 with
  /// 2.7 degrees, 0.5 degrees per second). The frames waited for are posed afterwards from their trails (Tracker), so waiting
  /// costs no poses. 0 = take the first solution (the two-view min_parallax_deg still applies).
  double preferred_parallax_deg = 3.0;
  double defer_min_surviving_fraction = 0.7;
  double defer_max_s = 1.0;
  /// The trails seen in the frames between the reference and the second view are kept (at most
  /// this many frames, the newest) so that those frames get a pose once the map exists (0 = none).
  int history_max_frames = 300;
  Status validate() const;
};

/// Where the trails were in one frame between the reference and the second view.
struct TrailFrame {
  double t = 0;
  std::vector<uint32_t> trail;  ///< trail index (its corner in the reference)
  std::vector<Vec2> uv;         ///< level-0 pixel in this frame
};

/// The trails of a successful initialisation: the reference's corners (by trail index) and the
/// frames between the reference and the second view, oldest first.
struct TrailHistory {
  double t_reference = 0;
  std::vector<Vec2> reference_uv;
  std::vector<TrailFrame> frames;
  int dropped = 0;  ///< frames seen after the reference but not kept (history_max_frames)
  std::string summary;  ///< the two-view solution taken, in words ("two-view essential with ...")
};

class Initialiser {
 public:
  /// `make_candidates` fills a frame's mapper candidates (both keyframes need them). No trail
  /// starts or stays inside a rectangle of `mask` (the detector's, image::FastConfig::mask).
  Initialiser(const Camera& camera, InitialiserConfig config,
              std::function<void(map::FrameFeatures&)> make_candidates, std::vector<std::array<int, 4>> mask = {});

  /// Feeds one frame. Returns a proposal when two-view geometry succeeded with this frame as the
  /// second view; otherwise nullopt and `status` says what it is waiting for.
  std::optional<map::InitialMapProposal> add_frame(const std::shared_ptr<map::FrameFeatures>& frame,
                                                   std::string& status);
  void reset();
  int trail_count() const { return static_cast<int>(current_.size()); }
  /// The trail history of the last proposal add_frame() returned (empty before the first one);
  /// taking it leaves it empty.
  TrailHistory take_history() { return std::exchange(proposed_history_, {}); }

 private:
  void start_reference(const std::shared_ptr<map::FrameFeatures>& frame);
  void remember(const map::FrameFeatures& frame);

  Camera camera_;
  InitialiserConfig config_;
  std::function<void(map::FrameFeatures&)> make_candidates_;
  std::vector<std::array<int, 4>> mask_;
  std::shared_ptr<map::FrameFeatures> reference_;
  cv::Mat previous_;                  // level-0 image of the previous frame
  std::vector<cv::Point2f> origin_;   // trail start (reference frame)
  std::vector<cv::Point2f> current_;  // trail end (previous frame)
  std::vector<uint32_t> trail_;       // trail index of each surviving trail
  TrailHistory history_;              // of the current reference
  TrailHistory proposed_history_;     // of the last proposal
  double next_attempt_motion_px_ = 0;
  int attempts_ = 0;
  bool deferred_ = false;  // a solution was put off for more parallax
  size_t reference_corners_ = 0;  // trails started on the reference
};

}  // namespace aeroptam::tracking
