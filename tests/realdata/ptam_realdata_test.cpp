// The PTAM core on the real sequences of ../shared/data, against their ground truth.
#include <gtest/gtest.h>

#include "aeroptam/eval/trajectory_eval.hpp"
#include "aeroptam/io/frame_source.hpp"
#include "aeroptam/system/config_yaml.hpp"
#include "aeroptam/system/system.hpp"
#include "aeroptam/testing/data.hpp"

namespace aeroptam {
namespace {

struct Run {
  std::vector<io::StampedPose> poses;
  int frames = 0;
  std::string last_message;
  int relocalisations = 0;
  int backfilled = 0;
  int maps = 1;
};

Run run_sequence(const std::filesystem::path& dir, system::SystemConfig cfg = {}) {
  Run out;
  auto input = io::open_input(dir.string(), std::nullopt);
  EXPECT_TRUE(input.ok()) << (input.ok() ? "" : input.error().message);
  if (!input.ok()) return out;
  cfg.deterministic = true;
  // As aeroptam run: a declared rolling shutter gets its readout estimated (unless cfg says).
  tracking::resolve_readout_estimation(cfg.tracker, input->calibration->shutter == io::Shutter::kRolling);
  auto sys = system::System::create(input->calibration->camera, cfg);
  EXPECT_TRUE(sys.ok());
  while (true) {
    auto f = input->source->next();
    EXPECT_TRUE(f.ok());
    if (!f.ok() || !f->has_value()) break;
    const auto r = (*sys)->process((*f)->grey, (*f)->t_s);
    // The initialisation's earlier frames are posed when the map exists (written before).
    // Poses in the first map's frame (a later map is joined to it: tracker.new_map_after_lost_s).
    for (const auto& [t, T_c_w] : r.backfilled) out.poses.push_back({t, r.S_w0_w.transform_pose(T_c_w.inverse())});
    out.backfilled += static_cast<int>(r.backfilled.size());
    if (r.T_c_w) out.poses.push_back({(*f)->t_s, r.S_w0_w.transform_pose(r.T_c_w->inverse())});
    if (!r.message.empty()) out.last_message = r.message;
    ++out.frames;
  }
  (*sys)->finish();
  out.relocalisations = (*sys)->relocalisations();
  out.maps = (*sys)->maps();
  return out;
}

eval::TrajectoryErrors errors_against_gt(const std::filesystem::path& dir, const Run& run) {
  auto gt = io::load_tum_trajectory(dir / "groundtruth.txt");
  EXPECT_TRUE(gt.ok());
  auto e = eval::evaluate(run.poses, *gt, {});
  EXPECT_TRUE(e.ok()) << (e.ok() ? "" : e.error().message);
  return e.ok() ? *e : eval::TrajectoryErrors{};
}

TEST(PtamRealData, TumFr1XyzTracksNearlyEveryFrameAccurately) {
  AEROPTAM_REQUIRE_SEQUENCE(dir, "tum_fr1_xyz_37");
  const auto run = run_sequence(dir);
  EXPECT_EQ(run.frames, 37);
  // PTAM's released code on the same frames: 32 of 37 frames, ATE 5.6 mm. Measured here: 37 (15
  // of them posed after the initialisation waited for parallax: 2.7 degrees at frame 15, when 30 %
  // of the trails were gone), ATE 4.0 mm (tracker seeds 1-6: 3.93-4.11 mm) with the readout of the
  // declared rolling shutter estimated while tracking (11 ms); 5.2-5.4 mm with one pose per image.
  EXPECT_GE(run.poses.size(), 33u);
  EXPECT_GE(run.backfilled, 10);
  const auto e = errors_against_gt(dir, run);
  EXPECT_LE(e.ate.rmse, 0.005) << "ATE " << e.ate.rmse;
  // The rotation must be right too (ATE only sees positions): initialised from ~1 degree of
  // parallax (frame 3), the map's depth distortion turned into 13 degrees of rotation error per
  // second; measured now 0.49 degrees.
  EXPECT_LT(e.rpe_rot_deg.rmse, 1.5) << "RPE rotation " << e.rpe_rot_deg.rmse << " deg over 1 s";
}

TEST(PtamRealData, TumFr1WithTheKinectsRollingShutterMeetsTheTarget) {
  AEROPTAM_REQUIRE_SEQUENCE(dir, "tum_fr1_xyz_37");
  // The shipped camera configuration (rolling shutter, a fixed 0.03 s readout, not estimated):
  // every tracked and backfilled frame's pose update sees each row from the pose moved on by its
  // exposure time.
  auto cfg = system::load_system_config(testing::source_dir() / "config" / "cameras" / "kinect_v1_rgb.yaml");
  ASSERT_TRUE(cfg.ok()) << cfg.error().message;
  ASSERT_GT(cfg->tracker.rolling_shutter_readout_s, 0.0);
  const auto run = run_sequence(dir, *cfg);
  EXPECT_GE(run.poses.size(), 33u);
  const auto e = errors_against_gt(dir, run);
  // Target <= 5 mm; measured 3.4 mm (session 16, tracker seeds 1-3: 3.41-3.54 mm).
  EXPECT_LE(e.ate.rmse, 0.005) << "ATE " << e.ate.rmse;
  EXPECT_LT(e.rpe_rot_deg.rmse, 1.5) << "RPE rotation " << e.rpe_rot_deg.rmse << " deg over 1 s";
}

TEST(PtamRealData, TumFr2DeskTracksMostFrames) {
  AEROPTAM_REQUIRE_SEQUENCE(dir, "tum_fr2_desk_20");
  const auto run = run_sequence(dir);
  EXPECT_EQ(run.frames, 20);
  // PTAM's code: 13 of 20, 19.7 mm. Measured here: 20 of 20 (4 posed before initialisation),
  // ATE 3.6 mm with the readout estimated (4.0 mm without; target 8 mm). From a static-camera start alone the first frame after the
  // initialisation (10 Hz, moving) is 46 mm off and the ATE 12.6 mm: that frame is not GOOD, so
  // the motion measured on the initialisation's posed frames is tried too.
  EXPECT_GE(run.poses.size(), 18u);
  const auto e = errors_against_gt(dir, run);
  EXPECT_LT(e.ate.rmse, 0.008) << "ATE " << e.ate.rmse;
  EXPECT_LT(e.ate.max, 0.02) << "worst frame " << e.ate.max;
  EXPECT_LT(e.rpe_rot_deg.rmse, 2.0) << "RPE rotation " << e.rpe_rot_deg.rmse << " deg over 1 s";
}

TEST(PtamRealData, EurocStaticCameraDoesNotInitialiseAndSaysSo) {
  AEROPTAM_REQUIRE_SEQUENCE(dir, "euroc_v101_micro");
  const auto run = run_sequence(dir);
  EXPECT_EQ(run.frames, 95);
  // The MAV stands still: no parallax, so no map and no (drifting) pose at all.
  EXPECT_TRUE(run.poses.empty());
  EXPECT_NE(run.last_message.find("waiting for parallax"), std::string::npos) << run.last_message;
}

TEST(PtamRealData, CrazyflieOfficeTracksMostOfTheCarriedFlight) {
  AEROPTAM_REQUIRE_SEQUENCE(dir, "crazyflie_fpv_office_147");
  const auto run = run_sequence(dir);
  EXPECT_EQ(run.frames, 147);
  // PTAM's code: 78 of 147. Target >= 120; measured 146 (9 of them posed before initialisation).
  EXPECT_GE(run.poses.size(), 120u);
}

TEST(PtamRealData, CrazyflieHallwayStartsANewMapAfterTheTurnAndJoinsIt) {
  AEROPTAM_REQUIRE_SEQUENCE(dir, "crazyflie_fpv_hallway_91");
  const auto run = run_sequence(dir);
  EXPECT_EQ(run.frames, 91);
  // PTAM's code: 49 of 91, ATE 1.33 m against the drone's onboard estimate. The map is lost in the
  // left turn at frame 47 and nothing of it is seen again: a new map is started after 1 s lost and
  // joined to the old one. Measured 81 frames with a pose (46 before), ATE 0.38 m over 8.8 m.
  EXPECT_GE(run.poses.size(), 80u);
  EXPECT_EQ(run.maps, 2);
  const auto e = errors_against_gt(dir, run);
  EXPECT_LT(e.ate.rmse, 0.5) << "ATE " << e.ate.rmse;
}

}  // namespace
}  // namespace aeroptam
