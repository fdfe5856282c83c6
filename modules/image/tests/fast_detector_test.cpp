#include "aeroptam/image/fast_detector.hpp"

#include <algorithm>

#include <gtest/gtest.h>
#include <opencv2/features2d.hpp>

#include "aeroptam/image/shi_tomasi.hpp"
#include "synthetic.hpp"

namespace aeroptam::image {
namespace {

// Axis-aligned squares whose edges are multiples of 8 level-0 pixels, so that every pyramid level
// (down to level 3) sees crisp squares with the original intensities.
struct Square {
  int x0, y0, size, value;
};

cv::Mat render_squares(int w, int h, int background, const std::vector<Square>& squares) {
  cv::Mat m(h, w, CV_8UC1, cv::Scalar(background));
  for (const Square& s : squares) m(cv::Rect(s.x0, s.y0, s.size, s.size)).setTo(s.value);
  return m;
}

// The four corner pixels (inside the square) of square s on `level`.
std::vector<Vec2> square_corners(const Square& s, int level) {
  const int k = level_scale(level);
  const double a = s.x0 / k;
  const double b = s.y0 / k;
  const double e = s.size / k - 1;
  return {Vec2(a, b), Vec2(a + e, b), Vec2(a, b + e), Vec2(a + e, b + e)};
}

std::vector<Square> grid_of_squares(const std::vector<int>& values) {
  std::vector<Square> out;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const int col = static_cast<int>(i % 4);
    const int row = static_cast<int>(i / 4);
    out.push_back({32 + 144 * col, 32 + 144 * row, 64, values[i]});
  }
  return out;
}

// The pyramid of a 640x480 image of `squares` on a background of 40.
ImagePyramid squares_pyramid(const std::vector<Square>& squares) {
  return ImagePyramid::build(render_squares(640, 480, 40, squares)).value();
}

// The corners a fresh detector with `config` finds on `pyr`.
FrameCorners detect_corners(const ImagePyramid& pyr, const FastConfig& config = {}) {
  FastDetector det(config);
  FrameCorners fc;
  det.detect(pyr, fc);
  return fc;
}

double nearest(const Vec2& p, const std::vector<Vec2>& set) {
  double best = 1e300;
  for (const Vec2& q : set) best = std::min(best, (p - q).norm());
  return best;
}

TEST(FastDetector, FindsSquareCornersOnEveryLevel) {
  const std::vector<Square> squares = grid_of_squares(std::vector<int>(12, 200));
  const ImagePyramid pyr = squares_pyramid(squares);
  FastDetector det;
  FrameCorners fc;
  const LevelCounts counts = det.detect(pyr, fc);
  ASSERT_EQ(fc.num_levels, 4);
  EXPECT_EQ(fc.thresholds, kPtamFastThresholds);
  EXPECT_EQ(fc.rounds, 1);
  for (int l = 0; l < 4; ++l) {
    std::vector<Vec2> truth;
    for (const Square& s : squares) {
      for (const Vec2& c : square_corners(s, l)) truth.push_back(c);
    }
    const LevelCorners& lc = fc.levels[static_cast<std::size_t>(l)];
    EXPECT_EQ(counts.corners[static_cast<std::size_t>(l)], static_cast<int>(lc.size()));
    EXPECT_EQ(lc.height(), pyr.size(l).height);
    std::vector<Vec2> found;
    for (const Corner& c : lc.corners()) found.emplace_back(c.x, c.y);
    ASSERT_FALSE(found.empty()) << "level " << l;
    // Every detection is at a square corner (FAST fires on the corner pixel and its inner
    // neighbours) and every square corner is detected.
    for (const Vec2& f : found) EXPECT_LE(nearest(f, truth), 2.0 + 1e-9) << "level " << l << " corner " << f.transpose();
    for (const Vec2& t : truth) EXPECT_LE(nearest(t, found), 0.01) << "level " << l << " missed " << t.transpose();
    // No non-max suppression: several corners per square corner.
    EXPECT_GT(found.size(), truth.size());
    // The frame-level radius query sees the cluster at a square corner.
    std::vector<Corner> near;
    fc.corners_in_circle(l, truth[0], 2.0, near);
    EXPECT_GE(near.size(), 3U);
    for (const Corner& c : near) EXPECT_LE((Vec2(c.x, c.y) - truth[0]).norm(), 2.0);
  }
}

// Squares 0-3 are the top row (x 32..640, y 32..96): a mask over the first two keeps every
// corner of the others on every level and none inside the rectangle.
TEST(FastDetector, MaskedRectanglesKeepNoCornerOnAnyLevel) {
  const std::vector<Square> squares = grid_of_squares(std::vector<int>(12, 200));
  const ImagePyramid pyr = squares_pyramid(squares);
  const FrameCorners all = detect_corners(pyr);
  FastConfig config;
  config.mask = {{0, 0, 280, 120}};
  const FrameCorners kept = detect_corners(pyr, config);
  for (int l = 0; l < 4; ++l) {
    const auto i = static_cast<std::size_t>(l);
    const double k = level_scale(l);
    int inside = 0;
    for (const Corner& c : all.levels[i].corners()) {
      const double x = (c.x + 0.5) * k - 0.5, y = (c.y + 0.5) * k - 0.5;
      inside += x < 280 && y < 120;
    }
    ASSERT_GT(inside, 0) << "level " << l;
    EXPECT_EQ(kept.levels[i].size() + static_cast<std::size_t>(inside), all.levels[i].size()) << "level " << l;
    for (const Corner& c : kept.levels[i].corners()) {
      const double x = (c.x + 0.5) * k - 0.5, y = (c.y + 0.5) * k - 0.5;
      EXPECT_FALSE(x < 280 && y < 120) << "level " << l << " kept " << c.x << "," << c.y;
    }
    // The row index still answers radius queries after the removal.
    std::vector<Corner> near;
    const Vec2 free_corner = square_corners(squares[3], l)[0];
    kept.corners_in_circle(l, free_corner, 2.0, near);
    EXPECT_GE(near.size(), 3U) << "level " << l;
  }
}

TEST(FastDetector, ThresholdIsAppliedPerLevel) {
  // 12 squares of contrast 6..72 above a background of 100.
  std::vector<int> values;
  std::vector<int> contrast;
  for (int i = 0; i < 12; ++i) {
    contrast.push_back(6 + 6 * i);
    values.push_back(100 + contrast.back());
  }
  const std::vector<Square> squares = grid_of_squares(values);
  const ImagePyramid pyr = ImagePyramid::build(render_squares(640, 480, 100, squares)).value();
  const LevelThresholds th{10, 25, 40, 55};
  FastDetector det(FastConfig{}, std::make_unique<FixedThresholds>(th));
  EXPECT_EQ(det.policy().name(), "fixed");
  FrameCorners fc;
  det.detect(pyr, fc);
  EXPECT_EQ(fc.thresholds, th);
  for (int l = 0; l < 4; ++l) {
    const LevelCorners& lc = fc.levels[static_cast<std::size_t>(l)];
    for (std::size_t i = 0; i < squares.size(); ++i) {
      const bool expected = contrast[i] > th[static_cast<std::size_t>(l)];  // FAST: strictly brighter than p + t
      bool seen = false;
      for (const Vec2& c : square_corners(squares[i], l)) {
        std::vector<Corner> hits;
        lc.in_circle(c, 0.5, hits);
        seen = seen || !hits.empty();
      }
      EXPECT_EQ(seen, expected) << "level " << l << " contrast " << contrast[i];
    }
  }
}

TEST(FastDetector, HigherThresholdGivesFewerCornersOnTexture) {
  const cv::Mat im = testing::render(640, 480, testing::SmoothTexture(5, 640, 480, 900, 1.5, 6.0, 90.0));
  const ImagePyramid pyr = ImagePyramid::build(im).value();
  FastDetector low(FastConfig{}, std::make_unique<FixedThresholds>(LevelThresholds{5, 5, 5, 5}));
  FastDetector mid(FastConfig{}, std::make_unique<FixedThresholds>(LevelThresholds{12, 12, 12, 12}));
  FastDetector high(FastConfig{}, std::make_unique<FixedThresholds>(LevelThresholds{25, 25, 25, 25}));
  FrameCorners a;
  FrameCorners b;
  FrameCorners c;
  const LevelCounts ca = low.detect(pyr, a);
  const LevelCounts cb = mid.detect(pyr, b);
  const LevelCounts cc = high.detect(pyr, c);
  for (int l = 0; l < 4; ++l) {
    const auto i = static_cast<std::size_t>(l);
    EXPECT_GT(ca.corners[i], cb.corners[i]) << "level " << l;
    EXPECT_GT(cb.corners[i], cc.corners[i]) << "level " << l;
    // FAST at a higher threshold finds a subset of the corners at a lower one.
    for (const Corner& k : c.levels[i].corners()) {
      std::vector<Corner> hits;
      b.levels[i].in_circle(Vec2(k.x, k.y), 0.0, hits);
      ASSERT_EQ(hits.size(), 1U);
    }
  }
  EXPECT_GT(cc.corners[0], 0);
}

// A policy that lowers level 2's threshold once when it sees fewer than `want` corners there.
class LowerOncePolicy final : public ThresholdPolicy {
 public:
  explicit LowerOncePolicy(int want) : want_(want) {}
  LevelThresholds thresholds() const override { return t_; }
  void update(const LevelCounts& counts, bool is_kf) override {
    calls.push_back(counts);
    kf_flags.push_back(is_kf);
    redetect_ = false;
    if (counts.corners[2] < want_ && t_[2] > 5) {
      t_[2] = 5;
      redetect_ = true;
    }
  }
  bool wants_redetect() const override { return redetect_; }
  std::string name() const override { return "lower-once"; }

  std::vector<LevelCounts> calls;
  std::vector<bool> kf_flags;

 private:
  LevelThresholds t_{20, 20, 40, 20};
  int want_;
  bool redetect_ = false;
};

TEST(FastDetector, PolicyCanAskToRedetectTheSameFrame) {
  const cv::Mat im = testing::render(640, 480, testing::SmoothTexture(6, 640, 480, 900, 1.5, 6.0, 90.0));
  const ImagePyramid pyr = ImagePyramid::build(im).value();
  auto policy = std::make_unique<LowerOncePolicy>(1000000);
  LowerOncePolicy* p = policy.get();
  FastDetector det(FastConfig{}, std::move(policy));
  FrameCorners fc;
  const LevelCounts counts = det.detect(pyr, fc, /*is_keyframe_candidate=*/true);
  ASSERT_EQ(p->calls.size(), 2U);
  EXPECT_EQ(fc.rounds, 2);
  EXPECT_EQ(fc.thresholds[2], 5);
  EXPECT_GT(counts.corners[2], p->calls[0].corners[2]);   // lower threshold -> more corners
  EXPECT_EQ(counts.corners[0], p->calls[0].corners[0]);   // other levels untouched
  EXPECT_TRUE(p->kf_flags[0] && p->kf_flags[1]);
  // Equivalent to a direct detection at the final thresholds.
  LevelCorners direct;
  det.detect_level(pyr.level(2), 5, direct);
  EXPECT_EQ(direct.size(), fc.levels[2].size());
}

TEST(FastDetector, RedetectRoundsAreBounded) {
  class Greedy final : public ThresholdPolicy {
   public:
    LevelThresholds thresholds() const override { return {t, t, t, t}; }
    void update(const LevelCounts&, bool) override { t = std::max(0, t - 1); }
    bool wants_redetect() const override { return true; }
    std::string name() const override { return "greedy"; }
    int t = 30;
  };
  const ImagePyramid pyr = ImagePyramid::build(testing::random_image(320, 240, 9)).value();
  FastConfig cfg;
  cfg.max_redetect_rounds = 3;
  FastDetector det(cfg, std::make_unique<Greedy>());
  FrameCorners fc;
  det.detect(pyr, fc);
  EXPECT_EQ(fc.rounds, 4);
  EXPECT_EQ(fc.thresholds[0], 27);
}

TEST(FastDetector, CandidatesAreMaximalScoredAndAwayFromTheBorder) {
  const std::vector<Square> squares = grid_of_squares(std::vector<int>(12, 200));
  const ImagePyramid pyr = squares_pyramid(squares);
  FastDetector det;
  FrameCorners fc;
  det.detect(pyr, fc);
  FrameCandidates cand;
  det.detect_candidates(pyr, fc, cand);
  ASSERT_EQ(cand.num_levels, 4);
  for (int l = 0; l < 4; ++l) {
    const auto i = static_cast<std::size_t>(l);
    const cv::Mat& im = pyr.level(l);
    const auto& list = cand.levels[i];
    ASSERT_FALSE(list.empty()) << "level " << l;
    EXPECT_LT(list.size(), fc.levels[i].size());  // non-max suppression removes the clusters
    std::vector<Vec2> truth;
    for (const Square& s : squares) {
      for (const Vec2& c : square_corners(s, l)) truth.push_back(c);
    }
    for (const Candidate& c : list) {
      EXPECT_GE(c.pos.x, 10);
      EXPECT_GE(c.pos.y, 10);
      EXPECT_LT(c.pos.x, im.cols - 10);
      EXPECT_LT(c.pos.y, im.rows - 10);
      EXPECT_GT(c.shi_tomasi, 70.0);
      EXPECT_DOUBLE_EQ(c.shi_tomasi, shi_tomasi_score(im, c.pos.x, c.pos.y));
      EXPECT_LE(nearest(Vec2(c.pos.x, c.pos.y), truth), 2.0 + 1e-9);
      EXPECT_EQ(c.fast_score, fast_score(im, c.pos.x, c.pos.y));
      // Every candidate is a tracker corner whose score no 8-neighbour corner beats.
      std::vector<Corner> hits;
      fc.levels[i].in_circle(Vec2(c.pos.x, c.pos.y), 0.0, hits);
      EXPECT_EQ(hits.size(), 1U);
      fc.levels[i].in_circle(Vec2(c.pos.x, c.pos.y), 1.5, hits);
      for (const Corner& n : hits) EXPECT_LE(fast_score(im, n.x, n.y), c.fast_score);
    }
    // At most a couple of candidates per square corner.
    EXPECT_LE(list.size(), 2 * truth.size());
  }
  // A higher Shi-Tomasi minimum keeps fewer candidates.
  FastConfig strict;
  strict.candidate_min_shi_tomasi = 1e9;
  FastDetector det2(strict);
  FrameCandidates none;
  det2.detect_candidates(pyr, fc, none);
  for (int l = 0; l < 4; ++l) EXPECT_TRUE(none.levels[static_cast<std::size_t>(l)].empty());
}

// Weak candidates: squares from faint to strong on a dark background. Without with_weak only the
// corners above PTAM's Shi-Tomasi floor are candidates; with it, a level short of
// candidate_min_count strong ones is made up by its best weak ones above candidate_floor_shi_tomasi.
TEST(FastDetector, WeakCandidatesMakeUpTheCountWithTheBestWeakCorners) {
  std::vector<int> values;
  for (int i = 0; i < 12; ++i) values.push_back(46 + 4 * i * i);  // contrast 6 .. 490 -> clipped
  for (int& v : values) v = std::min(v, 255);
  const ImagePyramid pyr = ImagePyramid::build(render_squares(640, 480, 40, grid_of_squares(values))).value();
  FastConfig cfg;
  cfg.candidate_floor_shi_tomasi = 1.0;
  cfg.candidate_min_count = 100000;  // every weak corner above the floor
  FastDetector det(cfg);
  FrameCorners fc;
  det.detect(pyr, fc);
  FrameCandidates strong, all;
  det.detect_candidates(pyr, fc, strong);
  det.detect_candidates(pyr, fc, all, /*with_weak=*/true);
  const auto& s0 = strong.levels[0];
  const auto& a0 = all.levels[0];
  ASSERT_FALSE(s0.empty());
  auto weak = [&](const Candidate& c) { return !(c.shi_tomasi > cfg.candidate_min_shi_tomasi); };
  for (const Candidate& c : s0) EXPECT_FALSE(weak(c));
  int n_weak = 0;
  for (const Candidate& c : a0) {
    EXPECT_GT(c.shi_tomasi, cfg.candidate_floor_shi_tomasi);
    n_weak += weak(c) ? 1 : 0;
  }
  ASSERT_GE(n_weak, 4) << "the faint squares give weak corners";
  EXPECT_EQ(a0.size(), s0.size() + static_cast<std::size_t>(n_weak));

  // A count of strong + 3: the three best weak ones (and any tied with the third) join.
  cfg.candidate_min_count = static_cast<int>(s0.size()) + 3;
  FastDetector det3(cfg);
  FrameCandidates some;
  det3.detect_candidates(pyr, fc, some, true);
  const auto& m0 = some.levels[0];
  ASSERT_GE(m0.size(), s0.size() + 3);
  double weakest_kept = 1e300;
  for (const Candidate& c : m0)
    if (weak(c)) weakest_kept = std::min(weakest_kept, c.shi_tomasi);
  std::size_t dropped = 0;
  for (const Candidate& c : a0) {
    const bool kept = std::any_of(m0.begin(), m0.end(), [&](const Candidate& k) { return k.pos.x == c.pos.x && k.pos.y == c.pos.y; });
    if (kept) continue;
    ++dropped;
    EXPECT_TRUE(weak(c));
    EXPECT_LT(c.shi_tomasi, weakest_kept);
  }
  EXPECT_EQ(dropped + m0.size(), a0.size());

  // Enough strong corners: nothing weak is added.
  cfg.candidate_min_count = 1;
  FastDetector det1(cfg);
  FrameCandidates enough;
  det1.detect_candidates(pyr, fc, enough, true);
  EXPECT_EQ(enough.levels[0].size(), s0.size());
}

TEST(FastDetector, FastScoreAgreesWithOpenCv) {
  const cv::Mat im = testing::render(320, 240, testing::SmoothTexture(12, 320, 240, 600, 1.0, 4.0, 90.0));
  // OpenCV's non-max-suppressed keypoints carry its score as the response.
  std::vector<cv::KeyPoint> kps;
  cv::FAST(im, kps, 10, true, cv::FastFeatureDetector::TYPE_9_16);
  ASSERT_GT(kps.size(), 50U);
  for (const cv::KeyPoint& k : kps) {
    ASSERT_EQ(fast_score(im, static_cast<int>(k.pt.x), static_cast<int>(k.pt.y)), static_cast<int>(k.response));
  }
  // A pixel is a corner at threshold t exactly when its score is >= t.
  FastDetector det;
  for (int t : {0, 7, 20}) {
    LevelCorners lc;
    det.detect_level(im, t, lc);
    std::size_t expected = 0;
    for (int y = 3; y < im.rows - 3; ++y) {
      for (int x = 3; x < im.cols - 3; ++x) expected += fast_score(im, x, y) >= t ? 1 : 0;
    }
    EXPECT_EQ(lc.size(), expected) << "threshold " << t;
    for (const Corner& c : lc.corners()) ASSERT_GE(fast_score(im, c.x, c.y), t);
  }
}

TEST(FastDetector, ConfigValidationNamesTheField) {
  FastConfig c;
  EXPECT_TRUE(c.validate().ok());
  c.candidate_border = 2;
  const Status s = c.validate();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("fast.candidate_border"), std::string::npos);
  c = FastConfig{};
  c.max_redetect_rounds = -1;
  EXPECT_NE(c.validate().error().message.find("fast.max_redetect_rounds"), std::string::npos);
  c = FastConfig{};
  c.candidate_floor_shi_tomasi = 80.0;  // above candidate_min_shi_tomasi
  EXPECT_NE(c.validate().error().message.find("fast.candidate_floor_shi_tomasi"), std::string::npos);
  c = FastConfig{};
  c.candidate_min_count = -1;
  EXPECT_NE(c.validate().error().message.find("fast.candidate_min_count"), std::string::npos);
  c = FastConfig{};
  c.mask = {{0, 0, 10, 10}, {20, 10, 20, 30}};  // the second is empty (x0 == x1)
  EXPECT_NE(c.validate().error().message.find("fast.mask[1]"), std::string::npos);
  c.mask = {{-1, 0, 10, 10}};
  EXPECT_NE(c.validate().error().message.find("fast.mask[0]"), std::string::npos);
}

}  // namespace
}  // namespace aeroptam::image
