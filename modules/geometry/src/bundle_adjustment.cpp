#include "aeroptam/geometry/bundle_adjustment.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>

#include <ceres/iteration_callback.h>
#include <ceres/loss_function.h>
#include <ceres/ordered_groups.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <ceres/types.h>

#include "ceres_se3.hpp"
#include "common.hpp"

namespace aeroptam {
namespace {

using geometry_internal::PoseParams;
using geometry_internal::ReprojectionCost;
using geometry_internal::SE3LeftManifold;

/// Returns SOLVER_ABORT once *flag is set; Ceres calls it after every iteration, including
/// iteration 0 (the starting point), so a flag set before the call stops the solve at once.
class AbortCallback final : public ceres::IterationCallback {
 public:
  explicit AbortCallback(const std::atomic<bool>* flag) : flag_(flag) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    if (flag_ != nullptr && flag_->load(std::memory_order_relaxed)) {
      triggered_ = true;
      return ceres::SOLVER_ABORT;
    }
    return ceres::SOLVER_CONTINUE;
  }
  bool triggered() const { return triggered_; }

 private:
  const std::atomic<bool>* flag_;
  bool triggered_ = false;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

/// PTAM's robust sigma: max(min_sigma, 1.4826 * median |r|) (whitened pixels).
double robust_sigma(const std::vector<double>& norms, const BAConfig& config) {
  if (!config.estimate_sigma) return 1.0;
  return std::max(config.min_sigma_px, 1.4826 * median(norms));
}

std::unique_ptr<ceres::LossFunction> make_loss(const BAConfig& config, double sigma) {
  const double a = config.loss_scale * sigma;
  switch (config.loss) {
    case RobustLoss::kNone: return nullptr;
    case RobustLoss::kHuber: return std::make_unique<ceres::HuberLoss>(a);
    case RobustLoss::kCauchy: return std::make_unique<ceres::CauchyLoss>(a);
    case RobustLoss::kTukey: return std::make_unique<ceres::TukeyLoss>(a);
  }
  return nullptr;
}

bool sparse_library(ceres::SparseLinearAlgebraLibraryType* type) {
  for (const auto t : {ceres::SUITE_SPARSE, ceres::EIGEN_SPARSE, ceres::CX_SPARSE}) {
    if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(t)) {
      *type = t;
      return true;
    }
  }
  return false;
}

/// Chooses the linear solver (see BALinearSolver) and sets the Schur ordering when one is used.
void configure_linear_solver(const BAConfig& config, int free_cams, int free_points,
                             ceres::Solver::Options& options) {
  ceres::SparseLinearAlgebraLibraryType sparse = ceres::SUITE_SPARSE;
  const bool have_sparse = sparse_library(&sparse);
  options.sparse_linear_algebra_library_type = sparse;
  const int free_params = 6 * free_cams + 3 * free_points;
  if (free_cams == 0) {
    // Structure only: block-diagonal normal equations.
    options.linear_solver_type = have_sparse ? ceres::SPARSE_NORMAL_CHOLESKY : free_params <= 600 ? ceres::DENSE_QR : ceres::CGNR;
    return;
  }
  if (free_points == 0) {
    // Motion only (e.g. refine_pose): a few dense pose blocks.
    options.linear_solver_type = free_params <= 600 || !have_sparse ? ceres::DENSE_QR : ceres::SPARSE_NORMAL_CHOLESKY;
    return;
  }
  BALinearSolver choice = config.linear_solver;
  if (choice == BALinearSolver::kAuto) {
    choice = free_cams <= config.dense_schur_max_cameras ? BALinearSolver::kDenseSchur
             : have_sparse                               ? BALinearSolver::kSparseSchur
                                                         : BALinearSolver::kIterativeSchur;
  }
  if (choice == BALinearSolver::kSparseSchur && !have_sparse) choice = BALinearSolver::kIterativeSchur;
  switch (choice) {
    case BALinearSolver::kDenseSchur: options.linear_solver_type = ceres::DENSE_SCHUR; break;
    case BALinearSolver::kSparseSchur: options.linear_solver_type = ceres::SPARSE_SCHUR; break;
    case BALinearSolver::kIterativeSchur:
    case BALinearSolver::kAuto:
      options.linear_solver_type = ceres::ITERATIVE_SCHUR;
      options.preconditioner_type = ceres::SCHUR_JACOBI;
      break;
  }
}

}  // namespace

Status BAProblem::validate() const {
  const size_t n_cams = T_c_w.size();
  if (!(cameras.size() == 1 || (n_cams > 0 && cameras.size() == n_cams)))
    return make_error("", "ba.cameras", "expected 1 shared camera or one per pose (" + std::to_string(n_cams) +
                                            "), got " + std::to_string(cameras.size()));
  if (!cam_fixed.empty() && cam_fixed.size() != n_cams)
    return make_error("", "ba.cam_fixed", "expected empty or " + std::to_string(n_cams) + " flags, got " +
                                              std::to_string(cam_fixed.size()));
  if (!point_fixed.empty() && point_fixed.size() != p_w.size())
    return make_error("", "ba.point_fixed", "expected empty or " + std::to_string(p_w.size()) +
                                                " flags, got " + std::to_string(point_fixed.size()));
  for (size_t k = 0; k < n_cams; ++k) {
    if (!T_c_w[k].matrix().allFinite())
      return make_error("", "ba.T_c_w[" + std::to_string(k) + "]", "expected a finite pose");
  }
  for (size_t i = 0; i < p_w.size(); ++i) {
    if (!p_w[i].allFinite()) return make_error("", "ba.p_w[" + std::to_string(i) + "]", "expected a finite point");
  }
  for (size_t j = 0; j < observations.size(); ++j) {
    const Observation& o = observations[j];
    const std::string where = "ba.observations[" + std::to_string(j) + "]";
    if (o.cam < 0 || static_cast<size_t>(o.cam) >= n_cams)
      return make_error("", where + ".cam", "expected 0.." + std::to_string(n_cams) + " (exclusive), got " + std::to_string(o.cam));
    if (o.point < 0 || static_cast<size_t>(o.point) >= p_w.size())
      return make_error("", where + ".point", "expected 0.." + std::to_string(p_w.size()) + " (exclusive), got " +
                                                  std::to_string(o.point));
    if (!o.uv.allFinite()) return make_error("", where + ".uv", "expected finite pixel coordinates");
    if (!(o.sigma_px > 0) || !std::isfinite(o.sigma_px))
      return make_error("", where + ".sigma_px", "expected a finite positive std-dev in pixels, got " + fmt_double(o.sigma_px));
  }
  return {};
}

Status BAConfig::validate() const {
  if (max_iterations < 0) return make_error("", "ba.max_iterations", "expected >= 0, got " + std::to_string(max_iterations));
  const auto nonneg = [](double v) { return v >= 0 && std::isfinite(v); };
  if (!nonneg(function_tolerance)) return make_error("", "ba.function_tolerance", "expected a finite value >= 0, got " + fmt_double(function_tolerance));
  if (!nonneg(gradient_tolerance)) return make_error("", "ba.gradient_tolerance", "expected a finite value >= 0, got " + fmt_double(gradient_tolerance));
  if (!nonneg(parameter_tolerance)) return make_error("", "ba.parameter_tolerance", "expected a finite value >= 0, got " + fmt_double(parameter_tolerance));
  if (!(initial_trust_region_radius > 0) || !std::isfinite(initial_trust_region_radius))
    return make_error("", "ba.initial_trust_region_radius", "expected a finite value > 0, got " + fmt_double(initial_trust_region_radius));
  if (!(loss_scale > 0) || !std::isfinite(loss_scale))
    return make_error("", "ba.loss_scale", "expected a finite value > 0 (multiple of sigma), got " + fmt_double(loss_scale));
  if (!(min_sigma_px > 0) || !std::isfinite(min_sigma_px))
    return make_error("", "ba.min_sigma_px", "expected a finite value > 0 pixels, got " + fmt_double(min_sigma_px));
  if (!(outlier_chi2 > 0) || !std::isfinite(outlier_chi2))
    return make_error("", "ba.outlier_chi2", "expected a finite value > 0, got " + fmt_double(outlier_chi2));
  if (dense_schur_max_cameras < 0)
    return make_error("", "ba.dense_schur_max_cameras", "expected >= 0, got " + std::to_string(dense_schur_max_cameras));
  if (max_robust_rounds < 1)
    return make_error("", "ba.max_robust_rounds", "expected >= 1, got " + std::to_string(max_robust_rounds));
  if (num_threads < 1) return make_error("", "ba.num_threads", "expected >= 1, got " + std::to_string(num_threads));
  return {};
}

std::optional<Vec2> reprojection_residual(const Camera& camera, const SE3& T_c_w, const Vec3& p_w,
                                          const Vec2& uv, double sigma_px, Mat26* J_pose, Mat23* J_point) {
  const Vec3 p_c = T_c_w * p_w;
  Mat23 J_proj;
  const bool want_jacobian = J_pose != nullptr || J_point != nullptr;
  const auto projected = camera.project(p_c, want_jacobian ? &J_proj : nullptr);
  if (!projected) return std::nullopt;
  const double inv_sigma = 1.0 / sigma_px;
  if (J_pose) *J_pose = (J_proj * SE3::point_jacobian_left(p_c)) * inv_sigma;
  if (J_point) *J_point = (J_proj * T_c_w.rotation()) * inv_sigma;
  return Vec2((*projected - uv) * inv_sigma);
}

Result<BAReport> run_bundle_adjustment(BAProblem& problem, const BAConfig& config,
                                       const std::atomic<bool>* abort_flag) {
  const auto t_start = std::chrono::steady_clock::now();
  if (Status s = config.validate(); !s) return s.error();
  if (Status s = problem.validate(); !s) return s.error();

  const size_t n_cams = problem.T_c_w.size();
  const size_t n_points = problem.p_w.size();
  const size_t n_obs = problem.observations.size();
  const auto cam_fixed = [&](int k) { return !problem.cam_fixed.empty() && problem.cam_fixed[static_cast<size_t>(k)]; };
  const auto point_fixed = [&](int i) { return !problem.point_fixed.empty() && problem.point_fixed[static_cast<size_t>(i)]; };

  BAReport report;
  report.outlier.assign(n_obs, false);

  // Starting residuals: observations that do not project are excluded from the solve.
  // Whitened residual norm of every observation not yet excluded (an observation that no longer
  // projects is excluded); `norms` receives the norms of the kept ones.
  std::vector<char> excluded(n_obs, 0);
  std::vector<double> norms;
  norms.reserve(n_obs);
  auto residual_norms = [&](std::vector<double>& per_obs) {
    norms.clear();
    for (size_t j = 0; j < n_obs; ++j) {
      if (excluded[j]) continue;
      const auto& o = problem.observations[j];
      const auto r = reprojection_residual(problem.camera(o.cam), problem.T_c_w[static_cast<size_t>(o.cam)],
                                           problem.p_w[static_cast<size_t>(o.point)], o.uv, o.sigma_px);
      if (!r) {
        excluded[j] = 1;
        continue;
      }
      per_obs[j] = r->norm();
      norms.push_back(per_obs[j]);
    }
  };
  std::vector<double> start_norm(n_obs, 0.0);
  residual_norms(start_norm);
  const double sigma = robust_sigma(norms, config);
  report.sigma_px = sigma;

  // Parameter buffers (copied back only when Ceres returns a usable state).
  std::vector<PoseParams> poses(n_cams);
  for (size_t k = 0; k < n_cams; ++k) poses[k] = geometry_internal::pose_to_params(problem.T_c_w[k]);
  std::vector<Vec3> points = problem.p_w;

  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem ceres_problem(problem_options);
  SE3LeftManifold manifold;
  // A wrapper so the scale can be changed between robust rounds; null for plain least squares.
  std::unique_ptr<ceres::LossFunctionWrapper> loss;
  if (auto inner = make_loss(config, sigma)) loss = std::make_unique<ceres::LossFunctionWrapper>(inner.release(), ceres::TAKE_OWNERSHIP);

  std::vector<char> cam_used(n_cams, 0), point_used(n_points, 0);
  int num_residuals = 0;
  for (size_t j = 0; j < n_obs; ++j) {
    const auto& o = problem.observations[j];
    if (excluded[j] || (cam_fixed(o.cam) && point_fixed(o.point))) continue;
    const auto k = static_cast<size_t>(o.cam);
    const auto i = static_cast<size_t>(o.point);
    ceres_problem.AddResidualBlock(new ReprojectionCost(&problem.camera(o.cam), o.uv, o.sigma_px), loss.get(),
                                   poses[k].data(), points[i].data());
    ++num_residuals;
    if (!cam_used[k]) {
      cam_used[k] = 1;
      ceres_problem.SetManifold(poses[k].data(), &manifold);
      if (cam_fixed(o.cam)) ceres_problem.SetParameterBlockConstant(poses[k].data());
    }
    if (!point_used[i]) {
      point_used[i] = 1;
      if (point_fixed(o.point)) ceres_problem.SetParameterBlockConstant(points[i].data());
    }
  }

  int free_cams = 0, free_points = 0;
  for (size_t k = 0; k < n_cams; ++k) free_cams += cam_used[k] && !cam_fixed(static_cast<int>(k));
  for (size_t i = 0; i < n_points; ++i) free_points += point_used[i] && !point_fixed(static_cast<int>(i));

  AbortCallback abort_callback(abort_flag);
  if (num_residuals > 0 && free_cams + free_points > 0) {
    ceres::Solver::Options options;
    options.minimizer_type = ceres::TRUST_REGION;
    options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    options.function_tolerance = config.function_tolerance;
    options.gradient_tolerance = config.gradient_tolerance;
    options.parameter_tolerance = config.parameter_tolerance;
    options.initial_trust_region_radius = config.initial_trust_region_radius;
    options.num_threads = config.num_threads;
    options.logging_type = ceres::SILENT;
    options.minimizer_progress_to_stdout = false;
    // Keep the state of the last completed iteration when the abort callback fires (PTAM keeps
    // the progress of an interrupted BA).
    options.update_state_every_iteration = true;
    options.callbacks.push_back(&abort_callback);
    configure_linear_solver(config, free_cams, free_points, options);
    if (options.linear_solver_type == ceres::DENSE_SCHUR || options.linear_solver_type == ceres::SPARSE_SCHUR ||
        options.linear_solver_type == ceres::ITERATIVE_SCHUR) {
      // Points are eliminated first (Schur complement), as PTAM's BA does.
      auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
      for (size_t i = 0; i < n_points; ++i)
        if (point_used[i]) ordering->AddElementToGroup(points[i].data(), 0);
      for (size_t k = 0; k < n_cams; ++k)
        if (cam_used[k]) ordering->AddElementToGroup(poses[k].data(), 1);
      options.linear_solver_ordering = ordering;
    }
    // Robust rounds: solve, re-estimate sigma from the current residuals, and solve again with the
    // smaller loss scale while it shrinks by more than kSigmaShrink (PTAM re-estimates sigma at
    // every iteration; restarting keeps Ceres's cost comparisons consistent within a solve).
    constexpr double kSigmaShrink = 0.7;
    int remaining = config.max_iterations;
    double sigma_used = sigma;
    for (int round = 0;; ++round) {
      options.max_num_iterations = remaining;
      ceres::Solver::Summary summary;
      ceres::Solve(options, &ceres_problem, &summary);
      if (round == 0) report.initial_cost = summary.initial_cost;
      report.final_cost = summary.final_cost;
      // summary.iterations holds iteration 0 (the starting point) and then one entry per LM step.
      const int its = std::max(0, static_cast<int>(summary.iterations.size()) - 1);
      report.iterations += its;
      remaining -= its;
      report.aborted = abort_callback.triggered();
      report.converged = summary.termination_type == ceres::CONVERGENCE;
      // USER_FAILURE is our abort: the state was written back every iteration, so it is usable.
      report.usable = summary.IsSolutionUsable() || report.aborted;
      report.solver_summary = summary.BriefReport();
      if (!report.usable || report.aborted || remaining <= 0 || !loss || !config.estimate_sigma ||
          round + 1 >= config.max_robust_rounds)
        break;
      norms.clear();
      for (size_t j = 0; j < n_obs; ++j) {
        const auto& o = problem.observations[j];
        if (excluded[j]) continue;
        const auto r = reprojection_residual(problem.camera(o.cam), geometry_internal::pose_from_params(poses[static_cast<size_t>(o.cam)].data()),
                                             points[static_cast<size_t>(o.point)], o.uv, o.sigma_px);
        if (r) norms.push_back(r->norm());
      }
      const double new_sigma = robust_sigma(norms, config);
      if (!(new_sigma < kSigmaShrink * sigma_used)) break;
      sigma_used = new_sigma;
      loss->Reset(make_loss(config, sigma_used).release(), ceres::TAKE_OWNERSHIP);
    }
    report.sigma_px = sigma_used;
  } else {
    report.converged = true;
    report.solver_summary = "nothing to optimise";
  }

  if (report.usable) {
    for (size_t k = 0; k < n_cams; ++k)
      if (cam_used[k] && !cam_fixed(static_cast<int>(k))) problem.T_c_w[k] = geometry_internal::pose_from_params(poses[k].data());
    for (size_t i = 0; i < n_points; ++i)
      if (point_used[i] && !point_fixed(static_cast<int>(i))) problem.p_w[i] = points[i];
  }

  // Final residuals, re-estimated sigma, outlier flags and RMS over the inliers.
  std::vector<double> final_norm(n_obs, 0.0);
  residual_norms(final_norm);
  const double final_sigma = robust_sigma(norms, config);
  const double gate2 = config.outlier_chi2 * final_sigma * final_sigma;
  double sum_start = 0.0, sum_final = 0.0;
  int n_in = 0;
  for (size_t j = 0; j < n_obs; ++j) {
    const bool outlier = excluded[j] || final_norm[j] * final_norm[j] > gate2;
    report.outlier[j] = outlier;
    if (outlier) {
      ++report.num_outliers;
      continue;
    }
    const double s = problem.observations[j].sigma_px;
    sum_start += start_norm[j] * start_norm[j] * s * s;
    sum_final += final_norm[j] * final_norm[j] * s * s;
    ++n_in;
  }
  if (n_in > 0) {
    report.initial_rms_px = std::sqrt(sum_start / n_in);
    report.final_rms_px = std::sqrt(sum_final / n_in);
  }
  report.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();
  return report;
}

Result<PoseRefinement> refine_pose(const Camera& camera, const SE3& T_c_w, const std::vector<Vec3>& p_w,
                                   const std::vector<Vec2>& uv, const std::vector<double>& sigma_px,
                                   const BAConfig& config, const std::atomic<bool>* abort_flag) {
  if (p_w.size() != uv.size())
    return make_error("", "refine_pose.uv", "expected one pixel per point (" + std::to_string(p_w.size()) +
                                                "), got " + std::to_string(uv.size()));
  if (!sigma_px.empty() && sigma_px.size() != p_w.size())
    return make_error("", "refine_pose.sigma_px", "expected empty or one sigma per point (" +
                                                      std::to_string(p_w.size()) + "), got " + std::to_string(sigma_px.size()));
  BAProblem problem;
  problem.T_c_w = {T_c_w};
  problem.p_w = p_w;
  problem.cameras = {camera};
  problem.cam_fixed = {false};
  problem.point_fixed.assign(p_w.size(), true);
  problem.observations.resize(p_w.size());
  for (size_t j = 0; j < p_w.size(); ++j) {
    auto& o = problem.observations[j];
    o.cam = 0;
    o.point = static_cast<int>(j);
    o.uv = uv[j];
    o.sigma_px = sigma_px.empty() ? 1.0 : sigma_px[j];
  }
  auto report = run_bundle_adjustment(problem, config, abort_flag);
  if (!report) return report.error();
  return PoseRefinement{problem.T_c_w[0], std::move(report.value())};
}

}  // namespace aeroptam
