#include "aeroptam/fast/orb_grid.hpp"

#include <algorithm>
#include <cstddef>

#include <opencv2/features2d.hpp>

namespace aeroptam::fast {

namespace {

constexpr int kFastRadius = 3;  // FAST's Bresenham circle; corners lie >= 3 px inside the image

}  // namespace

Status OrbGridConfig::validate() const {
  if (cell_size < 1) {
    return make_error("", "fast.orb_grid.cell_size", "expected >= 1, got " + std::to_string(cell_size));
  }
  if (min_th_fast < 0 || min_th_fast > 255) {
    return make_error("", "fast.orb_grid.min_th_fast", "expected in [0, 255], got " + std::to_string(min_th_fast));
  }
  if (ini_th_fast < min_th_fast || ini_th_fast > 255) {
    return make_error("", "fast.orb_grid.ini_th_fast",
                      "expected in [min_th_fast = " + std::to_string(min_th_fast) + ", 255], got " +
                          std::to_string(ini_th_fast));
  }
  return Status::success();
}

OrbGridDetector::OrbGridDetector(OrbGridConfig config) : config_(config) {
  const Status s = config_.validate();
  AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
}

namespace {

// Splits [begin, begin + extent) into ORB-SLAM's cells: n = max(1, extent / cell) cells of
// ceil(extent / n), the last one narrower. Calls f(start, length).
template <class F>
void split(int begin, int extent, int cell, F&& f) {
  const int n = std::max(1, extent / cell);
  const int len = (extent + n - 1) / n;
  for (int k = 0; k < n; ++k) {
    const int s = begin + k * len;
    const int e = std::min(begin + extent, s + len);
    if (s < e) f(s, e - s);
  }
}

}  // namespace

std::vector<cv::Rect> OrbGridDetector::cells(cv::Size size) const {
  std::vector<cv::Rect> out;
  const int w = size.width - 2 * kFastRadius;
  const int h = size.height - 2 * kFastRadius;
  if (w < 1 || h < 1) return out;
  split(kFastRadius, h, config_.cell_size, [&](int y, int hy) {
    split(kFastRadius, w, config_.cell_size, [&](int x, int wx) { out.emplace_back(x, y, wx, hy); });
  });
  return out;
}

void OrbGridDetector::detect_level(const cv::Mat& image, image::LevelCorners& out, OrbGridLevelStats* stats) {
  AEROPTAM_CHECK(image.type() == CV_8UC1, "OrbGridDetector needs a CV_8UC1 image");
  OrbGridLevelStats st;
  corners_.clear();
  cells_ = cells(image.size());
  st.cells = static_cast<int>(cells_.size());
  for (const cv::Rect& cell : cells_) {
    // The cell's corner positions grown by FAST's radius: FAST on this region finds exactly the
    // full image's corners inside `cell`.
    const cv::Rect region(cell.x - kFastRadius, cell.y - kFastRadius, cell.width + 2 * kFastRadius,
                          cell.height + 2 * kFastRadius);
    const cv::Mat roi = image(region);
    keypoints_.clear();
    cv::FAST(roi, keypoints_, config_.ini_th_fast, config_.nonmax_suppression, cv::FastFeatureDetector::TYPE_9_16);
    if (keypoints_.empty()) {
      ++st.retried;
      cv::FAST(roi, keypoints_, config_.min_th_fast, config_.nonmax_suppression, cv::FastFeatureDetector::TYPE_9_16);
      if (keypoints_.empty()) ++st.empty;
    }
    for (const cv::KeyPoint& k : keypoints_) {
      corners_.push_back({static_cast<int>(k.pt.x) + region.x, static_cast<int>(k.pt.y) + region.y});
    }
  }
  std::sort(corners_.begin(), corners_.end(),
            [](const image::Corner& a, const image::Corner& b) { return a.y < b.y || (a.y == b.y && a.x < b.x); });
  out.reset(image.rows);
  for (const image::Corner& c : corners_) out.push_back(c);
  out.finish_rows();
  if (stats) *stats = st;
}

image::LevelCounts OrbGridDetector::detect(const image::ImagePyramid& pyramid, image::FrameCorners& out) {
  AEROPTAM_CHECK(!pyramid.empty(), "OrbGridDetector::detect on an empty pyramid");
  const int n = pyramid.num_levels();
  out.num_levels = n;
  out.thresholds = {};
  stats_ = OrbGridStats{};
  bool retried = false;
  for (int l = 0; l < image::kMaxLevels; ++l) {
    const auto i = static_cast<std::size_t>(l);
    if (l >= n) {
      out.levels[i].reset(0);
      continue;
    }
    out.thresholds[i] = config_.ini_th_fast;
    detect_level(pyramid.level(l), out.levels[i], &stats_.levels[i]);
    retried = retried || stats_.levels[i].retried > 0;
  }
  out.rounds = retried ? 2 : 1;
  return out.counts();
}

}  // namespace aeroptam::fast
