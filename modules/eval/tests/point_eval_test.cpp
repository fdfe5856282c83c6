#include <cmath>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>

#include "aeroptam/eval/point_eval.hpp"
#include "aeroptam/io/sinks.hpp"
#include "aeroptam/testing/data.hpp"

namespace aeroptam::eval {
namespace {

constexpr double kPi = 3.14159265358979323846;

// ------------------------------------------------------------------------------- geometry
TEST(PointEvalGeometry, BoxDistanceOutsideInsideAndTurned) {
  const SceneBox b{Vec3::Zero(), Vec3(2, 2, 2), 0.0};
  EXPECT_NEAR(distance_to_surface(b, Vec3(3, 0, 0)), 2.0, 1e-12);
  EXPECT_NEAR(distance_to_surface(b, Vec3(2, 2, 0)), std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(distance_to_surface(b, Vec3(0.5, 0, 0)), 0.5, 1e-12);  // inside: to the nearest face
  EXPECT_NEAR(distance_to_surface(b, Vec3(1, 0.3, -0.2)), 0.0, 1e-12);
  // 4 x 2 x 2 box turned by 90 degrees about z: its long side now runs along world y.
  const SceneBox t{Vec3(1, 1, 0), Vec3(4, 2, 2), kPi / 2};
  EXPECT_NEAR(distance_to_surface(t, Vec3(1, 4, 0)), 1.0, 1e-12);
  EXPECT_NEAR(distance_to_surface(t, Vec3(3, 1, 0)), 1.0, 1e-12);
  const Vec3 q = closest_surface_point(t, Vec3(1, 4, 0));
  EXPECT_NEAR((q - Vec3(1, 3, 0)).norm(), 0.0, 1e-12);
  const Vec3 inside = closest_surface_point(b, Vec3(0.2, 0.9, 0.1));
  EXPECT_NEAR((inside - Vec3(0.2, 1.0, 0.1)).norm(), 0.0, 1e-12);
}

TEST(PointEvalGeometry, CylinderDistance) {
  const SceneCylinder c{Vec3(0, 0, 0), 1.0, 2.0};
  EXPECT_NEAR(distance_to_surface(c, Vec3(3, 0, 1)), 2.0, 1e-12);    // beside
  EXPECT_NEAR(distance_to_surface(c, Vec3(0, 0, 3)), 1.0, 1e-12);    // above the top cap
  EXPECT_NEAR(distance_to_surface(c, Vec3(2, 0, 3)), std::sqrt(2.0), 1e-12);  // beyond the rim
  EXPECT_NEAR(distance_to_surface(c, Vec3(0.5, 0, 1)), 0.5, 1e-12);  // inside, nearest the side
  EXPECT_NEAR(distance_to_surface(c, Vec3(0, 0, 0.2)), 0.2, 1e-12);  // inside, nearest the bottom
  EXPECT_NEAR((closest_surface_point(c, Vec3(0, 3, 1)) - Vec3(0, 1, 1)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((closest_surface_point(c, Vec3(0.1, 0, 1.9)) - Vec3(0.1, 0, 2)).norm(), 0.0, 1e-12);
}

TEST(PointEvalGeometry, SceneDistanceObstaclesOnlyAndInflatedBounds) {
  SceneObject floor;
  floor.id = 0;
  floor.obstacle = false;
  floor.parts = {SceneBox{Vec3(0, 0, -0.05), Vec3(10, 10, 0.1), 0.0}};
  SceneObject wall;
  wall.id = 1;
  wall.parts = {SceneBox{Vec3(3, 0, 1), Vec3(0.2, 4, 2), 0.0}};
  wall.bounds_min = Vec3(2.9, -2, 0);
  wall.bounds_max = Vec3(3.1, 2, 2);
  const std::vector<SceneObject> scene = {floor, wall};
  const Vec3 p(1.0, 0.0, 0.3);
  EXPECT_NEAR(distance_to_scene(scene, p, false), 0.3, 1e-12);  // the floor is nearer
  EXPECT_NEAR(distance_to_scene(scene, p, true), 1.9, 1e-12);   // the wall
  EXPECT_TRUE(inside_inflated_bounds(wall, Vec3(2.7, 0, 1), 0.25));
  EXPECT_FALSE(inside_inflated_bounds(wall, Vec3(2.6, 0, 1), 0.25));
  EXPECT_FALSE(inside_inflated_bounds(wall, Vec3::Constant(std::numeric_limits<double>::quiet_NaN()), 0.25));
}

TEST(PointEvalGeometry, ErrorStatsAndClouds) {
  const auto s = point_error_stats({0.0, 0.1, 0.2, 0.3, std::numeric_limits<double>::infinity()}, 0.15);
  EXPECT_EQ(s.stats.count, 4u);  // non-finite errors are left out
  EXPECT_NEAR(s.stats.median, 0.15, 1e-12);
  EXPECT_NEAR(s.stats.mean, 0.15, 1e-12);
  EXPECT_NEAR(s.fraction_within, 0.5, 1e-12);
  EXPECT_NEAR(s.p90, 0.27, 1e-12);
  const std::vector<Vec3> cloud = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(3, 0, 0)};
  EXPECT_NEAR(distance_to_cloud(cloud, Vec3(1, 2, 0)), 2.0, 1e-12);
  EXPECT_NEAR(median_spacing(cloud), 1.0, 1e-12);  // spacings 1, 1, 2
  EXPECT_TRUE(std::isinf(distance_to_cloud({}, Vec3::Zero())));
}

// ------------------------------------------------------------------------------- poses
/// Camera looking along world +x (z_c = x_w, x_c = -y_w, y_c = -z_w) at c.
SE3 looking_along_x(const Vec3& c) {
  Mat3 R;
  R.col(0) = Vec3(0, -1, 0);
  R.col(1) = Vec3(0, 0, -1);
  R.col(2) = Vec3(1, 0, 0);
  return SE3(SO3(Eigen::Quaterniond(R)), c);
}

TEST(PointEvalPoses, PoseAtInterpolatesWithinMaxDt) {
  const SE3 a = looking_along_x(Vec3(0, 0, 0));
  const SE3 b(SO3(Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Vec3::UnitZ()))) * a.so3(), Vec3(1, 0, 0));
  const std::vector<io::StampedPose> gt = {{0.0, a}, {0.01, b}};
  const auto mid = pose_at(gt, 0.005, 0.02);
  ASSERT_TRUE(mid);
  EXPECT_NEAR((mid->translation() - Vec3(0.5, 0, 0)).norm(), 0.0, 1e-12);
  const double angle = Eigen::AngleAxisd(a.so3().quaternion().conjugate() * mid->so3().quaternion()).angle();
  EXPECT_NEAR(angle, 0.1, 1e-9);
  EXPECT_NEAR((pose_at(gt, 0.01, 0.02)->translation() - Vec3(1, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_TRUE(pose_at(gt, 0.025, 0.02));   // nearest within max_dt
  EXPECT_FALSE(pose_at(gt, 0.05, 0.02));   // too far from any pose
  EXPECT_FALSE(pose_at({}, 0.0, 0.02));
}

TEST(PointEvalPoses, LeePointScaledByTheTrueBaseline) {
  const SE3 T = looking_along_x(Vec3(1, 2, 1));
  // 2 baseline units straight ahead with a 0.25 m baseline: 0.5 m ahead of the camera along +x.
  EXPECT_NEAR((lee_point_to_world(Vec3(0, 0, 2), T, 0.25) - Vec3(1.5, 2, 1)).norm(), 0.0, 1e-12);
  // 1 unit to the camera's right (x_c) is world -y.
  EXPECT_NEAR((lee_point_to_world(Vec3(1, 0, 0), T, 0.5) - Vec3(1, 1.5, 1)).norm(), 0.0, 1e-12);
}

TEST(PointEvalPoses, LocalAlignmentRecoversTheSimilarityAndSkipsHover) {
  // Ground truth along x with a wobble; the estimate is it under a similarity (scale 0.5).
  std::vector<io::StampedPose> gt, est;
  const Sim3 S_est_gt(0.5, SO3(Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()))), Vec3(3, 1, -2));
  for (int k = 0; k < 40; ++k) {
    const double t = 0.1 * k;
    const int m = std::min(k, 20);  // hovers from 2 s on
    const SE3 T = looking_along_x(Vec3(0.1 * m, 0.05 * std::sin(0.7 * m), 1.0));
    gt.push_back({t, T});
    est.push_back({t, S_est_gt.transform_pose(T)});
  }
  const Vec3 p_w(2.0, 0.3, 1.2);
  const auto S = local_alignment(est, gt, 1.0, est[10].T_w_c, 0.5, 0.02, 0.02);
  ASSERT_TRUE(S);
  EXPECT_NEAR(S->scale(), 2.0, 1e-9);
  EXPECT_NEAR((*S * (S_est_gt * p_w) - p_w).norm(), 0.0, 1e-9);
  EXPECT_FALSE(local_alignment(est, gt, 3.5, est[35].T_w_c, 0.5, 0.02, 0.02));  // hovering: no chord
  // Two poses 1 s apart (keyframes) with the window +-0.5 s around the first: both window ends
  // are nearest the first pose, the chord is taken to its neighbour.
  const std::vector<io::StampedPose> sparse = {est[0], est[10]};
  const auto Ss = local_alignment(sparse, gt, 0.0, est[0].T_w_c, 0.5, 0.02, 0.02);
  ASSERT_TRUE(Ss);
  EXPECT_NEAR(Ss->scale(), 2.0, 1e-9);
  EXPECT_FALSE(local_alignment({est[0]}, gt, 0.0, est[0].T_w_c, 0.5, 0.02, 0.02));
}

Camera test_camera() {
  auto c = Camera::create(640, 360, PinholeParams{320, 320, 319.5, 179.5});
  EXPECT_TRUE(c);
  return *c;
}

TEST(PointEvalObstacles, RelevantAreNearAndInViewFoundByInflatedBounds) {
  auto box = [](int id, const Vec3& c, const Vec3& s) {
    SceneObject o;
    o.id = id;
    o.name = fmt::format("box{}", id);
    o.parts = {SceneBox{c, s, 0.0}};
    o.bounds_min = c - 0.5 * s;
    o.bounds_max = c + 0.5 * s;
    return o;
  };
  const std::vector<SceneObject> scene = {box(0, Vec3(1.5, 0, 1), Vec3(0.2, 0.4, 0.4)),   // ahead, near
                                          box(1, Vec3(-1.5, 0, 1), Vec3(0.2, 0.4, 0.4)),  // behind
                                          box(2, Vec3(6.0, 0, 1), Vec3(0.2, 0.4, 0.4)),   // ahead, far
                                          box(3, Vec3(0.0, 1.2, 1), Vec3(0.2, 0.2, 0.2))};  // beside, near
  const std::vector<io::StampedPose> gt = {{0.0, looking_along_x(Vec3(0, 0, 1))}, {0.1, looking_along_x(Vec3(0.1, 0, 1))}};
  const auto rel = relevant_obstacles(scene, gt, test_camera(), 2.0);
  EXPECT_EQ(rel, std::vector<int>({0}));
  // A centre 0.2 m in front of box 0's face (x = 1.4) is found with a 0.25 m margin, not with 0.1.
  EXPECT_EQ(found_obstacles(scene, rel, {Vec3(1.2, 0, 1)}, 0.25), std::vector<int>({0}));
  EXPECT_TRUE(found_obstacles(scene, rel, {Vec3(1.2, 0, 1)}, 0.1).empty());
  // A centre inside box 2 does not count: box 2 is not relevant.
  EXPECT_TRUE(found_obstacles(scene, rel, {Vec3(6.0, 0, 1)}, 0.25).empty());
}

TEST(PointEvalWarnings, OracleRuleWarnsBelowThreeSecondsAndMergesConsecutivePairs) {
  // 1 m/s; obstacle at 5, 2.5, 2.0, 4 m at the pairs' second frames: pairs 2 and 3 warn.
  const std::vector<LeeWarningPair> pairs = {
      {0.0, 0.2, 1.0, 5.0}, {0.2, 0.4, 1.0, 2.5}, {0.4, 0.6, 1.0, 2.0}, {0.6, 0.8, 1.0, 4.0}, {0.8, 1.0, 0.0, 0.5}};
  const auto w = lee_oracle_warnings(pairs, 3.0);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NEAR(w[0].t_start, 0.4, 1e-12);
  EXPECT_NEAR(w[0].t_end, 0.8, 1e-12);  // held until the next pair's decision
  // Hovering (speed 0): no warning even at 0.5 m, as the rule's threshold is 0.
  const auto last = lee_oracle_warnings({pairs.back()}, 3.0);
  EXPECT_TRUE(last.empty());
  // A warned last pair is held for one pair period.
  const auto tail = lee_oracle_warnings({{0.0, 0.2, 1.0, 1.0}}, 3.0);
  ASSERT_EQ(tail.size(), 1u);
  EXPECT_NEAR(tail[0].t_end, 0.4, 1e-12);
}

// ------------------------------------------------------------------------------- files
// A synthetic simulated sequence: a wall with its face at x = 2.9, a floor, a pillar off to the
// side, a box far away; the camera flies along +x at 1 m/s (10 Hz) with a small wobble in y and z
// (so the trajectory's Sim(3) alignment is well posed), stops at x = 1.5 and hovers.
struct SyntheticSequence {
  std::filesystem::path dir;
  std::vector<io::StampedPose> gt;
};

Vec3 camera_centre(int k) {
  const int m = std::min(k, 15);  // hovers from frame 15 on
  return Vec3(0.1 * m, 0.05 * std::sin(0.7 * m), 1.0 + 0.03 * std::cos(1.3 * m));
}

SyntheticSequence write_sequence(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  std::ofstream y(dir / "obstacles.yaml");
  y << "# synthetic\nscene: \"test\"\nobjects:\n"
       "  - id: 0\n    name: \"floor\"\n    type: \"floor\"\n    obstacle: false\n"
       "    bounds: {min: [-5.000000, -5.000000, -0.100000], max: [15.000000, 5.000000, 0.000000]}\n"
       "    parts:\n      - box: {centre: [5.000000, 0.000000, -0.050000], size: [20.000000, 10.000000, 0.100000], yaw: 0.000000}\n"
       "  - id: 1\n    name: \"wall\"\n    type: \"wall\"\n    obstacle: true\n"
       "    bounds: {min: [2.900000, -2.000000, 0.000000], max: [3.100000, 2.000000, 2.000000]}\n"
       "    parts:\n      - box: {centre: [3.000000, 0.000000, 1.000000], size: [0.200000, 4.000000, 2.000000], yaw: 0.000000}\n"
       "  - id: 2\n    name: \"pillar\"\n    type: \"pillar\"\n    obstacle: true\n"
       "    bounds: {min: [0.800000, 1.800000, 0.000000], max: [1.200000, 2.200000, 2.000000]}\n"
       "    parts:\n      - cylinder: {base: [1.000000, 2.000000, 0.000000], radius: 0.200000, height: 2.000000}\n"
       "  - id: 3\n    name: \"far box\"\n    type: \"box\"\n    obstacle: true\n"
       "    bounds: {min: [9.500000, 4.500000, 0.000000], max: [10.500000, 5.500000, 1.000000]}\n"
       "    parts:\n      - box: {centre: [10.000000, 5.000000, 0.500000], size: [1.000000, 1.000000, 1.000000], yaw: 0.000000}\n";
  y.close();
  std::ofstream c(dir / "calib.yaml");
  c << "camera_model: pinhole\nwidth: 640\nheight: 360\nfx: 320\nfy: 320\ncx: 319.5\ncy: 179.5\n"
       "distortion_model: none\ndistortion_coeffs: []\nrate_hz: 10\n";
  c.close();
  SyntheticSequence s;
  s.dir = dir;
  std::ofstream g(dir / "groundtruth.txt");
  std::ofstream t(dir / "truth.csv");
  t << "frame,t,nearest_id,nearest_name,distance,horizontal_speed,speed,closing_speed,ttc,ttc_id,blackout\n";
  for (int k = 0; k < 20; ++k) {
    const double tk = 0.1 * k;
    const SE3 T = looking_along_x(camera_centre(k));
    s.gt.push_back({tk, T});
    const auto& q = T.so3().quaternion();
    g << fmt::format("{:.6f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f}\n", tk, T.translation().x(),
                     T.translation().y(), T.translation().z(), q.x(), q.y(), q.z(), q.w());
    const double d = 2.9 - T.translation().x();
    const bool moving = k < 15;
    t << fmt::format("{},{:.6f},1,wall,{:.6f},{},{},{},{},1,0\n", k, tk, d, moving ? 1.0 : 0.0, moving ? 1.0 : 0.0,
                     moving ? 1.0 : 0.0, moving ? fmt::format("{:.6f}", d) : std::string("inf"));
  }
  return s;
}

std::string vec_json(const Vec3& v) { return fmt::format("[{:.12f},{:.12f},{:.12f}]", v.x(), v.y(), v.z()); }

// `aeroptam lee` output for pairs (0,2), (2,4), ..., (16,18): per pair two obstacles, one whose
// nearest point is exactly on the wall's face and whose centre lies on the wall, one whose
// nearest point is 0.1 m in front of the face and whose centre floats in the room (on no
// obstacle). Points are written in view 0's camera frame in units of the true baseline, as
// `aeroptam lee` would with a perfect triangulation. The last pair (16,18) has no baseline.
void write_lee_run(const std::filesystem::path& dir, const SyntheticSequence& seq) {
  std::filesystem::create_directories(dir);
  std::ofstream csv(dir / "lee_pairs.csv");
  csv << "frame0,frame1,t0,t1,geometry_ok,mops_putative,mops_triangulated,sift_putative,sift_triangulated,points,"
         "outlines,obstacles,ms_mops_detect,ms_mops_describe,ms_contours,ms_sift,ms_matching_mops,ms_matching_sift,"
         "ms_homography,ms_triangulation,ms_outlines,ms_classification,ms_total,failure\n";
  std::ofstream jl(dir / "obstacles.jsonl");
  for (int f0 = 0; f0 + 2 < 20; f0 += 2) {
    const int f1 = f0 + 2;
    const SE3& T0 = seq.gt[static_cast<size_t>(f0)].T_w_c;
    const double b = (seq.gt[static_cast<size_t>(f1)].T_w_c.translation() - T0.translation()).norm();
    const double scale = b > 0 ? 1.0 / b : 1.0;
    const Vec3 C0 = T0.translation();
    auto to_c0 = [&](const Vec3& p_w) -> Vec3 { return scale * (T0.inverse() * p_w); };
    const Vec3 n1(2.9, C0.y(), C0.z()), c1(2.9, 0.3, 1.2);
    const Vec3 n2(2.8, C0.y() - 0.5, C0.z()), c2(1.5, -1.5, 1.0);
    const bool ok = f0 != 4;  // pair (4,6) gave no geometry
    csv << fmt::format("{},{},{:.6f},{:.6f},{},40,10,100,60,70,2,{},10,1,0,100,5,20,3,1,0.5,0.1,150,{}\n", f0, f1,
                       0.1 * f0, 0.1 * f1, ok ? 1 : 0, ok ? 2 : 0, ok ? "" : "\"too few matches, got 3\"");
    std::string obs;
    if (ok)
      obs = fmt::format(R"([{{"id":-1,"points":5,"centre_w_mu":{},"nearest_w_mu":{},"distance_centre_mu":{}}},)"
                        R"({{"id":-1,"points":4,"centre_w_mu":{},"nearest_w_mu":{},"distance_centre_mu":{}}}])",
                        vec_json(to_c0(c1)), vec_json(to_c0(n1)), to_c0(c1).norm(), vec_json(to_c0(c2)),
                        vec_json(to_c0(n2)), to_c0(c2).norm());
    else
      obs = "[]";
    jl << fmt::format(R"({{"t":{:.6f},"frame":{},"detector":"lee","map_points":0,"obstacles":{}}})", 0.1 * f1, f1, obs)
       << "\n";
  }
}

TEST(PointEvalFiles, ReadsSceneObjectsInTheSimulatorsFormat) {
  const auto tmp = testing::temp_dir();
  const auto seq = write_sequence(tmp / "seq");
  auto objs = load_scene_objects(seq.dir / "obstacles.yaml");
  ASSERT_TRUE(objs) << objs.error().message;
  ASSERT_EQ(objs->size(), 4u);
  EXPECT_EQ((*objs)[0].name, "floor");
  EXPECT_FALSE((*objs)[0].obstacle);
  EXPECT_TRUE((*objs)[2].obstacle);
  ASSERT_TRUE(std::holds_alternative<SceneCylinder>((*objs)[2].parts[0]));
  EXPECT_NEAR(std::get<SceneCylinder>((*objs)[2].parts[0]).radius, 0.2, 1e-12);
  EXPECT_NEAR((*objs)[1].bounds_min.x(), 2.9, 1e-12);
  // A bad file is one line naming the file and field.
  std::ofstream bad(seq.dir / "bad.yaml");
  bad << "objects:\n  - id: 0\n    name: x\n    bounds: {min: [0, 0], max: [1, 1, 1]}\n    parts: []\n";
  bad.close();
  auto e = load_scene_objects(seq.dir / "bad.yaml");
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("objects[0].bounds.min"), std::string::npos) << e.error().message;
}

TEST(PointEvalFiles, LeePairsCsvWithQuotedFailure) {
  const auto tmp = testing::temp_dir();
  const auto seq = write_sequence(tmp / "seq");
  const auto lee = tmp / "lee";
  write_lee_run(lee, seq);
  auto rows = load_lee_pairs(lee / "lee_pairs.csv");
  ASSERT_TRUE(rows) << rows.error().message;
  ASSERT_EQ(rows->size(), 9u);
  EXPECT_FALSE((*rows)[2].geometry_ok);
  EXPECT_EQ((*rows)[2].failure, "too few matches, got 3");
  EXPECT_EQ((*rows)[0].stage_ms.back().first, "total");
  EXPECT_DOUBLE_EQ((*rows)[0].stage_ms.back().second, 150.0);
}

TEST(PointEvalRun, LeeWithTrueBaselineScaleGivesTheKnownErrors) {
  const auto tmp = testing::temp_dir();
  const auto seq = write_sequence(tmp / "seq");
  const auto lee = tmp / "lee";
  write_lee_run(lee, seq);
  PointEvalOptions opt;
  opt.within_m = 0.05;
  auto r = evaluate_points(lee, seq.dir, opt);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->method, EvaluatedMethod::kLee);
  EXPECT_EQ(r->detector, "lee");
  EXPECT_EQ(r->units, 9);
  EXPECT_EQ(r->units_with_result, 8);
  EXPECT_NEAR(r->inlier_ratio, 70.0 / 140.0, 1e-12);
  EXPECT_NEAR(r->mops_inlier_ratio, 0.25, 1e-12);
  EXPECT_NEAR(r->sift_inlier_ratio, 0.6, 1e-12);
  ASSERT_FALSE(r->times.empty());
  EXPECT_EQ(r->times.back().name, "total");
  EXPECT_DOUBLE_EQ(r->times.back().median, 150.0);
  // Pair (16,18) hovers: skipped. Pair (4,6) has no obstacles. 7 pairs x 2 obstacles remain.
  EXPECT_EQ(r->pairs_skipped_baseline, 1);
  ASSERT_TRUE(r->obstacle_nearest);
  EXPECT_EQ(r->obstacle_nearest->stats.count, 14u);
  EXPECT_NEAR(r->obstacle_nearest->stats.median, 0.05, 1e-6);  // seven 0 and seven 0.1
  EXPECT_NEAR(r->obstacle_nearest->stats.max, 0.1, 1e-6);
  EXPECT_NEAR(r->obstacle_nearest->fraction_within, 0.5, 1e-12);
  // Relative: the 0.1 m errors over distances of ~1.5-2.9 m from view 0; the exact ones 0.
  ASSERT_TRUE(r->obstacle_nearest_relative);
  EXPECT_EQ(r->obstacle_nearest_relative->stats.count, 14u);
  EXPECT_GT(r->obstacle_nearest_relative->stats.max, 0.1 / 3.0);
  EXPECT_LT(r->obstacle_nearest_relative->stats.max, 0.1 / 1.3);
  // The wall is the only relevant obstacle (the pillar is only near when it is out of view, the
  // box is far); the centres on the wall find it; half the detections are on an obstacle.
  EXPECT_EQ(r->relevant, std::vector<int>({1}));
  EXPECT_EQ(r->found, std::vector<int>({1}));
  EXPECT_EQ(r->detections, 14);
  EXPECT_EQ(r->detections_on_obstacle, 7);
  // Oracle warnings: the approach is warned from the first pair's second frame (t = 0.2 s);
  // closest at t = 1.4 s (the last moving frame of the approach in truth.csv).
  ASSERT_TRUE(r->oracle_warnings);
  EXPECT_EQ(r->oracle_warnings->approaches, 1);
  EXPECT_EQ(r->oracle_warnings->warned, 1);
  ASSERT_EQ(r->oracle_warnings->lead_times.size(), 1u);
  EXPECT_NEAR(r->oracle_warnings->lead_times[0], 1.4 - 0.2, 1e-9);
  // Lee's own rule: pair (0,2) has the floating obstacle 2.1 m = ~10.5 baselines away, 10.5 x 0.2 s
  // = 2.1 s < 3 s: warned from t = 0.2 s as well.
  ASSERT_TRUE(r->own_warnings);
  EXPECT_EQ(r->own_warnings->warned, 1);
  ASSERT_EQ(r->own_warnings->lead_times.size(), 1u);
  EXPECT_NEAR(r->own_warnings->lead_times[0], 1.4 - 0.2, 1e-9);
}

TEST(PointEvalRun, LeePointsOffByAFactorShowTheError) {
  const auto tmp = testing::temp_dir();
  // The same run evaluated with a wrong (doubled) scale must not look accurate: write the points
  // at twice their distance and expect errors of the order of the distance to the wall.
  const auto seq = write_sequence(tmp / "seq");
  const auto lee = tmp / "lee";
  write_lee_run(lee, seq);
  std::ifstream in(lee / "obstacles.jsonl");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  // Parse and rewrite every nearest point doubled.
  std::ofstream out(lee / "obstacles.jsonl");
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    auto j = nlohmann::json::parse(line);
    for (auto& o : j["obstacles"])
      for (auto& v : o["nearest_w_mu"]) v = 2.0 * v.get<double>();
    out << j.dump() << "\n";
  }
  out.close();
  auto r = evaluate_points(lee, seq.dir, PointEvalOptions{});
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_TRUE(r->obstacle_nearest);
  EXPECT_GT(r->obstacle_nearest->stats.median, 0.5);
}

// A PTAM run on the synthetic sequence whose map frame is the world under a known similarity
// (scale 0.5, a rotation, a shift): trajectory.txt and map.ply are the truth mapped into it.
void write_ptam_run(const std::filesystem::path& dir, const SyntheticSequence& seq, const Sim3& S_map_w) {
  std::filesystem::create_directories(dir);
  std::ofstream traj(dir / "trajectory.txt");
  for (const auto& p : seq.gt) {
    const SE3 T = S_map_w.transform_pose(p.T_w_c);
    const auto& q = T.so3().quaternion();
    traj << fmt::format("{:.6f} {:.12f} {:.12f} {:.12f} {:.12f} {:.12f} {:.12f} {:.12f}\n", p.t, T.translation().x(),
                        T.translation().y(), T.translation().z(), q.x(), q.y(), q.z(), q.w());
  }
  io::PointCloud cloud;
  // Three points on the wall face, one on the floor, one 0.2 m in front of the wall.
  for (const Vec3& p_w : {Vec3(2.9, 0.5, 1.0), Vec3(2.9, -0.5, 1.5), Vec3(2.9, 1.0, 0.5), Vec3(1.0, 0.5, 0.0),
                          Vec3(2.7, 0.0, 1.0)})
    cloud.xyz.push_back(S_map_w * p_w);
  // Points 0-2 from keyframe 0 (t = 0), 3-4 from keyframe 1 (t = 1.0 s).
  cloud.properties = {{"source_keyframe", true, {0, 0, 0, 1, 1}}};
  ASSERT_TRUE(io::write_ply(dir / "map.ply", cloud));
  std::ofstream kf(dir / "keyframes.txt");
  kf << "# keyframes: id t tx ty tz qx qy qz qw\n";
  for (int id : {0, 1}) {
    const auto& p = seq.gt[static_cast<size_t>(10 * id)];
    const SE3 T = S_map_w.transform_pose(p.T_w_c);
    const auto& q = T.so3().quaternion();
    kf << fmt::format("{} {:.6f} {:.12f} {:.12f} {:.12f} {:.12f} {:.12f} {:.12f} {:.12f}\n", id, p.t, T.translation().x(),
                      T.translation().y(), T.translation().z(), q.x(), q.y(), q.z(), q.w());
  }
  kf.close();
  std::ofstream f(dir / "frames.csv");
  f << "frame,t,status,tracking_ms,inliers,attempted_0,found_0,attempted_1,found_1\n";
  for (size_t k = 0; k < seq.gt.size(); ++k)
    f << fmt::format("{},{:.6f},good,{},50,80,60,20,10\n", k, seq.gt[k].t, k < 10 ? 2.0 : 4.0);
  f.close();
  std::ofstream o(dir / "obstacles.jsonl");
  for (const auto& p : seq.gt)
    o << fmt::format(R"({{"t":{:.6f},"frame":0,"detector":"kmeans","obstacles":[{{"id":3,"points":12,)"
                     R"("centre_w_mu":{},"nearest_w_mu":{}}}]}})",
                     p.t, vec_json(S_map_w * Vec3(3.0, 0.0, 1.0)), vec_json(S_map_w * Vec3(2.9, 0.0, 1.0)))
      << "\n";
}

TEST(PointEvalRun, PtamMapAlignedBySim3GivesTheKnownErrors) {
  const auto tmp = testing::temp_dir();
  const auto seq = write_sequence(tmp / "seq");
  const auto run = tmp / "run";
  const Sim3 S_map_w(0.5, SO3(Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Vec3(0.2, 1, 0.3).normalized()))), Vec3(1, -2, 0.5));
  write_ptam_run(run, seq, S_map_w);
  auto r = evaluate_points(run, seq.dir, PointEvalOptions{});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->method, EvaluatedMethod::kPtam);
  EXPECT_EQ(r->detector, "kmeans");
  ASSERT_TRUE(r->aligned) << r->alignment_note;
  EXPECT_NEAR(r->alignment_scale, 2.0, 1e-6);
  EXPECT_LT(r->ate_rmse, 1e-6);
  EXPECT_EQ(r->units, 20);
  EXPECT_NEAR(r->mean_attempted, 100.0, 1e-12);
  EXPECT_NEAR(r->inlier_ratio, 0.7, 1e-12);
  ASSERT_EQ(r->times.size(), 2u);
  EXPECT_DOUBLE_EQ(r->times[0].median, 3.0);
  EXPECT_DOUBLE_EQ(r->times[0].mean, 3.0);
  EXPECT_EQ(r->times[1].name, "tracking_tracked");
  EXPECT_DOUBLE_EQ(r->times[1].median, 3.0);  // every synthetic frame is "good"
  // Map points locally: keyframe 0 (t = 0) gets its chord from keyframe 1 (t = 1 s).
  EXPECT_EQ(r->local_skipped, 0);
  ASSERT_TRUE(r->map_points);
  EXPECT_EQ(r->map_points->stats.count, 5u);
  EXPECT_NEAR(r->map_points->stats.max, 0.2, 1e-6);
  EXPECT_NEAR(r->map_points->stats.median, 0.0, 1e-6);
  // Against obstacle surfaces only, the floor point is 1 m from the nearest obstacle (the pillar
  // at (1, 2) with radius 0.2 is 1.3 m away, the wall 1.9 m): the max grows.
  ASSERT_TRUE(r->map_points_obstacles);
  EXPECT_NEAR(r->map_points_obstacles->stats.max, 1.3, 1e-6);
  ASSERT_TRUE(r->obstacle_nearest);
  EXPECT_NEAR(r->obstacle_nearest->stats.max, 0.0, 1e-6);
  // Locally mapped (true pose, chord scale) the same points come out the same; the hovering
  // frames 15-19 have no true chord within +-0.5 s... except those whose window reaches back
  // into the motion, so only some are skipped.
  ASSERT_TRUE(r->map_points_local);
  EXPECT_EQ(r->map_points_local->stats.count, 5u);
  EXPECT_NEAR(r->map_points_local->stats.max, 0.2, 1e-6);
  ASSERT_TRUE(r->obstacle_nearest_local);
  EXPECT_GE(r->obstacle_nearest_local->stats.count, 15u);
  EXPECT_NEAR(r->obstacle_nearest_local->stats.max, 0.0, 1e-6);
  EXPECT_EQ(r->found, std::vector<int>({1}));
  EXPECT_EQ(r->detections, 20);
  EXPECT_EQ(r->detections_on_obstacle, 20);
  EXPECT_EQ(r->found_local, std::vector<int>({1}));
  EXPECT_EQ(r->detections_on_obstacle_local, r->detections_local);
  EXPECT_GE(r->detections_local, 15);
}

TEST(PointEvalRun, RealClipAgainstAReferenceMap) {
  const auto tmp = testing::temp_dir();
  // Without obstacles.yaml the reference is another run's map, aligned by its own trajectory.
  auto seq = write_sequence(tmp / "seq");
  std::filesystem::remove(seq.dir / "obstacles.yaml");
  std::filesystem::remove(seq.dir / "truth.csv");
  const auto ref = tmp / "ref";
  write_ptam_run(ref, seq, Sim3(2.0, SO3(), Vec3(0.3, 0, 0)));
  const auto lee = tmp / "lee";
  write_lee_run(lee, seq);
  auto r = evaluate_points(lee, seq.dir, PointEvalOptions{}, ref);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->reference, "reference_map");
  ASSERT_TRUE(r->obstacle_nearest);
  // Expected: each Lee nearest point (world, as written by write_lee_run) against the reference
  // map's world points.
  const std::vector<Vec3> ref_w = {Vec3(2.9, 0.5, 1.0), Vec3(2.9, -0.5, 1.5), Vec3(2.9, 1.0, 0.5), Vec3(1.0, 0.5, 0.0),
                                   Vec3(2.7, 0.0, 1.0)};
  std::vector<double> expected;
  for (int f0 = 0; f0 <= 14; f0 += 2) {
    if (f0 == 4) continue;
    const Vec3 C0 = camera_centre(f0);
    expected.push_back(distance_to_cloud(ref_w, Vec3(2.9, C0.y(), C0.z())));
    expected.push_back(distance_to_cloud(ref_w, Vec3(2.8, C0.y() - 0.5, C0.z())));
  }
  const auto want = point_error_stats(expected, 0.1);
  EXPECT_EQ(r->obstacle_nearest->stats.count, 14u);
  EXPECT_NEAR(r->obstacle_nearest->stats.median, want.stats.median, 1e-6);
  EXPECT_NEAR(r->obstacle_nearest->stats.max, want.stats.max, 1e-6);
  EXPECT_GT(want.stats.median, 0.15);  // the check is not trivially zero
  EXPECT_GT(r->reference_spacing, 0.0);
  EXPECT_FALSE(r->oracle_warnings);
  EXPECT_TRUE(r->relevant.empty());
  // The reference run itself: its point errors are not measured.
  auto self = evaluate_points(ref, seq.dir, PointEvalOptions{}, ref);
  ASSERT_TRUE(self) << self.error().message;
  EXPECT_FALSE(self->map_points);
  EXPECT_NE(self->alignment_note.find("reference"), std::string::npos);
}

TEST(PointEvalRun, MissingFilesAreOneLineErrors) {
  const auto tmp = testing::temp_dir();
  const auto seq = write_sequence(tmp / "seq");
  const auto empty = tmp / "empty";
  std::filesystem::create_directories(empty);
  auto r = evaluate_points(empty, seq.dir, PointEvalOptions{});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("frames.csv"), std::string::npos) << r.error().message;
  PointEvalOptions bad;
  bad.found_margin_m = -1;
  auto b = evaluate_points(empty, seq.dir, bad);
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().message.find("margin"), std::string::npos);
}

}  // namespace
}  // namespace aeroptam::eval
