#include "aeroptam/image/patch.hpp"

#include <algorithm>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "synthetic.hpp"

namespace aeroptam::image {
namespace {

// Exact integer reference: floor((64 * sum (a-b)^2 - (sum a - sum b)^2) / 64).
int reference_zmssd(const Template8& t, const cv::Mat& im, int x, int y) {
  long long sd2 = 0;
  long long sa = 0;
  long long sb = 0;
  for (int r = 0; r < 8; ++r) {
    for (int c = 0; c < 8; ++c) {
      const int a = t.at(c, r);
      const int b = im.at<std::uint8_t>(y - 4 + r, x - 4 + c);
      sd2 += (a - b) * (a - b);
      sa += a;
      sb += b;
    }
  }
  return static_cast<int>((64 * sd2 - (sa - sb) * (sa - sb)) / 64);
}

TEST(Zmssd, TemplateGeometryAndSums) {
  const cv::Mat im = testing::random_image(64, 64, 1);
  const std::optional<Template8> t = make_template_no_warp(im, {20, 30});
  ASSERT_TRUE(t.has_value());
  // Template pixel (c, r) is image pixel (x - 4 + c, y - 4 + r).
  EXPECT_EQ(t->at(0, 0), im.at<std::uint8_t>(26, 16));
  EXPECT_EQ(t->at(4, 4), im.at<std::uint8_t>(30, 20));
  EXPECT_EQ(t->at(7, 7), im.at<std::uint8_t>(33, 23));
  int s = 0;
  int s2 = 0;
  for (std::uint8_t p : t->pixels) {
    s += p;
    s2 += p * p;
  }
  EXPECT_EQ(t->sum, s);
  EXPECT_EQ(t->sum_sq, s2);
  EXPECT_DOUBLE_EQ(t->mean(), s / 64.0);
  // Fit: the patch covers x-4..x+3.
  EXPECT_TRUE(make_template_no_warp(im, {4, 4}).has_value());
  EXPECT_FALSE(make_template_no_warp(im, {3, 10}).has_value());
  EXPECT_TRUE(make_template_no_warp(im, {60, 60}).has_value());
  EXPECT_FALSE(make_template_no_warp(im, {61, 10}).has_value());
}

TEST(Zmssd, MatchesExactReferenceAndIsZeroAtTheSource) {
  const cv::Mat im = testing::random_image(160, 120, 2);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> ux(4, 156);
  std::uniform_int_distribution<int> uy(4, 116);
  for (int i = 0; i < 300; ++i) {
    const Template8 t = make_template_no_warp(im, {ux(rng), uy(rng)}).value();
    const int x = ux(rng);
    const int y = uy(rng);
    ASSERT_EQ(zmssd_at(t, im, x, y), reference_zmssd(t, im, x, y));
  }
  const Template8 t = make_template_no_warp(im, {50, 60}).value();
  EXPECT_EQ(zmssd_at(t, im, 50, 60), 0);
  EXPECT_GT(zmssd_at(t, im, 51, 60), 0);
}

TEST(Zmssd, InvariantToBrightnessOffset) {
  cv::Mat im = testing::random_image(100, 100, 4);
  im = im * (180.0 / 255.0);  // leave headroom for the offset
  cv::Mat brighter;
  im.convertTo(brighter, CV_8U, 1.0, 40.0);
  ASSERT_EQ(cv::norm(brighter - im, cv::NORM_L1), 40.0 * 100 * 100);  // no saturation
  const Template8 t = make_template_no_warp(im, {30, 40}).value();
  EXPECT_EQ(zmssd_at(t, brighter, 30, 40), 0);
  for (int x = 20; x < 80; x += 7) {
    EXPECT_EQ(zmssd_at(t, brighter, x, 55), zmssd_at(t, im, x, 55));
  }
}

TEST(Zmssd, SearchFindsAPlantedPatchAmongDistractors) {
  const cv::Mat source = testing::random_image(200, 150, 5);
  const Template8 t = make_template_no_warp(source, {100, 70}).value();
  cv::Mat target = testing::random_image(200, 150, 6);
  // Plant the patch 20 grey levels brighter (clamped) at (83, 61).
  for (int r = 0; r < 8; ++r) {
    for (int c = 0; c < 8; ++c) {
      target.at<std::uint8_t>(61 - 4 + r, 83 - 4 + c) = static_cast<std::uint8_t>(std::min(255, t.at(c, r) + 20));
    }
  }
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> ux(60, 110);
  std::uniform_int_distribution<int> uy(40, 85);
  std::vector<Corner> corners;
  for (int i = 0; i < 200; ++i) corners.push_back({ux(rng), uy(rng)});
  corners.push_back({83, 61});
  corners.push_back({1, 1});     // patch does not fit: skipped
  corners.push_back({198, 148});
  LevelCorners lc;
  lc.assign(corners, target.rows);

  const std::optional<PatchMatch> m = search_in_circle(t, target, lc, Vec2(85.3, 63.8), 30.0);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->pos, (Corner{83, 61}));
  EXPECT_LT(m->score, 64 * 20);  // only the clamping at 255 leaves a residue
  EXPECT_EQ(m->score, zmssd_at(t, target, 83, 61));

  // Outside the circle: not found; the best distractor is far above PTAM's threshold.
  const std::optional<PatchMatch> far = search_in_circle(t, target, lc, Vec2(60, 120), 3.0);
  EXPECT_FALSE(far.has_value());
  // With the planted corner excluded the search gives up under the default maximum.
  std::vector<Corner> others(corners.begin(), corners.begin() + 200);
  EXPECT_FALSE(search_positions(t, target, others).has_value());
  const std::optional<PatchMatch> any = search_positions(t, target, others, 1 << 30);
  ASSERT_TRUE(any.has_value());
  EXPECT_GT(any->score, kDefaultMaxZmssd);
  // search_positions and search_in_circle agree.
  const std::optional<PatchMatch> listed = search_positions(t, target, corners);
  ASSERT_TRUE(listed.has_value());
  EXPECT_EQ(listed->pos, m->pos);
  // Acceptance is strict: a maximum equal to the best score rejects it.
  EXPECT_FALSE(search_in_circle(t, target, lc, Vec2(85.3, 63.8), 30.0, m->score).has_value());
  EXPECT_TRUE(search_in_circle(t, target, lc, Vec2(85.3, 63.8), 30.0, m->score + 1).has_value());
}

TEST(SearchInCircle, ASecondSearchThatSkipsTheFirstCircleGivesTheFullSearchsAnswer) {
  // best_in_circle over the new circle minus the old one, combined with the old circle's best when
  // that lies in the new circle (map::find_point's reuse), equals a full search of the new circle:
  // same corner, same score, ties to the corner first in row order. A texture repeating every 4
  // pixels makes ties common.
  const cv::Mat tile = testing::random_image(4, 4, 3);
  cv::Mat im(96, 96, CV_8UC1);
  for (int y = 0; y < im.rows; ++y)
    for (int x = 0; x < im.cols; ++x) im.at<std::uint8_t>(y, x) = tile.at<std::uint8_t>(y % 4, x % 4);
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> u(4, 91);
  std::vector<Corner> corners;
  for (int i = 0; i < 1500; ++i) corners.push_back({u(rng), u(rng)});
  std::sort(corners.begin(), corners.end(), [](const Corner& a, const Corner& b) { return a.y != b.y ? a.y < b.y : a.x < b.x; });
  corners.erase(std::unique(corners.begin(), corners.end()), corners.end());
  LevelCorners lc;
  lc.assign(corners, im.rows);
  std::uniform_real_distribution<double> uc(10.0, 86.0);
  std::uniform_real_distribution<double> ud(-6.0, 6.0);
  int combined = 0;
  int ties = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Template8 t = *make_template_no_warp(im, {u(rng) % 80 + 8, u(rng) % 80 + 8});
    const Vec2 first(uc(rng), uc(rng));
    const Vec2 second = first + Vec2(ud(rng), ud(rng));
    const double r1 = 3.0 + trial % 4;
    const double r2 = 2.0 * r1;
    CircleSearchOptions bounded;
    bounded.bound = trial % 2 == 0 ? std::numeric_limits<int>::max() : 40000;
    const auto full = best_in_circle(t, im, lc, second, r2, bounded);
    const auto old = best_in_circle(t, im, lc, first, r1, bounded);
    if (old && !SearchCircle(second, r2).contains(old->pos)) continue;
    CircleSearchOptions rest = bounded;
    rest.skip_centre = first;
    rest.skip_radius = r1;
    if (old) rest.bound = old->score + 1;
    auto got = best_in_circle(t, im, lc, second, r2, rest);
    if (old && (!got || better_match(*old, *got))) got = old;
    ASSERT_EQ(full.has_value(), got.has_value()) << trial;
    if (!full) continue;
    EXPECT_EQ(full->pos, got->pos) << trial;
    EXPECT_EQ(full->score, got->score) << trial;
    ++combined;
    int same_score = 0;
    lc.for_each_in_circle(second, r2, [&](const Corner& c) { same_score += zmssd_at(t, im, c.x, c.y) == full->score ? 1 : 0; });
    ties += same_score > 1 ? 1 : 0;
  }
  EXPECT_GT(combined, 100);
  EXPECT_GT(ties, 50);  // the tie rule is exercised
}

}  // namespace
}  // namespace aeroptam::image
