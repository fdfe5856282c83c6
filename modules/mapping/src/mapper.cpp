#include "aeroptam/mapping/mapper.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "aeroptam/geometry/bundle_adjustment.hpp"
#include "aeroptam/geometry/triangulate.hpp"
#include "aeroptam/image/patch.hpp"
#include "aeroptam/image/pyramid.hpp"

namespace aeroptam::mapping {
namespace {
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// Distance from q to the segment [a, b].
double segment_distance(const Vec2& q, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  double t = len2 > 0 ? (q - a).dot(ab) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return (a + t * ab - q).norm();
}
}  // namespace

Status MapperConfig::validate() const {
  auto bad = [](const char* field, const std::string& what) { return make_error("", field, what); };
  if (!(initial_baseline > 0)) return bad("initial_baseline", "expected a positive length in map units");
  if (min_initial_points < 8) return bad("min_initial_points", "expected at least 8");
  if (max_queue < 1) return bad("max_queue", "expected at least 1");
  if (local_ba_neighbours < 1) return bad("local_ba_neighbours", "expected at least 1");
  if (local_ba_iterations < 1 || local_ba_iterations > 1000) return bad("local_ba_iterations", "expected 1..1000");
  if (global_ba_iterations < 1 || global_ba_iterations > 1000) return bad("global_ba_iterations", "expected 1..1000");
  if (global_ba_every < 1) return bad("global_ba_every", "expected at least 1");
  if (!(epipolar_max_distance_px > 0)) return bad("epipolar_max_distance_px", "expected a positive distance");
  if (!(min_depth_ratio > 0 && min_depth_ratio < 1 && max_depth_ratio > 1))
    return bad("min_depth_ratio", "expected 0 < min_depth_ratio < 1 < max_depth_ratio");
  if (!(ba_outlier_sigma > 0)) return bad("ba_outlier_sigma", "expected a positive number of sigmas");
  if (!(point_depth_sigma_px >= 0)) return bad("point_depth_sigma_px", "expected a noise >= 0 pixels (0 = off)");
  if (!(min_parallax_deg >= 0) || !(uncertain_min_parallax_deg >= 0))
    return bad(min_parallax_deg >= 0 ? "uncertain_min_parallax_deg" : "min_parallax_deg", "expected an angle >= 0 degrees");
  return {};
}

MapperTask next_mapper_task(const MapperWork& w) {
  if (w.initialise_queued) return MapperTask::kInitialise;
  if (w.keyframes_queued > 0) return MapperTask::kAddKeyFrame;
  if (w.local_ba_due) return MapperTask::kLocalBA;
  if (w.refind_due) return MapperTask::kRefindNewPoints;
  if (w.global_ba_due) return MapperTask::kGlobalBA;
  if (w.retry_due) return MapperTask::kRetryOutliers;
  return MapperTask::kIdle;
}

const char* to_string(MapperTask task) {
  switch (task) {
    case MapperTask::kIdle: return "idle";
    case MapperTask::kInitialise: return "initialise";
    case MapperTask::kAddKeyFrame: return "add-keyframe";
    case MapperTask::kLocalBA: return "local-ba";
    case MapperTask::kRefindNewPoints: return "refind-new-points";
    case MapperTask::kGlobalBA: return "global-ba";
    case MapperTask::kRetryOutliers: return "retry-outliers";
  }
  return "?";
}

Mapper::Mapper(map::Map& map, MapperConfig config, bool deterministic)
    : map_(map), config_(config), deterministic_(deterministic) {
  AEROPTAM_CHECK(config_.validate().ok(), config_.validate().error().message);
  if (!deterministic_) thread_ = std::jthread([this](std::stop_token st) { run(st); });
}

Mapper::~Mapper() {
  if (thread_.joinable()) {
    thread_.request_stop();
    abort_ba_ = true;
    inbox_cv_.notify_all();
    thread_.join();
  }
}

void Mapper::submit_initialisation(InitialMapProposal proposal) {
  if (deterministic_) {
    {
      std::lock_guard lock(inbox_mutex_);
      inbox_.init = InitState::kPending;
    }
    do_initialise(std::move(proposal));
    return;
  }
  {
    std::lock_guard lock(inbox_mutex_);
    if (inbox_.finishing) return;  // no thread left to take it: it would stay pending for good
    if (inbox_.stopped) {
      inbox_.init = InitState::kFailed;
      inbox_.init_failure = "the mapping thread stopped: " + inbox_.stats.thread_error;
      return;
    }
    std::erase_if(inbox_.messages, [](const Message& m) { return std::holds_alternative<InitialMapProposal>(m); });
    inbox_.messages.emplace_front(std::move(proposal));
    inbox_.init = InitState::kPending;
    inbox_.idle = false;
    // Under the lock: the mapping thread clears the flag when it takes the last message (also
    // under the lock), so a flag set after this message was taken cannot abort the work it starts.
    abort_ba_ = true;
  }
  inbox_cv_.notify_all();
}

bool Mapper::submit_keyframe(KeyFrameProposal proposal) {
  AEROPTAM_CHECK(proposal.features != nullptr, "keyframe proposal without features");
  {
    std::lock_guard lock(inbox_mutex_);
    if (inbox_.init != InitState::kDone || inbox_.keyframes >= config_.max_queue || inbox_.finishing || inbox_.stopped)
      return false;
    if (!deterministic_) {
      inbox_.messages.emplace_back(QueuedKeyFrame{std::move(proposal), std::chrono::steady_clock::now()});
      ++inbox_.keyframes;
      inbox_.stats.max_queue = std::max(inbox_.stats.max_queue, inbox_.keyframes);
      inbox_.idle = false;
      abort_ba_ = true;  // under the lock, as in submit_initialisation
    }
  }
  if (deterministic_) {
    do_add_keyframe(std::move(proposal));
    return true;
  }
  inbox_cv_.notify_all();
  return true;
}

bool Mapper::queue_full() const {
  std::lock_guard lock(inbox_mutex_);
  return inbox_.keyframes >= config_.max_queue;
}

InitState Mapper::init_state() const {
  std::lock_guard lock(inbox_mutex_);
  return inbox_.init;
}

std::string Mapper::init_failure() const {
  std::lock_guard lock(inbox_mutex_);
  return inbox_.init_failure;
}

void Mapper::acknowledge_init_failure() {
  std::lock_guard lock(inbox_mutex_);
  if (inbox_.init == InitState::kFailed) inbox_.init = InitState::kNone;
}

void Mapper::request_new_map() {
  std::lock_guard lock(inbox_mutex_);
  // A keyframe already taken out of the queue is still counted until it is processed.
  const int dropped = static_cast<int>(
      std::erase_if(inbox_.messages, [](const Message& m) { return std::holds_alternative<QueuedKeyFrame>(m); }));
  inbox_.keyframes -= dropped;
  inbox_.stats.keyframes_dropped += dropped;
  inbox_.init = InitState::kNone;
}

bool Mapper::cancel_new_map() {
  std::lock_guard lock(inbox_mutex_);
  if (inbox_.init != InitState::kNone || map_.snapshot()->empty()) return false;
  inbox_.init = InitState::kDone;
  return true;
}

MapperStats Mapper::stats() const {
  std::lock_guard lock(inbox_mutex_);
  return inbox_.stats;
}

void Mapper::set_failure(const std::string& why) {
  std::lock_guard lock(inbox_mutex_);
  inbox_.stats.last_failure = why;
}

void Mapper::finish() {
  if (deterministic_) {
    if (map_.keyframes().size() >= 2) {
      do_bundle_adjustment(false);
      publish();
    }
    return;
  }
  if (!thread_.joinable()) return;
  {
    std::lock_guard lock(inbox_mutex_);
    inbox_.finishing = true;
  }
  inbox_cv_.notify_all();
  thread_.join();
}

void Mapper::wait_until_drained() {
  if (deterministic_ || !thread_.joinable()) return;
  std::unique_lock lock(inbox_mutex_);
  // idle is cleared by every submission and set only when nothing is queued, in flight or due.
  drained_cv_.wait(lock, [&] { return inbox_.idle || inbox_.finishing || inbox_.stopped; });
}

void Mapper::run(std::stop_token stop) {
  // Expected failures are values; an exception here (out of memory, an OpenCV error) must not end
  // the process with std::terminate and lose the run's outputs: the mapper stops, the tracker
  // keeps tracking against the last map, and the run reports the error at its end.
  try {
    run_loop(stop);
  } catch (const std::exception& e) {
    stop_on_error(e.what());
  } catch (...) {
    stop_on_error("unknown exception");
  }
}

void Mapper::stop_on_error(const std::string& what) {
  std::lock_guard lock(inbox_mutex_);
  inbox_.stats.thread_error = what;
  inbox_.stopped = true;
  inbox_.messages.clear();
  inbox_.keyframes = 0;
  inbox_.idle = true;
  if (inbox_.init == InitState::kPending) {
    inbox_.init = InitState::kFailed;
    inbox_.init_failure = "the mapping thread stopped: " + what;
  }
  drained_cv_.notify_all();
}

void Mapper::run_loop(std::stop_token stop) {
  while (!stop.stop_requested()) {
    std::optional<Message> msg;
    bool finishing = false;
    {
      std::unique_lock lock(inbox_mutex_);
      work_.initialise_queued = false;
      work_.keyframes_queued = 0;
      for (const auto& m : inbox_.messages) {
        if (std::holds_alternative<InitialMapProposal>(m)) work_.initialise_queued = true;
        else ++work_.keyframes_queued;
      }
      finishing = inbox_.finishing;
      const MapperTask task = next_mapper_task(work_);
      inbox_.idle = task == MapperTask::kIdle;
      if (task == MapperTask::kIdle) {
        drained_cv_.notify_all();
        if (finishing) break;
        inbox_cv_.wait(lock, stop, [&] { return !inbox_.messages.empty() || inbox_.finishing; });
        continue;
      }
      if (task == MapperTask::kInitialise || task == MapperTask::kAddKeyFrame) {
        msg = std::move(inbox_.messages.front());
        inbox_.messages.pop_front();
        if (inbox_.messages.empty()) abort_ba_ = false;
      } else {
        abort_ba_ = !inbox_.messages.empty();
      }
    }
    using Clock = std::chrono::steady_clock;
    const Clock::time_point started = Clock::now();
    if (msg) {
      const bool is_kf = std::holds_alternative<QueuedKeyFrame>(*msg);
      const Clock::time_point submitted = is_kf ? std::get<QueuedKeyFrame>(*msg).submitted : started;
      process(std::move(*msg));
      const Clock::time_point done = Clock::now();
      std::lock_guard lock(inbox_mutex_);
      inbox_.stats.busy_s += std::chrono::duration<double>(done - started).count();
      if (is_kf) {
        --inbox_.keyframes;
        inbox_.stats.keyframe_latency_s.push_back(std::chrono::duration<double>(done - submitted).count());
      }
      continue;
    }
    switch (next_mapper_task(work_)) {
      case MapperTask::kLocalBA:
        do_bundle_adjustment(true);
        break;
      case MapperTask::kRefindNewPoints:
        do_refind_new_points();
        break;
      case MapperTask::kGlobalBA:
        do_bundle_adjustment(false);
        break;
      case MapperTask::kRetryOutliers:
        work_.retry_due = false;
        break;
      default:
        break;
    }
    publish();
    const Clock::time_point done = Clock::now();
    std::lock_guard lock(inbox_mutex_);
    inbox_.stats.busy_s += std::chrono::duration<double>(done - started).count();
  }
  // End of stream: one last global bundle adjustment to convergence.
  if (!stop.stop_requested() && map_.keyframes().size() >= 2) {
    abort_ba_ = false;
    do_bundle_adjustment(false);
    publish();
  }
}

void Mapper::process(Message msg) {
  if (auto* init = std::get_if<InitialMapProposal>(&msg)) {
    do_initialise(std::move(*init));
  } else {
    do_add_keyframe(std::get<QueuedKeyFrame>(std::move(msg)).proposal);
  }
}

// ------------------------------------------------------------------------------ initialisation
void Mapper::do_initialise(InitialMapProposal p) {
  map_.clear();
  work_ = MapperWork{};
  refind_from_ = 0;
  keyframes_since_global_ = 0;
  const Camera& cam = map_.camera();
  const double t_norm = p.T_c1_c0.translation().norm();
  auto fail = [&](const std::string& why) {
    map_.clear();
    std::lock_guard lock(inbox_mutex_);
    inbox_.init = InitState::kFailed;
    inbox_.init_failure = why;
    inbox_.stats.last_failure = why;
  };
  if (!(t_norm > 0) || p.uv0.size() != p.p_c0.size() || p.uv1.size() != p.p_c0.size()) {
    fail("initial proposal has no baseline or inconsistent correspondences");
    return;
  }
  const double s = config_.initial_baseline / t_norm;
  map::KeyFrame kf0;
  kf0.T_c_w = SE3();
  kf0.features = p.first;
  kf0.fixed = true;
  map::KeyFrame kf1;
  kf1.T_c_w = SE3(p.T_c1_c0.so3(), p.T_c1_c0.translation() * s);
  kf1.features = p.second;
  const map::KeyFrameId id0 = map_.add_keyframe(std::move(kf0));
  const map::KeyFrameId id1 = map_.add_keyframe(std::move(kf1));
  for (size_t i = 0; i < p.p_c0.size(); ++i) {
    map::MapPoint mp;
    mp.p_w = p.p_c0[i] * s;
    mp.source_kf = id0;
    mp.source_level = 0;
    mp.source_uv = p.uv0[i];
    map::set_patch_axes(cam, map_.keyframe(id0).T_c_w, p.uv0[i], mp.p_w, mp);
    const map::PointId pid = map_.add_point(mp);
    map_.keyframe(id0).measurements.push_back({pid, p.uv0[i], 0, false});
    map_.keyframe(id1).measurements.push_back({pid, p.uv1[i], 0, false});
  }
  do_bundle_adjustment(false);
  for (auto& kf : map_.keyframes()) map_.update_depth_stats(kf);
  // More points on every level, from the second keyframe's candidates searched in the first.
  for (int level = 0; level < map::kLevels; ++level) add_points_epipolar(id1, id0, level, config_.min_parallax_deg);
  do_bundle_adjustment(false);
  remove_bad_points();
  for (auto& kf : map_.keyframes()) map_.update_depth_stats(kf);
  const int good = static_cast<int>(map_.good_point_count());
  if (good < config_.min_initial_points) {
    fail(fmt::format("initial map kept {} points after bundle adjustment, expected at least {}", good,
                     config_.min_initial_points));
    return;
  }
  refind_from_ = static_cast<map::PointId>(map_.points().size());
  publish();
  std::lock_guard lock(inbox_mutex_);
  inbox_.init = InitState::kDone;
  inbox_.stats.keyframes = static_cast<int>(map_.keyframes().size());
  inbox_.stats.points = good;
}

// ---------------------------------------------------------------------------------- keyframes
void Mapper::do_add_keyframe(KeyFrameProposal p) {
  map::KeyFrame kf;
  kf.T_c_w = p.T_c_w;
  kf.features = std::move(p.features);
  kf.measurements = std::move(p.measurements);
  const map::KeyFrameId id = map_.add_keyframe(std::move(kf));
  map_.update_depth_stats(map_.keyframe(id));
  const map::KeyFrameId near = nearest_keyframe(id);
  if (near >= 0) {
    const double min_parallax = config_.point_depth_sigma_px > 0 && p.normal_contrast ? config_.uncertain_min_parallax_deg
                                                                                      : config_.min_parallax_deg;
    for (int level = 0; level < map::kLevels; ++level) add_points_epipolar(id, near, level, min_parallax);
  }
  work_.local_ba_due = true;
  work_.refind_due = true;
  ++keyframes_since_global_;
  // Global BA on the same schedule in both modes (every global_ba_every keyframes): run after
  // every keyframe it measured worse on every sequence but TUM fr1 (dim flight 0.29 -> 0.49 m).
  work_.global_ba_due = keyframes_since_global_ >= config_.global_ba_every;
  if (deterministic_) {
    do_bundle_adjustment(true);
    do_refind_new_points();
    if (keyframes_since_global_ >= config_.global_ba_every) do_bundle_adjustment(false);
  }
  publish();
  std::lock_guard lock(inbox_mutex_);
  inbox_.stats.keyframes = static_cast<int>(map_.keyframes().size());
  inbox_.stats.points = static_cast<int>(map_.good_point_count());
}

map::KeyFrameId Mapper::nearest_keyframe(map::KeyFrameId id) const {
  const auto& kfs = map_.keyframes();
  const Vec3 c = kfs[static_cast<size_t>(id)].T_c_w.inverse().translation();
  map::KeyFrameId best = -1;
  double best_d = 1e300;
  for (const auto& kf : kfs) {
    if (kf.id == id) continue;
    const double d = (kf.T_c_w.inverse().translation() - c).squaredNorm();
    if (d < best_d) {
      best_d = d;
      best = kf.id;
    }
  }
  return best;
}

int Mapper::add_points_epipolar(map::KeyFrameId src_id, map::KeyFrameId tgt_id, int level, double min_parallax_deg) {
  const Camera& cam = map_.camera();
  map::KeyFrame& src = map_.keyframe(src_id);
  const map::KeyFrame& tgt = map_.keyframe(tgt_id);
  const auto& feats = *src.features;
  const auto& tfeat = *tgt.features;
  if (level >= feats.pyramid.num_levels() || level >= tfeat.pyramid.num_levels()) return 0;
  const auto& cands = feats.candidates.levels[static_cast<size_t>(level)];
  if (cands.empty()) return 0;
  const double scale = image::level_scale(level);
  // PTAM's ThinCandidates: a candidate is busy when a measurement of the same level or the one
  // above lies within candidate_thinning_px level pixels.
  const double thin2 = std::pow(config_.candidate_thinning_px * scale, 2);
  std::vector<Vec2> used;
  used.reserve(src.measurements.size());
  for (const auto& m : src.measurements) {
    if (m.level == level || m.level == level + 1) used.push_back(m.uv);
  }

  const double mu = src.depth_mean;
  const double sd = src.depth_sigma;
  const double dmin = std::max(mu - config_.epipolar_depth_sigmas * sd, config_.min_depth_ratio * mu);
  const double dmax = std::min(mu + config_.epipolar_depth_sigmas * sd, config_.max_depth_ratio * mu);
  const SE3 T_t_s = tgt.T_c_w * src.T_c_w.inverse();
  const SE3 T_w_s = src.T_c_w.inverse();
  const cv::Mat& src_img = feats.pyramid.level(level);
  const cv::Mat& tgt_img = tfeat.pyramid.level(level);
  const auto& tcorners = tfeat.corners.levels[static_cast<size_t>(level)];
  constexpr int kSamples = 12;
  int added = 0;
  int tried = 0;
  std::vector<Vec2> curve;
  for (const auto& c : cands) {
    const Vec2 uv0 = image::level_to_zero(Vec2(c.pos.x, c.pos.y), level);
    bool near_existing = false;
    for (const auto& u : used) {
      if ((u - uv0).squaredNorm() < thin2) {
        near_existing = true;
        break;
      }
    }
    if (near_existing) continue;
    ++tried;
    const auto tmpl = image::make_template_no_warp(src_img, c.pos);
    if (!tmpl) continue;
    const Vec3 b = cam.unproject(uv0);
    if (!(b.z() > 1e-3)) continue;
    const Vec3 ray = b / b.z();
    // The epipolar curve: the ray sampled uniformly in inverse depth, projected into the target.
    curve.clear();
    for (int k = 0; k <= kSamples; ++k) {
      const double inv = 1.0 / dmax + (1.0 / dmin - 1.0 / dmax) * k / kSamples;
      const auto q = cam.project(T_t_s * (ray / inv));
      if (q) curve.push_back(image::zero_to_level(*q, level));
    }
    if (curve.size() < 2) continue;
    Vec2 lo = curve[0], hi = curve[0];
    for (const auto& q : curve) {
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    const double r = config_.epipolar_max_distance_px;
    int best_score = config_.epipolar_max_zmssd;
    std::optional<image::Corner> best;
    for (const auto& tc : tcorners.rows(static_cast<int>(std::floor(lo.y() - r)), static_cast<int>(std::ceil(hi.y() + r)))) {
      if (tc.x < lo.x() - r || tc.x > hi.x() + r) continue;
      if (!image::patch_fits(tgt_img.size(), tc.x, tc.y)) continue;
      const Vec2 q(tc.x, tc.y);
      double dist = 1e300;
      for (size_t k = 1; k < curve.size() && dist > r; ++k) dist = std::min(dist, segment_distance(q, curve[k - 1], curve[k]));
      if (dist > r) continue;
      const int score = image::zmssd_at(*tmpl, tgt_img, tc.x, tc.y);
      if (score < best_score) {
        best_score = score;
        best = tc;
      }
    }
    if (!best) continue;
    const auto refined = image::refine_subpixel(*tmpl, tgt_img, Vec2(best->x, best->y));
    if (!refined) continue;
    const Vec2 uv1 = image::level_to_zero(refined->pos, level);
    const auto p_w = triangulate(src.T_c_w, tgt.T_c_w, b, cam.unproject(uv1));
    if (!p_w) continue;
    // Checks: in front of both, depth plausible, enough parallax, reprojection within 2 sigma.
    const Vec3 p_s = src.T_c_w * *p_w;
    const Vec3 p_t = tgt.T_c_w * *p_w;
    if (p_s.z() < 0.5 * dmin || p_s.z() > 2.0 * dmax || p_t.z() <= 0) continue;
    const Vec3 c_s = T_w_s.translation();
    const Vec3 c_t = tgt.T_c_w.inverse().translation();
    const double cos_par = (*p_w - c_s).normalized().dot((*p_w - c_t).normalized());
    if (cos_par > std::cos(min_parallax_deg * kDegToRad)) continue;
    const auto r0 = cam.project(p_s);
    const auto r1 = cam.project(p_t);
    if (!r0 || !r1 || (*r0 - uv0).norm() > 2.0 * scale || (*r1 - uv1).norm() > 2.0 * scale) continue;
    map::MapPoint mp;
    mp.p_w = *p_w;
    mp.source_kf = src_id;
    mp.source_level = level;
    mp.source_uv = uv0;
    map::set_patch_axes(cam, src.T_c_w, uv0, p_s, mp);
    const map::PointId pid = map_.add_point(mp);
    src.measurements.push_back({pid, uv0, level, false});
    map_.keyframe(tgt_id).measurements.push_back({pid, uv1, level, false});
    used.push_back(uv0);
    ++added;
  }
  std::lock_guard lock(inbox_mutex_);
  inbox_.stats.epipolar_tried[static_cast<size_t>(level)] += tried;
  inbox_.stats.epipolar_added[static_cast<size_t>(level)] += added;
  return added;
}

// ------------------------------------------------------------------------- data association
int Mapper::refind_in_keyframe(map::KeyFrameId kf_id, double radius_px, map::PointId first_point) {
  map::KeyFrame& kf = map_.keyframe(kf_id);
  std::vector<char> measured(map_.points().size(), 0);
  for (const auto& m : kf.measurements) measured[static_cast<size_t>(m.point)] = 1;
  const Camera& cam = map_.camera();
  map::FindConfig fc;
  int found = 0;
  for (size_t i = static_cast<size_t>(first_point); i < map_.points().size(); ++i) {
    const auto& p = map_.points()[i];
    if (p.bad || measured[i]) continue;
    const auto pred = map::predict_point(cam, kf.T_c_w, p, kf.features->pyramid.num_levels());
    if (!pred) continue;
    const auto& source = *map_.keyframe(p.source_kf).features;
    const auto hit = map::find_point(*pred, p, source, *kf.features, radius_px, fc);
    if (!hit) continue;
    kf.measurements.push_back({p.id, hit->uv, hit->level, false});
    ++found;
  }
  return found;
}

void Mapper::do_refind_new_points() {
  // PTAM's ReFindNewlyMade: search the points made since the last pass in every keyframe.
  const map::PointId from = refind_from_;
  int n = 0;
  for (const auto& kf : map_.keyframes()) n += refind_in_keyframe(kf.id, config_.refind_radius_px, from);
  {
    std::lock_guard lock(inbox_mutex_);
    inbox_.stats.refound += n;
  }
  refind_from_ = static_cast<map::PointId>(map_.points().size());
  work_.refind_due = false;
}

// ------------------------------------------------------------------------- bundle adjustment
bool Mapper::do_bundle_adjustment(bool local) {
  auto& kfs = map_.keyframes();
  auto& pts = map_.points();
  if (kfs.size() < 2) {
    work_.local_ba_due = work_.global_ba_due = false;
    return true;
  }
  // Which keyframes move: all (global) or the newest and its nearest neighbours (local).
  std::vector<char> adjust(kfs.size(), local ? 0 : 1);
  if (local) {
    const map::KeyFrameId newest = kfs.back().id;
    adjust[static_cast<size_t>(newest)] = 1;
    const Vec3 c = kfs.back().T_c_w.inverse().translation();
    std::vector<std::pair<double, map::KeyFrameId>> dist;
    for (const auto& kf : kfs) {
      if (kf.id != newest) dist.emplace_back((kf.T_c_w.inverse().translation() - c).squaredNorm(), kf.id);
    }
    std::sort(dist.begin(), dist.end());
    for (size_t k = 0; k < dist.size() && static_cast<int>(k) < config_.local_ba_neighbours; ++k)
      adjust[static_cast<size_t>(dist[k].second)] = 1;
  }
  // Points: those measured in an adjusted keyframe. Keyframes: adjusted ones plus the fixed
  // ones that also see those points.
  std::vector<char> point_used(pts.size(), 0);
  for (const auto& kf : kfs) {
    if (!adjust[static_cast<size_t>(kf.id)]) continue;
    for (const auto& m : kf.measurements) {
      if (!pts[static_cast<size_t>(m.point)].bad) point_used[static_cast<size_t>(m.point)] = 1;
    }
  }
  BAProblem prob;
  prob.cameras.push_back(map_.camera());
  std::vector<int> cam_index(kfs.size(), -1), point_index(pts.size(), -1);
  std::vector<std::pair<size_t, size_t>> obs_ref;  // (keyframe, measurement index)
  for (const auto& kf : kfs) {
    bool sees = adjust[static_cast<size_t>(kf.id)] != 0;
    if (!sees) {
      for (const auto& m : kf.measurements) {
        if (point_used[static_cast<size_t>(m.point)]) {
          sees = true;
          break;
        }
      }
    }
    if (!sees) continue;
    cam_index[static_cast<size_t>(kf.id)] = static_cast<int>(prob.T_c_w.size());
    prob.T_c_w.push_back(kf.T_c_w);
    prob.cam_fixed.push_back(kf.fixed || !adjust[static_cast<size_t>(kf.id)]);
  }
  for (size_t i = 0; i < pts.size(); ++i) {
    if (!point_used[i]) continue;
    point_index[i] = static_cast<int>(prob.p_w.size());
    prob.p_w.push_back(pts[i].p_w);
    prob.point_fixed.push_back(false);
  }
  for (size_t k = 0; k < kfs.size(); ++k) {
    if (cam_index[k] < 0) continue;
    for (size_t j = 0; j < kfs[k].measurements.size(); ++j) {
      const auto& m = kfs[k].measurements[j];
      const int pi = point_index[static_cast<size_t>(m.point)];
      if (pi < 0) continue;
      prob.observations.push_back({cam_index[k], pi, m.uv, static_cast<double>(image::level_scale(m.level))});
      obs_ref.emplace_back(k, j);
    }
  }
  if (prob.observations.empty()) {
    if (local) work_.local_ba_due = false;
    else work_.global_ba_due = false;
    return true;
  }
  BAConfig cfg;
  cfg.max_iterations = local ? config_.local_ba_iterations : config_.global_ba_iterations;
  cfg.outlier_chi2 = config_.ba_outlier_sigma * config_.ba_outlier_sigma;
  auto result = run_bundle_adjustment(prob, cfg, deterministic_ ? nullptr : &abort_ba_);
  if (!result || !result->usable) {
    set_failure(result ? "bundle adjustment failed: " + result->solver_summary : result.error().message);
    if (local) work_.local_ba_due = false;
    else work_.global_ba_due = false;
    return false;
  }
  const BAReport& report = *result;
  // Write the results back (the mapper is the only writer).
  for (size_t k = 0; k < kfs.size(); ++k) {
    if (cam_index[k] >= 0) kfs[k].T_c_w = prob.T_c_w[static_cast<size_t>(cam_index[k])];
  }
  for (size_t i = 0; i < pts.size(); ++i) {
    if (point_index[i] >= 0) pts[i].p_w = prob.p_w[static_cast<size_t>(point_index[i])];
  }
  for (size_t o = 0; o < obs_ref.size(); ++o) {
    auto& m = kfs[obs_ref[o].first].measurements[obs_ref[o].second];
    m.outlier = report.outlier[o];
  }
  remove_bad_points();
  {
    std::lock_guard lock(inbox_mutex_);
    if (local) ++inbox_.stats.local_ba_runs;
    else ++inbox_.stats.global_ba_runs;
    if (report.aborted) ++inbox_.stats.ba_aborted;
  }
  if (!report.aborted) {
    if (local) {
      work_.local_ba_due = false;
    } else {
      work_.global_ba_due = false;
      work_.local_ba_due = false;
      keyframes_since_global_ = 0;
    }
  }
  return !report.aborted;
}

void set_depth_axes(std::vector<map::MapPoint>& points, const std::vector<map::KeyFrame>& keyframes, double noise_rad) {
  std::vector<Vec3> centre(keyframes.size());
  for (size_t k = 0; k < keyframes.size(); ++k) centre[k] = keyframes[k].T_c_w.inverse().translation();
  // Per point: the widest angle between its source ray and another measurement's ray (its cosine).
  std::vector<double> min_cos(points.size(), 1.0);
  for (size_t k = 0; k < keyframes.size(); ++k) {
    for (const auto& m : keyframes[k].measurements) {
      const auto i = static_cast<size_t>(m.point);
      const auto& p = points[i];
      if (p.bad || m.outlier || p.source_kf == keyframes[k].id) continue;
      const Vec3 r_s = (p.p_w - centre[static_cast<size_t>(p.source_kf)]).normalized();
      const Vec3 r_k = (p.p_w - centre[k]).normalized();
      min_cos[i] = std::min(min_cos[i], r_s.dot(r_k));
    }
  }
  for (size_t i = 0; i < points.size(); ++i) {
    auto& p = points[i];
    if (p.bad) continue;
    const Vec3 ray = p.p_w - centre[static_cast<size_t>(p.source_kf)];
    const double sine = std::max(1e-3, std::sqrt(std::max(0.0, 1.0 - min_cos[i] * min_cos[i])));
    p.depth_axis_w = ray * (noise_rad * image::level_scale(p.source_level) / sine);
  }
}

void Mapper::publish() {
  if (config_.point_depth_sigma_px > 0)
    set_depth_axes(map_.points(), map_.keyframes(), config_.point_depth_sigma_px / map_.camera().fx());
  map_.publish();
}

void Mapper::remove_bad_points() {
  auto& pts = map_.points();
  std::vector<int> inl(pts.size(), 0), outl(pts.size(), 0);
  for (const auto& kf : map_.keyframes()) {
    for (const auto& m : kf.measurements) {
      if (m.outlier) ++outl[static_cast<size_t>(m.point)];
      else ++inl[static_cast<size_t>(m.point)];
    }
  }
  int removed = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    auto& p = pts[i];
    p.n_inliers = inl[i];
    p.n_outliers = outl[i];
    if (p.bad) continue;
    if ((outl[i] > config_.max_outliers && outl[i] > inl[i]) || inl[i] < 2 || !p.p_w.allFinite()) {
      p.bad = true;
      ++removed;
    }
  }
  if (removed == 0) return;
  for (auto& kf : map_.keyframes()) {
    std::erase_if(kf.measurements, [&](const map::Measurement& m) { return pts[static_cast<size_t>(m.point)].bad; });
  }
  std::lock_guard lock(inbox_mutex_);
  inbox_.stats.points_removed += removed;
}

}  // namespace aeroptam::mapping
