#pragma once
// Finding a map point in a frame (PTAM's PatchFinder as the tracker and the mapper's data
// association use it): project the point, warp its source patch into the view, search the FAST
// corners around the prediction with ZMSSD, refine to sub-pixel.
//
// Responsible for: the per-point geometry (projection, affine warp from the point's patch axes,
// search level), the search, and what one point's searches can share (PointSearchCache: its
// template, its last circle and refinement). Not responsible for: choosing which points to
// search, the pose update (tracking) or deciding what is an outlier (mapping).
#include <cstdint>
#include <optional>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/image/patch.hpp"
#include "aeroptam/image/patch_warp.hpp"
#include "aeroptam/image/subpixel.hpp"
#include "aeroptam/map/map.hpp"

namespace aeroptam::map {

/// A map point predicted in a view.
struct PredictedPoint {
  Vec3 p_c = Vec3::Zero();    ///< point in the view's camera frame
  Vec2 uv = Vec2::Zero();     ///< predicted level-0 pixel
  Mat2 warp = Mat2::Identity();  ///< d(view level-0 px) / d(source level-0 px)
  int search_level = 0;       ///< level to search on
};

/// Projects `point` into a view with pose T_c_w. nullopt when it is behind the camera, outside
/// the image (with `border` level-0 pixels), or PTAM's level choice rejects the warp.
std::optional<PredictedPoint> predict_point(const Camera& camera, const SE3& T_c_w, const MapPoint& point,
                                            int num_levels, double border = 4.0);

struct FindConfig {
  int max_zmssd = image::kDefaultMaxZmssd;  ///< accept a match only below this score
  /// When > 0, a match must also score below this times the template's energy (the sum of its
  /// squared deviations from its mean): PTAM's absolute maximum accepts almost anything for a
  /// low-contrast template; 0.7 is roughly a normalised cross-correlation above 0.65. Off (0)
  /// here (the mapper's searches); the tracker's default is 0.7 on frames with contrast
  /// (TrackerConfig::find, energy_gate_min_fast_threshold; README, tracker study).
  double max_zmssd_per_energy = 0.0;
  bool subpixel = true;                     ///< refine the match to sub-pixel
  /// When the refinement does not converge, keep the integer match instead of dropping the point
  /// (PTAM ignores the refinement's outcome; on textured or slightly mis-warped patches the
  /// 6x6 Gauss-Newton often fails to meet its 0.03 px test although the match is right).
  bool keep_unrefined = true;
  image::SubPixConfig subpix;               ///< settings of the refinement
};

struct FoundPoint {
  Vec2 uv = Vec2::Zero();  ///< level-0 pixel of the match
  int level = 0;           ///< level it was found on
  int score = 0;           ///< ZMSSD of the integer match
  /// How the sub-pixel refinement ended (kConverged: uv is refined; kFlat also when refinement is
  /// off). The caller decides what to do with matches that ran away (tracker.drop_diverged).
  image::SubPixStatus subpix = image::SubPixStatus::kFlat;
};

/// Searches `target` for a predicted point whose source patch lives in `source`, within
/// `radius_px` level-0 pixels of the prediction (scaled to the search level, at least 2 level
/// pixels), on the level choose_search_level picks from the warp. nullopt when nothing scores
/// below the maximum or the template cannot be built.
std::optional<FoundPoint> find_point(const PredictedPoint& pred, const MapPoint& point, const FrameFeatures& source,
                                     const FrameFeatures& target, double radius_px, const FindConfig& config);

/// One map point's last template and last search, kept by the caller between find_point calls
/// (PTAM keeps a PatchFinder per map point in its tracker). Value type; one per point; not
/// synchronised; the owner clears it when the map changes (ids of another map name other patches).
struct PointSearchCache {
  std::optional<image::WarpedTemplate> tmpl;
  std::optional<image::SubPixTemplate> subpix;  ///< tmpl prepared for refinement, when one ran
  // What the template was made from (a point's source patch does not move, but ids of another
  // map may name another patch: the owner clears the caches when the map changes, this is a guard).
  const FrameFeatures* source = nullptr;
  KeyFrameId source_kf = -1;
  int source_level = -1;
  Vec2 source_uv = Vec2::Zero();
  // The last search with this template: in which target, the circle (search-level pixels), the
  // score limit and refinement settings, the best corner in it below the limit, and that corner's
  // sub-pixel refinement. A search with another limit or other settings does not reuse it.
  std::uint64_t target_key = 0;  ///< 0: none
  Vec2 centre = Vec2::Zero();
  double radius = -1.0;
  int limit = 0;
  bool subpixel_on = false;
  image::SubPixConfig subpix_config;
  std::optional<image::PatchMatch> best;
  std::optional<image::SubPixOutcome> refined;
};

/// find_point with a cache, for a tracker that searches the same points frame after frame and
/// the same frame from two poses:
/// - the template is remade only when the source patch or the search level changed, or a column
///   of the sampling matrix (WarpedTemplate::source_per_template: source pixels per template
///   pixel) moved by more than `refresh_limit` since it was made (PTAM's MakeTemplateCoarseCont:
///   0.07; 0 remakes it whenever the warp changed);
/// - a second search in the same target (`target_key`, nonzero, unique per target image) with the
///   same template, score limit and refinement settings scores only the corners the last search
///   did not when the last search's best corner lies in the new circle (else all of the new
///   circle), and reuses the last refinement when the same corner wins.
/// The result is what find_point without a cache gives with the cached template.
std::optional<FoundPoint> find_point(const PredictedPoint& pred, const MapPoint& point, const FrameFeatures& source,
                                     const FrameFeatures& target, double radius_px, const FindConfig& config,
                                     PointSearchCache& cache, std::uint64_t target_key, double refresh_limit);

/// The patch axes (see MapPoint) of a point at camera-frame position p_c seen at level-0 pixel uv
/// in a keyframe with pose T_c_w: one level-0 pixel along u and v on the fronto-parallel plane
/// through the point, in world coordinates.
void set_patch_axes(const Camera& camera, const SE3& T_c_w, const Vec2& uv, const Vec3& p_c, MapPoint& point);

}  // namespace aeroptam::map
