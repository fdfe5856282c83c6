#include "aeroptam/image/corners.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace aeroptam::image {
namespace {

std::vector<Corner> random_corners(std::mt19937& rng, int n, int w, int h) {
  std::uniform_int_distribution<int> ux(0, w - 1);
  std::uniform_int_distribution<int> uy(0, h - 1);
  std::vector<Corner> v;
  for (int i = 0; i < n; ++i) v.push_back({ux(rng), uy(rng)});
  return v;
}

TEST(LevelCorners, RowIndexPointsAtFirstCornerOfEachRow) {
  LevelCorners lc;
  lc.assign({{5, 2}, {1, 0}, {3, 2}, {7, 5}}, 8);
  ASSERT_EQ(lc.size(), 4U);
  EXPECT_EQ(lc.corners()[0], (Corner{1, 0}));
  EXPECT_EQ(lc.corners()[1], (Corner{3, 2}));  // sorted by (y, x)
  EXPECT_EQ(lc.row_begin(0), 0);
  EXPECT_EQ(lc.row_begin(1), 1);
  EXPECT_EQ(lc.row_begin(2), 1);
  EXPECT_EQ(lc.row_begin(3), 3);
  EXPECT_EQ(lc.row_begin(5), 3);
  EXPECT_EQ(lc.row_begin(6), 4);
  EXPECT_EQ(lc.row_begin(8), 4);
  EXPECT_EQ(lc.row_begin(100), 4);  // clamped
  EXPECT_EQ(lc.row_begin(-3), 0);
  EXPECT_EQ(lc.rows(2, 4).size(), 2U);
  EXPECT_EQ(lc.rows(6, 7).size(), 0U);
  EXPECT_EQ(lc.rows(-10, 100).size(), 4U);
}

TEST(LevelCorners, InCircleMatchesBruteForce) {
  std::mt19937 rng(42);
  const int w = 200;
  const int h = 150;
  const std::vector<Corner> all = random_corners(rng, 3000, w, h);
  LevelCorners lc;
  lc.assign(all, h);
  std::uniform_real_distribution<double> ucx(-20.0, w + 20.0);
  std::uniform_real_distribution<double> ucy(-20.0, h + 20.0);
  std::uniform_real_distribution<double> ur(0.0, 25.0);
  std::vector<Corner> got;
  int nonempty = 0;
  for (int trial = 0; trial < 500; ++trial) {
    Vec2 c(ucx(rng), ucy(rng));
    // Some integer radii; with an integer centre, corners land exactly on the circle and its box.
    if (trial % 5 == 0) c = Vec2(std::round(c.x()), std::round(c.y()));
    const double r = trial % 50 == 0 || trial % 5 == 0 ? static_cast<double>(trial % 7) : ur(rng);
    lc.in_circle(c, r, got);
    std::vector<Corner> want;
    for (const Corner& k : all) {
      if ((Vec2(k.x, k.y) - c).squaredNorm() <= r * r) want.push_back(k);
    }
    auto less = [](const Corner& a, const Corner& b) { return a.y != b.y ? a.y < b.y : a.x < b.x; };
    std::sort(want.begin(), want.end(), less);
    ASSERT_EQ(got, want) << "centre " << c.transpose() << " radius " << r;
    // The membership test a second search uses to skip the first one's circle agrees too.
    const SearchCircle circle(c, r);
    std::vector<Corner> contained;
    for (const Corner& k : lc.corners())
      if (circle.contains(k)) contained.push_back(k);
    ASSERT_EQ(contained, want) << "centre " << c.transpose() << " radius " << r;
    nonempty += got.empty() ? 0 : 1;
  }
  EXPECT_FALSE(SearchCircle(Vec2(5, 5), -1.0).contains(Corner{5, 5}));
  EXPECT_GT(nonempty, 300);  // the test really exercises non-trivial queries
}

TEST(LevelCorners, InCircleIncludesCornersExactlyOnTheBoundary) {
  LevelCorners lc;
  lc.assign({{10, 10}, {13, 14}, {10, 15}, {16, 10}}, 20);
  std::vector<Corner> got;
  lc.in_circle(Vec2(10, 10), 5.0, got);  // (13,14) and (10,15) at distance 5
  EXPECT_EQ(got.size(), 3U);
  const SearchCircle circle(Vec2(10, 10), 5.0);
  EXPECT_TRUE(circle.contains({13, 14}));
  EXPECT_TRUE(circle.contains({10, 15}));
  EXPECT_FALSE(circle.contains({16, 10}));
}

TEST(LevelCorners, PushBackBuildsTheSameIndexAsAssign) {
  std::mt19937 rng(3);
  std::vector<Corner> v = random_corners(rng, 500, 64, 48);
  LevelCorners a;
  a.assign(v, 48);
  LevelCorners b;
  b.reset(48);
  for (const Corner& c : a.corners()) b.push_back(c);
  b.finish_rows();
  for (int y = 0; y <= 48; ++y) ASSERT_EQ(a.row_begin(y), b.row_begin(y));
  // fill() (unsorted corners appended to the storage) gives the same corners and queries.
  LevelCorners c;
  c.fill(48, [&](std::vector<Corner>& out) { out = v; });
  EXPECT_TRUE(std::equal(a.corners().begin(), a.corners().end(), c.corners().begin(), c.corners().end()));
  std::vector<Corner> ga, gc;
  for (int i = 0; i < 50; ++i) {
    const Vec2 q(1.3 * i, 0.9 * i);
    a.in_circle(q, 6.0, ga);
    c.in_circle(q, 6.0, gc);
    ASSERT_EQ(ga, gc);
  }
}

// Corners at x < 0 (assign() accepts any column) are found like the others.
TEST(LevelCorners, InCircleFindsCornersAtNegativeColumns) {
  LevelCorners lc;
  lc.assign({{-5, 3}, {-1, 3}, {2, 3}, {40, 3}, {-3, 4}}, 10);
  std::vector<Corner> got;
  lc.in_circle(Vec2(-2.0, 3.0), 3.5, got);
  EXPECT_EQ(got, (std::vector<Corner>{{-5, 3}, {-1, 3}, {-3, 4}}));
  lc.in_circle(Vec2(38.0, 3.0), 3.0, got);
  EXPECT_EQ(got, (std::vector<Corner>{{40, 3}}));
}

}  // namespace
}  // namespace aeroptam::image
