// The incremental noise filter against brute force: after any sequence of snapshots (points added,
// removed, reordered), a point is kept iff at least min_neighbours other points of the snapshot
// lie within r of it (positions unchanged here, so reference positions are the positions).
#include "aeroptam/perception/noise_filter.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "aeroptam/perception/detector.hpp"

namespace aeroptam::perception {
namespace {

// A clustered cloud with stray points: dense blobs (kept) and uniform noise (mostly dropped).
std::vector<Vec3> cloud(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  std::normal_distribution<double> g(0.0, 0.3);
  std::vector<Vec3> pts;
  for (size_t i = 0; i < n; ++i) {
    if (i % 5 == 0) {
      pts.emplace_back(u(rng), u(rng), u(rng));
    } else {
      const double c = static_cast<double>(i % 7) - 3.0;
      pts.emplace_back(c + g(rng), 0.5 * c + g(rng), g(rng));
    }
  }
  return pts;
}

std::vector<uint32_t> brute_kept(const std::vector<Vec3>& pts, double r, int min_neighbours) {
  std::vector<uint32_t> kept;
  for (size_t i = 0; i < pts.size(); ++i) {
    int c = 0;
    for (size_t j = 0; j < pts.size(); ++j)
      if (j != i && squared_distance(pts[i], pts[j]) <= r * r) ++c;
    if (c >= min_neighbours) kept.push_back(static_cast<uint32_t>(i));
  }
  return kept;
}

// A snapshot: points of `all` selected by id (id = index into all), in the given order.
struct Snapshot {
  std::vector<Vec3> points;
  std::vector<uint64_t> ids;
};

Snapshot take(const std::vector<Vec3>& all, const std::vector<uint64_t>& ids) {
  Snapshot s;
  s.ids = ids;
  for (uint64_t id : ids) s.points.push_back(all[id]);
  return s;
}

std::vector<uint64_t> range(uint64_t from, uint64_t to) {
  std::vector<uint64_t> v(to - from);
  std::iota(v.begin(), v.end(), from);
  return v;
}

TEST(NoiseFilter, FullPassMatchesBruteForce) {
  const auto pts = cloud(800, 1);
  NoiseFilterConfig cfg;
  cfg.radius = 0.35;
  NoiseFilter f(cfg);
  const auto& kept = f.update(pts, {});
  EXPECT_FALSE(f.last_was_incremental());
  const auto expected = brute_kept(pts, 0.35, cfg.min_neighbours);
  EXPECT_EQ(kept, expected);
  // The cloud has both: blobs kept, most stray points dropped.
  EXPECT_GT(expected.size(), 500u);
  EXPECT_LT(expected.size(), 780u);
}

TEST(NoiseFilter, AddedAndRemovedPointsGiveTheVerdictsOfAFullPass) {
  const auto all = cloud(1500, 2);
  NoiseFilterConfig cfg;
  cfg.radius = 0.3;
  cfg.rebuild_fraction = 10.0;  // never a full pass after the first: every step below is incremental
  NoiseFilter f(cfg);
  std::vector<uint64_t> ids = range(0, 1000);
  std::vector<uint64_t> returning;
  std::mt19937 rng(7);
  for (int step = 0; step < 12; ++step) {
    const Snapshot s = take(all, ids);
    const auto& kept = f.update(s.points, s.ids);
    EXPECT_EQ(f.last_was_incremental(), step > 0) << "step " << step;
    ASSERT_EQ(kept, brute_kept(s.points, cfg.radius, cfg.min_neighbours)) << "step " << step;
    // Next snapshot: remove some points (from anywhere), add new ones (a keyframe's worth, some
    // into the blobs, some stray), and bring back ids removed a step ago (their neighbourhoods
    // have changed since).
    std::shuffle(ids.begin(), ids.end(), rng);
    const size_t keep = ids.size() - 20 - static_cast<size_t>(step);
    std::vector<uint64_t> dropped(ids.begin() + static_cast<std::ptrdiff_t>(keep), ids.end());
    ids.resize(keep);
    for (uint64_t id = 1000 + 40 * static_cast<uint64_t>(step); id < 1040 + 40 * static_cast<uint64_t>(step); ++id)
      ids.push_back(id);
    ids.insert(ids.end(), returning.begin(), returning.end());
    returning.assign(dropped.begin(), dropped.begin() + 5);
    if (step % 3 == 2) std::sort(ids.begin(), ids.end());  // sorted and unsorted ids
  }
}

// Points keep being counted where they entered the filter (their reference position) until the
// next full pass, even when the snapshot moves them: bundle adjustment moves points by far less
// than r, and a full pass follows once enough changed.
TEST(NoiseFilter, AMovedPointIsCountedAtItsReferencePositionUntilTheNextFullPass) {
  std::vector<Vec3> pts;
  for (int i = 0; i < 5; ++i) pts.emplace_back(0.01 * i, 0.0, 0.0);  // a blob of 5 at the origin
  pts.emplace_back(3.0, 0.0, 0.0);                                    // a lone point
  std::vector<uint64_t> ids = range(0, 6);
  NoiseFilterConfig cfg;
  cfg.radius = 0.5;
  cfg.rebuild_fraction = 10.0;
  NoiseFilter f(cfg);
  EXPECT_EQ(f.update(pts, ids), (std::vector<uint32_t>{0, 1, 2, 3, 4}));
  // The lone point moves into the blob (same id) and a new point arrives next to its old place.
  pts[5] = Vec3(0.05, 0.0, 0.0);
  pts.emplace_back(3.1, 0.0, 0.0);
  ids.push_back(6);
  const auto& kept = f.update(pts, ids);
  EXPECT_TRUE(f.last_was_incremental());
  // Counted at its reference position (3, 0, 0): one neighbour (the new point), noise; the new
  // point is counted against that reference too. The blob does not count the moved point.
  EXPECT_EQ(kept, (std::vector<uint32_t>{0, 1, 2, 3, 4}));
  NoiseFilter fresh(cfg);
  EXPECT_EQ(fresh.update(pts, ids), (std::vector<uint32_t>{0, 1, 2, 3, 4, 5}));
}

// Recounts after removals must see the points added since the last full pass.
TEST(NoiseFilter, RecountsAfterRemovalsSeeThePointsAddedSinceTheFullPass) {
  std::vector<Vec3> all;
  for (int i = 0; i < 20; ++i) all.emplace_back(0.01 * i, 0.0, 0.0);  // ids 0-19: a saturating blob
  for (int i = 0; i < 3; ++i) all.emplace_back(0.01 * i, 0.05, 0.0);  // ids 20-22: added later
  NoiseFilterConfig cfg;
  cfg.radius = 0.5;
  cfg.rebuild_fraction = 10.0;
  NoiseFilter f(cfg);
  f.update(take(all, range(0, 20)).points, range(0, 20));
  auto s = take(all, range(0, 23));
  f.update(s.points, s.ids);
  ASSERT_TRUE(f.last_was_incremental());
  // Remove 18 of the blob: the 2 left have 1 blob neighbour + 3 added ones = 4 >= 3: kept.
  std::vector<uint64_t> ids{18, 19, 20, 21, 22};
  s = take(all, ids);
  const auto& kept = f.update(s.points, s.ids);
  EXPECT_TRUE(f.last_was_incremental());
  EXPECT_EQ(kept, brute_kept(s.points, cfg.radius, cfg.min_neighbours));
  EXPECT_EQ(kept.size(), 5u);
}

TEST(NoiseFilter, ResetForgetsEveryPoint) {
  const auto all = cloud(300, 8);
  NoiseFilterConfig cfg;
  cfg.radius = 0.3;
  NoiseFilter f(cfg);
  f.update(take(all, range(0, 200)).points, range(0, 200));
  f.reset();
  EXPECT_EQ(f.radius(), 0.0);
  const auto s = take(all, range(100, 300));  // overlapping ids, other points
  EXPECT_EQ(f.update(s.points, s.ids), brute_kept(s.points, cfg.radius, cfg.min_neighbours));
  EXPECT_FALSE(f.last_was_incremental());
}

// A dense blob saturates the full pass's counts (they become lower bounds); removing part of it
// takes the bounds below min_neighbours while the true counts stay above: the points must be
// counted again, not declared noise.
TEST(NoiseFilter, RemovalsFromADenseBlobKeepTheRestOfIt) {
  std::vector<Vec3> all;
  for (int i = 0; i < 20; ++i) all.emplace_back(0.01 * i, 0.0, 0.0);  // 20 points within 0.2
  for (int i = 0; i < 20; ++i) all.emplace_back(5.0 + 0.01 * i, 0.0, 0.0);  // a second blob
  NoiseFilterConfig cfg;
  cfg.radius = 0.5;
  cfg.rebuild_fraction = 10.0;
  NoiseFilter f(cfg);
  EXPECT_EQ(f.update(all, range(0, 40)).size(), 40u);
  // Remove 9 of the first blob: 11 points left, each with 10 neighbours.
  const auto s = take(all, range(9, 40));
  const auto& kept = f.update(s.points, s.ids);
  EXPECT_TRUE(f.last_was_incremental());
  EXPECT_EQ(kept.size(), 31u);
  EXPECT_EQ(kept, brute_kept(s.points, cfg.radius, cfg.min_neighbours));
  // Remove all but 3 of it: those are noise now.
  const auto t = take(all, range(17, 40));
  EXPECT_EQ(f.update(t.points, t.ids), brute_kept(t.points, cfg.radius, cfg.min_neighbours));
  EXPECT_EQ(f.update(t.points, t.ids).size(), 20u);
}

TEST(NoiseFilter, AFullPassComesBackWhenManyPointsChanged) {
  const auto all = cloud(2000, 3);
  NoiseFilterConfig cfg;  // automatic radius, rebuild after a quarter changed
  cfg.full_pass_chunk = 0;  // the whole pass in the update that finds it due
  NoiseFilter f(cfg);
  f.update(take(all, range(0, 1000)).points, range(0, 1000));
  const double r0 = f.radius();
  EXPECT_GT(r0, 0.0);
  // 200 new points: 20 % of the counted ones, incremental; the radius is the full pass's.
  auto s = take(all, range(0, 1200));
  f.update(s.points, s.ids);
  EXPECT_TRUE(f.last_was_incremental());
  EXPECT_EQ(f.radius(), r0);
  EXPECT_EQ(f.update(s.points, s.ids), brute_kept(s.points, r0, cfg.min_neighbours));
  // 100 more: 30 % since the full pass: a full pass, radius recomputed on this snapshot.
  s = take(all, range(0, 1300));
  const auto& kept = f.update(s.points, s.ids);
  EXPECT_FALSE(f.last_was_incremental());
  EXPECT_NE(f.radius(), r0);
  EXPECT_EQ(kept, brute_kept(s.points, f.radius(), cfg.min_neighbours));
}

// The staged full pass: the update that finds it due builds the next generation over its
// snapshot, the following ones count full_pass_chunk points each while points keep coming and
// going, and the update that counts the last chunk switches to it. Every update's verdicts are
// exact for the generation in use: the old radius until the switch, then the radius of the
// snapshot the pass was started on.
TEST(NoiseFilter, AStagedFullPassCountsAcrossUpdatesAndSwitchesWhenDone) {
  const auto all = cloud(3000, 9);
  NoiseFilterConfig cfg;  // automatic radius
  cfg.full_pass_chunk = 300;
  NoiseFilter f(cfg);
  std::vector<uint64_t> ids = range(0, 1000);
  f.update(take(all, ids).points, ids);
  const double r0 = f.radius();
  // 300 new points: 30 % > 25 %: the pass is started on this snapshot, verdicts still with r0.
  ids = range(0, 1300);
  auto s = take(all, ids);
  EXPECT_EQ(f.update(s.points, s.ids), brute_kept(s.points, r0, cfg.min_neighbours));
  EXPECT_TRUE(f.last_was_incremental());
  EXPECT_TRUE(f.full_pass_pending());
  EXPECT_EQ(f.radius(), r0);
  NoiseFilter fresh(cfg);
  fresh.update(s.points, s.ids);
  const double r1 = fresh.radius();  // the radius of the snapshot the pass started on
  ASSERT_NE(r1, r0);
  // 1300 points, 300 per update: 5 counting updates, with changes (some of the pass's points
  // removed before and after their chunk was counted, new points added) in each.
  std::mt19937 rng(4);
  uint64_t next_id = 1300;
  int updates = 0;
  while (f.full_pass_pending()) {
    ASSERT_LT(updates, 10);
    std::shuffle(ids.begin(), ids.end(), rng);
    ids.resize(ids.size() - 15);
    for (int i = 0; i < 20; ++i) ids.push_back(next_id++);
    s = take(all, ids);
    const auto& kept = f.update(s.points, s.ids);
    ++updates;
    EXPECT_TRUE(f.last_was_incremental());
    const double r = f.full_pass_pending() ? r0 : r1;
    EXPECT_EQ(f.radius(), r) << "update " << updates;
    ASSERT_EQ(kept, brute_kept(s.points, r, cfg.min_neighbours)) << "update " << updates;
  }
  EXPECT_EQ(updates, 5);
  // After the switch: incremental on the new generation.
  ids.resize(ids.size() - 10);
  s = take(all, ids);
  EXPECT_EQ(f.update(s.points, s.ids), brute_kept(s.points, r1, cfg.min_neighbours));
  EXPECT_TRUE(f.last_was_incremental());
}

// Groups of 4 points (3 neighbours each: kept) far apart: taking one point out of a group makes
// the other three noise, putting one next to a group of 3 makes it kept again. Such changes made
// while the staged pass counts, to groups whose chunk was counted already and to groups whose
// chunk comes later, must all show in the verdicts after the switch.
TEST(NoiseFilter, AStagedFullPassSeesTheChangesMadeWhileItCounts) {
  std::vector<Vec3> all;
  auto group = [&](double x, int n) {
    for (int i = 0; i < n; ++i) all.emplace_back(x, 0.02 * i, 0.0);
  };
  for (int g = 0; g < 300; ++g) group(5.0 * g, 4);          // ids 0..1199
  for (int g = 0; g < 100; ++g) group(5.0 * g + 2.5, 3);    // ids 1200..1499: groups of 3 (noise)
  const size_t n_spare = all.size();
  for (int g = 0; g < 100; ++g) all.emplace_back(5.0 * g + 2.5, 0.1, 0.0);  // the 4th of each group of 3
  NoiseFilterConfig cfg;
  cfg.radius = 0.3;
  cfg.rebuild_fraction = 0.2;
  cfg.full_pass_chunk = 200;
  NoiseFilter f(cfg);
  std::vector<uint64_t> ids = range(0, 1200);
  f.update(take(all, ids).points, ids);
  ids = range(0, 1500);  // 25 % new (> 20 %): the pass starts on this snapshot
  auto s = take(all, ids);
  f.update(s.points, s.ids);
  ASSERT_TRUE(f.full_pass_pending());
  int updates = 0;
  while (f.full_pass_pending()) {
    ASSERT_LT(updates, 20);
    // Take the first point out of two groups of 4: one early (counted chunk) and one late.
    const auto early = static_cast<uint64_t>(4 * (2 * updates));
    const auto late = static_cast<uint64_t>(4 * (299 - 2 * updates));
    std::erase_if(ids, [&](uint64_t id) { return id == early || id == late; });
    // Complete two groups of 3.
    ids.push_back(n_spare + static_cast<uint64_t>(2 * updates));
    ids.push_back(n_spare + static_cast<uint64_t>(99 - 2 * updates));
    s = take(all, ids);
    const auto& kept = f.update(s.points, s.ids);
    ++updates;
    ASSERT_EQ(kept, brute_kept(s.points, cfg.radius, cfg.min_neighbours)) << "update " << updates;
  }
  EXPECT_EQ(updates, 8);  // 1500 points, 200 per update
  // The changes removed 2 x 8 groups' kept points and added 2 x 8 kept groups.
  EXPECT_EQ(f.kept().size(), 1200u - 16u * 4u + 16u * 4u);
}

// Steady churn while the pass is staged: the changes since the last full pass keep growing past
// twice rebuild_fraction before the staging ends; the staged pass still completes (it is not
// thrown away for a pass in one update). A dense blob counted early (saturated counts, lower
// bounds) loses most of its points after its chunk was counted: its last points must be counted
// again exactly.
TEST(NoiseFilter, AStagedFullPassSurvivesSteadyChurnAndRecountsSaturatedPoints) {
  std::vector<Vec3> all;
  for (int i = 0; i < 20; ++i) all.emplace_back(100.0 + 0.01 * i, 0.0, 0.0);  // ids 0-19: a dense blob
  const auto rest = cloud(3000, 12);
  all.insert(all.end(), rest.begin(), rest.end());
  NoiseFilterConfig cfg;
  cfg.radius = 0.3;
  cfg.full_pass_chunk = 250;
  NoiseFilter f(cfg);
  std::vector<uint64_t> ids = range(0, 1000);
  f.update(take(all, ids).points, ids);
  uint64_t next_id = 1000;
  auto churn = [&](size_t n_remove, size_t n_add) {
    // Remove the oldest non-blob points, add new ones.
    std::vector<uint64_t> kept_ids;
    size_t removed = 0;
    for (uint64_t id : ids) {
      if (id >= 20 && removed < n_remove) {
        ++removed;
        continue;
      }
      kept_ids.push_back(id);
    }
    ids = kept_ids;
    for (size_t i = 0; i < n_add; ++i) ids.push_back(next_id++);
  };
  // 2 x 140 = 280 > 250 changes: the pass starts.
  churn(140, 140);
  auto s = take(all, ids);
  f.update(s.points, s.ids);
  ASSERT_TRUE(f.full_pass_pending());
  int updates = 0;
  while (f.full_pass_pending()) {
    ASSERT_LT(updates, 10);
    churn(70, 70);  // 140 changes an update: 280 + 4 x 140 = 840 > 2 x 250 before the switch
    if (updates == 1) {
      // The blob was in the first chunk (its ids come first): keep 5 of its 20 points.
      std::erase_if(ids, [](uint64_t id) { return id < 15; });
    }
    s = take(all, ids);
    const auto& kept = f.update(s.points, s.ids);
    ++updates;
    EXPECT_TRUE(f.last_was_incremental()) << "update " << updates;
    ASSERT_EQ(kept, brute_kept(s.points, cfg.radius, cfg.min_neighbours)) << "update " << updates;
  }
  EXPECT_EQ(updates, 4);  // 1000 points of the pass, 250 counted an update
  // The blob's last 5 points (4 neighbours each) are kept.
  size_t blob_kept = 0;
  for (uint32_t i : f.kept()) blob_kept += s.ids[i] < 20;
  EXPECT_EQ(blob_kept, 5u);
}

// Whatever interrupts a staged pass (a snapshot without ids, a repeated id, reset) ends it with a
// pass in one update.
TEST(NoiseFilter, AStagedFullPassEndsWhenTheSnapshotCannotBeFollowed) {
  const auto all = cloud(2000, 13);
  NoiseFilterConfig cfg;
  cfg.radius = 0.3;
  cfg.full_pass_chunk = 100;
  auto started = [&](NoiseFilter& f) {
    f.update(take(all, range(0, 1000)).points, range(0, 1000));
    const auto s = take(all, range(0, 1300));
    f.update(s.points, s.ids);
    return f.full_pass_pending();
  };
  {
    NoiseFilter f(cfg);
    ASSERT_TRUE(started(f));
    const auto s = take(all, range(0, 1310));
    EXPECT_EQ(f.update(s.points, {}), brute_kept(s.points, cfg.radius, cfg.min_neighbours));
    EXPECT_FALSE(f.last_was_incremental());
    EXPECT_FALSE(f.full_pass_pending());
  }
  {
    NoiseFilter f(cfg);
    ASSERT_TRUE(started(f));
    std::vector<uint64_t> ids = range(0, 1310);
    ids.push_back(5);
    const auto s = take(all, ids);
    EXPECT_EQ(f.update(s.points, s.ids), brute_kept(s.points, cfg.radius, cfg.min_neighbours));
    EXPECT_FALSE(f.last_was_incremental());
    EXPECT_FALSE(f.full_pass_pending());
  }
  {
    NoiseFilter f(cfg);
    ASSERT_TRUE(started(f));
    f.reset();
    EXPECT_FALSE(f.full_pass_pending());
    const auto s = take(all, range(500, 1500));
    EXPECT_EQ(f.update(s.points, s.ids), brute_kept(s.points, cfg.radius, cfg.min_neighbours));
    EXPECT_FALSE(f.last_was_incremental());
  }
}

// A snapshot that alone adds and removes more than twice rebuild_fraction of the points (a new
// map) is counted from scratch at once.
TEST(NoiseFilter, AMuchChangedSnapshotIsCountedAtOnce) {
  const auto all = cloud(2000, 5);
  NoiseFilterConfig cfg;
  NoiseFilter f(cfg);
  f.update(take(all, range(0, 1000)).points, range(0, 1000));
  const auto s = take(all, range(600, 1700));  // 600 removed, 700 new: 130 %
  const auto& kept = f.update(s.points, s.ids);
  EXPECT_FALSE(f.last_was_incremental());
  EXPECT_FALSE(f.full_pass_pending());
  EXPECT_EQ(kept, brute_kept(s.points, f.radius(), cfg.min_neighbours));
}

TEST(NoiseFilter, SnapshotsWithoutIdsOrWithRepeatedIdsAreCountedFromScratch) {
  const auto all = cloud(600, 4);
  NoiseFilterConfig cfg;
  cfg.radius = 0.3;
  NoiseFilter f(cfg);
  auto s = take(all, range(0, 500));
  f.update(s.points, s.ids);
  s = take(all, range(0, 510));
  f.update(s.points, {});
  EXPECT_FALSE(f.last_was_incremental());
  f.update(s.points, s.ids);
  std::vector<uint64_t> ids = range(0, 520);
  ids.push_back(3);  // id 3 twice
  s = take(all, ids);
  const auto& kept = f.update(s.points, s.ids);
  EXPECT_FALSE(f.last_was_incremental());
  EXPECT_EQ(kept, brute_kept(s.points, cfg.radius, cfg.min_neighbours));
  // Fewer ids than points: counted from scratch, and so is the next snapshot.
  s = take(all, range(0, 530));
  const std::vector<uint64_t> short_ids = range(0, 100);
  EXPECT_EQ(f.update(s.points, short_ids), brute_kept(s.points, cfg.radius, cfg.min_neighbours));
  EXPECT_FALSE(f.last_was_incremental());
  s = take(all, range(0, 540));
  EXPECT_EQ(f.update(s.points, s.ids), brute_kept(s.points, cfg.radius, cfg.min_neighbours));
  EXPECT_FALSE(f.last_was_incremental());
  // rebuild_fraction 0: never incremental.
  cfg.rebuild_fraction = 0.0;
  NoiseFilter g(cfg);
  g.update(take(all, range(0, 500)).points, range(0, 500));
  g.update(take(all, range(0, 501)).points, range(0, 501));
  EXPECT_FALSE(g.last_was_incremental());
}

TEST(NoiseFilter, DisabledKeepsEveryPoint) {
  NoiseFilterConfig cfg;
  cfg.enabled = false;
  NoiseFilter f(cfg);
  const auto pts = cloud(50, 5);
  EXPECT_EQ(f.update(pts, {}).size(), pts.size());
}

TEST(NoiseFilter, ValidationNamesTheField) {
  NoiseFilterConfig cfg;
  cfg.rebuild_fraction = -1.0;
  const Status s = cfg.validate();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("perception.kmeans.noise.rebuild_fraction"), std::string::npos) << s.error().message;
}

// The detector gives the same obstacles whether its noise filter updates incrementally or counts
// every snapshot from scratch (fixed radius, positions unchanged: the verdicts are equal).
TEST(NoiseFilter, DetectorObstaclesDoNotDependOnIncrementalUpdates) {
  const auto all = cloud(3000, 6);
  KMeansDetectorConfig inc;
  inc.noise.radius = 0.3;
  inc.noise.rebuild_fraction = 10.0;
  KMeansDetectorConfig full = inc;
  full.noise.rebuild_fraction = 0.0;
  KMeansDetector a(inc), b(full);
  for (uint64_t n = 1000; n <= 3000; n += 100) {
    const auto ids = range(n / 4, n);  // old points go, new ones come
    const Snapshot s = take(all, ids);
    PerceptionInput in;
    in.points_w = s.points;
    in.point_ids = s.ids;
    const auto oa = a.detect(in);
    const auto ob = b.detect(in);
    ASSERT_EQ(a.last_kept(), b.last_kept()) << n;
    ASSERT_EQ(oa.size(), ob.size()) << n;
    for (size_t i = 0; i < oa.size(); ++i) {
      EXPECT_EQ(oa[i].members, ob[i].members) << n;
      EXPECT_EQ(oa[i].centre_w, ob[i].centre_w) << n;
    }
  }
}

}  // namespace
}  // namespace aeroptam::perception
