#pragma once
// Helpers shared by the fast module's tests: a policy decorator that logs every detection round,
// and independent corner counting.
#include <memory>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "aeroptam/fast/adaptive_thresholds.hpp"
#include "aeroptam/image/fast_detector.hpp"
#include "aeroptam/image/pyramid.hpp"

namespace aeroptam::fast::testing {

/// The step-logic tests work out their expected thresholds by hand from these targets and
/// floors (the first defaults), so they pin them instead of following the defaults.
inline AdaptiveFastConfig hand_config() {
  AdaptiveFastConfig c;
  c.num_i = {1000, 500, 250, 125};
  c.min_thresh_i = {5, 4, 3, 3};
  return c;
}

/// One detection round as seen by the policy: the thresholds used and the counts they gave.
struct Round {
  image::LevelThresholds thresholds{};
  image::LevelCounts counts{};
};

/// Forwards to `inner` and appends every update() to `log` (owned by the test).
class RecordingPolicy final : public image::ThresholdPolicy {
 public:
  RecordingPolicy(image::ThresholdPolicy* inner, std::vector<Round>* log) : inner_(inner), log_(log) {}
  image::LevelThresholds thresholds() const override { return inner_->thresholds(); }
  void update(const image::LevelCounts& counts, bool kf) override {
    log_->push_back({inner_->thresholds(), counts});
    inner_->update(counts, kf);
  }
  bool wants_redetect() const override { return inner_->wants_redetect(); }
  std::string name() const override { return inner_->name(); }

 private:
  image::ThresholdPolicy* inner_;
  std::vector<Round>* log_;
};

/// FAST corners of `level` of `pyramid` at threshold `t`, counted by a fresh detector (independent
/// of any policy).
inline int count_at(const image::ImagePyramid& pyramid, int level, int t) {
  image::FastDetector det;
  image::LevelCorners lc;
  det.detect_level(pyramid.level(level), t, lc);
  return static_cast<int>(lc.size());
}

/// Counts of every level at `thresholds`.
inline image::LevelCounts counts_at(const image::ImagePyramid& pyramid, const image::LevelThresholds& thresholds) {
  image::LevelCounts c;
  for (int l = 0; l < pyramid.num_levels(); ++l) {
    const auto i = static_cast<std::size_t>(l);
    c.corners[i] = count_at(pyramid, l, thresholds[i]);
  }
  return c;
}

inline image::ImagePyramid pyramid_of(const cv::Mat& grey) {
  auto p = image::ImagePyramid::build(grey);
  AEROPTAM_CHECK(p.ok(), p.ok() ? std::string() : p.error().message);
  return std::move(p).value();
}

}  // namespace aeroptam::fast::testing
