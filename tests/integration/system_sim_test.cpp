// End-to-end runs of the PTAM core on short simulated flights with exact ground truth.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

#include <unistd.h>

#include <gtest/gtest.h>

#include "aeroptam/eval/trajectory_eval.hpp"
#include "aeroptam/image/pyramid.hpp"
#include "aeroptam/io/frame_source.hpp"
#include "aeroptam/map/inbox.hpp"
#include "aeroptam/mapping/mapper.hpp"
#include "aeroptam/sim/sequence.hpp"
#include "aeroptam/system/system.hpp"
#include "aeroptam/testing/data.hpp"
#include "aeroptam/tracking/tracker.hpp"

namespace aeroptam {
namespace {

struct RunResult {
  std::vector<io::StampedPose> poses;
  int frames = 0;
  int first_tracked = -1;
  std::string trajectory_text;  // exact text, for determinism checks
  std::vector<tracking::FrameResult> results;  // every processed frame's result
  int relocalisations = 0;
  int maps = 0;
  std::shared_ptr<const map::MapSnapshot> map;  // the final map
  mapping::MapperStats mapper;                   // after finish()
};

// Renders `flight` of `scene` (default the meeting room) once into a cache folder.
std::filesystem::path simulated(const std::string& flight, int max_frames, const std::vector<std::pair<double, double>>& blackouts = {},
                                sim::LightMode light = sim::LightMode::kNormal, const std::string& scene_name = "meeting-room") {
  std::string name = "aeroptam_systest_" + scene_name + "_" + flight + "_" + std::to_string(max_frames);
  if (light == sim::LightMode::kDim) name += "_dim";
  for (const auto& b : blackouts) name += "_b" + std::to_string(static_cast<int>(b.first * 10));
  const auto dir = std::filesystem::temp_directory_path() / name;
  if (std::filesystem::exists(dir / "frames.txt")) return dir;
  auto scene = sim::load_builtin_scene(scene_name);
  EXPECT_TRUE(scene.ok());
  auto fl = sim::make_flight(flight, *scene, 1);
  EXPECT_TRUE(fl.ok()) << (fl.ok() ? "" : fl.error().message);
  auto cam = sim::default_camera("radtan");
  EXPECT_TRUE(cam.ok());
  sim::SequenceOptions opt;
  opt.light = light;
  opt.max_frames = max_frames;
  opt.blackouts = blackouts;
  // Test processes run in parallel (ctest -j) and may render the same flight: each renders into
  // its own folder, the first rename wins and the others drop theirs.
  const auto tmp = dir.string() + ".tmp" + std::to_string(::getpid());
  std::filesystem::remove_all(tmp);
  auto summary = sim::write_sequence(*scene, *fl, *cam, opt, tmp);
  EXPECT_TRUE(summary.ok()) << (summary.ok() ? "" : summary.error().message);
  std::error_code ec;
  std::filesystem::rename(tmp, dir, ec);
  if (ec) {
    EXPECT_TRUE(std::filesystem::exists(dir / "frames.txt")) << "cannot rename " << tmp << ": " << ec.message();
    std::filesystem::remove_all(tmp);
  }
  return dir;
}

// Runs the system on `seq`, from frame `skip` on (the frames before it are read and dropped).
RunResult run_system(const std::filesystem::path& seq, const system::SystemConfig& cfg, int skip = 0) {
  RunResult out;
  auto input = io::open_input(seq.string(), std::nullopt);
  EXPECT_TRUE(input.ok()) << (input.ok() ? "" : input.error().message);
  auto sys = system::System::create(input->calibration->camera, cfg);
  EXPECT_TRUE(sys.ok());
  std::ostringstream text;
  while (true) {
    auto f = input->source->next();
    EXPECT_TRUE(f.ok());
    if (!f.ok() || !f->has_value()) break;
    if (skip > 0) {
      --skip;
      continue;
    }
    const auto& r = out.results.emplace_back((*sys)->process((*f)->grey, (*f)->t_s));
    if (r.T_c_w) {
      const SE3 T_w_c = r.S_w0_w.transform_pose(r.T_c_w->inverse());
      out.poses.push_back({(*f)->t_s, T_w_c});
      if (out.first_tracked < 0) out.first_tracked = out.frames;
      const auto& q = T_w_c.so3().quaternion();
      text.precision(17);
      text << (*f)->t_s << ' ' << T_w_c.translation().transpose() << ' ' << q.coeffs().transpose() << '\n';
    }
    ++out.frames;
  }
  (*sys)->finish();
  out.trajectory_text = text.str();
  out.relocalisations = (*sys)->relocalisations();
  out.maps = (*sys)->maps();
  out.map = (*sys)->map_snapshot();
  out.mapper = (*sys)->mapper_stats();
  return out;
}

std::vector<io::StampedPose> ground_truth(const std::filesystem::path& seq) {
  auto gt = io::load_tum_trajectory(seq / "groundtruth.txt");
  EXPECT_TRUE(gt.ok());
  return gt.ok() ? *gt : std::vector<io::StampedPose>{};
}

system::SystemConfig deterministic_config() {
  system::SystemConfig cfg;
  cfg.deterministic = true;
  return cfg;
}

// The checks on a simulated flight: initialised within the first 2 s (60 frames at 30 Hz,
// no key press), at least `tracked` of the frames after that with a pose, Sim3-aligned ATE
// against the exact ground truth below `max_ate` of the path flown.
void expect_tracked_accurately(const RunResult& r, const std::filesystem::path& seq, double tracked, double max_ate) {
  ASSERT_GE(r.first_tracked, 0);
  EXPECT_LT(r.first_tracked, 60);
  EXPECT_GE(static_cast<double>(r.poses.size()), tracked * (r.frames - r.first_tracked));
  auto err = eval::evaluate(r.poses, ground_truth(seq), {});
  ASSERT_TRUE(err.ok()) << err.error().message;
  EXPECT_LT(err->ate.rmse, max_ate * err->gt_path_length) << "ATE " << err->ate.rmse << " m over " << err->gt_path_length << " m";
}

// The target on a whole normal-light flight of `frames` frames, as the tracker study
// counts it: one map, initialised within 2 s, >= 98 % of the frames after that with a pose, ATE
// <= 0.5 % of the path. Empty when met, else what missed.
std::string whole_flight_miss(const RunResult& r, const std::filesystem::path& seq, int frames) {
  std::ostringstream why;
  auto err = eval::evaluate(r.poses, ground_truth(seq), {});
  const double ate = err.ok() ? err->ate.rmse / err->gt_path_length : 1.0;
  if (r.frames != frames) why << r.frames << " of " << frames << " frames read; ";
  if (r.maps != 1) why << r.maps << " maps; ";
  if (r.first_tracked < 0 || r.first_tracked >= 60) why << "first pose at frame " << r.first_tracked << "; ";
  if (static_cast<double>(r.poses.size()) < 0.98 * (r.frames - r.first_tracked))
    why << r.poses.size() << " of " << r.frames << " frames with a pose; ";
  if (!(ate < 0.005)) why << "ATE " << 100 * ate << " % of the path; ";
  return why.str();
}

// A whole normal-light flight within the target on one tracker seed.
void expect_whole_flight_on_one_map(const std::string& scene, const std::string& flight, int frames, std::uint32_t seed = 1) {
  const auto seq = simulated(flight, frames, {}, sim::LightMode::kNormal, scene);
  auto cfg = deterministic_config();
  cfg.tracker.seed = seed;
  EXPECT_EQ(whole_flight_miss(run_system(seq, cfg), seq, frames), "");
}

// ... and on at least two of tracker seeds 1-3 (single runs of the long flights are chaotic: a
// rounding difference moves a keyframe by a frame).
void expect_two_of_three_seeds_on_one_map(const std::string& scene, const std::string& flight, int frames,
                                          const system::SystemConfig& base = deterministic_config()) {
  const auto seq = simulated(flight, frames, {}, sim::LightMode::kNormal, scene);
  int met = 0;
  std::ostringstream log;
  for (std::uint32_t seed = 1; seed <= 3; ++seed) {
    auto cfg = base;
    cfg.tracker.seed = seed;
    const std::string miss = whole_flight_miss(run_system(seq, cfg), seq, frames);
    met += miss.empty() ? 1 : 0;
    log << "seed " << seed << ": " << (miss.empty() ? "met" : miss) << "\n";
  }
  EXPECT_GE(met, 2) << log.str();
}

TEST(SystemSim, SurveyFlightInitialisesEarlyAndTracksAccurately) {
  const auto seq = simulated("survey", 240);
  const auto r = run_system(seq, deterministic_config());
  ASSERT_EQ(r.frames, 240);
  // Measured: 0.71% of the path over these 8 s (2.8% before the coarse stage yielded to a good
  // prediction; the whole 24 s flight: 0.46%, the target being 0.5%).
  expect_tracked_accurately(r, seq, 0.98, 0.015);
}

// The whole hallway flight: 1 m/s down the corridor, a stop 0.45 m from the end wall, a left turn
// on the spot into the side corridor and on along it. The turn gives no baseline; the keyframes
// taken as the view turns (tracker.keyframe_turn_deg) carry the map into the side corridor, with
// points of low parallax (mapper.uncertain_min_parallax_deg) whose depth uncertainty the pose
// update weighs. Measured (the CLI, seeds 1-6): 706 of 706 frames, one map, 0.16-0.35 %
// (session 15, before the coarse pose was compared with the prediction: 704-705 frames,
// 0.18-0.21 %); session 13 (neither): 706 frames, 0.14-0.19 %; without
// the turn keyframes 683 frames, 2.0 % (lost in the turn, then DODGY on ~20 points along the side
// corridor with no keyframe).
TEST(SystemSim, KeyframesTakenWhileTurningCarryTheMapRoundTheHallwayCorner) {
  expect_two_of_three_seeds_on_one_map("hallway", "corridor-corner", 706);
}

// The whole atrium corner approach: it ends hovering 0.45 m from a bare wall whose keyframes have
// 0-27 corners above PTAM's Shi-Tomasi floor at level 0. Those keyframes (few points measured)
// get weak candidates too (fast.candidate_min_count, tracker.weak_candidates_below_measurements).
// Measured: 647 of 647 frames, ATE 0.20 % of the path (tracker seeds 2, 3: 0.28, 0.16 %); without
// them 546 frames, 2.3 % (lost at the wall, then a new map).
TEST(SystemSim, WeakCandidatesCarryTheMapUpToTheBareWallOfTheAtriumCorner) {
  expect_whole_flight_on_one_map("atrium", "corner-approach", 647);
}

// The whole chair approach: braking to a hover 0.4 m from a chair back, then turning 50 degrees
// next to it. The coarse levels find 3-12 % of their points there while 60-80 fine-level matches
// agree with the pose: consistent matches keep those frames from BAD
// (tracker.consistent_min_inliers) and the coarse stage, whose levels do not see the map, is
// skipped at that slow speed (coarse_min_previous_ratio); where the coarse stage still runs, the
// fine stage from the motion model's prediction keeps the frames its pose loses
// (retry_without_coarse). Tracker seed 3: 584 of 584 frames with a pose, ATE 0.25 % of the path.
// Without the consistency rule 551 frames (lost in the turn, a second map), 2.4 %; without the
// coarse skip 510 (481 tracked, lost for 2.4 s), 0.85 %; without the retry 546, 11.3 %.
TEST(SystemSim, ConsistentMatchesAndNoBlindCoarseStageCarryTheChairApproachThroughItsTurn) {
  expect_whole_flight_on_one_map("meeting-room", "approach-chairs", 584, 3);
}

// The whole atrium pillars pass ends with a yaw on the spot past the pillars. That yaw runs the
// coarse stage on every frame, and on some its pose, from a few dozen coarse-level matches, is
// wrong by 1-1.6 degrees and still GOOD (frame 685: 102 inliers, 154 the frame before); the fine
// stage from it cannot undo that with its 5 px radius, and the next keyframes keep the error.
// The fine stage from the prediction runs too and its pose is kept when more of its matches fit
// (tracker.coarse_compare_prediction). Measured (the CLI, tracker seeds 1-12): 754 of 754 frames,
// 0.11-0.16 %; without the comparison seed 4 (this test) moved 0.5 m in the yaw, 1.17 %, and
// seeds 1-12 met the target on 9.
TEST(SystemSim, ThePredictionOverrulesAWrongCoarsePoseInThePillarsPassFinalYaw) {
  expect_whole_flight_on_one_map("atrium", "pillars-pass", 754, 4);
}

// The whole desk pass: a 90-degree turn on the spot towards the desks leaves the map with no
// baseline; tracking is lost and a new map starts as the drone slides along the desks. The join
// takes the rotation over the lost frames from matched corners and the unit from the old map's
// points in the new first view. Measured (tracker seed 1): 583 frames tracked (the CLI poses 634,
// with the new map's initialisation frames), 2 maps, ATE 2.25 % of the path (the CLI, seeds 2, 3:
// 1.2, 2.5 %); with the thumbnail rotation and the two views' depths 16.6 % (12.4, 13.6 %).
// Without the points' depth uncertainty and the coarse pose's comparison with the prediction
// (session 13's defaults; with either the map holds through the turn), where the join decides
// the ATE.
TEST(SystemSim, TheNewMapAfterTheTurnToTheDesksJoinsTheOldOneInItsScene) {
  const auto seq = simulated("pass-desks", 667, {}, sim::LightMode::kNormal, "meeting-room");
  auto cfg = deterministic_config();
  cfg.mapper.point_depth_sigma_px = 0.0;
  cfg.tracker.coarse_compare_prediction = false;
  const auto r = run_system(seq, cfg);
  ASSERT_EQ(r.frames, 667);
  EXPECT_EQ(r.maps, 2);
  expect_tracked_accurately(r, seq, 0.9, 0.035);
}

// The same pass by default: the points' depth uncertainty in the pose update
// (mapper.point_depth_sigma_px): the turn's points, triangulated from the lever arm's centimetres,
// no longer pull the camera's position, and the map holds through the turn. Measured (the CLI,
// tracker seeds 1-12): 666-667 of 667 frames in one map at 0.09-0.20 % on eleven seeds; seed 10 is
// lost in the turn (633 frames, 2 maps, 1.81 %).
TEST(SystemSim, WithTheDepthUncertaintyTheDeskPassKeepsOneMapThroughTheTurn) {
  expect_two_of_three_seeds_on_one_map("meeting-room", "pass-desks", 667);
}

// The three tracker options that are off by default (README, issue 4): each must still track the
// survey from initialisation to the end; dropping the matches whose sub-pixel refinement ran away
// and the energy gate must make it more accurate than the default's 0.71 %.
TEST(SystemSim, DroppingDivergedMatchesTracksTheSurveyWithinTheTarget) {
  const auto seq = simulated("survey", 240);
  auto cfg = deterministic_config();
  cfg.tracker.drop_diverged = true;
  // Measured: 0.27 % of the path (default: 0.71 %); the target is 0.5 %.
  expect_tracked_accurately(run_system(seq, cfg), seq, 0.98, 0.005);
}

// The detection mask (tracker.fast.mask) over the left 40 % of the image: the survey still
// initialises and tracks, and nothing of the map comes from the masked part: no point's source
// pixel (a sub-pixel position may leave its corner by up to a level-3 pixel, 8 level-0 pixels)
// and no keyframe's mapper candidate lies in it.
TEST(SystemSim, NothingOfTheMapComesFromTheMaskedPartOfTheImage) {
  const auto seq = simulated("survey", 240);
  auto cfg = deterministic_config();
  constexpr int kMaskRight = 256;
  cfg.tracker.fast.mask = {{0, 0, kMaskRight, 1000}};
  const auto r = run_system(seq, cfg);
  expect_tracked_accurately(r, seq, 0.98, 0.015);
  ASSERT_TRUE(r.map);
  int points = 0;
  for (const auto& p : r.map->points) {
    if (p.bad) continue;
    ++points;
    EXPECT_GE(p.source_uv.x(), kMaskRight - 8.0) << "point " << p.id;
  }
  EXPECT_GT(points, 200);
  // The keyframes' mapper candidates (corners) are all outside it.
  for (const auto& kf : r.map->keyframes) {
    for (int l = 0; l < kf.features->candidates.num_levels; ++l) {
      for (const auto& c : kf.features->candidates.levels[static_cast<size_t>(l)])
        EXPECT_GE(image::level_to_zero(Vec2(c.pos.x, c.pos.y), l).x(), kMaskRight) << "keyframe " << kf.id << " level " << l;
    }
  }
  // Without the mask the map does use that part of the image.
  const auto plain = run_system(seq, deterministic_config());
  int left = 0;
  for (const auto& p : plain.map->points) left += !p.bad && p.source_uv.x() < kMaskRight - 8.0;
  EXPECT_GT(left, 50);
}

TEST(SystemSim, RotationEstimatorKeepsTrackingTheSurvey) {
  const auto seq = simulated("survey", 240);
  auto cfg = deterministic_config();
  cfg.tracker.rotation_estimator = true;
  // Measured: 0.74 % of the path (default: 0.71 %).
  expect_tracked_accurately(run_system(seq, cfg), seq, 0.98, 0.015);
}

TEST(SystemSim, EnergyGateTracksTheSurveyWithinTheTarget) {
  const auto seq = simulated("survey", 240);
  auto cfg = deterministic_config();
  cfg.tracker.find.max_zmssd_per_energy = 0.7;
  // Measured: 0.28 % of the path (default: 0.71 %).
  expect_tracked_accurately(run_system(seq, cfg), seq, 0.98, 0.005);
}

TEST(SystemSim, DeterministicModeGivesIdenticalTrajectories) {
  const auto seq = simulated("survey", 120);
  const auto a = run_system(seq, deterministic_config());
  const auto b = run_system(seq, deterministic_config());
  ASSERT_FALSE(a.poses.empty());
  EXPECT_EQ(a.trajectory_text, b.trajectory_text);
}

TEST(SystemSim, TwoSystemsInOneProcessAreIndependent) {
  const auto seq = simulated("survey", 120);
  auto input1 = io::open_input(seq.string(), std::nullopt);
  auto input2 = io::open_input(seq.string(), std::nullopt);
  ASSERT_TRUE(input1.ok() && input2.ok());
  auto s1 = system::System::create(input1->calibration->camera, deterministic_config());
  auto s2 = system::System::create(input2->calibration->camera, deterministic_config());
  ASSERT_TRUE(s1.ok() && s2.ok());
  int same = 0, tracked = 0;
  // Interleave the two systems frame by frame; each must behave as if alone.
  while (true) {
    auto f1 = input1->source->next();
    auto f2 = input2->source->next();
    ASSERT_TRUE(f1.ok() && f2.ok());
    if (!f1->has_value() || !f2->has_value()) break;
    const auto r1 = (*s1)->process((*f1)->grey, (*f1)->t_s);
    const auto r2 = (*s2)->process((*f2)->grey, (*f2)->t_s);
    if (r1.T_c_w && r2.T_c_w) {
      ++tracked;
      same += (r1.T_c_w->matrix() - r2.T_c_w->matrix()).norm() == 0.0 ? 1 : 0;
    }
  }
  EXPECT_GT(tracked, 50);
  EXPECT_EQ(same, tracked);
  const auto alone = run_system(seq, deterministic_config());
  EXPECT_EQ(static_cast<int>(alone.poses.size()), tracked);
}

TEST(SystemSim, ThreadedMappingTracksTheSameFlight) {
  // Mapping on its own thread, paced so that each frame waits for queued keyframes to be taken
  // in (bundle adjustment runs beside tracking): as accurate as the deterministic run, whatever
  // the machine's load (sanitizers, other tests on the other core).
  const auto seq = simulated("survey", 240);
  system::SystemConfig cfg;
  cfg.deterministic = false;
  cfg.pace_to_mapper = true;
  const auto r = run_system(seq, cfg);
  expect_tracked_accurately(r, seq, 0.9, 0.04);
  // The initialisation's frames are posed once, on the frame where the tracker first sees the
  // map: older frames in time order (the second view's own pose included, as the map was built
  // from an older frame than the one that sees it), none of them tracked.
  int with_backfill = 0;
  for (size_t f = 0; f < r.results.size(); ++f) {
    const auto& b = r.results[f].backfilled;
    if (b.empty()) continue;
    ++with_backfill;
    EXPECT_GE(b.size(), 20u);
    for (size_t i = 0; i < b.size(); ++i) {
      EXPECT_LT(b[i].first, r.results[f].t);
      if (i > 0) {
        EXPECT_GT(b[i].first, b[i - 1].first);
      }
    }
    for (size_t g = 0; g < f; ++g) {
      EXPECT_FALSE(r.results[g].T_c_w.has_value()) << g;
    }
  }
  EXPECT_EQ(with_backfill, 1);
  // How the mapper kept up: paced, no keyframe waits behind another, none is deferred, and every
  // proposed keyframe (all after the initial two) was taken in once, with its latency measured.
  EXPECT_EQ(r.mapper.max_queue, 1);
  for (const auto& f : r.results) EXPECT_FALSE(f.keyframe_deferred) << f.index;
  ASSERT_EQ(r.maps, 1);
  ASSERT_GE(r.map->keyframes.size(), 4u);
  EXPECT_EQ(r.mapper.keyframe_latency_s.size(), r.map->keyframes.size() - 2);
  const auto proposed = std::count_if(r.results.begin(), r.results.end(), [](const auto& f) { return f.keyframe_proposed; });
  EXPECT_EQ(static_cast<size_t>(proposed), r.mapper.keyframe_latency_s.size());
  EXPECT_EQ(r.mapper.keyframes_dropped, 0);
  for (double l : r.mapper.keyframe_latency_s) EXPECT_TRUE(l > 0 && l < 60) << l;
  EXPECT_GT(r.mapper.busy_s, 0.0);
}

TEST(SystemSim, ThreadedFreeRunningKeepsAConsistentMap) {
  // Free-running threads, frames as fast as the tracker takes them: how far the mapper keeps up
  // depends on the machine, so only what must hold at any speed is asserted (the map is built,
  // every pose is finite, finish() joins the thread with a final bundle adjustment).
  const auto seq = simulated("survey", 240);
  system::SystemConfig cfg;
  cfg.deterministic = false;
  auto input = io::open_input(seq.string(), std::nullopt);
  ASSERT_TRUE(input.ok());
  auto sys = system::System::create(input->calibration->camera, cfg);
  ASSERT_TRUE(sys.ok());
  int frames = 0, posed = 0, proposed = 0;
  while (true) {
    auto f = input->source->next();
    ASSERT_TRUE(f.ok());
    if (!f->has_value()) break;
    const auto res = (*sys)->process((*f)->grey, (*f)->t_s);
    proposed += res.keyframe_proposed ? 1 : 0;
    if (res.T_c_w) {
      ++posed;
      EXPECT_TRUE(res.T_c_w->matrix().allFinite()) << "frame " << frames;
    }
    ++frames;
  }
  (*sys)->finish();
  EXPECT_EQ(frames, 240);
  EXPECT_GT(posed, 0);
  const auto snap = (*sys)->map_snapshot();
  EXPECT_GE(snap->keyframes.size(), 2u);
  EXPECT_GT(snap->points.size(), 50u);
  for (const auto& p : snap->points) EXPECT_TRUE(p.p_w.allFinite());
  const auto stats = (*sys)->mapper_stats();
  EXPECT_GE(stats.global_ba_runs, 1);
  // Whatever the speed, every proposed keyframe was taken in (with its latency) or dropped for a
  // new map, once.
  EXPECT_EQ(static_cast<size_t>(proposed), stats.keyframe_latency_s.size() + static_cast<size_t>(stats.keyframes_dropped));
}

// A mapper inbox that reports a full queue on demand, passing everything else on.
class GatedInbox final : public map::MapperInbox {
 public:
  explicit GatedInbox(map::MapperInbox& inner) : inner_(inner) {}
  bool full = false;
  int submitted_while_full = 0;
  void submit_initialisation(map::InitialMapProposal p) override { inner_.submit_initialisation(std::move(p)); }
  bool submit_keyframe(map::KeyFrameProposal p) override {
    submitted_while_full += full ? 1 : 0;
    return inner_.submit_keyframe(std::move(p));
  }
  bool queue_full() const override { return full || inner_.queue_full(); }
  map::InitState init_state() const override { return inner_.init_state(); }
  std::string init_failure() const override { return inner_.init_failure(); }
  void acknowledge_init_failure() override { inner_.acknowledge_init_failure(); }
  void request_new_map() override { inner_.request_new_map(); }
  bool cancel_new_map() override { return inner_.cancel_new_map(); }

 private:
  map::MapperInbox& inner_;
};

TEST(SystemSim, AFullMapperQueueDefersTheDueKeyframeToTheFirstFrameWithRoom) {
  // The tracker's side of a mapper that does not keep up (PTAM's rule): while the queue is full a
  // due keyframe is not proposed but reported deferred, frame after frame; the first frame with
  // room proposes it.
  const auto seq = simulated("survey", 240);
  auto input = io::open_input(seq.string(), std::nullopt);
  ASSERT_TRUE(input.ok());
  const Camera camera = input->calibration->camera;
  const system::SystemConfig cfg = deterministic_config();
  map::Map map(camera);
  mapping::Mapper mapper(map, cfg.mapper, /*deterministic=*/true);
  GatedInbox inbox(mapper);
  tracking::Tracker tracker(camera, cfg.tracker, map, inbox);
  int frame = 0, first_proposal = -1, deferred_in_gate = 0, proposed_in_gate = 0, first_after_gate = -1;
  constexpr int kGateFrames = 45;
  while (true) {
    auto f = input->source->next();
    ASSERT_TRUE(f.ok());
    if (!f->has_value()) break;
    const bool gated = first_proposal >= 0 && frame > first_proposal && frame <= first_proposal + kGateFrames;
    inbox.full = gated;
    const auto r = tracker.track(tracker.prepare((*f)->grey, (*f)->t_s));
    if (first_proposal < 0 && r.keyframe_proposed) first_proposal = frame;
    if (gated) {
      deferred_in_gate += r.keyframe_deferred ? 1 : 0;
      proposed_in_gate += r.keyframe_proposed ? 1 : 0;
    } else {
      EXPECT_FALSE(r.keyframe_deferred) << frame;
      if (first_proposal >= 0 && frame > first_proposal + kGateFrames && first_after_gate < 0 && r.keyframe_proposed)
        first_after_gate = frame;
    }
    ++frame;
  }
  ASSERT_GE(first_proposal, 0) << "no keyframe after the initial map";
  EXPECT_EQ(proposed_in_gate, 0);
  EXPECT_EQ(inbox.submitted_while_full, 0);
  EXPECT_GE(deferred_in_gate, 10);  // 1.5 s of the survey's flight: a keyframe falls due in it
  EXPECT_EQ(first_after_gate, first_proposal + kGateFrames + 1);
}

}  // namespace
}  // namespace aeroptam

namespace aeroptam {
namespace {
TEST(SystemSim, RecoversWithinTenFramesAfterOneSecondOfBlackFrames) {
  // Frames 180..209 (6 s to 7 s) are black: noise only.
  const auto seq = simulated("survey", 300, {{6.0, 1.0}});
  const RunResult run = run_system(seq, deterministic_config());
  const auto& results = run.results;
  ASSERT_EQ(results.size(), 300u);
  // No pose is claimed for the black frames once the tracker has noticed (a few frames).
  int posed_in_blackout = 0;
  for (int i = 185; i < 210; ++i) posed_in_blackout += results[static_cast<size_t>(i)].T_c_w ? 1 : 0;
  EXPECT_EQ(posed_in_blackout, 0);
  // Tracking is back within 10 frames of the view returning (frame 210), through relocalisation.
  int back = -1;
  for (int i = 210; i < 300; ++i) {
    if (results[static_cast<size_t>(i)].T_c_w) {
      back = i;
      break;
    }
  }
  ASSERT_GE(back, 210);
  EXPECT_LE(back, 220);
  EXPECT_GE(run.relocalisations, 1);
}

TEST(SystemSim, RelocalisesIntoTheOldMapWhileSeekingANewOneAfterALongBlackout) {
  // Frames 180..239 (6 s to 8 s) are black: after 1 s lost the tracker seeks a new map, but the
  // view returns to the mapped room, so relocalisation into the old map wins and the old map stays.
  const auto seq = simulated("survey", 330, {{6.0, 2.0}});
  const RunResult run = run_system(seq, deterministic_config());
  const auto& results = run.results;
  ASSERT_EQ(results.size(), 330u);
  int asked = -1;
  for (int i = 180; i < 240 && asked < 0; ++i) asked = results[static_cast<size_t>(i)].new_map ? i : -1;
  EXPECT_GE(asked, 200) << "a new map is sought after about 1 s lost";
  int back = -1;
  for (int i = 240; i < 330 && back < 0; ++i) back = results[static_cast<size_t>(i)].T_c_w ? i : -1;
  ASSERT_GE(back, 240);
  EXPECT_LE(back, 250);
  EXPECT_TRUE(results[static_cast<size_t>(back)].relocalised);
  EXPECT_EQ(run.maps, 1);
  EXPECT_EQ(results.back().map_id, 0);
}

// Issue 5: the dim meeting room (the paper's setting), first 8 s of the approach to the chairs.
system::SystemConfig with_policy(fast::FastPolicy policy) {
  auto cfg = deterministic_config();
  cfg.tracker.corner_policy.policy = policy;
  return cfg;
}

double good_fraction(const std::vector<tracking::FrameResult>& results) {
  int from = -1, good = 0;
  for (size_t i = 0; i < results.size(); ++i) {
    if (from < 0 && results[i].T_c_w) from = static_cast<int>(i);
    if (from >= 0 && results[i].status == tracking::TrackingStatus::kGood) ++good;
  }
  return from < 0 ? 0.0 : static_cast<double>(good) / static_cast<double>(results.size() - static_cast<size_t>(from));
}

TEST(SystemSimDim, AdaptiveThresholdsKeepTrackingGoodWhereFixedOnesFail) {
  const auto seq = simulated("approach-chairs", 240, {}, sim::LightMode::kDim);
  const auto adaptive = run_system(seq, with_policy(fast::FastPolicy::adaptive)).results;
  const auto fixed = run_system(seq, with_policy(fast::FastPolicy::fixed)).results;
  ASSERT_EQ(adaptive.size(), 240u);
  ASSERT_EQ(fixed.size(), 240u);
  auto posed = [](const std::vector<tracking::FrameResult>& rs) {
    return std::count_if(rs.begin(), rs.end(), [](const tracking::FrameResult& r) { return r.T_c_w.has_value(); });
  };
  // Measured with the dim-light energy gate (tracker.dim_max_zmssd_per_energy 1.0): adaptive 198
  // of 240 frames with a pose (after initialising at frame 30), 87 % of them GOOD (the gate makes
  // the closest frames DODGY); PTAM's fixed thresholds 87, 1 % GOOD. Without the dim gate: 210,
  // all GOOD, against 159, none GOOD.
  EXPECT_GE(posed(adaptive), 190);
  EXPECT_GE(good_fraction(adaptive), 0.80);
  EXPECT_LT(posed(fixed), posed(adaptive) - 30);
  EXPECT_LT(good_fraction(fixed), 0.5);
  // And the adaptive map is the more accurate one (measured 4.1 % of the path vs 12.6 %).
  std::vector<io::StampedPose> poses;
  for (const auto& r : adaptive)
    if (r.T_c_w) poses.push_back({r.t, r.T_c_w->inverse()});
  auto err = eval::evaluate(poses, ground_truth(seq), {});
  ASSERT_TRUE(err.ok()) << err.error().message;
  EXPECT_LT(err->ate.rmse, 0.07 * err->gt_path_length) << "ATE " << err->ate.rmse << " m over " << err->gt_path_length << " m";
}

TEST(SystemSimDim, InitialisesFromAStartInTheHover) {
  // Started at frame 90 (3 s: hovering before the flight to the chairs), the reference frame is
  // taken in the hover and its trails gain little parallax once the forward flight begins (the
  // ones that would leave the image first). The initialiser restarts its reference once half of
  // the trails are gone and initialises within 2.5 s (measured: at frame 132, 42 frames in).
  const auto seq = simulated("approach-chairs", 240, {}, sim::LightMode::kDim);
  const auto r = run_system(seq, deterministic_config(), 90);
  ASSERT_EQ(r.frames, 150);
  ASSERT_GE(r.first_tracked, 0) << "did not initialise";
  // Without the restart: frame 192, 102 frames in.
  EXPECT_LT(r.first_tracked, 75);
  EXPECT_GE(static_cast<double>(r.poses.size()), 0.9 * (r.frames - r.first_tracked));
}
// The initialisation's earlier frames: the reference and every frame between it and the second
// view get a pose once the map exists, in time order before the first tracked one, as accurate as
// tracked poses; waiting for 5 degrees of parallax takes the second view later than the first
// acceptable solution (which has 3 degrees here), with more parallax, and loses no pose.
TEST(SystemSim, InitialisationPosesTheFramesBeforeTheMapExisted) {
  const auto seq = simulated("survey", 120);
  auto run_with = [&](double preferred_parallax_deg) {
    auto cfg = deterministic_config();
    cfg.tracker.initialiser.preferred_parallax_deg = preferred_parallax_deg;
    return run_system(seq, cfg);
  };
  const auto waited = run_with(5.0);
  const auto first = run_with(0.0);
  for (const RunResult* r : {&waited, &first}) {
    ASSERT_GE(r->first_tracked, 0);
    const auto& init = r->results[static_cast<size_t>(r->first_tracked)];
    ASSERT_TRUE(init.initialised_here);
    // Every frame from the reference on has a pose (the reference was the first frame here).
    ASSERT_EQ(static_cast<int>(init.backfilled.size()), r->first_tracked) << init.message;
    for (size_t i = 0; i < init.backfilled.size(); ++i) {
      EXPECT_EQ(init.backfilled[i].first, r->results[i].t);
      EXPECT_FALSE(r->results[i].T_c_w.has_value());
    }
    for (size_t f = 0; f < r->results.size(); ++f) {
      if (f != static_cast<size_t>(r->first_tracked)) {
        EXPECT_TRUE(r->results[f].backfilled.empty()) << f;
      }
    }
    // The backfilled poses against the truth, aligned together with the tracked ones.
    std::vector<io::StampedPose> all;
    for (const auto& [t, T_c_w] : init.backfilled) all.push_back({t, T_c_w.inverse()});
    all.insert(all.end(), r->poses.begin(), r->poses.end());
    auto err = eval::evaluate(all, ground_truth(seq), {});
    ASSERT_TRUE(err.ok()) << err.error().message;
    EXPECT_LT(err->ate.rmse, 0.015 * err->gt_path_length) << "ATE " << err->ate.rmse << " m over " << err->gt_path_length;
    for (size_t i = 0; i < init.backfilled.size(); ++i)
      EXPECT_LT(err->ate_per_pose[i], 0.02 * err->gt_path_length) << "backfilled frame " << i;
  }
  EXPECT_GT(waited.first_tracked, first.first_tracked);
  // "... median parallax X deg ...": more than the first acceptable solution had (the wait ends
  // at 5 degrees, after defer_max_s or when 30 % of the trails are gone).
  auto parallax = [](const RunResult& r) {
    const std::string& msg = r.results[static_cast<size_t>(r.first_tracked)].message;
    EXPECT_NE(msg.find("earlier frames posed"), std::string::npos) << msg;
    const auto at = msg.find("median parallax ");
    return at == std::string::npos ? 0.0 : std::stod(msg.substr(at + 16));
  };
  const double p_first = parallax(first);
  EXPECT_GE(p_first, 3.0);
  EXPECT_GT(parallax(waited), p_first + 0.5);
}

TEST(SystemSim, NoHistoryKeptMeansNoEarlierPoses) {
  const auto seq = simulated("survey", 120);
  auto cfg = deterministic_config();
  cfg.tracker.initialiser.history_max_frames = 0;
  const auto r = run_system(seq, cfg);
  ASSERT_GE(r.first_tracked, 0);
  // Only the reference (the first keyframe's own pose) is known without the trails' history.
  EXPECT_EQ(r.results[static_cast<size_t>(r.first_tracked)].backfilled.size(), 1u);
}
}  // namespace
}  // namespace aeroptam
