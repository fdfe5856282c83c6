#pragma once
// The SLAM map: keyframes, map points and their measurements, and the immutable snapshots that
// every reader (tracker, relocaliser, perception, UI) works from.
//
// Responsible for: storing map structure, ids, and publishing snapshots.
// Not responsible for: deciding what goes into the map (Mapper), tracking (Tracker).
//
// Threads: the Mapper is the only writer (every non-const method, on the mapping thread, or on
// the caller's thread in deterministic mode). Readers never touch Map's containers: they call
// snapshot(), which is safe from any thread and returns an immutable, shared copy.
#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/core/lie.hpp"
#include "aeroptam/image/fast_detector.hpp"
#include "aeroptam/image/pyramid.hpp"
#include "aeroptam/image/small_blurry_image.hpp"

namespace aeroptam::map {

using KeyFrameId = std::int32_t;
using PointId = std::int32_t;
inline constexpr int kLevels = image::kMaxLevels;

/// The images and corners of one frame, built once by the tracker and immutable afterwards;
/// shared (shared_ptr<const>) between the tracker, the keyframe that keeps it and snapshots.
struct FrameFeatures {
  double t = 0;                       ///< timestamp (s)
  image::ImagePyramid pyramid;        ///< grey levels
  image::FrameCorners corners;        ///< all FAST corners per level (tracker)
  image::FrameCandidates candidates;  ///< NMS + Shi-Tomasi corners per level (mapper; keyframes only)
  image::SmallBlurryImage sbi;        ///< small blurry image (relocaliser)
};

/// One measurement of a map point in a keyframe.
struct Measurement {
  PointId point = -1;
  Vec2 uv = Vec2::Zero();  ///< level-0 pixel position in the keyframe image (distorted)
  int level = 0;           ///< pyramid level it was found on (noise sigma = 2^level px)
  bool outlier = false;    ///< set by bundle adjustment
};

/// A 3D point of the map with the data the tracker needs to find it again: its source patch.
struct MapPoint {
  PointId id = -1;
  Vec3 p_w = Vec3::Zero();       ///< position in the world frame (map units)
  KeyFrameId source_kf = -1;     ///< keyframe whose image holds the reference patch
  int source_level = 0;          ///< pyramid level of the reference patch
  Vec2 source_uv = Vec2::Zero(); ///< level-0 pixel of the patch centre in the source keyframe
  /// World-frame displacement on the patch plane (fronto-parallel to the source camera) that
  /// corresponds to +1 level-0 pixel along u and v in the source image. Projecting p_w and p_w +
  /// axis into another view gives the patch's affine warp.
  Vec3 axis_u_w = Vec3::Zero();
  Vec3 axis_v_w = Vec3::Zero();
  /// Uncertainty along the source keyframe's ray (unit ray direction times the standard deviation
  /// of the position along it, map units): from the widest angle between the rays of the point's
  /// measurements (mapping::MapperConfig::point_depth_sigma_px; zero when off).
  Vec3 depth_axis_w = Vec3::Zero();
  int n_inliers = 0;   ///< measurements BA accepted
  int n_outliers = 0;  ///< measurements BA rejected
  bool bad = false;    ///< removed from tracking and snapshots, kept so ids stay indices
  std::uint64_t created_in_kf_count = 0;  ///< keyframe count when created (for refinement order)
};

struct KeyFrame {
  KeyFrameId id = -1;
  SE3 T_c_w;                                      ///< world-to-camera pose
  std::shared_ptr<const FrameFeatures> features;  ///< never null
  std::vector<Measurement> measurements;
  double depth_mean = 1.0;   ///< mean depth of the points measured in it (map units)
  double depth_sigma = 0.5;  ///< their standard deviation
  bool fixed = false;        ///< gauge: not moved by bundle adjustment
};

/// An immutable view of the map for readers.
struct MapSnapshot {
  struct KeyFrameView {
    KeyFrameId id = -1;
    SE3 T_c_w;
    std::shared_ptr<const FrameFeatures> features;
    double depth_mean = 1.0;
    double depth_sigma = 0.5;
  };
  std::uint64_t version = 0;         ///< increases with every publish()
  std::vector<MapPoint> points;      ///< good points only
  std::vector<KeyFrameView> keyframes;
  /// Keyframe by id, or nullptr.
  const KeyFrameView* keyframe(KeyFrameId id) const;
  bool empty() const { return keyframes.empty(); }
};

class Map {
 public:
  /// The camera every keyframe was taken with.
  explicit Map(const Camera& camera);
  const Camera& camera() const { return camera_; }

  // ---- writer side (mapper only) ----------------------------------------------------------
  KeyFrameId add_keyframe(KeyFrame kf);  ///< assigns and returns the id
  PointId add_point(MapPoint p);         ///< assigns and returns the id
  std::vector<KeyFrame>& keyframes() { return keyframes_; }
  const std::vector<KeyFrame>& keyframes() const { return keyframes_; }
  std::vector<MapPoint>& points() { return points_; }
  const std::vector<MapPoint>& points() const { return points_; }
  KeyFrame& keyframe(KeyFrameId id);
  MapPoint& point(PointId id);
  size_t good_point_count() const;
  /// Recomputes a keyframe's depth statistics from its inlier measurements.
  void update_depth_stats(KeyFrame& kf) const;
  /// Removes everything (a reset after failed initialisation).
  void clear();
  /// Makes the current state visible to readers as a new snapshot.
  void publish();

  // ---- reader side (any thread) -----------------------------------------------------------
  std::shared_ptr<const MapSnapshot> snapshot() const;

 private:
  Camera camera_;
  std::vector<KeyFrame> keyframes_;  // index == id
  std::vector<MapPoint> points_;     // index == id
  std::uint64_t version_ = 0;

  // Written by the mapper in publish(), read by anyone in snapshot().
  mutable std::mutex snapshot_mutex_;
  std::shared_ptr<const MapSnapshot> snapshot_;
};

}  // namespace aeroptam::map
