// `aeroptam run` as a user runs it: the outputs of a short simulated flight, deterministic
// reruns, the effective config loaded back, the rolling-shutter note, and bad input ending with
// one error line with what was tracked written out.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "aeroptam/testing/cli.hpp"
#include "aeroptam/testing/data.hpp"

namespace fs = std::filesystem;

namespace {

using aeroptam::testing::CliRun;
using aeroptam::testing::data_lines;
using aeroptam::testing::one_error_line;
using aeroptam::testing::slurp;

CliRun run(const std::string& args, const fs::path& dir) { return aeroptam::testing::run_cli(args, dir); }
std::string q(const fs::path& p) { return aeroptam::testing::shell_quote(p.string()); }

// A 3 s normal-light flight at 320x180 (the map initialises after about 1 s), rendered into the
// test's own folder.
fs::path render_flight(const fs::path& dir) {
  const CliRun r = run("simulate --light normal --size 320x180 --frames 90 --quiet --out " + q(dir / "flight"), dir);
  EXPECT_EQ(r.code, 0) << r.err;
  return dir / "flight";
}

nlohmann::json read_json(const fs::path& p) {
  const std::string text = slurp(p);
  auto j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  EXPECT_FALSE(j.is_discarded()) << p << ": " << text;
  return j;
}

TEST(RunCli, WritesEveryOutputOnTheInputsTimestampsAndRerunsIdentically) {
  AEROPTAM_REQUIRE_BIN();
  const fs::path dir = aeroptam::testing::temp_dir();
  const fs::path flight = render_flight(dir);
  const CliRun r = run("run " + q(flight) + " --out " + q(dir / "a") + " --deterministic", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"trajectory.txt", "frames.csv", "map.ply", "keyframes.txt", "config.yaml", "run.json",
                        "obstacles.jsonl", "warnings.jsonl", "report.html"})
    EXPECT_TRUE(fs::exists(dir / "a" / f)) << f;

  const nlohmann::json j = read_json(dir / "a" / "run.json");
  EXPECT_EQ(j["frames"], 90);
  EXPECT_EQ(j["error"], "");
  const int tracked = j["tracked_frames"];
  const int posed = j["posed_frames"];
  EXPECT_GT(tracked, 45);  // initialised within about 1 s of the 3
  EXPECT_NEAR(j["tracked_fraction"].get<double>(), tracked / 90.0, 1e-12);
  EXPECT_GE(j["init_frame"].get<int>(), 0);
  EXPECT_GE(j["keyframes"].get<int>(), 2);
  EXPECT_GT(j["map_points"].get<int>(), 50);
  EXPECT_EQ(j["relocalisations"], 0);
  for (const char* k : {"median", "p95", "max"}) EXPECT_GT(j["tracking_ms"][k].get<double>(), 0.0) << k;
  EXPECT_GT(j["wall_s"].get<double>(), 0.0);
  // Mapping inline: nothing queued, nothing waited for.
  EXPECT_EQ(j["mapper"]["keyframes_taken_in"], 0);
  EXPECT_EQ(j["mapper"]["max_queue"], 0);
  EXPECT_EQ(j["mapper"]["keyframes_deferred"], 0);
  EXPECT_EQ(r.out.find("mapper:"), std::string::npos) << r.out;

  // Every line of trajectory.txt is a frame of the input, at its timestamp, in order.
  std::set<long long> input_us;
  for (const auto& line : data_lines(flight / "frames.txt")) input_us.insert(std::llround(std::stod(line) * 1e6));
  const auto traj = data_lines(dir / "a" / "trajectory.txt");
  EXPECT_EQ(static_cast<int>(traj.size()), posed);
  long long previous = -1;
  for (const auto& line : traj) {
    std::istringstream in(line);
    double t = 0, v = 0;
    int fields = 0;
    in >> t;
    while (in >> v) ++fields;
    EXPECT_EQ(fields, 7) << line;  // tx ty tz qx qy qz qw
    const long long us = std::llround(t * 1e6);
    EXPECT_TRUE(input_us.count(us)) << "not an input timestamp: " << line;
    EXPECT_GT(us, previous) << line;
    previous = us;
  }
  EXPECT_EQ(data_lines(dir / "a" / "frames.csv").size(), 91u);  // header + one row per frame

  // aeroptam info reads the same input: 90 frames and the simulator's declared global shutter.
  const CliRun info = run("info " + q(flight), dir);
  ASSERT_EQ(info.code, 0) << info.err;
  EXPECT_NE(info.out.find("frames:       90 of 320x180"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("shutter:      global"), std::string::npos) << info.out;

  // Deterministic: a second run, and a run with the written effective config, give the same poses.
  const CliRun again = run("run " + q(flight) + " --out " + q(dir / "b") + " --deterministic --quiet", dir);
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(slurp(dir / "a" / "trajectory.txt"), slurp(dir / "b" / "trajectory.txt"));
  const CliRun loaded = run("run " + q(flight) + " --out " + q(dir / "c") + " --deterministic --quiet --config " +
                                q(dir / "a" / "config.yaml"),
                            dir);
  ASSERT_EQ(loaded.code, 0) << loaded.err;
  EXPECT_EQ(slurp(dir / "a" / "trajectory.txt"), slurp(dir / "c" / "trajectory.txt"));
  EXPECT_EQ(slurp(dir / "a" / "config.yaml"), slurp(dir / "c" / "config.yaml"));

  // Mapping on its thread (paced: each frame waits for the queued keyframes): run.json and the
  // summary say how the mapper kept up; every keyframe after the initial two went through the
  // queue, alone in it.
  const CliRun paced = run("run " + q(flight) + " --out " + q(dir / "p") + " --pace", dir);
  ASSERT_EQ(paced.code, 0) << paced.err;
  const nlohmann::json p = read_json(dir / "p" / "run.json");
  const auto& m = p["mapper"];
  ASSERT_GT(p["keyframes"].get<int>(), 2) << p;
  ASSERT_EQ(p["maps"], 1) << p;
  EXPECT_EQ(m["keyframes_taken_in"].get<int>(), p["keyframes"].get<int>() - 2) << m;
  EXPECT_EQ(m["max_queue"], 1) << m;
  EXPECT_EQ(m["keyframes_dropped"], 0) << m;
  EXPECT_EQ(m["keyframes_deferred"], 0) << m;
  EXPECT_GT(m["busy_s"].get<double>(), 0.0) << m;
  EXPECT_GE(m["keyframe_latency_ms"]["max"].get<double>(), m["keyframe_latency_ms"]["median"].get<double>()) << m;
  const std::string line = "mapper: " + std::to_string(m["keyframes_taken_in"].get<int>()) + " keyframes taken in ";
  EXPECT_NE(paced.out.find(line), std::string::npos) << paced.out;
}

TEST(RunCli, ADeclaredRollingShutterGetsItsReadoutEstimatedOrANoteWhenThatIsOff) {
  AEROPTAM_REQUIRE_BIN();
  const fs::path dir = aeroptam::testing::temp_dir();
  const fs::path flight = render_flight(dir);
  // The simulator renders a global shutter and its calib.yaml says so; the same camera declared
  // rolling gets its readout estimated, and the estimate must find (about) none: the truth.
  const std::string calib = slurp(flight / "calib.yaml");
  const std::string global = "shutter: global";
  const auto at = calib.find(global);
  ASSERT_NE(at, std::string::npos) << calib;
  std::ofstream(dir / "rolling.yaml") << calib.substr(0, at) << "shutter: rolling (a remark)" << calib.substr(at + global.size());
  const std::string base = "run " + q(flight) + " --deterministic --calib " + q(dir / "rolling.yaml");
  const CliRun estimated = run(base + " --out " + q(dir / "a"), dir);
  ASSERT_EQ(estimated.code, 0) << estimated.err;
  EXPECT_NE(estimated.out.find("rolling shutter: readout estimated"), std::string::npos) << estimated.out;
  const nlohmann::json a = read_json(dir / "a" / "run.json");
  EXPECT_EQ(a["rolling_shutter"]["estimated"], true) << a.dump();
  EXPECT_GE(a["rolling_shutter"]["readout_s"].get<double>(), 0.0);
  EXPECT_LT(a["rolling_shutter"]["readout_s"].get<double>(), 0.002) << "a global-shutter camera's readout";
  EXPECT_NE(slurp(dir / "a" / "config.yaml").find("rolling_shutter_estimate: on"), std::string::npos);
  // Estimation off: one pose per image, and the summary says so.
  std::ofstream(dir / "off.yaml") << "tracker:\n  rolling_shutter_estimate: off\n";
  const CliRun noted = run(base + " --out " + q(dir / "b") + " --config " + q(dir / "off.yaml"), dir);
  ASSERT_EQ(noted.code, 0) << noted.err;
  EXPECT_NE(noted.out.find("declares a rolling shutter"), std::string::npos) << noted.out;
  EXPECT_NE(noted.out.find("rolling.yaml"), std::string::npos) << noted.out;
  EXPECT_EQ(read_json(dir / "b" / "run.json")["rolling_shutter"]["estimated"], false);
  // A fixed readout: no note, the readout as given.
  std::ofstream(dir / "fixed.yaml") << "tracker:\n  rolling_shutter_estimate: off\n  rolling_shutter_readout_s: 0.005\n";
  const CliRun fixed = run(base + " --out " + q(dir / "c") + " --config " + q(dir / "fixed.yaml"), dir);
  ASSERT_EQ(fixed.code, 0) << fixed.err;
  EXPECT_EQ(fixed.out.find("rolling shutter"), std::string::npos) << fixed.out;
  EXPECT_DOUBLE_EQ(read_json(dir / "c" / "run.json")["rolling_shutter"]["readout_s"].get<double>(), 0.005);
  // Declared global: nothing estimated, no note, and the same trajectory as estimation off.
  const CliRun plain = run("run " + q(flight) + " --deterministic --out " + q(dir / "d"), dir);
  ASSERT_EQ(plain.code, 0) << plain.err;
  EXPECT_EQ(plain.out.find("rolling shutter"), std::string::npos) << plain.out;
  EXPECT_EQ(read_json(dir / "d" / "run.json")["rolling_shutter"]["estimated"], false);
  EXPECT_EQ(slurp(dir / "d" / "trajectory.txt"), slurp(dir / "b" / "trajectory.txt"));
  // A bad value names the field.
  std::ofstream(dir / "bad.yaml") << "tracker:\n  rolling_shutter_estimate: sometimes\n";
  const CliRun bad = run(base + " --out " + q(dir / "e") + " --config " + q(dir / "bad.yaml"), dir);
  EXPECT_TRUE(aeroptam::testing::one_error_line(bad, {"bad.yaml", "rolling_shutter_estimate", "off, on or auto"}));
}

TEST(RunCli, BadInputEndsWithOneErrorLineAndWhatWasTrackedWrittenOut) {
  AEROPTAM_REQUIRE_BIN();
  const fs::path dir = aeroptam::testing::temp_dir();
  const fs::path flight = render_flight(dir);

  // Too short to initialise: the error names the input and the frames; the outputs are written,
  // and run.json says the same.
  const CliRun short_run = run("run " + q(flight) + " --out " + q(dir / "short") + " --deterministic --max-frames 10", dir);
  EXPECT_TRUE(one_error_line(short_run, {"the input ended after 10 frames without initialising the map"}));
  const nlohmann::json j = read_json(dir / "short" / "run.json");
  EXPECT_EQ(j["frames"], 10);
  EXPECT_EQ(j["init_frame"], -1);
  EXPECT_NE(j["error"].get<std::string>().find("without initialising"), std::string::npos) << j.dump();
  EXPECT_EQ(data_lines(dir / "short" / "frames.csv").size(), 11u);
  for (const char* f : {"trajectory.txt", "config.yaml", "map.ply", "keyframes.txt", "report.html"})
    EXPECT_TRUE(fs::exists(dir / "short" / f)) << f;

  // A calibration that does not fit the images: the image, its size and the calibration's.
  std::string calib = slurp(flight / "calib.yaml");
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"width: 320", "width: 640"}, {"height: 180", "height: 480"}}) {
    const auto at = calib.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    calib = calib.substr(0, at) + to + calib.substr(at + from.size());
  }
  std::ofstream(dir / "big.yaml") << calib;
  const CliRun big = run("run " + q(flight) + " --out " + q(dir / "big") + " --calib " + q(dir / "big.yaml"), dir);
  EXPECT_TRUE(one_error_line(big, {"000000.png", "320x180", "640x480", "big.yaml"}));
  EXPECT_TRUE(fs::exists(dir / "big" / "run.json"));

  // No calibration next to the input.
  fs::create_directories(dir / "nocalib");
  fs::copy_file(flight / "frames.txt", dir / "nocalib" / "frames.txt");
  const CliRun nocalib = run("run " + q(dir / "nocalib") + " --out " + q(dir / "nc"), dir);
  EXPECT_TRUE(one_error_line(nocalib, {"nocalib", "no calibration found"}));

  // A bad config value: the file and the field.
  std::ofstream(dir / "bad.yaml") << "tracker:\n  fine_max_points: 5\n";
  const CliRun bad = run("run " + q(flight) + " --out " + q(dir / "bc") + " --config " + q(dir / "bad.yaml"), dir);
  EXPECT_TRUE(one_error_line(bad, {"bad.yaml", "fine_max_points", "at least 10"}));

  // --paused without the ground station (nothing could resume it): refused before any output.
  const CliRun paused = run("run " + q(flight) + " --out " + q(dir / "p") + " --paused", dir);
  EXPECT_TRUE(one_error_line(paused, {"--paused", "--serve"}));
  EXPECT_FALSE(fs::exists(dir / "p" / "trajectory.txt"));

  // A missing input.
  const CliRun missing = run("run " + q(dir / "does_not_exist") + " --out " + q(dir / "m"), dir);
  EXPECT_TRUE(one_error_line(missing, {"does_not_exist", "no such file"}));

  // Command-line mistakes are one line too: conflicting modes, a frame count below 1.
  EXPECT_TRUE(one_error_line(run("run " + q(flight) + " --out " + q(dir / "x") + " --deterministic --pace", dir),
                             {"aeroptam: error:", "--deterministic excludes --pace"}));
  EXPECT_TRUE(one_error_line(run("run " + q(flight) + " --out " + q(dir / "x") + " --max-frames 0", dir),
                             {"aeroptam: error:", "--max-frames", "not in range 1 to"}));
  // Settings whose values would not track at all or exhaust memory: the field and the range.
  std::ofstream(dir / "iter.yaml") << "tracker:\n  pose: {iterations: -5}\n";
  EXPECT_TRUE(one_error_line(run("run " + q(flight) + " --out " + q(dir / "x") + " --config " + q(dir / "iter.yaml"), dir),
                             {"iter.yaml", "pose.iterations", "1..1000"}));
  std::ofstream(dir / "klt.yaml") << "tracker:\n  initialiser: {klt_window: 100000}\n";
  EXPECT_TRUE(one_error_line(run("run " + q(flight) + " --out " + q(dir / "x") + " --config " + q(dir / "klt.yaml"), dir),
                             {"klt.yaml", "initialiser.klt_window", "5..101"}));
  EXPECT_FALSE(fs::exists(dir / "x"));
}

}  // namespace
