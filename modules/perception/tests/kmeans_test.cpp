// K-means against a brute-force Lloyd written from the documented algorithm (kmeans.hpp), with
// the same seeds: assignments, centres and iteration counts must be identical.
#include "aeroptam/perception/kmeans.hpp"

#include <gtest/gtest.h>

#include <random>

#include "aeroptam/perception/kdtree.hpp"

namespace aeroptam::perception {
namespace {

std::vector<Vec3> blobs(size_t per_blob, int blobs, double spread, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, spread);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  std::vector<Vec3> pts;
  for (int b = 0; b < blobs; ++b) {
    const Vec3 c(u(rng), u(rng), u(rng));
    for (size_t i = 0; i < per_blob; ++i) pts.push_back(c + Vec3(g(rng), g(rng), g(rng)));
  }
  std::shuffle(pts.begin(), pts.end(), rng);
  return pts;
}

std::vector<Vec3> uniform(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 4.0);
  std::vector<Vec3> pts;
  for (size_t i = 0; i < n; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
  return pts;
}

// ---- brute-force reference, written from the header's description -------------------------
double sqd(const Vec3& a, const Vec3& b) {
  const double dx = a.x() - b.x(), dy = a.y() - b.y(), dz = a.z() - b.z();
  return dx * dx + dy * dy + dz * dz;
}

std::vector<Vec3> ref_plus_plus(const std::vector<Vec3>& pts, int k, std::mt19937& rng) {
  std::vector<Vec3> c;
  const size_t n = pts.size();
  c.push_back(pts[std::uniform_int_distribution<size_t>(0, n - 1)(rng)]);
  std::vector<double> d2(n);
  for (size_t i = 0; i < n; ++i) d2[i] = sqd(pts[i], c[0]);
  while (static_cast<int>(c.size()) < k) {
    double sum = 0.0;
    for (double d : d2) sum += d;
    const double u = std::uniform_real_distribution<double>(0.0, sum)(rng);
    double run = 0.0;
    size_t pick = n - 1;
    for (size_t i = 0; i < n; ++i) {
      run += d2[i];
      if (run > u) {
        pick = i;
        break;
      }
    }
    c.push_back(pts[pick]);
    for (size_t i = 0; i < n; ++i) d2[i] = std::min(d2[i], sqd(pts[i], pts[pick]));
  }
  return c;
}

std::vector<Vec3> ref_random(const std::vector<Vec3>& pts, int k, std::mt19937& rng) {
  std::vector<size_t> idx(pts.size());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::vector<Vec3> c;
  for (size_t j = 0; j < static_cast<size_t>(k); ++j) {
    std::swap(idx[j], idx[std::uniform_int_distribution<size_t>(j, pts.size() - 1)(rng)]);
    c.push_back(pts[idx[j]]);
  }
  return c;
}

struct Ref {
  std::vector<Vec3> centres;
  std::vector<int> assignment;
  int iterations = 0;
  bool converged = false;
};

Ref ref_lloyd(const std::vector<Vec3>& pts, std::vector<Vec3> c, int max_it, double tol) {
  Ref r;
  const size_t k = c.size();
  r.assignment.assign(pts.size(), -1);
  for (int it = 1; it <= max_it; ++it) {
    r.iterations = it;
    for (size_t i = 0; i < pts.size(); ++i) {
      int best = 0;
      double bd = sqd(pts[i], c[0]);
      for (size_t j = 1; j < k; ++j) {
        const double d = sqd(pts[i], c[j]);
        if (d < bd) {
          bd = d;
          best = static_cast<int>(j);
        }
      }
      r.assignment[i] = best;
    }
    std::vector<double> sx(k, 0.0), sy(k, 0.0), sz(k, 0.0);
    std::vector<int> cnt(k, 0);
    for (size_t i = 0; i < pts.size(); ++i) {
      const auto a = static_cast<size_t>(r.assignment[i]);
      sx[a] += pts[i].x();
      sy[a] += pts[i].y();
      sz[a] += pts[i].z();
      ++cnt[a];
    }
    double max_move = 0.0;
    for (size_t j = 0; j < k; ++j) {
      if (cnt[j] == 0) continue;
      const Vec3 m(sx[j] / cnt[j], sy[j] / cnt[j], sz[j] / cnt[j]);
      max_move = std::max(max_move, std::sqrt(sqd(m, c[j])));
      c[j] = m;
    }
    if (max_move <= tol) {
      r.converged = true;
      break;
    }
  }
  r.centres = c;
  return r;
}

void expect_same(const KMeansResult& got, const Ref& want) {
  ASSERT_EQ(got.centres.size(), want.centres.size());
  EXPECT_EQ(got.iterations, want.iterations);
  EXPECT_EQ(got.converged, want.converged);
  EXPECT_EQ(got.assignment, want.assignment);
  for (size_t j = 0; j < want.centres.size(); ++j) {
    EXPECT_EQ(got.centres[j].x(), want.centres[j].x()) << "centre " << j;
    EXPECT_EQ(got.centres[j].y(), want.centres[j].y()) << "centre " << j;
    EXPECT_EQ(got.centres[j].z(), want.centres[j].z()) << "centre " << j;
  }
}

// ---- tests ---------------------------------------------------------------------------------
struct Case {
  size_t n;
  int k;
  uint32_t seed;
  bool blobby;
};

class KMeansVsBruteForce : public ::testing::TestWithParam<Case> {};

TEST_P(KMeansVsBruteForce, PlusPlusSeedsAndLloydAreIdentical) {
  const Case c = GetParam();
  const auto pts = c.blobby ? blobs(c.n / 6, 6, 0.8, c.seed) : uniform(c.n, c.seed);
  KMeansOptions opt;
  opt.seed = c.seed * 31 + 7;
  std::mt19937 a(opt.seed), b(opt.seed);
  const auto seeds = seed_kmeans_plus_plus(pts, c.k, a);
  const auto ref_seeds = ref_plus_plus(pts, c.k, b);
  ASSERT_EQ(seeds.size(), ref_seeds.size());
  for (size_t j = 0; j < seeds.size(); ++j) EXPECT_EQ(seeds[j], ref_seeds[j]);

  const KMeansResult got = kmeans(pts, c.k, opt);
  expect_same(got, ref_lloyd(pts, ref_seeds, opt.max_iterations, opt.tolerance));
  EXPECT_TRUE(got.converged);
  EXPECT_GT(got.iterations, 1);
}

TEST_P(KMeansVsBruteForce, RandomStartIsIdentical) {
  const Case c = GetParam();
  const auto pts = c.blobby ? blobs(c.n / 6, 6, 0.8, c.seed) : uniform(c.n, c.seed);
  KMeansOptions opt;
  opt.init = KMeansInit::kRandom;
  opt.seed = c.seed + 99;
  std::mt19937 b(opt.seed);
  const auto ref_seeds = ref_random(pts, c.k, b);
  expect_same(kmeans(pts, c.k, opt), ref_lloyd(pts, ref_seeds, opt.max_iterations, opt.tolerance));
}

TEST_P(KMeansVsBruteForce, ToleranceAndIterationCapMatch) {
  const Case c = GetParam();
  const auto pts = uniform(c.n, c.seed + 5);
  KMeansOptions opt;
  opt.seed = c.seed;
  opt.tolerance = 1e-3;
  std::mt19937 b(opt.seed);
  const auto ref_seeds = ref_plus_plus(pts, c.k, b);
  expect_same(kmeans(pts, c.k, opt), ref_lloyd(pts, ref_seeds, opt.max_iterations, opt.tolerance));
  opt.tolerance = 0.0;
  opt.max_iterations = 2;
  const KMeansResult capped = kmeans(pts, c.k, opt);
  expect_same(capped, ref_lloyd(pts, ref_seeds, 2, 0.0));
  EXPECT_FALSE(capped.converged);
}

INSTANTIATE_TEST_SUITE_P(Clouds, KMeansVsBruteForce,
                         ::testing::Values(Case{300, 3, 1, true}, Case{600, 6, 2, true}, Case{1200, 24, 3, false},
                                           Case{2400, 48, 4, true}, Case{5000, 100, 5, false}));

TEST(KMeans, ConvergedResultIsAFixedPoint) {
  const auto pts = uniform(1500, 11);
  const KMeansResult r = kmeans(pts, 20, {});
  ASSERT_TRUE(r.converged);
  // Every point sits with its nearest centre, and every centre is the mean of its points.
  std::vector<Vec3> sum(r.centres.size(), Vec3::Zero());
  std::vector<int> cnt(r.centres.size(), 0);
  for (size_t i = 0; i < pts.size(); ++i) {
    int best = 0;
    for (size_t j = 1; j < r.centres.size(); ++j)
      if (sqd(pts[i], r.centres[j]) < sqd(pts[i], r.centres[static_cast<size_t>(best)])) best = static_cast<int>(j);
    ASSERT_EQ(r.assignment[i], best) << "point " << i;
    sum[static_cast<size_t>(best)] += pts[i];
    ++cnt[static_cast<size_t>(best)];
  }
  double inertia = 0.0;
  for (size_t j = 0; j < r.centres.size(); ++j) {
    EXPECT_EQ(cnt[j], r.counts[j]);
    if (cnt[j] > 0) {
      EXPECT_LT((sum[j] / cnt[j] - r.centres[j]).norm(), 1e-12);
    }
  }
  for (size_t i = 0; i < pts.size(); ++i) inertia += sqd(pts[i], r.centres[static_cast<size_t>(r.assignment[i])]);
  EXPECT_NEAR(r.inertia, inertia, 1e-9 * inertia);
}

TEST(KMeans, PlusPlusIsDeterministicPerSeed) {
  const auto pts = uniform(800, 3);
  std::mt19937 a(42), b(42), c(43);
  const auto s1 = seed_kmeans_plus_plus(pts, 10, a);
  const auto s2 = seed_kmeans_plus_plus(pts, 10, b);
  const auto s3 = seed_kmeans_plus_plus(pts, 10, c);
  EXPECT_EQ(s1, s2);
  EXPECT_NE(s1, s3);
  KMeansOptions opt;
  opt.seed = 42;
  const KMeansResult r1 = kmeans(pts, 10, opt);
  const KMeansResult r2 = kmeans(pts, 10, opt);
  EXPECT_EQ(r1.assignment, r2.assignment);
  EXPECT_EQ(r1.centres, r2.centres);
}

TEST(KMeans, SeparatedBlobsAreRecovered) {
  // Six tight blobs 20 units apart: each cluster must be exactly one blob.
  std::vector<Vec3> pts;
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 0.3);
  for (int b = 0; b < 6; ++b)
    for (int i = 0; i < 80; ++i) pts.push_back(Vec3(20.0 * b, 5.0 * (b % 2), 0.0) + Vec3(g(rng), g(rng), g(rng)));
  const KMeansResult r = kmeans(pts, 6, {});
  ASSERT_TRUE(r.converged);
  for (int b = 0; b < 6; ++b)
    for (int i = 1; i < 80; ++i)
      EXPECT_EQ(r.assignment[static_cast<size_t>(b * 80 + i)], r.assignment[static_cast<size_t>(b * 80)]);
  for (int c : r.counts) EXPECT_EQ(c, 80);
}

TEST(KMeans, WarmStartFromConvergedCentresTakesOneIteration) {
  const auto pts = blobs(200, 5, 1.0, 9);
  const KMeansResult cold = kmeans(pts, 12, {});
  const KMeansResult warm = kmeans_from(pts, cold.centres, {});
  EXPECT_EQ(warm.iterations, 1);
  EXPECT_TRUE(warm.converged);
  EXPECT_EQ(warm.assignment, cold.assignment);
  // Warm start from arbitrary centres equals brute-force Lloyd from the same centres.
  std::vector<Vec3> start = {pts[0], pts[10], pts[20], pts[30]};
  expect_same(kmeans_from(pts, start, {}), ref_lloyd(pts, start, 100, 0.0));
}

TEST(KMeans, CarriedBoundsOverMovedPointsEqualLloyd) {
  // Frame 1 converges; in frame 2 every point moved a little and 5% moved a lot. Carrying the
  // bounds (widened by each point's motion) must give exactly Lloyd from frame 1's centres.
  const auto pts1 = blobs(300, 8, 1.2, 21);
  const KMeansResult r1 = kmeans(pts1, 30, {});
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0.0, 0.01);
  std::vector<Vec3> pts2 = pts1;
  for (size_t i = 0; i < pts2.size(); ++i)
    pts2[i] += (i % 20 == 0) ? Vec3(1.5, -1.0, 0.5) : Vec3(g(rng), g(rng), g(rng));
  KMeansWarmState warm;
  warm.assignment = r1.assignment;
  for (size_t i = 0; i < pts2.size(); ++i) {
    const double d = (pts2[i] - pts1[i]).norm();
    warm.upper.push_back(r1.upper[i] + d);
    warm.lower.push_back(r1.lower[i] - d);
  }
  warm.assignment[5] = -1;  // an unknown point is simply queried
  const KMeansResult r2 = kmeans_from(pts2, r1.centres, {}, &warm);
  expect_same(r2, ref_lloyd(pts2, r1.centres, 100, 0.0));
  // The final bounds are valid for the final centres.
  for (size_t i = 0; i < pts2.size(); ++i) {
    const auto a = static_cast<size_t>(r2.assignment[i]);
    EXPECT_GE(r2.upper[i] * (1 + 1e-12), std::sqrt(sqd(pts2[i], r2.centres[a])));
    for (size_t j = 0; j < r2.centres.size(); ++j)
      if (j != a) {
        EXPECT_LE(r2.lower[i], std::sqrt(sqd(pts2[i], r2.centres[j])) * (1 + 1e-12));
      }
  }
}

TEST(KMeans, ExtendAddsDistinctCentresAndKIsClampedToN) {
  const auto pts = uniform(50, 8);
  std::mt19937 rng(1);
  std::vector<Vec3> centres = {pts[0]};
  extend_kmeans_plus_plus(pts, 4, rng, centres);
  ASSERT_EQ(centres.size(), 5u);
  for (size_t a = 0; a < centres.size(); ++a)
    for (size_t b = a + 1; b < centres.size(); ++b) EXPECT_NE(centres[a], centres[b]);
  const KMeansResult r = kmeans(std::vector<Vec3>(pts.begin(), pts.begin() + 3), 10, {});
  EXPECT_EQ(r.centres.size(), 3u);
  // All points identical: only one distinct centre is possible.
  const KMeansResult same = kmeans(std::vector<Vec3>(7, Vec3(1, 2, 3)), 3, {});
  EXPECT_EQ(same.centres.size(), 1u);
  EXPECT_EQ(same.counts[0], 7);
  EXPECT_TRUE(kmeans({}, 3, {}).centres.empty());
}

}  // namespace
}  // namespace aeroptam::perception
