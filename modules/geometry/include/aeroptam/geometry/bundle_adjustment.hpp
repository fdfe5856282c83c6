#pragma once
// Bundle adjustment (cameras + points) and motion-only pose refinement on plain data, with Ceres.
//
// Responsible for: minimising the robustified reprojection error of pixel observations over
// camera poses T_c_w and world points p_w (some of either held fixed), with an abort flag that
// stops the solve between iterations (the mapper sets it when a new keyframe arrives), and
// flagging outlier observations after the solve.
// Not responsible for: choosing which keyframes/points take part (local vs global BA is the
// mapper's choice), deleting outliers from the map, or threading (the caller's thread runs the
// solve; Ceres runs single-threaded so results are deterministic).
//
// Model (PTAM's, Klein & Murray 2007 section 6.3): observation j of point i in camera k,
//   r_j = (project_k(T_c_w[k] * p_w[i]) - uv_j) / sigma_j          (whitened, "pixels at level 0")
//   cost = 1/2 sum_j rho(|r_j|^2)
// with project_k the camera model (distortion included) and sigma_j = 2^level (PTAM: noise grows
// with the pyramid level scale). Poses are updated on the left: T <- exp(delta) * T with
// delta = (upsilon, omega) translation first, as in aeroptam/core/lie.hpp.
#include <atomic>
#include <string>
#include <vector>

#include "aeroptam/core/camera.hpp"
#include "aeroptam/core/lie.hpp"
#include "aeroptam/core/result.hpp"
#include "aeroptam/core/types.hpp"

namespace aeroptam {

/// One BA problem; run_bundle_adjustment updates T_c_w and p_w in place.
struct BAProblem {
  struct Observation {
    int cam = 0;            ///< Index into T_c_w.
    int point = 0;          ///< Index into p_w.
    Vec2 uv = Vec2::Zero(); ///< Measured pixel in the camera's (distorted) image, level-0 pixels.
    double sigma_px = 1.0;  ///< Measurement std-dev, level-0 pixels (PTAM: 2^pyramid level).
  };
  std::vector<SE3> T_c_w;   ///< Camera poses, world to camera.
  std::vector<Vec3> p_w;    ///< Points, world frame.
  /// Either one camera shared by every pose, or one per pose (same size as T_c_w).
  std::vector<Camera> cameras;
  std::vector<Observation> observations;
  /// Same size as T_c_w (true: held fixed; fix at least one for the gauge), or empty: all free.
  std::vector<bool> cam_fixed;
  /// Same size as p_w, or empty: all free.
  std::vector<bool> point_fixed;

  /// Camera of pose k (handles the shared-camera case). k must be valid.
  const Camera& camera(int k) const { return cameras.size() == 1 ? cameras[0] : cameras[static_cast<size_t>(k)]; }
  /// Error naming the first bad field or observation (index out of range, sigma <= 0, sizes).
  Status validate() const;
};

enum class RobustLoss { kNone, kHuber, kCauchy, kTukey };
/// Linear solver for the normal equations. kAuto: DENSE_SCHUR up to dense_schur_max_cameras free
/// cameras, then SPARSE_SCHUR (SuiteSparse, else Eigen sparse), else ITERATIVE_SCHUR; problems
/// without free points or without free cameras use a (sparse or dense) normal-equation solver.
enum class BALinearSolver { kAuto, kDenseSchur, kSparseSchur, kIterativeSchur };

struct BAConfig {
  /// Levenberg-Marquardt iterations (PTAM: 20 for local BA).
  int max_iterations = 20;
  /// Relative decrease of the cost below which Ceres stops.
  double function_tolerance = 1e-6;
  /// Max-norm of the gradient below which Ceres stops.
  double gradient_tolerance = 1e-10;
  /// Relative step size below which Ceres stops (PTAM: squared update < 1e-6).
  double parameter_tolerance = 1e-8;
  /// Initial LM trust region radius (1 / lambda; PTAM's lambda0 = 1e-4).
  double initial_trust_region_radius = 1e4;

  /// Robust loss on the whitened residual (PTAM: Tukey).
  RobustLoss loss = RobustLoss::kTukey;
  /// Loss scale a, as a multiple of the noise sigma: Huber/Cauchy's a, Tukey's cut-off (weight
  /// zero beyond a). 4.6851 is Tukey's 95%-efficiency constant (PTAM), Huber's is 1.345, Cauchy's
  /// 2.385.
  double loss_scale = 4.6851;
  /// When true, sigma = max(min_sigma_px, 1.4826 * median |r|) of the starting residuals (PTAM's
  /// robust estimate); when false sigma = 1 (the observations' sigma_px are taken as exact).
  bool estimate_sigma = true;
  /// With estimate_sigma: after a solve, sigma is re-estimated from the current residuals and,
  /// when it shrank below 0.7 of the value used, the solve restarts with the smaller loss scale
  /// (within the same max_iterations budget), at most this many solves in all. PTAM re-estimates
  /// sigma at every iteration; restarting keeps each Ceres solve's cost comparisons consistent.
  int max_robust_rounds = 3;
  /// Lower bound of the estimated sigma, whitened pixels (PTAM: 0.4).
  double min_sigma_px = 0.4;
  /// After the solve, an observation is an outlier when |r|^2 > outlier_chi2 * sigma^2, with sigma
  /// re-estimated from the final residuals as above (5.991: 95% of a 2-dof chi-square).
  double outlier_chi2 = 5.991;

  BALinearSolver linear_solver = BALinearSolver::kAuto;
  /// kAuto uses DENSE_SCHUR up to this many free cameras.
  int dense_schur_max_cameras = 60;
  /// Ceres threads. 1 keeps results bit-identical run to run (deterministic replays).
  int num_threads = 1;

  /// Error naming the first bad field, or success.
  Status validate() const;
};

struct BAReport {
  double initial_cost = 0;      ///< Ceres cost 1/2 sum rho(|r|^2) at the start (first round's loss).
  double final_cost = 0;        ///< ... and at the end (last round's loss scale).
  /// RMS reprojection error in pixels (not whitened) over the observations that are not flagged
  /// as outliers at the end, before and after the solve.
  double initial_rms_px = 0;
  double final_rms_px = 0;
  int iterations = 0;           ///< LM iterations run (0 when aborted before the first).
  bool aborted = false;         ///< Stopped by the abort flag (the progress so far is kept).
  bool converged = false;       ///< Ceres reported convergence (a tolerance was met).
  bool usable = true;           ///< False when Ceres failed (poses/points are then unchanged).
  double sigma_px = 1;          ///< Noise sigma of the last round's loss scale (whitened pixels).
  /// One flag per observation: outlier after the solve, or excluded because the point did not
  /// project (behind the camera / outside the model) at the start.
  std::vector<bool> outlier;
  int num_outliers = 0;
  double time_ms = 0;           ///< Wall time of the whole call.
  std::string solver_summary;   ///< Ceres's one-line summary (for logs).
};

/// Runs LM bundle adjustment on `problem` in place (poses and points of free blocks change).
/// `abort_flag`, when given, is read between iterations (at every Ceres iteration callback,
/// including the one before the first iteration); once true the solve stops and keeps the state
/// of the last completed iteration. Bad input (see BAProblem::validate, BAConfig::validate)
/// returns an Error and leaves the problem untouched. Thread: the caller's; problem must not be
/// touched by others meanwhile; the flag may be set from any thread.
Result<BAReport> run_bundle_adjustment(BAProblem& problem, const BAConfig& config,
                                       const std::atomic<bool>* abort_flag = nullptr);

/// Motion-only BA: refines one camera pose T_c_w against fixed points with the same residual,
/// loss and outlier rule as run_bundle_adjustment (used after PnP by the relocaliser and
/// for pose refinement). p_w, uv and sigma_px have one entry per observation (sigma_px may be
/// empty: all 1).
struct PoseRefinement {
  SE3 T_c_w;
  BAReport report;
};
Result<PoseRefinement> refine_pose(const Camera& camera, const SE3& T_c_w,
                                   const std::vector<Vec3>& p_w, const std::vector<Vec2>& uv,
                                   const std::vector<double>& sigma_px, const BAConfig& config,
                                   const std::atomic<bool>* abort_flag = nullptr);

/// The BA residual of one observation and its analytic Jacobians (exposed for tests and for
/// callers that build their own solvers): r = (project(T_c_w * p_w) - uv) / sigma_px,
///   J_pose  = dr/d(delta) for T_c_w <- exp(delta) * T_c_w = J_proj [I | -hat(p_c)] / sigma,
///   J_point = dr/d(p_w) = J_proj R / sigma,
/// with J_proj = d(project)/d(p_c) from Camera::project. nullopt when the point does not project.
std::optional<Vec2> reprojection_residual(const Camera& camera, const SE3& T_c_w, const Vec3& p_w,
                                          const Vec2& uv, double sigma_px, Mat26* J_pose = nullptr,
                                          Mat23* J_point = nullptr);

}  // namespace aeroptam
