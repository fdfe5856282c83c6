#include "aeroptam/tracking/initialiser.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "aeroptam/core/median.hpp"
#include "aeroptam/image/fast_detector.hpp"

namespace aeroptam::tracking {

Status InitialiserConfig::validate() const {
  if (max_corners < 20) return make_error("", "initialiser.max_corners", "expected at least 20");
  if (min_trails < 8) return make_error("", "initialiser.min_trails", "expected at least 8");
  if (!(min_median_motion_px > 0)) return make_error("", "initialiser.min_median_motion_px", "expected > 0");
  if (!(max_fb_error_px > 0)) return make_error("", "initialiser.max_fb_error_px", "expected > 0");
  if (!(restart_surviving_fraction >= 0 && restart_surviving_fraction < 1))
    return make_error("", "initialiser.restart_surviving_fraction", "expected 0 <= value < 1");
  if (klt_window < 5 || klt_window > 101) return make_error("", "initialiser.klt_window", "expected a window of 5..101 px");
  if (klt_levels < 0 || klt_levels > 8) return make_error("", "initialiser.klt_levels", "expected 0..8 pyramid levels");
  if (!(preferred_parallax_deg >= 0)) return make_error("", "initialiser.preferred_parallax_deg", "expected >= 0 (0 = off)");
  if (!(defer_min_surviving_fraction >= 0 && defer_min_surviving_fraction <= 1))
    return make_error("", "initialiser.defer_min_surviving_fraction", "expected a fraction in [0, 1]");
  if (!(defer_max_s >= 0)) return make_error("", "initialiser.defer_max_s", "expected >= 0 seconds");
  if (history_max_frames < 0) return make_error("", "initialiser.history_max_frames", "expected >= 0 (0 = keep none)");
  return two_view.validate();
}

Initialiser::Initialiser(const Camera& camera, InitialiserConfig config,
                         std::function<void(map::FrameFeatures&)> make_candidates, std::vector<std::array<int, 4>> mask)
    : camera_(camera), config_(std::move(config)), make_candidates_(std::move(make_candidates)), mask_(std::move(mask)) {}

void Initialiser::reset() {
  reference_.reset();
  previous_.release();
  origin_.clear();
  current_.clear();
  trail_.clear();
  history_ = {};
  attempts_ = 0;
  deferred_ = false;
  next_attempt_motion_px_ = 0;
}

void Initialiser::start_reference(const std::shared_ptr<map::FrameFeatures>& frame) {
  reset();
  const cv::Mat& img = frame->pyramid.level(0);
  std::vector<cv::Point2f> corners;
  cv::Mat mask(img.size(), CV_8UC1, cv::Scalar(0));
  const int border = 12;
  if (img.cols > 2 * border && img.rows > 2 * border)
    mask(cv::Rect(border, border, img.cols - 2 * border, img.rows - 2 * border)).setTo(255);
  for (const auto& r : mask_) mask(cv::Rect(r[0], r[1], r[2] - r[0], r[3] - r[1]) & cv::Rect(0, 0, img.cols, img.rows)).setTo(0);
  cv::goodFeaturesToTrack(img, corners, config_.max_corners, config_.corner_quality, config_.corner_min_distance, mask);
  if (static_cast<int>(corners.size()) < config_.min_trails) return;  // try again next frame
  reference_ = frame;
  previous_ = img;
  origin_ = corners;
  current_ = corners;
  trail_.resize(corners.size());
  for (size_t i = 0; i < trail_.size(); ++i) trail_[i] = static_cast<uint32_t>(i);
  history_.t_reference = frame->t;
  history_.reference_uv.reserve(corners.size());
  for (const cv::Point2f& c : corners) history_.reference_uv.emplace_back(c.x, c.y);
  reference_corners_ = corners.size();
  next_attempt_motion_px_ = config_.min_median_motion_px;
}

std::optional<map::InitialMapProposal> Initialiser::add_frame(const std::shared_ptr<map::FrameFeatures>& frame,
                                                              std::string& status) {
  if (!reference_) {
    start_reference(frame);
    status = reference_ ? fmt::format("initialising: reference frame with {} corners", origin_.size())
                        : "initialising: too few corners for a reference frame";
    return std::nullopt;
  }
  const cv::Mat& img = frame->pyramid.level(0);
  std::vector<cv::Point2f> next, back;
  std::vector<unsigned char> ok_f, ok_b;
  std::vector<float> err;
  const cv::Size win(config_.klt_window, config_.klt_window);
  const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
  cv::calcOpticalFlowPyrLK(previous_, img, current_, next, ok_f, err, win, config_.klt_levels, term);
  cv::calcOpticalFlowPyrLK(img, previous_, next, back, ok_b, err, win, config_.klt_levels, term);
  std::vector<cv::Point2f> o2, c2;
  std::vector<uint32_t> t2;
  const double fb2 = config_.max_fb_error_px * config_.max_fb_error_px;
  for (size_t i = 0; i < next.size(); ++i) {
    if (!ok_f[i] || !ok_b[i]) continue;
    const cv::Point2f d = back[i] - current_[i];
    if (d.dot(d) > fb2) continue;
    if (!camera_.in_image(Vec2(next[i].x, next[i].y), 4.0) || image::in_mask(next[i].x, next[i].y, mask_)) continue;
    o2.push_back(origin_[i]);
    c2.push_back(next[i]);
    t2.push_back(trail_[i]);
  }
  origin_ = std::move(o2);
  current_ = std::move(c2);
  trail_ = std::move(t2);
  previous_ = img;
  if (static_cast<int>(current_.size()) < config_.min_trails) {
    const size_t lost_with = current_.size();
    start_reference(frame);
    status = fmt::format("initialising: only {} trails survived, restarted the reference", lost_with);
    return std::nullopt;
  }
  std::vector<double> motion;
  motion.reserve(current_.size());
  for (size_t i = 0; i < current_.size(); ++i) {
    const cv::Point2f d = current_[i] - origin_[i];
    motion.push_back(std::sqrt(d.dot(d)));
  }
  const double median_motion = upper_median(motion);
  const double surviving = static_cast<double>(current_.size()) / static_cast<double>(std::max<size_t>(1, reference_corners_));
  const bool may_defer = surviving >= config_.defer_min_surviving_fraction && frame->t - reference_->t < config_.defer_max_s;
  // A solution deferred before is tried again at once when waiting is over (the trails are
  // going, or the reference is too old), not only after more motion.
  const bool waiting_over = deferred_ && !may_defer;
  if (median_motion < next_attempt_motion_px_ && !waiting_over) {
    remember(*frame);
    status = fmt::format("initialising: waiting for parallax ({} trails, median motion {:.1f} px of {:.1f})",
                         current_.size(), median_motion, next_attempt_motion_px_);
    return std::nullopt;
  }
  std::vector<Vec3> b0, b1;
  b0.reserve(current_.size());
  b1.reserve(current_.size());
  for (size_t i = 0; i < current_.size(); ++i) {
    b0.push_back(camera_.unproject(Vec2(origin_[i].x, origin_[i].y)));
    b1.push_back(camera_.unproject(Vec2(current_[i].x, current_[i].y)));
  }
  const double focal = 0.5 * (camera_.fx() + camera_.fy());
  auto tv = initialise_two_view(b0, b1, focal, config_.two_view);
  if (!tv) {
    remember(*frame);
    ++attempts_;
    next_attempt_motion_px_ = median_motion + config_.retry_motion_step_px;
    status = "initialising: two-view refused: " + tv.error().message;
    if (attempts_ >= config_.max_attempts_per_reference ||
        static_cast<double>(current_.size()) < config_.restart_surviving_fraction * static_cast<double>(reference_corners_))
      start_reference(frame);
    return std::nullopt;
  }
  if (tv->median_parallax_deg < config_.preferred_parallax_deg && may_defer) {
    remember(*frame);
    deferred_ = true;
    next_attempt_motion_px_ = median_motion + config_.retry_motion_step_px;
    status = fmt::format("initialising: two-view {} possible with {:.2f} deg parallax, waiting for {:.1f} deg ({:.0f}% of the trails left)",
                         to_string(tv->model), tv->median_parallax_deg, config_.preferred_parallax_deg, 100.0 * surviving);
    return std::nullopt;
  }
  map::InitialMapProposal p;
  make_candidates_(*reference_);
  make_candidates_(*frame);
  p.first = reference_;
  p.second = frame;
  p.T_c1_c0 = tv->T_1_0;
  for (size_t i = 0; i < current_.size(); ++i) {
    if (!tv->inliers[i] || !tv->triangulated[i]) continue;
    p.uv0.emplace_back(origin_[i].x, origin_[i].y);
    p.uv1.emplace_back(current_[i].x, current_[i].y);
    p.p_c0.push_back(tv->points_0[i]);
  }
  history_.summary = fmt::format("two-view {} with {} points, median parallax {:.2f} deg", to_string(tv->model),
                                 p.p_c0.size(), tv->median_parallax_deg);
  status = "initialising: " + history_.summary;
  proposed_history_ = std::move(history_);
  reset();
  return p;
}

void Initialiser::remember(const map::FrameFeatures& frame) {
  if (config_.history_max_frames <= 0) {
    ++history_.dropped;
    return;
  }
  if (history_.frames.size() >= static_cast<size_t>(config_.history_max_frames)) {
    history_.frames.erase(history_.frames.begin());
    ++history_.dropped;
  }
  TrailFrame f;
  f.t = frame.t;
  f.trail = trail_;
  f.uv.reserve(current_.size());
  for (const cv::Point2f& c : current_) f.uv.emplace_back(c.x, c.y);
  history_.frames.push_back(std::move(f));
}

}  // namespace aeroptam::tracking
