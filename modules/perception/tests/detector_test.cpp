// Detectors: Euclidean clusters against brute-force connected components, K-means detector on
// scenes with known boxes, noise filtering, clu_thresh, caching, choice of k.
#include "aeroptam/perception/detector.hpp"

#include <gtest/gtest.h>

#include <numeric>
#include <random>

#include "scenes.hpp"

namespace aeroptam::perception {
namespace {

using testing_scenes::box_points;

// Union-find over all pairs closer than r (inclusive).
std::vector<std::vector<uint32_t>> brute_components(const std::vector<Vec3>& pts, double r) {
  std::vector<size_t> parent(pts.size());
  std::iota(parent.begin(), parent.end(), size_t{0});
  auto find = [&](size_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (size_t i = 0; i < pts.size(); ++i)
    for (size_t j = i + 1; j < pts.size(); ++j)
      if (squared_distance(pts[i], pts[j]) <= r * r) parent[find(i)] = find(j);
  std::vector<std::vector<uint32_t>> by_root(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) by_root[find(i)].push_back(static_cast<uint32_t>(i));
  std::vector<std::vector<uint32_t>> out;
  for (auto& c : by_root)
    if (!c.empty()) out.push_back(c);
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.front() < b.front(); });
  return out;
}

TEST(EuclideanComponents, MatchBruteForceConnectedComponents) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 10.0);
    std::vector<Vec3> pts;
    for (int i = 0; i < 1500; ++i) pts.emplace_back(u(rng), u(rng), 0.2 * u(rng));
    const PointKdTree tree(pts);
    for (double r : {0.2, 0.35, 0.6}) {
      const auto got = euclidean_components(tree, r);
      const auto want = brute_components(pts, r);
      ASSERT_EQ(got.size(), want.size()) << "seed " << seed << " r " << r;
      EXPECT_EQ(got, want);
    }
  }
}

PerceptionInput input_for(const std::vector<Vec3>& pts) {
  PerceptionInput in;
  in.points_w = pts;
  return in;
}

// n boxes of points, box b centred at b * step, with ids first_id, first_id + 1, ...
struct IdBoxes {
  std::vector<Vec3> pts;
  std::vector<uint64_t> ids;
};
IdBoxes id_boxes(int n, const Vec3& step, const Vec3& half, int per_box, uint32_t seed, uint64_t first_id) {
  IdBoxes out;
  for (int b = 0; b < n; ++b)
    box_points(static_cast<double>(b) * step, half, per_box, seed + static_cast<uint32_t>(b), out.pts);
  out.ids.resize(out.pts.size());
  std::iota(out.ids.begin(), out.ids.end(), first_id);
  return out;
}

TEST(EuclideanClusterDetector, FindsSeparatedBoxesAndDropsSmallClusters) {
  std::vector<Vec3> pts;
  box_points(Vec3(5, 0, 0), Vec3(0.5, 0.5, 0.5), 200, 1, pts);
  box_points(Vec3(0, 5, 0), Vec3(0.4, 0.4, 0.8), 150, 2, pts);
  box_points(Vec3(-5, 0, 1), Vec3(0.2, 0.2, 0.2), 10, 3, pts);  // below clu_thresh = 15
  EuclideanClusterDetectorConfig cfg;
  cfg.tolerance = 0.4;
  EuclideanClusterDetector det(cfg);
  const auto obs = det.detect(input_for(pts));
  ASSERT_EQ(obs.size(), 2u);
  EXPECT_EQ(obs[0].point_count, 200);
  EXPECT_EQ(obs[1].point_count, 150);
  EXPECT_LT((obs[0].centre_w - Vec3(5, 0, 0)).norm(), 0.1);
  EXPECT_LT((obs[1].centre_w - Vec3(0, 5, 0)).norm(), 0.1);
  // Box: within the generating box, and close to its faces.
  EXPECT_TRUE((obs[0].box_min_w.array() >= Vec3(4.5, -0.5, -0.5).array()).all());
  EXPECT_TRUE((obs[0].box_max_w.array() <= Vec3(5.5, 0.5, 0.5).array()).all());
  EXPECT_GT(obs[0].box_max_w.x(), 5.4);
  // Camera at the origin: distances to centre and nearest point.
  EXPECT_NEAR(obs[0].distance_centre, obs[0].centre_w.norm(), 1e-12);
  EXPECT_NEAR(obs[0].distance_nearest, obs[0].nearest_w.norm(), 1e-12);
  EXPECT_LT(obs[0].distance_nearest, obs[0].distance_centre);
  EXPECT_GE(obs[0].distance_nearest, 4.5 * std::sqrt(1.0) - 1e-9);
  // Automatic tolerance gives the same two clusters.
  EuclideanClusterDetector auto_det;
  EXPECT_EQ(auto_det.detect(input_for(pts)).size(), 2u);
}

TEST(KMeansDetector, ChooseK) {
  KMeansDetectorConfig c;
  EXPECT_EQ(choose_k(c, 0), 0);
  EXPECT_EQ(choose_k(c, 10), 1);
  EXPECT_EQ(choose_k(c, 5000), 100);
  EXPECT_EQ(choose_k(c, 1274), 25);
  EXPECT_EQ(choose_k(c, 100000), 100);
  // Warm starts: a dead band of 5 % (at least 1) around the previous k.
  EXPECT_EQ(choose_k(c, 4950, 100), 100);  // rule 99
  EXPECT_EQ(choose_k(c, 4750, 100), 100);  // rule 95: within 5
  EXPECT_EQ(choose_k(c, 4650, 100), 93);   // rule 93: outside
  EXPECT_EQ(choose_k(c, 100, 3), 3);       // rule 2: within 1
  EXPECT_EQ(choose_k(c, 50, 3), 1);        // rule 1
  c.k_choice = KChoice::kFixed;
  c.k_fixed = 7;
  EXPECT_EQ(choose_k(c, 5000), 7);
  EXPECT_EQ(choose_k(c, 5000, 3), 7);
  EXPECT_EQ(choose_k(c, 4), 4);
}

TEST(KMeansDetector, ThreeBoxesWithFixedKAndNoise) {
  std::vector<Vec3> pts;
  box_points(Vec3(4, 0, 0), Vec3(0.3, 0.3, 0.3), 120, 1, pts);
  box_points(Vec3(0, 4, 0), Vec3(0.3, 0.3, 0.3), 90, 2, pts);
  box_points(Vec3(0, 0, 4), Vec3(0.3, 0.3, 0.3), 60, 3, pts);
  const size_t n_clean = pts.size();
  // Isolated noise points far from everything and from each other.
  for (int i = 0; i < 5; ++i) pts.emplace_back(-10.0 - 3.0 * i, 7.0, -3.0 * i);
  KMeansDetectorConfig c;
  c.k_choice = KChoice::kFixed;
  c.k_fixed = 3;
  KMeansDetector det(c);
  const auto obs = det.detect(input_for(pts));
  ASSERT_EQ(obs.size(), 3u);
  EXPECT_EQ(det.last_kept().size(), n_clean);  // all 5 noise points removed
  std::vector<int> counts;
  for (const auto& o : obs) counts.push_back(o.point_count);
  std::sort(counts.begin(), counts.end());
  EXPECT_EQ(counts, (std::vector<int>{60, 90, 120}));
  for (const auto& o : obs)
    for (uint32_t i : o.members) EXPECT_LT(i, n_clean);
  // Without the noise filter the noise points join the clusters and pull the centres.
  c.noise.enabled = false;
  KMeansDetector raw(c);
  raw.detect(input_for(pts));
  EXPECT_EQ(raw.last_kept().size(), pts.size());
}

TEST(KMeansDetector, CluThreshDecidesWhatIsAnObstacle) {
  std::vector<Vec3> pts;
  box_points(Vec3(4, 0, 0), Vec3(0.3, 0.3, 0.3), 40, 1, pts);
  box_points(Vec3(0, 4, 0), Vec3(0.3, 0.3, 0.3), 14, 2, pts);
  KMeansDetectorConfig c;
  c.k_choice = KChoice::kFixed;
  c.k_fixed = 2;
  c.clu_thresh = 15;
  EXPECT_EQ(KMeansDetector(c).detect(input_for(pts)).size(), 1u);
  c.clu_thresh = 14;
  EXPECT_EQ(KMeansDetector(c).detect(input_for(pts)).size(), 2u);
}

TEST(KMeansDetector, IdenticalSnapshotIsCachedAndDistancesFollowTheCamera) {
  std::vector<Vec3> pts;
  box_points(Vec3(4, 0, 0), Vec3(0.5, 0.5, 0.5), 300, 1, pts);
  KMeansDetector det;
  PerceptionInput in = input_for(pts);
  const auto a = det.detect(in);
  EXPECT_FALSE(det.last_was_cached());
  in.T_w_c = SE3(SO3(), Vec3(1, 0, 0));
  const auto b = det.detect(in);
  EXPECT_TRUE(det.last_was_cached());
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].centre_w, b[i].centre_w);
    EXPECT_NEAR(b[i].distance_centre, (b[i].centre_w - Vec3(1, 0, 0)).norm(), 1e-12);
  }
  // A changed map version or a moved point invalidates the cache.
  in.map_version = 5;
  det.detect(in);
  EXPECT_FALSE(det.last_was_cached());
  det.detect(in);
  EXPECT_TRUE(det.last_was_cached());
  std::vector<Vec3> moved = pts;
  moved[17].x() += 1e-9;
  in.points_w = moved;
  det.detect(in);
  EXPECT_FALSE(det.last_was_cached());
}

TEST(KMeansDetector, WarmStartKeepsClustersWhenThePointsJitter) {
  std::vector<Vec3> pts;
  for (int b = 0; b < 4; ++b) box_points(Vec3(6.0 * b, 0, 0), Vec3(0.5, 0.5, 0.5), 100, 10u + b, pts);
  KMeansDetector det;  // k = 400 / 50 = 8
  auto first = det.detect(input_for(pts));
  const KMeansResult before = det.last_clustering();
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 0.002);
  std::vector<Vec3> jittered = pts;
  for (auto& p : jittered) p += Vec3(g(rng), g(rng), g(rng));
  det.detect(input_for(jittered));
  const KMeansResult after = det.last_clustering();
  EXPECT_LE(after.iterations, 3);
  ASSERT_EQ(before.centres.size(), after.centres.size());
  for (size_t j = 0; j < before.centres.size(); ++j) EXPECT_LT((before.centres[j] - after.centres[j]).norm(), 0.05);
}

TEST(KMeansDetector, RefinedSnapshotEqualsLloydFromLastCentres) {
  // Same points (same ids), refined positions: the detector keeps the noise verdicts and its
  // warm start with carried bounds equals a plain Lloyd from last frame's centres with the same
  // cap on Lloyd steps per frame.
  const auto [pts, ids] = id_boxes(5, Vec3(3.0, 1.0, 0), Vec3(0.6, 0.6, 0.6), 300, 30u, 1000);
  KMeansDetector det;
  KMeansOptions capped;
  capped.max_iterations = KMeansDetectorConfig{}.warm_max_iterations;
  PerceptionInput in = input_for(pts);
  in.point_ids = ids;
  det.detect(in);
  const KMeansResult first = det.last_clustering();
  const std::vector<uint32_t> kept_first = det.last_kept();
  std::mt19937 rng(8);
  std::normal_distribution<double> g(0.0, 0.02);
  std::vector<Vec3> refined = pts;
  for (auto& p : refined) p += Vec3(g(rng), g(rng), g(rng));
  in.points_w = refined;
  det.detect(in);
  EXPECT_FALSE(det.last_was_cached());
  EXPECT_EQ(det.last_kept(), kept_first);
  std::vector<Vec3> kept_points;
  for (uint32_t i : kept_first) kept_points.push_back(refined[i]);
  const KMeansResult plain = kmeans_from(kept_points, first.centres, capped);
  EXPECT_EQ(det.last_clustering().assignment, plain.assignment);
  EXPECT_EQ(det.last_clustering().centres, plain.centres);
  EXPECT_EQ(det.last_clustering().iterations, plain.iterations);
  // Structure change (ids shuffled and 20 new points): bounds are carried by id.
  std::vector<Vec3> more = refined;
  std::vector<uint64_t> more_ids = ids;
  std::reverse(more.begin(), more.end());
  std::reverse(more_ids.begin(), more_ids.end());
  box_points(Vec3(0, 0, 3), Vec3(0.3, 0.3, 0.3), 20, 99, more);
  for (int i = 0; i < 20; ++i) more_ids.push_back(5000 + static_cast<uint64_t>(i));
  const KMeansResult before = det.last_clustering();
  in.points_w = more;
  in.point_ids = more_ids;
  det.detect(in);
  std::vector<Vec3> kept_more;
  for (uint32_t i : det.last_kept()) kept_more.push_back(more[i]);
  const KMeansResult plain2 = kmeans_from(kept_more, before.centres, capped);
  EXPECT_EQ(det.last_clustering().assignment, plain2.assignment);
  EXPECT_EQ(det.last_clustering().centres, plain2.centres);
}

// A warm start runs at most warm_max_iterations Lloyd steps per frame; the same snapshot again
// continues Lloyd where it stopped (not cached) until it converges, and ends where an uncapped
// Lloyd from the first frame's centres ends; after that the snapshot is reused as it is.
TEST(KMeansDetector, CappedWarmStartsConvergeOverFramesToLloyd) {
  const auto [pts, ids] = id_boxes(6, Vec3(2.0, 0.7, 0), Vec3(0.8, 0.8, 0.5), 250, 50u, 1);
  KMeansDetectorConfig cfg;
  cfg.warm_max_iterations = 1;
  KMeansDetector det(cfg);
  PerceptionInput in = input_for(pts);
  in.point_ids = ids;
  det.detect(in);
  const KMeansResult first = det.last_clustering();
  // Move one box: its clusters need several Lloyd steps to follow.
  std::vector<Vec3> moved = pts;
  for (size_t i = 0; i < 250; ++i) moved[i] += Vec3(0.9, 0.4, 0.0);
  in.points_w = moved;
  std::vector<Vec3> kept;
  det.detect(in);
  for (uint32_t i : det.last_kept()) kept.push_back(moved[i]);
  const KMeansResult lloyd = kmeans_from(kept, first.centres, {});
  ASSERT_GT(lloyd.iterations, 3) << "the scene must need several steps";
  EXPECT_EQ(det.last_clustering().iterations, 1);
  EXPECT_FALSE(det.last_clustering().converged);
  int frames = 1;
  while (!det.last_clustering().converged && frames < 200) {
    det.detect(in);
    EXPECT_FALSE(det.last_was_cached());
    ++frames;
  }
  EXPECT_EQ(frames, lloyd.iterations);  // one Lloyd step a frame
  EXPECT_EQ(det.last_clustering().centres, lloyd.centres);
  EXPECT_EQ(det.last_clustering().assignment, lloyd.assignment);
  det.detect(in);
  EXPECT_TRUE(det.last_was_cached());
}

// A clustering stopped by kmeans.max_iterations (not by the per-frame cap of a warm start) is
// final: an identical snapshot reuses it.
TEST(KMeansDetector, AClusteringStoppedByTheIterationCapIsReused) {
  const auto [pts, ids] = id_boxes(4, Vec3(2.0, 0.0, 0), Vec3(0.8, 0.8, 0.5), 200, 70u, 1);
  KMeansDetectorConfig cfg;
  cfg.warm_start = false;
  cfg.kmeans.max_iterations = 1;
  KMeansDetector det(cfg);
  PerceptionInput in = input_for(pts);
  in.point_ids = ids;
  det.detect(in);
  ASSERT_FALSE(det.last_clustering().converged);
  det.detect(in);
  EXPECT_TRUE(det.last_was_cached());
}

TEST(KMeansDetector, ValidateNamesTheField) {
  KMeansDetectorConfig c;
  c.k_max = 0;
  const Status s = c.validate();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("perception.kmeans.k_max"), std::string::npos) << s.error().message;
  EuclideanClusterDetectorConfig e;
  e.tolerance = -1;
  ASSERT_FALSE(e.validate().ok());
  EXPECT_NE(e.validate().error().message.find("perception.euclidean.tolerance"), std::string::npos);
}

}  // namespace
}  // namespace aeroptam::perception
