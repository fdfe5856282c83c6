#include "aeroptam/tracking/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <utility>
#include <fmt/format.h>

#include "aeroptam/core/median.hpp"
#include "aeroptam/image/pyramid.hpp"
#include "aeroptam/image/sbi_rotation.hpp"

namespace aeroptam::tracking {

const char* to_string(TrackingStatus s) {
  switch (s) {
    case TrackingStatus::kInitialising: return "initialising";
    case TrackingStatus::kGood: return "good";
    case TrackingStatus::kDodgy: return "dodgy";
    case TrackingStatus::kLost: return "lost";
  }
  return "?";
}

Result<TrackerConfig::ReadoutEstimation> parse_readout_estimation(const std::string& text) {
  using E = TrackerConfig::ReadoutEstimation;
  if (text == "off" || text == "false") return E::kOff;
  if (text == "on" || text == "true") return E::kOn;
  if (text == "auto") return E::kAuto;
  return make_error("", "", "expected off, on or auto, got '" + text + "'");
}

const char* to_string(TrackerConfig::ReadoutEstimation e) {
  switch (e) {
    case TrackerConfig::ReadoutEstimation::kOff: return "off";
    case TrackerConfig::ReadoutEstimation::kOn: return "on";
    case TrackerConfig::ReadoutEstimation::kAuto: return "auto";
  }
  return "auto";
}

void resolve_readout_estimation(TrackerConfig& config, bool rolling_shutter_declared) {
  using E = TrackerConfig::ReadoutEstimation;
  if (config.rolling_shutter_estimate == E::kAuto) config.rolling_shutter_estimate = rolling_shutter_declared ? E::kOn : E::kOff;
}

Status TrackerConfig::validate() const {
  if (auto s = pyramid.validate(); !s) return s;
  if (auto s = fast.validate(); !s) return s;
  if (auto s = corner_policy.validate(); !s) return s;
  if (auto s = sbi.validate(); !s) return s;
  if (auto s = initialiser.validate(); !s) return s;
  if (!(velocity_decay >= 0 && velocity_decay <= 1)) return make_error("", "velocity_decay", "expected a value in [0, 1]");
  if (rotation_iterations < 1) return make_error("", "rotation_iterations", "expected at least 1");
  if (coarse_min_points < 4 || coarse_max_points < coarse_min_points)
    return make_error("", "coarse_min_points", "expected 4 <= coarse_min_points <= coarse_max_points");
  if (fine_max_points < 10) return make_error("", "fine_max_points", "expected at least 10");
  if (!(new_map_after_lost_s >= 0)) return make_error("", "new_map_after_lost_s", "expected >= 0 seconds (0 = never)");
  if (!(fine_radius_px > 0) || !(coarse_radius_px > 0) || !(fine_radius_after_coarse_px > 0))
    return make_error("", "fine_radius_px", "expected positive search radii");
  if (!(coarse_min_correction_px >= 0)) return make_error("", "coarse_min_correction_px", "expected >= 0");
  if (!(template_refresh_limit >= 0 && template_refresh_limit < 1e3))
    return make_error("", "template_refresh_limit",
                      "expected source pixels per template pixel in [0, 1000) (0 = remade whenever the warp changes)");
  if (!(coarse_compare_max_interval_s >= 0))
    return make_error("", "coarse_compare_max_interval_s", "expected >= 0 seconds between tracked frames");
  if (!(find.max_zmssd_per_energy >= 0)) return make_error("", "max_zmssd_per_energy", "expected >= 0 (0 = off)");
  if (!(dim_max_zmssd_per_energy >= 0)) return make_error("", "dim_max_zmssd_per_energy", "expected >= 0 (0 = off)");
  if (!(good_ratio > lost_ratio && lost_ratio >= 0)) return make_error("", "good_ratio", "expected good_ratio > lost_ratio >= 0");
  if (lost_after_bad_frames < 1) return make_error("", "lost_after_bad_frames", "expected at least 1");
  if (!(rolling_shutter_readout_s >= 0 && rolling_shutter_readout_s < 1))
    return make_error("", "rolling_shutter_readout_s", "expected seconds in [0, 1) (0 = global shutter)");
  if (!(rolling_shutter_prior_information >= 0 && std::isfinite(rolling_shutter_prior_information)))
    return make_error("", "rolling_shutter_prior_information", "expected a finite number >= 0");
  if (initial_velocity_frames < 0) return make_error("", "initial_velocity_frames", "expected >= 0 (0 = PTAM's zero velocity only)");
  if (consistent_min_inliers < 0) return make_error("", "consistent_min_inliers", "expected >= 0 (0 = off)");
  if (!(consistent_min_fraction > 0 && consistent_min_fraction <= 1))
    return make_error("", "consistent_min_fraction", "expected a fraction in (0, 1]");
  if (!(coarse_min_previous_ratio >= 0 && coarse_min_previous_ratio <= 1))
    return make_error("", "coarse_min_previous_ratio", "expected a fraction in [0, 1] (0 = off)");
  if (!(coarse_blind_max_speed >= 0)) return make_error("", "coarse_blind_max_speed", "expected >= 0");
  if (keyframe_min_frames < 1) return make_error("", "keyframe_min_frames", "expected at least 1");
  if (!(keyframe_distance_ratio > 0)) return make_error("", "keyframe_distance_ratio", "expected > 0");
  if (!(keyframe_turn_deg >= 0 && keyframe_turn_deg < 180)) return make_error("", "keyframe_turn_deg", "expected degrees in [0, 180) (0 = off)");
  if (pose.iterations < 1 || pose.iterations > 1000) return make_error("", "pose.iterations", "expected 1..1000 Gauss-Newton iterations");
  if (pose.fix_sigma_after < 0) return make_error("", "pose.fix_sigma_after", "expected >= 0 iterations");
  if (!(pose.min_sigma2 > 0 && std::isfinite(pose.min_sigma2))) return make_error("", "pose.min_sigma2", "expected a finite number > 0");
  if (!(pose.prior >= 0 && std::isfinite(pose.prior))) return make_error("", "pose.prior", "expected a finite number >= 0");
  if (!(pose.tukey_c > 0 && std::isfinite(pose.tukey_c))) return make_error("", "pose.tukey_c", "expected a finite number > 0");
  if (!(pose.converged_step >= 0)) return make_error("", "pose.converged_step", "expected >= 0");
  if (!(pose.inlier_max_error > 0)) return make_error("", "pose.inlier_max_error", "expected > 0 sigmas");
  return {};
}

namespace {
// Better tracking quality ranks higher.
int rank(TrackingStatus s) {
  switch (s) {
    case TrackingStatus::kGood: return 2;
    case TrackingStatus::kDodgy: return 1;
    default: return 0;
  }
}

// Mean motion per frame into the second view (pose T_second) over the last (up to) max_frames
// frames before it: only a run of consecutive posed frames that ends right before the second view
// counts (`posed`: the back-filled poses, a subsequence of the reference and the history frames).
std::optional<Vec6> motion_into_second_view(const TrailHistory& h, const std::vector<std::pair<double, SE3>>& posed,
                                            const SE3& T_second, int max_frames) {
  std::vector<double> before;  // the frames before the second view, oldest first
  if (h.dropped == 0) before.push_back(h.t_reference);  // the reference is the frame before the oldest kept
  for (const TrailFrame& f : h.frames) before.push_back(f.t);
  const size_t limit = std::min({static_cast<size_t>(std::max(0, max_frames)), posed.size(), before.size()});
  size_t n = 0;
  while (n < limit && posed[posed.size() - 1 - n].first == before[before.size() - 1 - n]) ++n;
  if (n == 0) return std::nullopt;
  return Vec6((T_second * posed[posed.size() - n].second.inverse()).log() / static_cast<double>(n));
}

fast::CornerDetector make_detector(const Camera& camera, const TrackerConfig& config) {
  fast::FastPolicyConfig pc = config.corner_policy;
  pc.adaptive = fast::scale_targets_to_image(pc.adaptive, camera.width(), camera.height());
  auto d = fast::CornerDetector::create(pc, config.fast);
  AEROPTAM_CHECK(d.ok(), d.ok() ? "" : d.error().message);
  return std::move(d).value();
}
}  // namespace

Tracker::Tracker(const Camera& camera, TrackerConfig config, const map::Map& map, map::MapperInbox& inbox)
    : camera_(camera),
      config_(std::move(config)),
      map_(map),
      inbox_(inbox),
      detector_(make_detector(camera_, config_)),
      initialiser_(camera, config_.initialiser, [this](map::FrameFeatures& f) { make_candidates(f); }, config_.fast.mask),
      rng_(config_.seed),
      readout_(config_.rolling_shutter_readout_s, config_.rolling_shutter_prior_information) {
  AEROPTAM_CHECK(config_.validate().ok(), config_.validate().error().message);
}

void Tracker::reset() {
  initialised_ = false;
  lost_ = false;
  bad_frames_ = 0;
  velocity_ = Vec6::Zero();
  previous_coarse_ratio_ = 1.0;
  pose_t_.reset();
  initialiser_.reset();
  init_history_ = {};
  init_motion_.reset();
  search_cache_.clear();
}

std::shared_ptr<map::FrameFeatures> Tracker::prepare(const cv::Mat& grey, double t) {
  auto f = std::make_shared<map::FrameFeatures>();
  f->t = t;
  auto st = f->pyramid.assign(grey, config_.pyramid);
  AEROPTAM_CHECK(st.ok(), st.ok() ? "" : st.error().message);
  // A frame that could become a keyframe lets the adaptive policy run its keyframe loop.
  const bool kf_candidate = !initialised_ || (frame_index_ + 1 - last_keyframe_frame_) >= config_.keyframe_min_frames;
  detector_.detect(f->pyramid, f->corners, kf_candidate);
  f->sbi = image::SmallBlurryImage::from_pyramid(f->pyramid, config_.sbi);
  return f;
}

void Tracker::make_candidates(map::FrameFeatures& f, bool with_weak) {
  if (f.candidates.num_levels > 0) return;
  detector_.detect_candidates(f.pyramid, f.corners, f.candidates, with_weak);
}

TrackingStatus Tracker::assess(const Attempt& a, bool strict) const {
  int att = 0, fnd = 0;
  for (int l = 0; l < map::kLevels; ++l) {
    att += a.attempted[static_cast<size_t>(l)];
    fnd += a.found[static_cast<size_t>(l)];
  }
  if (att == 0 || a.inliers < config_.min_inliers) return TrackingStatus::kLost;
  const double ratio = static_cast<double>(a.inliers) / att;
  // PTAM judges by ratios alone. Points hidden behind a close obstacle are attempted and never
  // found, so the ratios fall while hundreds of inliers still pin the pose down: enough inliers
  // overrule the ratios (points that disagree with the pose get zero Tukey weight, so a wrong
  // pose cannot collect them).
  // Fewer inliers that nearly all of the found matches agree with keep the frame from BAD
  // (consistent_min_inliers): the coarse levels of a view next to an obstacle find little.
  // A relocalisation hypothesis must pass PTAM's ratio test itself (strict).
  const bool many = !strict && a.inliers >= config_.good_min_inliers;
  const bool consistent = !strict && config_.consistent_min_inliers > 0 && a.inliers >= config_.consistent_min_inliers &&
                          a.inliers >= config_.consistent_min_fraction * fnd;
  if (!many && !consistent && coarse_ratio(a) < config_.lost_ratio) return TrackingStatus::kLost;
  if (ratio > config_.good_ratio || many) return TrackingStatus::kGood;
  return TrackingStatus::kDodgy;
}

double Tracker::coarse_ratio(const Attempt& a) const {
  int att_c = 0, fnd_c = 0;
  for (int l = 2; l < map::kLevels; ++l) {
    att_c += a.attempted[static_cast<size_t>(l)];
    fnd_c += a.found[static_cast<size_t>(l)];
  }
  return att_c > config_.min_coarse_attempted ? static_cast<double>(fnd_c) / att_c : 1.0;
}

Tracker::RowTimes Tracker::row_times(double t, double t_previous, double readout) const {
  RowTimes r;
  if (t > t_previous) {
    r.per_px_per_readout = 1.0 / ((t - t_previous) * camera_.height());
    if (readout > 0) r.per_px = readout / ((t - t_previous) * camera_.height());  // as before the estimate existed
    r.mid_row = 0.5 * (camera_.height() - 1);
  }
  return r;
}

ReadoutObservation Tracker::observe_readout(const RowTimes& rows, const SE3& T_c_w, const SE3& T_c_w_previous,
                                            const std::vector<PoseMeasurement>& ms, const std::vector<double>& weights,
                                            double readout) const {
  std::vector<double> per_readout(ms.size());
  for (size_t i = 0; i < ms.size(); ++i) per_readout[i] = (ms[i].uv.y() - rows.mid_row) * rows.per_px_per_readout;
  return readout_observation(camera_, T_c_w, T_c_w_previous, ms, weights, per_readout, readout);
}

bool Tracker::low_contrast(const map::FrameFeatures& f) const {
  // The corner policy's threshold tells the contrast (energy_gate_min_fast_threshold).
  return f.corners.thresholds[0] < config_.energy_gate_min_fast_threshold;
}

double Tracker::energy_gate(const map::FrameFeatures& f) const {
  return low_contrast(f) ? config_.dim_max_zmssd_per_energy : config_.find.max_zmssd_per_energy;
}

Tracker::Attempt Tracker::track_from(const map::MapSnapshot& snap, const map::FrameFeatures& f, const SE3& T_pred,
                                     bool after_recovery) {
  Attempt a;
  a.T_c_w = T_pred;
  const int levels = f.pyramid.num_levels();
  map::FindConfig find_config = config_.find;
  find_config.max_zmssd_per_energy = energy_gate(f);
  // Rolling shutter: against the previous tracked pose (none after a recovery: it is a guess).
  const RowTimes rows = after_recovery || !pose_t_ ? RowTimes{} : row_times(f.t, *pose_t_, readout_.readout());
  const SE3* T_previous = rows.rolling() ? &T_c_w_ : nullptr;
  // The points' depth uncertainty (MapPoint::depth_axis_w, zero unless the mapper sets it) in the
  // pose update, not on low-contrast frames: there it cost the dim pillars pass 654 -> 500 frames
  // (6.6 -> 18.7 %; the seven dim flights' ATE sum 61 -> 64 %, tracker seed 1).
  const bool depth_axes = !low_contrast(f);
  auto measurement = [&](const map::MapPoint& p, const map::FoundPoint& hit) {
    return PoseMeasurement{p.p_w, hit.uv, static_cast<double>(image::level_scale(hit.level)), rows.of(hit.uv),
                           depth_axes ? p.depth_axis_w : Vec3::Zero()};
  };
  struct Cand {
    size_t point;
    map::PredictedPoint pred;
  };
  std::vector<Cand> cands;
  std::vector<Cand> cands_of_prediction;  // kept when a coarse pose replaces the prediction's cands
  auto predict_all = [&](const SE3& T) {
    cands.clear();
    for (size_t i = 0; i < snap.points.size(); ++i) {
      if (auto pred = map::predict_point(camera_, T, snap.points[i], levels)) cands.push_back({i, *pred});
    }
  };
  auto source_of = [&](const map::MapPoint& p) -> const map::FrameFeatures* {
    const auto* kf = snap.keyframe(p.source_kf);
    return kf ? kf->features.get() : nullptr;
  };
  // Searches a point in this frame through its cache (frame_index_ + 1 > 0 names the frame).
  auto find = [&](const map::PredictedPoint& pred, const map::MapPoint& p, const map::FrameFeatures& src, double radius) {
    if (p.id < 0) return map::find_point(pred, p, src, f, radius, find_config);  // not a map's point: no cache
    const auto id = static_cast<size_t>(p.id);
    if (id >= search_cache_.size()) search_cache_.resize(id + 1);
    return map::find_point(pred, p, src, f, radius, find_config, search_cache_[id], static_cast<std::uint64_t>(frame_index_ + 1),
                           config_.template_refresh_limit);
  };

  predict_all(T_pred);
  // Coarse stage: few points on the coarse levels, large radius, when the motion is fast.
  const double speed = velocity_.head<3>().norm() / std::max(1e-9, snap.keyframes.empty() ? 1.0 : snap.keyframes.back().depth_mean) +
                       velocity_.tail<3>().norm();
  double fine_radius = config_.fine_radius_px;
  // Coarse levels that did not see the map on the last tracked frame, at a speed the fine stage
  // can follow: no coarse stage (coarse_min_previous_ratio).
  const bool coarse_blind = !after_recovery && previous_coarse_ratio_ < config_.coarse_min_previous_ratio &&
                            speed < config_.coarse_blind_max_speed;
  if ((speed > config_.coarse_speed_threshold && !coarse_blind) || after_recovery) {
    std::vector<size_t> coarse;
    for (size_t k = 0; k < cands.size(); ++k) {
      if (cands[k].pred.search_level >= std::max(0, levels - 2)) coarse.push_back(k);
    }
    if (static_cast<int>(coarse.size()) >= config_.coarse_min_points) {
      std::shuffle(coarse.begin(), coarse.end(), rng_);
      // Prefer the coarsest level (PTAM searches level 3 first).
      std::stable_sort(coarse.begin(), coarse.end(),
                       [&](size_t x, size_t y) { return cands[x].pred.search_level > cands[y].pred.search_level; });
      const int n = std::min<int>(static_cast<int>(coarse.size()), config_.coarse_max_points * (after_recovery ? 2 : 1));
      const double radius = config_.coarse_radius_px * (after_recovery ? 2.0 : 1.0);
      std::vector<PoseMeasurement> ms;
      std::vector<double> shifts;
      for (int k = 0; k < n; ++k) {
        const auto& c = cands[coarse[static_cast<size_t>(k)]];
        const auto& p = snap.points[c.point];
        const auto* src = source_of(p);
        if (!src) continue;
        const auto hit = find(c.pred, p, *src, radius);
        if (!hit || (config_.drop_diverged && hit->subpix == image::SubPixStatus::kDiverged)) continue;
        ms.push_back(measurement(p, *hit));
        shifts.push_back((hit->uv - c.pred.uv).norm());
      }
      // The coarse pose (few points, coarse levels) is less precise than a good prediction: when
      // the coarse matches sit where the motion model put them, the fine stage starts from the
      // prediction with its full radius (after a recovery the prediction is a guess: always use it).
      bool prediction_holds = false;
      if (!after_recovery && !shifts.empty()) prediction_holds = upper_median(shifts) < config_.coarse_min_correction_px;
      if (!prediction_holds && static_cast<int>(ms.size()) >= config_.coarse_min_points / 2) {
        const auto upd = update_pose(camera_, T_pred, ms, config_.pose, T_previous);
        if (upd.inliers >= 6) {
          a.T_c_w = upd.T_c_w;
          a.coarse = true;
          fine_radius = config_.fine_radius_after_coarse_px;
          cands_of_prediction = std::move(cands);
          predict_all(a.T_c_w);
        }
      }
    }
  }

  // Fine stage: up to fine_max_points, every level, from the attempt so far (its pose; cands
  // predicted from it).
  auto fine_stage = [&](const Attempt& start, double radius) {
    Attempt a = start;
    std::vector<size_t> order(cands.size());
    for (size_t k = 0; k < order.size(); ++k) order[k] = k;
    if (static_cast<int>(order.size()) > config_.fine_max_points) {
      std::shuffle(order.begin(), order.end(), rng_);
      order.resize(static_cast<size_t>(config_.fine_max_points));
      std::sort(order.begin(), order.end());
    }
    // The matches whose sub-pixel refinement ran away are mostly wrong (drop_diverged): with that
    // option the pose is computed without them, and with them only when it fails without.
    struct Hit {
      PoseMeasurement m;
      map::Measurement meas;
      bool diverged = false;
    };
    std::vector<Hit> hits;
    hits.reserve(order.size());
    for (size_t k : order) {
      const auto& c = cands[k];
      const auto& p = snap.points[c.point];
      const auto* src = source_of(p);
      if (!src) continue;
      ++a.attempted[static_cast<size_t>(c.pred.search_level)];
      const auto hit = find(c.pred, p, *src, radius);
      if (!hit) continue;
      hits.push_back({measurement(p, *hit),
                      {p.id, hit->uv, hit->level, false},
                      hit->subpix == image::SubPixStatus::kDiverged});
    }
    // Solves the pose from the hits, with or without the diverged ones.
    auto solve = [&](bool with_diverged) {
      Attempt b = a;
      std::vector<PoseMeasurement> ms;
      std::vector<const map::Measurement*> found;
      ms.reserve(hits.size());
      found.reserve(hits.size());
      for (const Hit& h : hits) {
        if (h.diverged && !with_diverged) continue;
        ++b.found[static_cast<size_t>(h.meas.level)];
        ms.push_back(h.m);
        found.push_back(&h.meas);
      }
      auto upd = update_pose(camera_, a.T_c_w, ms, config_.pose, T_previous);
      b.T_c_w = upd.T_c_w;
      b.inliers = upd.inliers;
      std::vector<double> depths;
      for (size_t i = 0; i < found.size(); ++i) {
        if (upd.weights[i] <= 0) continue;
        // Only well-fitting measurements go to the mapper with a keyframe.
        if (upd.errors[i] <= config_.keyframe_measurement_max_error) b.measurements.push_back(*found[i]);
        depths.push_back((b.T_c_w * ms[i].p_w).z());
      }
      if (!depths.empty()) b.median_depth = upper_median(depths);
      b.quality = assess(b, false);
      if (estimating_readout() && rows.per_px_per_readout > 0) {
        b.pose_ms = std::move(ms);
        b.pose_weights = std::move(upd.weights);  // last use
        b.rows = rows;
      }
      return b;
    };
    const bool drop = config_.drop_diverged;
    Attempt best = solve(!drop);
    if (drop && best.quality != TrackingStatus::kGood) {
      // Not GOOD without them: the diverged matches may be what carries a hard frame (blur, noise).
      Attempt with = solve(true);
      if (rank(with.quality) > rank(best.quality)) best = std::move(with);
    }
    return best;
  };
  Attempt fine = fine_stage(a, fine_radius);
  if (!fine.coarse) return fine;
  // The coarse pose rests on few matches of the coarse levels. When the fine stage from it is not
  // GOOD, the fine stage from the prediction (full radius) may be (braking close to an obstacle:
  // the coarse levels find 2 of 27 points; retry_without_coarse). When it is GOOD it may still be
  // wrong (a yaw past repetitive pillars: 1.6 degrees off on 102 inliers; with the comparison
  // the prediction's fine stage has 142 where the coarse pose's has 113): the prediction's pose
  // is kept when it is GOOD too and more of its matches fit within keyframe_measurement_max_error
  // (coarse_compare_prediction). The prediction searches with the full radius, the coarse pose
  // with the smaller one after a coarse stage, as each would alone; that favours the prediction
  // a little, which is what was measured.
  const bool good = fine.quality == TrackingStatus::kGood;
  const double since_pose = pose_t_ ? f.t - *pose_t_ : -1.0;  // none after a bad frame or a recovery
  const bool video_rate = since_pose > 0 && since_pose <= config_.coarse_compare_max_interval_s;
  if (good ? config_.coarse_compare_prediction && !after_recovery && video_rate
           : config_.retry_without_coarse && !low_contrast(f)) {
    Attempt plain;
    plain.T_c_w = T_pred;
    cands = std::move(cands_of_prediction);  // fine.coarse: predicted from T_pred before the coarse stage
    Attempt other = fine_stage(plain, config_.fine_radius_px);
    const bool better = good ? other.quality == TrackingStatus::kGood && other.measurements.size() > fine.measurements.size()
                             : rank(other.quality) > rank(fine.quality);
    if (better) fine = std::move(other);
  }
  return fine;
}

Tracker::KeyframeWish Tracker::want_keyframe(const map::MapSnapshot& snap, const map::FrameFeatures& f,
                                             const Attempt& a) const {
  // PTAM adds keyframes only when tracking is GOOD. A view that leaves the map (flying up to an
  // obstacle: the points behind it are occluded) turns DODGY exactly when it needs new points
  // most, so a DODGY frame with enough inliers may become a keyframe too.
  const bool usable = a.quality == TrackingStatus::kGood ||
                      (a.quality == TrackingStatus::kDodgy && a.inliers >= config_.keyframe_min_inliers_dodgy);
  if (!usable) return KeyframeWish::kNo;
  if (frame_index_ - last_keyframe_frame_ < config_.keyframe_min_frames) return KeyframeWish::kNo;
  // The paper's least_num: too few corners on the two finest levels for a keyframe.
  if (!detector_.is_keyframe_candidate(f.corners.counts())) return KeyframeWish::kNo;
  const Vec3 c = a.T_c_w.inverse().translation();
  const double depth = std::max(1e-9, a.median_depth);
  // Optical axes in the world: the turn rule compares cosines (the closest-looking near keyframe).
  const bool turn_rule = config_.keyframe_turn_deg > 0;
  const Vec3 axis = a.T_c_w.rotation().row(2).transpose();
  double nearest = 1e300;
  double best_cos = -1.0;
  for (const auto& kf : snap.keyframes) {
    const double d = (kf.T_c_w.inverse().translation() - c).norm();
    nearest = std::min(nearest, d);
    if (turn_rule && d / depth <= config_.keyframe_distance_ratio)
      best_cos = std::max(best_cos, axis.dot(kf.T_c_w.rotation().row(2).transpose()));
  }
  int att = 0;
  for (int n : a.attempted) att += n;
  // Far from every keyframe, or turned away from the near ones, or leaving the mapped area (few of
  // the points it could see were found).
  const bool due = nearest / depth > config_.keyframe_distance_ratio ||
                   (turn_rule && best_cos < std::cos(config_.keyframe_turn_deg * std::numbers::pi / 180.0)) ||
                   (att > 0 && static_cast<double>(a.inliers) / att < config_.keyframe_low_overlap_ratio &&
                    nearest / std::max(1e-9, a.median_depth) > 0.5 * config_.keyframe_distance_ratio);
  if (!due) return KeyframeWish::kNo;
  // PTAM's rule: no keyframe while the mapper's queue is full (it is not keeping up).
  return inbox_.queue_full() ? KeyframeWish::kMapperBusy : KeyframeWish::kYes;
}

bool Tracker::relocalise(const map::MapSnapshot& snap, const map::FrameFeatures& frame, const std::vector<SE3>& poses,
                         FrameResult& r) {
  for (const SE3& T : poses) {
    velocity_ = Vec6::Zero();
    Attempt a = track_from(snap, frame, T, true);
    if (assess(a, true) != TrackingStatus::kGood) continue;
    lost_ = false;
    bad_frames_ = 0;
    previous_coarse_ratio_ = coarse_ratio(a);
    T_c_w_ = a.T_c_w;
    pose_t_ = frame.t;
    r.status = TrackingStatus::kGood;
    r.T_c_w = a.T_c_w;
    r.attempted = a.attempted;
    r.found = a.found;
    r.inliers = a.inliers;
    r.measurements = a.measurements;
    r.median_depth = a.median_depth;
    r.relocalised = true;
    r.message = "relocalised";
    return true;
  }
  return false;
}

FrameResult Tracker::track(const std::shared_ptr<map::FrameFeatures>& frame, const std::vector<SE3>& relocalisation_poses) {
  ++frame_index_;
  // The rotation estimator compares with the frame just before, whatever became of it.
  image::SmallBlurryImage previous;
  if (config_.rotation_estimator) previous = std::exchange(previous_sbi_, frame->sbi);
  FrameResult r;
  r.index = frame_index_;
  r.t = frame->t;
  r.map_id = map_epoch_;
  r.readout_s = readout_.readout();
  r.energy_gated = energy_gate(*frame) > 0;
  for (int l = 0; l < map::kLevels; ++l) {
    r.corners[static_cast<size_t>(l)] = l < frame->corners.num_levels ? static_cast<int>(frame->corners.levels[static_cast<size_t>(l)].size()) : 0;
    r.thresholds[static_cast<size_t>(l)] = frame->corners.thresholds[static_cast<size_t>(l)];
  }

  // ---- initialisation ---------------------------------------------------------------------
  if (!initialised_ && seeking_new_map_ && !relocalisation_poses.empty() && inbox_.init_state() == map::InitState::kNone) {
    // The old map is still there while no new initial map was proposed: the view may return to it.
    const auto snap = map_.snapshot();
    FrameResult back = r;
    if (!snap->empty() && relocalise(*snap, *frame, relocalisation_poses, back) && inbox_.cancel_new_map()) {
      initialised_ = true;
      seeking_new_map_ = false;
      initialiser_.reset();
      return back;
    }
  }
  if (!initialised_) {
    const auto state = inbox_.init_state();
    if (state == map::InitState::kFailed) {
      r.message = "initialising: the mapper refused the initial map (" + inbox_.init_failure() + "); starting over";
      inbox_.acknowledge_init_failure();
      initialiser_.reset();
    }
    if (state == map::InitState::kNone || state == map::InitState::kFailed) {
      auto proposal = initialiser_.add_frame(frame, r.message);
      if (proposal) {
        init_history_ = initialiser_.take_history();
        inbox_.submit_initialisation(std::move(*proposal));
      }
    }
    if (inbox_.init_state() == map::InitState::kDone) {
      const auto snap = map_.snapshot();
      search_cache_.clear();  // the new map's ids name other patches
      if (seeking_new_map_) {
        ++map_epoch_;
        seeking_new_map_ = false;
        r.map_id = map_epoch_;
      }
      initialised_ = true;
      lost_ = false;
      bad_frames_ = 0;
      velocity_ = Vec6::Zero();
      T_c_w_ = snap->keyframes.back().T_c_w;
      pose_t_ = snap->keyframes.back().features->t;
      last_keyframe_frame_ = frame_index_;
      r.initialised_here = frame.get() == snap->keyframes.back().features.get();
      const TrailHistory history = std::exchange(init_history_, {});
      if (estimating_readout()) {
        // The backfilled frames tell the readout too; they are posed again with its estimate.
        std::vector<std::pair<ReadoutObservation, double>> observations;
        const double before = readout_.readout();
        r.backfilled = backfill(*snap, history, !r.initialised_here, before, &observations);
        for (const auto& [o, interval] : observations) readout_.add(o, interval);
        if (readout_.readout() != before) r.backfilled = backfill(*snap, history, !r.initialised_here, readout_.readout(), nullptr);
      } else {
        r.backfilled = backfill(*snap, history, !r.initialised_here, readout_.readout(), nullptr);
      }
      r.readout_s = readout_.readout();
      if (r.initialised_here) {
        // The first frame's other prediction (see the tracking stage): the initialisation may
        // end in the middle of a fast move.
        if (auto v = motion_into_second_view(history, r.backfilled, T_c_w_, config_.initial_velocity_frames)) {
          init_motion_ = config_.velocity_decay * *v;
          if (config_.initial_velocity_first) velocity_ = *init_motion_;
        }
        r.status = TrackingStatus::kGood;
        r.T_c_w = T_c_w_;
        r.message = fmt::format("initialised: {} keyframes, {} points ({}; {} earlier frames posed)", snap->keyframes.size(),
                                snap->points.size(), history.summary, r.backfilled.size());
        return r;
      }
      // The map was built from an older frame (threaded mode): track this one normally below.
    } else {
      r.status = TrackingStatus::kInitialising;
      if (inbox_.init_state() == map::InitState::kPending && r.message.empty())
        r.message = "initialising: the mapper is building the initial map";
      return r;
    }
  }

  const auto snap = map_.snapshot();
  if (snap->empty()) {
    // The map was reset under us.
    reset();
    r.status = TrackingStatus::kInitialising;
    r.message = "initialising: the map is empty";
    return r;
  }

  // ---- relocalisation ---------------------------------------------------------------------
  if (lost_) {
    if (relocalise(*snap, *frame, relocalisation_poses, r)) return r;
    r.status = TrackingStatus::kLost;
    r.message = relocalisation_poses.empty() ? "lost: no relocalisation candidate" : "lost: relocalisation failed";
    if (config_.new_map_after_lost_s > 0 && frame->t - lost_since_t_ >= config_.new_map_after_lost_s) {
      // Far from every keyframe for too long: initialise a new map from the coming views (the
      // old map stays, and relocalisation into it is still tried, until the new one is built).
      r.message = fmt::format("lost for {:.1f} s: starting a new map", frame->t - lost_since_t_);
      reset();
      inbox_.request_new_map();
      seeking_new_map_ = true;
      r.new_map = true;
    }
    return r;
  }

  // ---- tracking ---------------------------------------------------------------------------
  Vec6 motion = velocity_;
  if (!previous.empty() && previous.size() == frame->sbi.size()) {
    // PTAM's ApplyMotionModel with the rotation estimator: the thumbnail alignment explains the
    // image motion as a rotation, so the sideways translation of the motion model is dropped.
    const auto al = frame->sbi.align_to(previous, config_.rotation_iterations);
    const SO3 R_cur_prev = image::rotation_from_alignment(camera_, al, frame->sbi.size(), frame->pyramid.size(0).width);
    motion.tail<3>() = R_cur_prev.log();
    motion[0] = 0;
    motion[1] = 0;
  }
  SE3 T_pred = SE3::exp(motion) * T_c_w_;
  Attempt a = track_from(*snap, *frame, T_pred, false);
  if (init_motion_) {
    // The first frame after initialisation has two predictions: PTAM's static camera and the
    // motion measured on the posed initialisation frames. The first one tried is the motion model
    // (zero unless initial_velocity_first); the other is tried when that does not track GOOD (or
    // always, with initial_velocity_first) and the better attempt is kept.
    const Vec6 other = config_.initial_velocity_first ? Vec6::Zero() : *init_motion_;
    init_motion_.reset();
    if (config_.initial_velocity_first || a.quality != TrackingStatus::kGood) {
      const SE3 T_other = SE3::exp(other) * T_c_w_;
      // The coarse stage follows the speed of the prediction being tried.
      const Vec6 tried = std::exchange(velocity_, other);
      Attempt b = track_from(*snap, *frame, T_other, false);
      if (rank(b.quality) > rank(a.quality) || (rank(b.quality) == rank(a.quality) && b.inliers > a.inliers)) {
        a = std::move(b);
        T_pred = T_other;
      } else {
        velocity_ = tried;
      }
    }
  }
  r.attempted = a.attempted;
  r.found = a.found;
  r.inliers = a.inliers;
  r.coarse_stage = a.coarse;
  if (a.quality == TrackingStatus::kLost) {
    ++bad_frames_;
    if (bad_frames_ >= config_.lost_after_bad_frames) {
      lost_ = true;
      lost_since_t_ = frame->t;
      velocity_ = Vec6::Zero();
      r.status = TrackingStatus::kLost;
      r.message = "lost: tracking failed for " + std::to_string(bad_frames_) + " frames";
      return r;
    }
    // A bad frame: keep the prediction as the pose (PTAM does too) but report it as dodgy only
    // when the pose update still had support.
    r.status = TrackingStatus::kLost;
    r.message = "bad frame";
    T_c_w_ = T_pred;
    pose_t_.reset();
    return r;
  }
  bad_frames_ = 0;
  if (estimating_readout() && a.quality == TrackingStatus::kGood && pose_t_ && a.rows.per_px_per_readout > 0)
    readout_.add(observe_readout(a.rows, a.T_c_w, T_c_w_, a.pose_ms, a.pose_weights, readout_.readout()), frame->t - *pose_t_);
  r.readout_s = readout_.readout();
  previous_coarse_ratio_ = coarse_ratio(a);
  const Vec6 delta = (a.T_c_w * T_c_w_.inverse()).log();
  velocity_ = config_.velocity_decay * (0.5 * delta + 0.5 * velocity_);
  T_c_w_ = a.T_c_w;
  pose_t_ = frame->t;
  r.status = a.quality;
  r.T_c_w = a.T_c_w;
  r.median_depth = a.median_depth;
  r.measurements = a.measurements;

  const KeyframeWish wish = want_keyframe(*snap, *frame, a);
  r.keyframe_deferred = wish == KeyframeWish::kMapperBusy;
  if (wish == KeyframeWish::kYes) {
    const bool normal_contrast = !low_contrast(*frame);
    make_candidates(*frame, normal_contrast && static_cast<int>(a.measurements.size()) < config_.weak_candidates_below_measurements);
    map::KeyFrameProposal kp;
    kp.features = frame;
    kp.T_c_w = a.T_c_w;
    kp.measurements = std::move(a.measurements);
    kp.normal_contrast = normal_contrast;
    if (inbox_.submit_keyframe(std::move(kp))) {
      r.keyframe_proposed = true;
      last_keyframe_frame_ = frame_index_;
    }
  }
  return r;
}

// Poses for the frames the initialiser followed before the map existed: the reference is the
// first keyframe; every frame between it and the second view is posed by the robust pose update
// from its trail positions, each trail standing for the map point triangulated from it (found by
// the point's source pixel in the first keyframe), starting from the previous frame's pose.
// Frames with fewer than min_inliers inliers get no pose (and later ones start from the last
// pose found).
std::vector<std::pair<double, SE3>> Tracker::backfill(
    const map::MapSnapshot& snap, const TrailHistory& h, bool with_second_view, double readout,
    std::vector<std::pair<ReadoutObservation, double>>* observations) const {
  std::vector<std::pair<double, SE3>> out;
  if (snap.keyframes.size() < 2 || h.reference_uv.empty()) return out;
  const auto& kf0 = snap.keyframes.front();
  if (!kf0.features || kf0.features->t != h.t_reference) return out;
  out.emplace_back(h.t_reference, kf0.T_c_w);
  // Trail index -> map point, through the point's source pixel (the trail's reference corner).
  std::map<std::pair<double, double>, const map::MapPoint*> by_source;
  for (const map::MapPoint& p : snap.points)
    if (p.source_kf == kf0.id && p.source_level == 0) by_source.emplace(std::pair{p.source_uv.x(), p.source_uv.y()}, &p);
  std::vector<const map::MapPoint*> point_of(h.reference_uv.size(), nullptr);
  for (size_t i = 0; i < h.reference_uv.size(); ++i) {
    const auto it = by_source.find({h.reference_uv[i].x(), h.reference_uv[i].y()});
    if (it != by_source.end()) point_of[i] = it->second;
  }
  SE3 T = kf0.T_c_w;
  double t_T = h.t_reference;
  std::vector<PoseMeasurement> ms;
  for (const TrailFrame& f : h.frames) {
    // Rolling shutter against the previous posed frame, as in tracking.
    const RowTimes rows = row_times(f.t, t_T, readout);
    ms.clear();
    for (size_t j = 0; j < f.trail.size(); ++j) {
      const map::MapPoint* p = f.trail[j] < point_of.size() ? point_of[f.trail[j]] : nullptr;
      if (p) ms.push_back({p->p_w, f.uv[j], 1.0, rows.of(f.uv[j])});
    }
    if (static_cast<int>(ms.size()) < config_.min_inliers) continue;
    const PoseUpdateResult pr = update_pose(camera_, T, ms, config_.pose, rows.rolling() ? &T : nullptr);
    if (pr.inliers < config_.min_inliers) continue;
    if (observations && rows.per_px_per_readout > 0)
      observations->emplace_back(observe_readout(rows, pr.T_c_w, T, ms, pr.weights, readout), f.t - t_T);
    T = pr.T_c_w;
    t_T = f.t;
    out.emplace_back(f.t, T);
  }
  // Threaded mode: the map was built from an older frame than the one that sees it, so the second
  // view's own pose is an output here too.
  const auto& kf1 = snap.keyframes[1];
  if (with_second_view && kf1.features && kf1.features->t > out.back().first) out.emplace_back(kf1.features->t, kf1.T_c_w);
  return out;
}

}  // namespace aeroptam::tracking
