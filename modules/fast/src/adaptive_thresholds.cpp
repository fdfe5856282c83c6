#include "aeroptam/fast/adaptive_thresholds.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace aeroptam::fast {

namespace {

constexpr const char* kPrefix = "fast.adaptive.";

std::string field(const char* name) { return std::string(kPrefix) + name; }
std::string field(const char* name, int level) {
  return std::string(kPrefix) + name + "[" + std::to_string(level) + "]";
}

constexpr std::size_t at(int level) { return static_cast<std::size_t>(level); }

}  // namespace

std::string to_string(StepPolicy policy) {
  switch (policy) {
    case StepPolicy::proportional:
      return "proportional";
    case StepPolicy::fixed_step:
      return "fixed_step";
  }
  AEROPTAM_CHECK(false, "unknown StepPolicy");
  return {};
}

Result<StepPolicy> parse_step_policy(std::string_view text, const std::string& field_name) {
  if (text == "proportional") return StepPolicy::proportional;
  if (text == "fixed_step") return StepPolicy::fixed_step;
  return make_error("", field_name,
                    "expected one of proportional, fixed_step, got '" + std::string(text) + "'");
}

Status AdaptiveFastConfig::validate() const {
  for (int l = 0; l < image::kMaxLevels; ++l) {
    const std::size_t i = at(l);
    if (num_i[i] < 0) return make_error("", field("num_i", l), "expected >= 0, got " + std::to_string(num_i[i]));
    if (min_thresh_i[i] < 0 || min_thresh_i[i] > 255) {
      return make_error("", field("min_thresh_i", l), "expected in [0, 255], got " + std::to_string(min_thresh_i[i]));
    }
    if (thresh_i[i] < min_thresh_i[i] || thresh_i[i] > 255) {
      return make_error("", field("thresh_i", l),
                        "expected in [min_thresh_i = " + std::to_string(min_thresh_i[i]) + ", 255], got " +
                            std::to_string(thresh_i[i]));
    }
    if (max_thresh_i[i] < thresh_i[i] || max_thresh_i[i] > 255) {
      return make_error("", field("max_thresh_i", l),
                        "expected in [thresh_i = " + std::to_string(thresh_i[i]) + ", 255], got " +
                            std::to_string(max_thresh_i[i]));
    }
  }
  if (least_num < 0) return make_error("", field("least_num"), "expected >= 0, got " + std::to_string(least_num));
  if (step_policy != StepPolicy::proportional && step_policy != StepPolicy::fixed_step) {
    return make_error("", field("step_policy"), "expected proportional or fixed_step");
  }
  if (!std::isfinite(gamma) || gamma <= 0.0) {
    return make_error("", field("gamma"), "expected a finite number > 0, got " + std::to_string(gamma));
  }
  if (!std::isfinite(min_factor) || min_factor <= 0.0 || min_factor >= 1.0) {
    return make_error("", field("min_factor"), "expected in (0, 1), got " + std::to_string(min_factor));
  }
  if (fixed_step < 1) return make_error("", field("fixed_step"), "expected >= 1, got " + std::to_string(fixed_step));
  if (!std::isfinite(raise_factor) || raise_factor <= 1.0) {
    return make_error("", field("raise_factor"), "expected a finite number > 1, got " + std::to_string(raise_factor));
  }
  if (raise_step < 0) return make_error("", field("raise_step"), "expected >= 0, got " + std::to_string(raise_step));
  if (max_rounds < 1) return make_error("", field("max_rounds"), "expected >= 1, got " + std::to_string(max_rounds));
  return Status::success();
}

AdaptiveFastConfig scale_targets_to_image(AdaptiveFastConfig config, int width, int height) {
  AEROPTAM_CHECK(width > 0 && height > 0, "scale_targets_to_image needs a positive image size");
  const double s = static_cast<double>(width) * static_cast<double>(height) / (640.0 * 480.0);
  const auto scale = [s](int n) { return n == 0 ? 0 : std::max(1, static_cast<int>(std::lround(n * s))); };
  for (int& n : config.num_i) n = scale(n);
  config.least_num = scale(config.least_num);
  return config;
}

int lowered_threshold(const AdaptiveFastConfig& config, int level, int thresh, int count) {
  AEROPTAM_CHECK(level >= 0 && level < image::kMaxLevels, "lowered_threshold: bad level");
  const int floor_t = config.min_thresh_i[at(level)];
  const int num = config.num_i[at(level)];
  AEROPTAM_CHECK(thresh > floor_t && count < num && count >= 0, "lowered_threshold: level needs no lowering");
  int next = thresh - config.fixed_step;
  if (config.step_policy == StepPolicy::proportional) {
    const double ratio = static_cast<double>(count) / static_cast<double>(num);
    const double factor = std::max(config.min_factor, std::pow(ratio, config.gamma));
    // +1e-9: products that are integers in exact arithmetic (10 * 0.8) must not floor to one less.
    next = std::min(thresh - 1, static_cast<int>(std::floor(thresh * factor + 1e-9)));
  }
  return std::max(floor_t, next);
}

AdaptiveThresholds::AdaptiveThresholds(AdaptiveFastConfig config) : config_(config), thresh_(config.thresh_i) {
  const Status s = config_.validate();
  AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
  record_.next_thresholds = thresh_;
}

bool AdaptiveThresholds::is_keyframe_candidate(const LevelCounts& counts) const {
  return counts.corners[0] + counts.corners[1] >= config_.least_num;
}

void AdaptiveThresholds::begin_frame() {
  if (in_frame_) finish_frame();
  redetect_ = false;
}

void AdaptiveThresholds::start_frame(const LevelCounts& counts, bool is_keyframe_candidate) {
  record_ = AdaptiveFrameRecord{};
  record_.first_counts = counts;
  record_.first_thresholds = thresh_;
  record_.adapted = (is_keyframe_candidate || config_.apply_every_frame) &&
                    (!config_.least_num_before_adapting || this->is_keyframe_candidate(counts));
  in_frame_ = true;
}

void AdaptiveThresholds::update(const LevelCounts& counts, bool is_keyframe_candidate) {
  if (!redetect_) start_frame(counts, is_keyframe_candidate);
  ++record_.rounds;
  last_counts_ = counts;
  record_.final_counts = counts;
  record_.final_thresholds = thresh_;

  bool lowered = false;
  if (record_.adapted) {
    for (int l = 0; l < image::kMaxLevels; ++l) {
      const std::size_t i = at(l);
      const int num = config_.num_i[i];
      if (num == 0 || counts.corners[i] >= num || thresh_[i] <= config_.min_thresh_i[i]) continue;
      thresh_[i] = lowered_threshold(config_, l, thresh_[i], counts.corners[i]);
      record_.lowered[i] = true;
      lowered = true;
    }
  }
  redetect_ = lowered && record_.rounds < config_.max_rounds;
  if (!redetect_) finish_frame();
}

void AdaptiveThresholds::finish_frame() {
  in_frame_ = false;
  redetect_ = false;
  record_.keyframe_candidate = is_keyframe_candidate(record_.final_counts);
  if (config_.raise_step > 0 && (config_.raise_every_frame || record_.adapted)) {
    for (int l = 0; l < image::kMaxLevels; ++l) {
      const std::size_t i = at(l);
      const int num = config_.num_i[i];
      if (num == 0 || record_.lowered[i] || thresh_[i] >= config_.max_thresh_i[i]) continue;
      if (static_cast<double>(record_.final_counts.corners[i]) <= config_.raise_factor * num) continue;
      thresh_[i] = std::min(config_.max_thresh_i[i], thresh_[i] + config_.raise_step);
      record_.raised[i] = true;
    }
  }
  record_.next_thresholds = thresh_;
}

}  // namespace aeroptam::fast
