// aeroptam eval EST GT: accuracy of an estimated trajectory against ground truth.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "aeroptam/eval/trajectory_eval.hpp"
#include "aeroptam/io/groundtruth.hpp"
#include "commands.hpp"

namespace aeroptam::app {
namespace {

struct EvalArgs {
  std::string est;
  std::string gt;
  bool json = false;
  std::string plot;
  std::string errors;
  std::string align = "sim3";
  double max_dt = 0.02;
  double rpe_delta = 1.0;
};

Result<std::vector<io::StampedPose>> load_any(const std::string& path) {
  if (path.size() > 4 && path.substr(path.size() - 4) == ".csv") return io::load_euroc_groundtruth(path, std::nullopt);
  return io::load_tum_trajectory(path);
}

int fail(const Error& e) {
  std::fprintf(stderr, "aeroptam: error: %s\n", e.message.c_str());
  return 1;
}

int run_eval(const EvalArgs& a) {
  auto est = load_any(a.est);
  if (!est) return fail(est.error());
  auto gt = load_any(a.gt);
  if (!gt) return fail(gt.error());
  auto alignment = eval::parse_alignment(a.align);
  if (!alignment) return fail(alignment.error());
  eval::EvalOptions opt;
  opt.alignment = *alignment;
  opt.max_dt_s = a.max_dt;
  opt.rpe_delta_s = a.rpe_delta;
  auto r = eval::evaluate(*est, *gt, opt);
  if (!r) return fail(make_error(a.est, "", r.error().message));
  if (!a.plot.empty()) {
    if (auto st = eval::write_top_view(a.plot, *r, "aeroptam eval: " + a.est); !st) return fail(st.error());
  }
  if (!a.errors.empty()) {
    std::ofstream out(a.errors);
    out << "t,ate,est_x,est_y,est_z,gt_x,gt_y,gt_z\n";
    for (size_t i = 0; i < r->t.size(); ++i) {
      const Vec3& e = r->p_est_aligned[i];
      const Vec3& g = r->p_gt[i];
      out << fmt::format("{:.6f},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n", r->t[i], r->ate_per_pose[i], e.x(),
                         e.y(), e.z(), g.x(), g.y(), g.z());
    }
    if (!out.flush()) return fail(make_error(a.errors, "", "cannot write the per-pose errors"));
  }
  if (a.json) {
    auto stats = [](const eval::ErrorStats& s) {
      return nlohmann::json{{"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median}, {"max", s.max}, {"count", s.count}};
    };
    nlohmann::json j = {
        {"estimate", a.est},
        {"ground_truth", a.gt},
        {"alignment", a.align},
        {"estimated", r->estimated},
        {"ground_truth_poses", r->ground_truth},
        {"matched", r->matched},
        {"scale", r->scale},
        {"ate_rmse_m", r->ate.rmse},
        {"ate_mean_m", r->ate.mean},
        {"ate_median_m", r->ate.median},
        {"ate_max_m", r->ate.max},
        {"gt_path_length_m", r->gt_path_length},
        {"rpe_delta_s", a.rpe_delta},
        {"rpe_trans_m", stats(r->rpe_trans)},
        {"rpe_rot_deg", stats(r->rpe_rot_deg)},
        {"rpe_frame_trans_m", stats(r->rpe_frame_trans)},
        {"rpe_frame_rot_deg", stats(r->rpe_frame_rot_deg)},
    };
    std::cout << j.dump() << "\n";
  } else {
    std::cout << fmt::format("matched        {} of {} estimated ({} ground-truth poses)\n", r->matched, r->estimated,
                             r->ground_truth)
              << fmt::format("alignment      {}  scale {:.6f}\n", a.align, r->scale)
              << fmt::format("ATE            rmse {:.6f}  median {:.6f}  mean {:.6f}  max {:.6f}  (gt units)\n",
                             r->ate.rmse, r->ate.median, r->ate.mean, r->ate.max)
              << fmt::format("RPE {:.2g} s      trans rmse {:.6f}  rot rmse {:.4f} deg  ({} pairs)\n", a.rpe_delta,
                             r->rpe_trans.rmse, r->rpe_rot_deg.rmse, r->rpe_trans.count)
              << fmt::format("RPE per frame  trans rmse {:.6f}  rot rmse {:.4f} deg\n", r->rpe_frame_trans.rmse,
                             r->rpe_frame_rot_deg.rmse)
              << fmt::format("gt path        {:.4f}\n", r->gt_path_length);
    if (!a.plot.empty()) std::cout << "plot           " << a.plot << "\n";
  }
  return 0;
}

}  // namespace

void register_eval(CLI::App& app, Action& action) {
  auto args = std::make_shared<EvalArgs>();
  auto* cmd = app.add_subcommand("eval", "Accuracy of an estimated trajectory (TUM) against ground truth (TUM or EuRoC csv)");
  cmd->add_option("EST", args->est, "estimated trajectory, TUM format (t tx ty tz qx qy qz qw)")->required();
  cmd->add_option("GT", args->gt, "ground truth: TUM format, or EuRoC state_groundtruth_estimate0/data.csv")->required();
  cmd->add_flag("--json", args->json, "print one JSON object");
  cmd->add_option("--plot", args->plot, "draw a top view of estimate vs ground truth (.svg or .png)");
  cmd->add_option("--errors", args->errors,
                  "write the matched poses' errors as CSV: t, ate, aligned estimate xyz, ground truth xyz");
  cmd->add_option("--align", args->align, "sim3 (monocular default), se3 or none")->capture_default_str();
  cmd->add_option("--max-dt", args->max_dt, "association tolerance in seconds")->capture_default_str();
  cmd->add_option("--rpe-delta", args->rpe_delta, "time span of the relative pose error in seconds")->capture_default_str();
  cmd->callback([args, &action] { action = [args] { return run_eval(*args); }; });
}

}  // namespace aeroptam::app
