// k-d tree queries against brute force on random clouds.
#include "aeroptam/perception/kdtree.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace aeroptam::perception {
namespace {

std::vector<Vec3> random_cloud(size_t n, uint32_t seed, bool with_duplicates) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  std::vector<Vec3> pts;
  for (size_t i = 0; i < n; ++i) pts.emplace_back(u(rng), u(rng), 0.3 * u(rng));
  if (with_duplicates)
    for (size_t i = 0; i < n / 10; ++i) pts.push_back(pts[i * 7 % n]);
  return pts;
}

bool less(const Neighbour& a, const Neighbour& b) {
  return a.dist_sq < b.dist_sq || (a.dist_sq == b.dist_sq && a.index < b.index);
}

std::vector<Neighbour> brute_sorted(const std::vector<Vec3>& pts, const Vec3& q) {
  std::vector<Neighbour> all;
  for (size_t i = 0; i < pts.size(); ++i) all.push_back({static_cast<uint32_t>(i), squared_distance(pts[i], q)});
  std::sort(all.begin(), all.end(), less);
  return all;
}

class KdTreeRandom : public ::testing::TestWithParam<std::tuple<size_t, uint32_t, bool>> {};

TEST_P(KdTreeRandom, QueriesMatchBruteForce) {
  const auto [n, seed, dups] = GetParam();
  const std::vector<Vec3> pts = random_cloud(n, seed, dups);
  const PointKdTree tree(pts);
  ASSERT_EQ(tree.size(), pts.size());
  std::mt19937 rng(seed + 1000);
  std::uniform_real_distribution<double> u(-6.0, 6.0);
  std::vector<Neighbour> got;
  for (int qi = 0; qi < 200; ++qi) {
    // Half the queries at existing points (exact ties with duplicates), half anywhere.
    const Vec3 q = qi % 2 == 0 ? pts[static_cast<size_t>(qi * 13) % pts.size()] : Vec3(u(rng), u(rng), u(rng));
    const std::vector<Neighbour> ref = brute_sorted(pts, q);

    const Neighbour nn = tree.nearest(q);
    EXPECT_EQ(nn.index, ref[0].index);
    EXPECT_EQ(nn.dist_sq, ref[0].dist_sq);

    for (size_t k : {size_t{1}, size_t{2}, size_t{7}, size_t{40}}) {
      tree.knn(q, k, got);
      ASSERT_EQ(got.size(), std::min(k, pts.size()));
      for (size_t i = 0; i < got.size(); ++i) {
        EXPECT_EQ(got[i].index, ref[i].index) << "k=" << k << " i=" << i;
        EXPECT_EQ(got[i].dist_sq, ref[i].dist_sq);
      }
    }

    for (double r : {0.0, 0.3, 1.0, 2.5}) {
      tree.radius(q, r, got);
      std::vector<Neighbour> want;
      for (const Neighbour& x : ref)
        if (x.dist_sq <= r * r) want.push_back(x);
      ASSERT_EQ(got.size(), want.size()) << "r=" << r;
      for (size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i].index, want[i].index);
      for (size_t m : {size_t{1}, size_t{4}, size_t{1000000}})
        EXPECT_EQ(tree.radius_count(q, r, m), std::min(m, want.size())) << "r=" << r << " m=" << m;
      // Unsorted: the same points.
      tree.radius(q, r, got, /*sorted=*/false);
      std::vector<uint32_t> a, b;
      for (const Neighbour& x : got) a.push_back(x.index);
      for (const Neighbour& x : want) b.push_back(x.index);
      std::sort(a.begin(), a.end());
      std::sort(b.begin(), b.end());
      EXPECT_EQ(a, b) << "r=" << r;
      // Masked count: only the points whose mask entry is set (every third point masked out).
      std::vector<uint8_t> mask(pts.size());
      for (size_t i = 0; i < mask.size(); ++i) mask[i] = i % 3 != 0;
      size_t masked = 0;
      for (const Neighbour& x : want) masked += mask[x.index];
      for (size_t m : {size_t{1}, size_t{4}, size_t{1000000}})
        EXPECT_EQ(tree.radius_count(q, r, m, mask), std::min(m, masked)) << "r=" << r << " m=" << m;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Clouds, KdTreeRandom,
                         ::testing::Values(std::make_tuple(size_t{1}, 1u, false), std::make_tuple(size_t{5}, 2u, false),
                                           std::make_tuple(size_t{100}, 3u, true),
                                           std::make_tuple(size_t{2000}, 4u, false),
                                           std::make_tuple(size_t{3000}, 5u, true)));

TEST(KdTree, RadiusIsInclusiveOnExactBoundaries) {
  // Points on a lattice: distance exactly 1 from the query must be included.
  const std::vector<Vec3> pts = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {2, 0, 0}, {-1, 0, 0}};
  const PointKdTree tree(pts, 1);
  std::vector<Neighbour> got;
  tree.radius(Vec3::Zero(), 1.0, got);
  ASSERT_EQ(got.size(), 5u);
  EXPECT_EQ(got[0].index, 0u);
  EXPECT_EQ(got[1].index, 1u);  // ties at distance 1 in index order
  EXPECT_EQ(got[4].index, 5u);
  EXPECT_EQ(tree.radius_count(Vec3::Zero(), 1.0, 100), 5u);
  // Nearest among equal distances: the lowest index.
  EXPECT_EQ(tree.nearest(Vec3(0.5, 0.5, 0)).index, 0u);
}

TEST(KdTree, EmptyAndRebuild) {
  PointKdTree tree;
  std::vector<Neighbour> got;
  tree.knn(Vec3::Zero(), 3, got);
  EXPECT_TRUE(got.empty());
  EXPECT_EQ(tree.radius_count(Vec3::Zero(), 1.0, 10), 0u);
  tree.rebuild(std::vector<Vec3>{{3, 0, 0}, {1, 0, 0}});
  EXPECT_EQ(tree.nearest(Vec3::Zero()).index, 1u);
  tree.rebuild(std::vector<Vec3>{{-1, 0, 0}});
  EXPECT_EQ(tree.size(), 1u);
  EXPECT_EQ(tree.nearest(Vec3(5, 5, 5)).index, 0u);
}

}  // namespace
}  // namespace aeroptam::perception
