#include "aeroptam/geometry/bundle_adjustment.hpp"

#include <atomic>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "ceres_se3.hpp"
#include "synthetic.hpp"

namespace aeroptam {
namespace {

using geometry_internal::PoseParams;
using geometry_internal::ReprojectionCost;
using geometry_internal::SE3LeftManifold;

struct BAScene {
  std::vector<SE3> T_c_w_true;
  std::vector<Vec3> p_w_true;
  BAProblem problem;  // perturbed start
  std::vector<bool> gross;  // per observation: an injected outlier
};

/// n_cams cameras on a curve 2.4 m wide looking at a 3 m cube of n_points points about 4 m away;
/// every visible point observed with noise_px per axis; poses perturbed by ~1 degree and 5 cm
/// (all but the first), points by 10 cm.
BAScene make_ba_scene(const Camera& cam, int n_cams, int n_points, double noise_px, unsigned seed,
                      double outlier_fraction = 0.0) {
  std::mt19937 rng(seed);
  BAScene s;
  for (int k = 0; k < n_cams; ++k) {
    const double a = n_cams > 1 ? -1.2 + 2.4 * k / (n_cams - 1) : 0.0;
    s.T_c_w_true.push_back(test::look_at(Vec3(a, 0.3 * std::sin(1.5 * a), 0.2 * a * a), Vec3(0.0, 0.0, 4.0)));
  }
  std::uniform_real_distribution<double> cube(-1.5, 1.5);
  for (int i = 0; i < n_points; ++i) s.p_w_true.emplace_back(cube(rng), cube(rng), 4.0 + cube(rng));
  s.problem.cameras = {cam};
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < n_points; ++i) {
    for (int k = 0; k < n_cams; ++k) {
      auto uv = test::observe(cam, s.T_c_w_true[static_cast<size_t>(k)] * s.p_w_true[static_cast<size_t>(i)], noise_px, rng);
      if (!uv) continue;
      const bool gross = unit(rng) < outlier_fraction;
      if (gross) *uv += 25.0 * test::random_unit(rng).head<2>().normalized();
      s.problem.observations.push_back({k, i, *uv, 1.0});
      s.gross.push_back(gross);
    }
  }
  std::normal_distribution<double> n(0.0, 1.0);
  s.problem.T_c_w = s.T_c_w_true;
  for (int k = 1; k < n_cams; ++k) {
    Vec6 xi;
    xi << 0.05 / std::sqrt(3.0) * Vec3(n(rng), n(rng), n(rng)), test::rad(1.0) / std::sqrt(3.0) * Vec3(n(rng), n(rng), n(rng));
    s.problem.T_c_w[static_cast<size_t>(k)] = SE3::exp(xi) * s.T_c_w_true[static_cast<size_t>(k)];
  }
  s.problem.p_w = s.p_w_true;
  for (auto& p : s.problem.p_w) p += 0.1 / std::sqrt(3.0) * Vec3(n(rng), n(rng), n(rng));
  s.problem.cam_fixed.assign(static_cast<size_t>(n_cams), false);
  s.problem.cam_fixed[0] = true;  // gauge
  return s;
}

struct PoseErrors {
  double max_position = 0;  // m, after removing the free scale about camera 0
  double max_rotation_deg = 0;
};

/// Monocular BA with one camera fixed leaves the scale free: align it about camera 0's centre.
PoseErrors pose_errors(const std::vector<SE3>& est, const std::vector<SE3>& truth) {
  std::vector<Vec3> C, Cg;
  for (size_t k = 0; k < est.size(); ++k) {
    C.push_back(est[k].inverse().translation());
    Cg.push_back(truth[k].inverse().translation());
  }
  double num = 0, den = 0;
  for (size_t k = 1; k < est.size(); ++k) {
    num += (C[k] - C[0]).dot(Cg[k] - Cg[0]);
    den += (Cg[k] - Cg[0]).squaredNorm();
  }
  const double s = num / den;
  PoseErrors e;
  for (size_t k = 0; k < est.size(); ++k) {
    e.max_position = std::max(e.max_position, (C[0] + (C[k] - C[0]) / s - Cg[k]).norm());
    e.max_rotation_deg = std::max(e.max_rotation_deg, test::rotation_error_deg(est[k].so3(), truth[k].so3()));
  }
  return e;
}

TEST(BundleAdjustment, RecoversPerturbedPosesAndPoints) {
  const Camera cam = test::pinhole_camera();
  BAScene s = make_ba_scene(cam, 10, 500, 0.5, 11);
  const PoseErrors before = pose_errors(s.problem.T_c_w, s.T_c_w_true);
  BAConfig config;
  config.max_iterations = 50;
  const auto report = run_bundle_adjustment(s.problem, config);
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_TRUE(report->usable);
  EXPECT_FALSE(report->aborted);
  // At the optimum the cost is noise: about 1/2 * (0.5^2 * 2) per observation (robust, a bit less).
  EXPECT_LT(report->final_cost, 0.3 * static_cast<double>(s.problem.observations.size()));
  EXPECT_GT(report->initial_cost, 10.0 * report->final_cost);
  // Noise is 0.5 px per axis: the RMS of the residual norm is about 0.5 * sqrt(2).
  EXPECT_GT(report->final_rms_px, 0.6);
  EXPECT_LT(report->final_rms_px, 0.75);
  EXPECT_GT(report->initial_rms_px, 5.0);
  EXPECT_LT(report->num_outliers, static_cast<int>(0.01 * s.problem.observations.size()));
  const PoseErrors after = pose_errors(s.problem.T_c_w, s.T_c_w_true);
  EXPECT_LT(after.max_position, before.max_position / 10.0) << before.max_position << " -> " << after.max_position;
  EXPECT_LT(after.max_rotation_deg, before.max_rotation_deg / 10.0)
      << before.max_rotation_deg << " -> " << after.max_rotation_deg;
  EXPECT_EQ(s.problem.T_c_w[0].matrix(), s.T_c_w_true[0].matrix());  // fixed camera untouched
}

TEST(BundleAdjustment, RobustLossIgnoresAndFlagsGrossOutliers) {
  const Camera cam = test::pinhole_camera();
  BAScene s = make_ba_scene(cam, 10, 500, 0.5, 12, 0.03);
  BAConfig config;
  config.max_iterations = 50;
  const auto report = run_bundle_adjustment(s.problem, config);
  ASSERT_TRUE(report.ok()) << report.error().message;
  int caught = 0, gross = 0, false_alarms = 0;
  for (size_t j = 0; j < s.gross.size(); ++j) {
    gross += s.gross[j];
    caught += s.gross[j] && report->outlier[j];
    false_alarms += !s.gross[j] && report->outlier[j];
  }
  ASSERT_GT(gross, 50);
  EXPECT_EQ(caught, gross);
  EXPECT_LT(false_alarms, static_cast<int>(0.005 * s.gross.size()));
  EXPECT_LT(report->final_rms_px, 0.75);
  const PoseErrors after = pose_errors(s.problem.T_c_w, s.T_c_w_true);
  EXPECT_LT(after.max_position, 0.01);
  EXPECT_LT(after.max_rotation_deg, 0.1);
}

TEST(BundleAdjustment, AbortFlagSetBeforehandStopsAtOnce) {
  const Camera cam = test::pinhole_camera();
  BAScene s = make_ba_scene(cam, 10, 200, 0.5, 13);
  const std::vector<SE3> start = s.problem.T_c_w;
  std::atomic<bool> abort{true};
  const auto report = run_bundle_adjustment(s.problem, BAConfig{}, &abort);
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_TRUE(report->aborted);
  EXPECT_LE(report->iterations, 1);
  EXPECT_DOUBLE_EQ(report->final_cost, report->initial_cost);
  for (size_t k = 0; k < start.size(); ++k) EXPECT_LT((s.problem.T_c_w[k].log() - start[k].log()).norm(), 1e-12);
  // Unset, the same problem solves.
  abort = false;
  const auto full = run_bundle_adjustment(s.problem, BAConfig{}, &abort);
  ASSERT_TRUE(full.ok());
  EXPECT_FALSE(full->aborted);
  EXPECT_GT(full->iterations, 1);
}

TEST(BundleAdjustment, PyramidLevelSigmasAndPerPoseCamerasAndDistortion) {
  // One camera per pose (radtan), observations at pyramid levels 0..2 with noise 0.5 * 2^level:
  // with sigma_px = 2^level the whitened problem is consistent, and weighting by it is more
  // accurate than treating every observation alike.
  const Camera cam = test::radtan_camera();
  BAScene s = make_ba_scene(cam, 8, 400, 0.0, 14);
  std::mt19937 rng(140);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_int_distribution<int> level(0, 2);
  for (auto& o : s.problem.observations) {
    o.sigma_px = std::pow(2.0, level(rng));
    o.uv += 0.5 * o.sigma_px * Vec2(n(rng), n(rng));
  }
  s.problem.cameras.assign(8, cam);
  BAProblem unweighted = s.problem;
  for (auto& o : unweighted.observations) o.sigma_px = 1.0;
  BAConfig config;
  config.max_iterations = 50;
  config.linear_solver = BALinearSolver::kSparseSchur;  // falls back gracefully if unavailable
  const auto report = run_bundle_adjustment(s.problem, config);
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_TRUE(report->usable);
  const auto report_unweighted = run_bundle_adjustment(unweighted, config);
  ASSERT_TRUE(report_unweighted.ok());
  const PoseErrors after = pose_errors(s.problem.T_c_w, s.T_c_w_true);
  const PoseErrors after_unweighted = pose_errors(unweighted.T_c_w, s.T_c_w_true);
  EXPECT_LT(after.max_position, 0.02);
  EXPECT_LT(after.max_rotation_deg, 0.2);
  EXPECT_LT(after.max_position, after_unweighted.max_position);
  EXPECT_LT(after.max_rotation_deg, after_unweighted.max_rotation_deg);
  // Robust whitened sigma: 1.4826 * median |r| of a 2D Gaussian with 0.5 per axis (0.87), a bit
  // less at the optimum (the fit absorbs some noise).
  EXPECT_GT(report->sigma_px, 0.65);
  EXPECT_LT(report->sigma_px, 0.9);
}

TEST(BundleAdjustment, LinearSolversAgreeAndRunsAreDeterministic) {
  const Camera cam = test::pinhole_camera();
  const BAScene s = make_ba_scene(cam, 6, 200, 0.5, 18);
  std::vector<std::vector<SE3>> results;
  for (BALinearSolver solver : {BALinearSolver::kDenseSchur, BALinearSolver::kDenseSchur, BALinearSolver::kSparseSchur,
                                BALinearSolver::kIterativeSchur}) {
    BAProblem problem = s.problem;
    BAConfig config;
    config.max_iterations = 50;
    config.function_tolerance = 1e-12;
    config.parameter_tolerance = 1e-12;
    config.linear_solver = solver;
    const auto report = run_bundle_adjustment(problem, config);
    ASSERT_TRUE(report.ok()) << report.error().message;
    EXPECT_TRUE(report->usable) << report->solver_summary;
    results.push_back(problem.T_c_w);
  }
  for (size_t k = 0; k < results[0].size(); ++k)
    EXPECT_EQ(results[0][k].matrix(), results[1][k].matrix());  // bit-identical run to run
  // The same optimum up to the free scale (inexact iterative steps drift along that gauge).
  for (size_t i = 2; i < results.size(); ++i) {
    const PoseErrors d = pose_errors(results[i], results[0]);
    EXPECT_LT(d.max_position, 1e-5) << "solver " << i;
    EXPECT_LT(d.max_rotation_deg, 1e-4) << "solver " << i;
  }
}

TEST(BundleAdjustment, FixedPointsStayFixedAndStructureOnlyWorks) {
  const Camera cam = test::pinhole_camera();
  BAScene s = make_ba_scene(cam, 5, 100, 0.0, 15);
  s.problem.T_c_w = s.T_c_w_true;
  s.problem.cam_fixed.assign(5, true);  // structure only
  s.problem.point_fixed.assign(100, false);
  s.problem.point_fixed[7] = true;
  const Vec3 p7 = s.problem.p_w[7];
  const auto report = run_bundle_adjustment(s.problem, BAConfig{});
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_EQ(s.problem.p_w[7], p7);
  std::vector<int> seen(100, 0);
  for (const auto& o : s.problem.observations) ++seen[static_cast<size_t>(o.point)];
  for (size_t i = 0; i < 100; ++i)
    if (i != 7 && seen[i] >= 2) {
      EXPECT_LT((s.problem.p_w[i] - s.p_w_true[i]).norm(), 1e-6);
    }
}

TEST(BundleAdjustment, RejectsBadProblems) {
  const Camera cam = test::pinhole_camera();
  BAScene s = make_ba_scene(cam, 3, 20, 0.5, 16);
  BAProblem bad = s.problem;
  bad.observations[5].point = 99;
  auto r = run_bundle_adjustment(bad, BAConfig{});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("ba.observations[5].point"), std::string::npos) << r.error().message;
  bad = s.problem;
  bad.observations[2].sigma_px = 0.0;
  r = run_bundle_adjustment(bad, BAConfig{});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("sigma_px"), std::string::npos) << r.error().message;
  bad = s.problem;
  bad.cameras = {cam, cam};
  r = run_bundle_adjustment(bad, BAConfig{});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("ba.cameras"), std::string::npos) << r.error().message;
  BAConfig config;
  config.loss_scale = -1;
  r = run_bundle_adjustment(s.problem, config);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("ba.loss_scale"), std::string::npos) << r.error().message;
}

TEST(BundleAdjustment, ExcludesObservationsBehindTheCamera) {
  const Camera cam = test::pinhole_camera();
  BAScene s = make_ba_scene(cam, 4, 50, 0.5, 17);
  s.problem.p_w[3] = s.problem.T_c_w[1].inverse() * Vec3(0.0, 0.0, -2.0);  // behind camera 1
  const auto report = run_bundle_adjustment(s.problem, BAConfig{});
  ASSERT_TRUE(report.ok()) << report.error().message;
  for (size_t j = 0; j < s.problem.observations.size(); ++j) {
    const auto& o = s.problem.observations[j];
    if (o.point == 3 && o.cam == 1) {
      EXPECT_TRUE(report->outlier[j]);
    }
  }
}

// --- Jacobians --------------------------------------------------------------------------------

/// Numeric d(residual)/d(delta) of r(exp(delta) * T) and d/d(p), central differences.
void numeric_jacobians(const Camera& cam, const SE3& T, const Vec3& p, const Vec2& uv, double sigma, Mat26& J_pose,
                       Mat23& J_point) {
  const double h = 1e-6;
  for (int k = 0; k < 6; ++k) {
    Vec6 d = Vec6::Zero();
    d(k) = h;
    const auto rp = reprojection_residual(cam, SE3::exp(d) * T, p, uv, sigma);
    const auto rm = reprojection_residual(cam, SE3::exp(-d) * T, p, uv, sigma);
    ASSERT_TRUE(rp && rm);
    J_pose.col(k) = (*rp - *rm) / (2 * h);
  }
  for (int k = 0; k < 3; ++k) {
    Vec3 d = Vec3::Zero();
    d(k) = h;
    const auto rp = reprojection_residual(cam, T, p + d, uv, sigma);
    const auto rm = reprojection_residual(cam, T, p - d, uv, sigma);
    ASSERT_TRUE(rp && rm);
    J_point.col(k) = (*rp - *rm) / (2 * h);
  }
}

TEST(BAJacobians, AnalyticMatchesNumericForPinholeAndRadtan) {
  std::mt19937 rng(21);
  std::normal_distribution<double> n(0.0, 1.0);
  for (const Camera& cam : {test::pinhole_camera(), test::radtan_camera()}) {
    for (int trial = 0; trial < 50; ++trial) {
      Vec6 xi;
      xi << Vec3(n(rng), n(rng), n(rng)), 0.5 * Vec3(n(rng), n(rng), n(rng));
      const SE3 T_c_w = SE3::exp(xi);
      // A point in front of the camera and inside the image.
      const Vec3 p_c(0.4 * n(rng), 0.3 * n(rng), 2.0 + std::abs(n(rng)));
      if (!cam.project(p_c) || !cam.in_image(*cam.project(p_c))) continue;
      const Vec3 p_w = T_c_w.inverse() * p_c;
      const Vec2 uv(300.0, 200.0);
      const double sigma = 2.0;
      Mat26 Ja, Jn;
      Mat23 Pa, Pn;
      ASSERT_TRUE(reprojection_residual(cam, T_c_w, p_w, uv, sigma, &Ja, &Pa).has_value());
      numeric_jacobians(cam, T_c_w, p_w, uv, sigma, Jn, Pn);
      EXPECT_LT((Ja - Jn).norm(), 1e-5 * (1.0 + Jn.norm())) << cam.model_name() << "\n" << Ja << "\n\n" << Jn;
      EXPECT_LT((Pa - Pn).norm(), 1e-5 * (1.0 + Pn.norm())) << cam.model_name();
    }
  }
}

TEST(BAJacobians, CeresCostTimesManifoldJacobianMatchesNumeric) {
  // What Ceres uses is J_ambient(7) * PlusJacobian(7x6): compare it with numeric differentiation
  // of the Ceres cost through SE3LeftManifold::Plus.
  const Camera cam = test::radtan_camera();
  const SE3LeftManifold manifold;
  std::mt19937 rng(22);
  std::normal_distribution<double> n(0.0, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 30; ++trial) {
    Vec6 xi;
    xi << Vec3(n(rng), n(rng), n(rng)), 0.5 * Vec3(n(rng), n(rng), n(rng));
    const SE3 T_c_w = SE3::exp(xi);
    const Vec3 p_c(0.3 * n(rng), 0.2 * n(rng), 2.5);
    if (!cam.project(p_c) || !cam.in_image(*cam.project(p_c))) continue;
    Vec3 p_w = T_c_w.inverse() * p_c;
    PoseParams x = geometry_internal::pose_to_params(T_c_w);
    const ReprojectionCost cost(&cam, Vec2(320.0, 240.0), 1.5);
    double r[2];
    double J_pose[14], J_point[6];
    double* jac[2] = {J_pose, J_point};
    const double* params[2] = {x.data(), p_w.data()};
    ASSERT_TRUE(cost.Evaluate(params, r, jac));
    double plus_jac[42];
    ASSERT_TRUE(manifold.PlusJacobian(x.data(), plus_jac));
    const Eigen::Matrix<double, 2, 6> J_local = Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>>(J_pose) *
                                                Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>>(plus_jac);
    Eigen::Matrix<double, 2, 6> J_num;
    const double h = 1e-6;
    for (int k = 0; k < 6; ++k) {
      Vec6 d = Vec6::Zero();
      d(k) = h;
      PoseParams xp, xm;
      ASSERT_TRUE(manifold.Plus(x.data(), d.data(), xp.data()));
      d(k) = -h;
      ASSERT_TRUE(manifold.Plus(x.data(), d.data(), xm.data()));
      double rp[2], rm[2];
      const double* pp[2] = {xp.data(), p_w.data()};
      const double* pm[2] = {xm.data(), p_w.data()};
      ASSERT_TRUE(cost.Evaluate(pp, rp, nullptr));
      ASSERT_TRUE(cost.Evaluate(pm, rm, nullptr));
      J_num.col(k) = (Vec2(rp[0], rp[1]) - Vec2(rm[0], rm[1])) / (2 * h);
    }
    EXPECT_LT((J_local - J_num).norm(), 1e-5 * (1.0 + J_num.norm())) << J_local << "\n\n" << J_num;
    // Minus inverts Plus.
    Vec6 d;
    d << 0.01, -0.02, 0.03, 0.004, -0.005, 0.006;
    PoseParams y;
    ASSERT_TRUE(manifold.Plus(x.data(), d.data(), y.data()));
    Vec6 back;
    ASSERT_TRUE(manifold.Minus(y.data(), x.data(), back.data()));
    EXPECT_LT((back - d).norm(), 1e-12);
    ++checked;
  }
  EXPECT_GT(checked, 15);
}

// --- Motion-only BA ---------------------------------------------------------------------------

TEST(RefinePose, RecoversAPerturbedPoseWithOutliers) {
  const Camera cam = test::pinhole_camera();
  std::mt19937 rng(31);
  const SE3 T_true = test::look_at(Vec3(0.3, -0.2, 0.1), Vec3(0.0, 0.0, 4.0));
  std::uniform_real_distribution<double> cube(-1.5, 1.5);
  std::vector<Vec3> p_w;
  std::vector<Vec2> uv;
  while (p_w.size() < 300) {
    const Vec3 p(cube(rng), cube(rng), 4.0 + cube(rng));
    const auto o = test::observe(cam, T_true * p, 0.5, rng);
    if (!o) continue;
    uv.push_back(p_w.size() % 10 == 0 ? Vec2(*o + Vec2(30.0, -20.0)) : *o);
    p_w.push_back(p);
  }
  Vec6 xi;
  xi << 0.05, -0.03, 0.04, test::rad(1.5), -test::rad(1.0), test::rad(0.5);
  const auto r = refine_pose(cam, SE3::exp(xi) * T_true, p_w, uv, {}, BAConfig{});
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LT((r->T_c_w.inverse().translation() - T_true.inverse().translation()).norm(), 0.01);
  EXPECT_LT(test::rotation_error_deg(r->T_c_w.so3(), T_true.so3()), 0.05);
  int flagged = 0;
  for (size_t j = 0; j < p_w.size(); ++j) flagged += (j % 10 == 0) == r->report.outlier[j];
  EXPECT_GT(flagged, 295);
}

}  // namespace
}  // namespace aeroptam
