#include "aeroptam/fast/policy.hpp"

#include <cstddef>
#include <utility>

namespace aeroptam::fast {

std::string to_string(FastPolicy policy) {
  switch (policy) {
    case FastPolicy::fixed:
      return "fixed";
    case FastPolicy::adaptive:
      return "adaptive";
    case FastPolicy::ethz:
      return "ethz";
    case FastPolicy::orb_grid:
      return "orb-grid";
  }
  AEROPTAM_CHECK(false, "unknown FastPolicy");
  return {};
}

Result<FastPolicy> parse_fast_policy(std::string_view text, const std::string& field) {
  for (FastPolicy p : {FastPolicy::fixed, FastPolicy::adaptive, FastPolicy::ethz, FastPolicy::orb_grid}) {
    if (text == to_string(p)) return p;
  }
  return make_error("", field, "expected one of fixed, adaptive, ethz, orb-grid, got '" + std::string(text) + "'");
}

Status FixedFastConfig::validate() const {
  for (int l = 0; l < image::kMaxLevels; ++l) {
    const int t = thresh_i[static_cast<std::size_t>(l)];
    if (t < 0 || t > 255) {
      return make_error("", "fast.fixed.thresh_i[" + std::to_string(l) + "]",
                        "expected in [0, 255], got " + std::to_string(t));
    }
  }
  return Status::success();
}

Status FastPolicyConfig::validate() const {
  if (policy != FastPolicy::fixed && policy != FastPolicy::adaptive && policy != FastPolicy::ethz &&
      policy != FastPolicy::orb_grid) {
    return make_error("", "fast.policy", "expected one of fixed, adaptive, ethz, orb-grid");
  }
  if (Status s = fixed.validate(); !s) return s;
  if (Status s = adaptive.validate(); !s) return s;
  if (Status s = ethz.validate(); !s) return s;
  if (Status s = orb_grid.validate(); !s) return s;
  return Status::success();
}

Result<std::unique_ptr<image::ThresholdPolicy>> make_threshold_policy(const std::string& name,
                                                                      const FastPolicyConfig& config) {
  const Result<FastPolicy> policy = parse_fast_policy(name);
  if (!policy) return policy.error();
  std::unique_ptr<image::ThresholdPolicy> out;
  switch (*policy) {
    case FastPolicy::fixed:
      if (Status s = config.fixed.validate(); !s) return s.error();
      out = std::make_unique<image::FixedThresholds>(config.fixed.thresh_i);
      break;
    case FastPolicy::adaptive:
      if (Status s = config.adaptive.validate(); !s) return s.error();
      out = std::make_unique<AdaptiveThresholds>(config.adaptive);
      break;
    case FastPolicy::ethz:
      if (Status s = config.ethz.validate(); !s) return s.error();
      out = std::make_unique<EthzThresholds>(config.ethz);
      break;
    case FastPolicy::orb_grid:
      return make_error("", "fast.policy",
                        "'orb-grid' is a grid detector, not a per-level threshold policy: use fast::CornerDetector");
  }
  return out;
}

Result<std::unique_ptr<image::ThresholdPolicy>> make_threshold_policy(const FastPolicyConfig& config) {
  return make_threshold_policy(to_string(config.policy), config);
}

CornerDetector::CornerDetector(FastPolicy policy, image::FastDetector fast, AdaptiveThresholds* adaptive,
                               std::optional<OrbGridDetector> grid)
    : policy_(policy), fast_(std::move(fast)), adaptive_(adaptive), grid_(std::move(grid)) {}

Result<CornerDetector> CornerDetector::create(const FastPolicyConfig& config, const image::FastConfig& fast_config) {
  if (Status s = config.validate(); !s) return s.error();
  if (Status s = fast_config.validate(); !s) return s.error();
  if (config.policy == FastPolicy::orb_grid) {
    // The FastDetector is kept for detect_candidates(); its policy is never consulted.
    return CornerDetector(config.policy, image::FastDetector(fast_config), nullptr, OrbGridDetector(config.orb_grid));
  }
  Result<std::unique_ptr<image::ThresholdPolicy>> policy = make_threshold_policy(config);
  if (!policy) return policy.error();
  auto* adaptive = dynamic_cast<AdaptiveThresholds*>(policy->get());
  return CornerDetector(config.policy, image::FastDetector(fast_config, std::move(*policy)), adaptive, std::nullopt);
}

image::LevelCounts CornerDetector::detect(const image::ImagePyramid& pyramid, image::FrameCorners& out,
                                          bool is_keyframe_candidate) {
  if (grid_) {
    grid_->detect(pyramid, out);
    for (int l = 0; l < out.num_levels; ++l) image::remove_masked(out.levels[static_cast<std::size_t>(l)], l, fast_.config().mask);
    return out.counts();
  }
  if (adaptive_) adaptive_->begin_frame();
  return fast_.detect(pyramid, out, is_keyframe_candidate);
}

void CornerDetector::detect_candidates(const image::ImagePyramid& pyramid, const image::FrameCorners& corners,
                                       image::FrameCandidates& out, bool with_weak) {
  fast_.detect_candidates(pyramid, corners, out, with_weak);
}

bool CornerDetector::is_keyframe_candidate(const image::LevelCounts& counts) const {
  return adaptive_ ? adaptive_->is_keyframe_candidate(counts) : true;
}

std::string CornerDetector::name() const { return grid_ ? to_string(FastPolicy::orb_grid) : fast_.policy().name(); }

const image::ThresholdPolicy* CornerDetector::threshold_policy() const { return grid_ ? nullptr : &fast_.policy(); }

}  // namespace aeroptam::fast
