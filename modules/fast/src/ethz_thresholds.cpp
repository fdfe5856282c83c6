#include "aeroptam/fast/ethz_thresholds.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace aeroptam::fast {

namespace {

std::string level_field(const char* name, int level) {
  std::string f = "fast.ethz.";
  f += name;
  f += '[';
  f += std::to_string(level);
  f += ']';
  return f;
}

}  // namespace

double EthzFastConfig::target(int level) const {
  AEROPTAM_CHECK(level >= 0 && level < image::kMaxLevels, "EthzFastConfig::target: bad level");
  return adaptive_thrs_mult * max_patches_per_frame / static_cast<double>(image::level_scale(level));
}

Status EthzFastConfig::validate() const {
  if (!std::isfinite(max_patches_per_frame) || max_patches_per_frame <= 0.0) {
    return make_error("", "fast.ethz.max_patches_per_frame",
                      "expected a finite number > 0, got " + std::to_string(max_patches_per_frame));
  }
  if (!std::isfinite(adaptive_thrs_mult) || adaptive_thrs_mult <= 0.0) {
    return make_error("", "fast.ethz.adaptive_thrs_mult",
                      "expected a finite number > 0, got " + std::to_string(adaptive_thrs_mult));
  }
  for (int l = 0; l < image::kMaxLevels; ++l) {
    const auto i = static_cast<std::size_t>(l);
    if (min_thresh_i[i] < 0 || min_thresh_i[i] > 255) {
      return make_error("", level_field("min_thresh_i", l), "expected in [0, 255], got " + std::to_string(min_thresh_i[i]));
    }
    if (thresh_i[i] < min_thresh_i[i] || thresh_i[i] > 255) {
      return make_error("", level_field("thresh_i", l),
                        "expected in [min_thresh_i = " + std::to_string(min_thresh_i[i]) + ", 255], got " +
                            std::to_string(thresh_i[i]));
    }
    if (max_thresh_i[i] < thresh_i[i] || max_thresh_i[i] > 255) {
      return make_error("", level_field("max_thresh_i", l),
                        "expected in [thresh_i = " + std::to_string(thresh_i[i]) + ", 255], got " +
                            std::to_string(max_thresh_i[i]));
    }
  }
  return Status::success();
}

EthzThresholds::EthzThresholds(EthzFastConfig config) : config_(config), thresh_(config.thresh_i) {
  const Status s = config_.validate();
  AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
}

void EthzThresholds::update(const image::LevelCounts& counts, bool /*is_keyframe_candidate*/) {
  for (int l = 0; l < image::kMaxLevels; ++l) {
    const auto i = static_cast<std::size_t>(l);
    // ethzasl_ptam: buff = size - mult * MaxPatchesPerFrame / 2^i; thrs += (buff > 0) - (buff < 0).
    const double diff = static_cast<double>(counts.corners[i]) - config_.target(l);
    const int step = (diff > 0.0) - (diff < 0.0);
    thresh_[i] = std::clamp(thresh_[i] + step, config_.min_thresh_i[i], config_.max_thresh_i[i]);
  }
}

}  // namespace aeroptam::fast
