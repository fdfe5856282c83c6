#include "aeroptam/image/fast_detector.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cmath>

#include <opencv2/features2d.hpp>

#include "aeroptam/image/shi_tomasi.hpp"

namespace aeroptam::image {

namespace {

void check_threshold(int t) { AEROPTAM_CHECK(t >= 0 && t <= 255, "FAST threshold must be in [0, 255]"); }

void run_fast(const cv::Mat& image, int threshold, bool nonmax, std::vector<cv::KeyPoint>& keypoints) {
  AEROPTAM_CHECK(image.type() == CV_8UC1, "FAST needs a CV_8UC1 image");
  check_threshold(threshold);
  keypoints.clear();
  cv::FAST(image, keypoints, threshold, nonmax, cv::FastFeatureDetector::TYPE_9_16);
}

}  // namespace

FixedThresholds::FixedThresholds(LevelThresholds thresholds) : thresholds_(thresholds) {
  for (int t : thresholds_) check_threshold(t);
}

Status FastConfig::validate() const {
  if (max_redetect_rounds < 0) {
    return make_error("", "fast.max_redetect_rounds", "expected >= 0, got " + std::to_string(max_redetect_rounds));
  }
  if (!std::isfinite(candidate_min_shi_tomasi)) {
    return make_error("", "fast.candidate_min_shi_tomasi", "expected a finite number");
  }
  if (candidate_min_count < 0) {
    return make_error("", "fast.candidate_min_count", "expected >= 0 (0 = off), got " + std::to_string(candidate_min_count));
  }
  if (!(candidate_floor_shi_tomasi >= 0 && candidate_floor_shi_tomasi <= candidate_min_shi_tomasi)) {
    return make_error("", "fast.candidate_floor_shi_tomasi", "expected a score in [0, candidate_min_shi_tomasi]");
  }
  if (shi_tomasi_half_box < 1) {
    return make_error("", "fast.shi_tomasi_half_box", "expected >= 1, got " + std::to_string(shi_tomasi_half_box));
  }
  for (std::size_t i = 0; i < mask.size(); ++i) {
    const auto& r = mask[i];
    if (!(r[0] >= 0 && r[1] >= 0 && r[0] < r[2] && r[1] < r[3]))
      return make_error("", "fast.mask[" + std::to_string(i) + "]",
                        "expected a rectangle [x0, y0, x1, y1] of level-0 pixels with 0 <= x0 < x1 and 0 <= y0 < y1");
  }
  if (candidate_border < shi_tomasi_half_box + 1) {
    return make_error("", "fast.candidate_border",
                      "expected >= shi_tomasi_half_box + 1 = " + std::to_string(shi_tomasi_half_box + 1) + ", got " +
                          std::to_string(candidate_border));
  }
  return Status::success();
}

LevelCounts FrameCorners::counts() const {
  LevelCounts c;
  for (int l = 0; l < num_levels; ++l) c.corners[static_cast<std::size_t>(l)] = static_cast<int>(levels[static_cast<std::size_t>(l)].size());
  return c;
}

FastDetector::FastDetector(FastConfig config, std::unique_ptr<ThresholdPolicy> policy)
    : config_(config), policy_(std::move(policy)) {
  const Status s = config_.validate();
  AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
  if (!policy_) policy_ = std::make_unique<FixedThresholds>();
}

void FastDetector::detect_level(const cv::Mat& image, int threshold, LevelCorners& out) {
  run_fast(image, threshold, /*nonmax=*/false, keypoints_);
  // cv::FAST emits corners row by row, left to right (fill() sorts them if not); keypoint
  // coordinates are integers.
  out.fill(image.rows, [&](std::vector<Corner>& corners) {
    corners.reserve(keypoints_.size());
    for (const cv::KeyPoint& k : keypoints_) corners.push_back({static_cast<int>(k.pt.x), static_cast<int>(k.pt.y)});
  });
}

bool in_mask(double x, double y, const std::vector<std::array<int, 4>>& mask) {
  return std::any_of(mask.begin(), mask.end(), [&](const std::array<int, 4>& r) { return x >= r[0] && x < r[2] && y >= r[1] && y < r[3]; });
}

void remove_masked(LevelCorners& corners, int level, const std::vector<std::array<int, 4>>& mask) {
  if (mask.empty() || corners.empty()) return;
  const double scale = std::ldexp(1.0, level);
  // One pass; the kept corners stay in (y, x) order, so the row index is rebuilt without a sort.
  std::vector<Corner> kept;
  kept.reserve(corners.size());
  for (const Corner& c : corners.corners())
    if (!in_mask((c.x + 0.5) * scale - 0.5, (c.y + 0.5) * scale - 0.5, mask)) kept.push_back(c);
  if (kept.size() == corners.size()) return;
  corners.reset(corners.height());
  for (const Corner& c : kept) corners.push_back(c);
  corners.finish_rows();
}

LevelCounts FastDetector::detect(const ImagePyramid& pyramid, FrameCorners& out, bool is_keyframe_candidate) {
  AEROPTAM_CHECK(!pyramid.empty(), "FastDetector::detect on an empty pyramid");
  const int n = pyramid.num_levels();
  out.num_levels = n;
  out.thresholds = policy_->thresholds();
  for (int l = 0; l < n; ++l) {
    detect_level(pyramid.level(l), out.thresholds[static_cast<std::size_t>(l)], out.levels[static_cast<std::size_t>(l)]);
    remove_masked(out.levels[static_cast<std::size_t>(l)], l, config_.mask);
  }
  for (int l = n; l < kMaxLevels; ++l) out.levels[static_cast<std::size_t>(l)].reset(0);
  out.rounds = 1;
  LevelCounts counts = out.counts();
  policy_->update(counts, is_keyframe_candidate);
  for (int round = 0; round < config_.max_redetect_rounds && policy_->wants_redetect(); ++round) {
    const LevelThresholds next = policy_->thresholds();
    for (int l = 0; l < n; ++l) {
      const auto i = static_cast<std::size_t>(l);
      if (next[i] == out.thresholds[i]) continue;
      detect_level(pyramid.level(l), next[i], out.levels[i]);
      remove_masked(out.levels[i], l, config_.mask);
    }
    out.thresholds = next;
    ++out.rounds;
    counts = out.counts();
    policy_->update(counts, is_keyframe_candidate);
  }
  return counts;
}

int fast_score(const cv::Mat& image, int x, int y) {
  AEROPTAM_CHECK(image.type() == CV_8UC1, "fast_score needs a CV_8UC1 image");
  AEROPTAM_CHECK(x >= 3 && y >= 3 && x < image.cols - 3 && y < image.rows - 3, "fast_score too close to the border");
  // The 16-pixel Bresenham circle of radius 3, in order around the circle.
  static constexpr int kCircle[16][2] = {{3, 0},  {3, 1},   {2, 2},   {1, 3},   {0, 3},  {-1, 3}, {-2, 2}, {-3, 1},
                                         {-3, 0}, {-3, -1}, {-2, -2}, {-1, -3}, {0, -3}, {1, -3}, {2, -2}, {3, -1}};
  constexpr int kArc = 9;
  const std::uint8_t* p = image.ptr<std::uint8_t>(y) + x;
  const auto step = static_cast<std::ptrdiff_t>(image.step[0]);
  const int centre = p[0];
  // d doubled so that every arc of 9 is a contiguous run d[k .. k+8], k = 0..15.
  std::array<int, 32> d{};
  for (int i = 0; i < 16; ++i) {
    const int v = p[kCircle[i][1] * step + kCircle[i][0]] - centre;
    d[static_cast<std::size_t>(i)] = v;
    d[static_cast<std::size_t>(i + 16)] = v;
  }
  // Corner at t iff some arc of 9 has all d > t (bright) or all -d > t (dark); the largest such t
  // is (max over arcs of the arc's smallest |d| of one sign) - 1.
  int best = 0;
  for (int k = 0; k < 16; ++k) {
    int lo = 255;
    int hi = -255;
    for (int j = 0; j < kArc; ++j) {
      const int v = d[static_cast<std::size_t>(k + j)];
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    best = std::max({best, lo, -hi});
  }
  return best - 1;
}

void FastDetector::detect_candidates(const ImagePyramid& pyramid, const FrameCorners& corners, FrameCandidates& out,
                                     bool with_weak) {
  AEROPTAM_CHECK(!pyramid.empty(), "FastDetector::detect_candidates on an empty pyramid");
  AEROPTAM_CHECK(corners.num_levels == pyramid.num_levels(), "detect_candidates: corners of another pyramid");
  out.num_levels = pyramid.num_levels();
  const int b = config_.candidate_border;
  for (int l = 0; l < kMaxLevels; ++l) {
    auto& list = out.levels[static_cast<std::size_t>(l)];
    list.clear();
    if (l >= out.num_levels) continue;
    const cv::Mat& im = pyramid.level(l);
    const LevelCorners& lc = corners.levels[static_cast<std::size_t>(l)];
    AEROPTAM_CHECK(lc.height() == im.rows, "detect_candidates: corners of another pyramid");
    const std::span<const Corner> all = lc.corners();
    const bool fill = with_weak && config_.candidate_min_count > 0;
    const double floor = fill ? config_.candidate_floor_shi_tomasi : config_.candidate_min_shi_tomasi;
    scores_.resize(all.size());
    for (std::size_t i = 0; i < all.size(); ++i) scores_[i] = fast_score(im, all[i].x, all[i].y);
    for (std::size_t i = 0; i < all.size(); ++i) {
      const Corner c = all[i];
      if (c.x < b || c.y < b || c.x >= im.cols - b || c.y >= im.rows - b) continue;
      // 3x3 non-maximum suppression over the corner list: in each of rows y-1..y+1 (row index)
      // binary-search the corners with x in [x-1, x+1].
      const int s = scores_[i];
      bool maximal = true;
      for (int row = c.y - 1; row <= c.y + 1 && maximal; ++row) {
        const std::span<const Corner> r = lc.rows(row, row);
        auto it = std::lower_bound(r.begin(), r.end(), c.x - 1, [](const Corner& k, int x) { return k.x < x; });
        for (; it != r.end() && it->x <= c.x + 1 && maximal; ++it) {
          const auto ju = static_cast<std::size_t>(&*it - all.data());
          if (ju == i) continue;
          const int sj = scores_[ju];
          maximal = s > sj || (s == sj && ju > i);
        }
      }
      if (!maximal) continue;
      const double st = shi_tomasi_score(im, c.x, c.y, config_.shi_tomasi_half_box);
      if (st > floor) list.push_back({c, s, st});
    }
    if (fill) {
      // The strong ones, made up to the level's count by the best weak ones (ties at the cut kept).
      auto weak = [&](const Candidate& k) { return !(k.shi_tomasi > config_.candidate_min_shi_tomasi); };
      const std::ptrdiff_t strong = std::ssize(list) - std::count_if(list.begin(), list.end(), weak);
      const std::ptrdiff_t want = std::max(1, config_.candidate_min_count >> (2 * l));
      const std::ptrdiff_t keep = std::max(strong, std::min(want, std::ssize(list)));
      if (keep < std::ssize(list)) {
        std::vector<double> st(list.size());
        std::transform(list.begin(), list.end(), st.begin(), [](const Candidate& k) { return k.shi_tomasi; });
        std::nth_element(st.begin(), st.begin() + (keep - 1), st.end(), std::greater<>());
        const double cut = st[static_cast<std::size_t>(keep - 1)];
        std::erase_if(list, [&](const Candidate& k) { return weak(k) && k.shi_tomasi < cut; });
      }
    }
  }
}

}  // namespace aeroptam::image
