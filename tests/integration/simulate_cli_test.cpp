// `aeroptam simulate` end to end: defaults, the files it writes, byte-identical reruns, and one-line
// errors for bad input. The binary comes from $AEROPTAM_BIN (set by CMake for integration tests).
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "aeroptam/testing/cli.hpp"
#include "aeroptam/testing/data.hpp"

namespace {

namespace fs = std::filesystem;

using aeroptam::testing::CliRun;
using aeroptam::testing::slurp;
CliRun run(const std::string& args, const fs::path& dir) { return aeroptam::testing::run_cli(args, dir); }
#define REQUIRE_BIN() AEROPTAM_REQUIRE_BIN()

using aeroptam::testing::one_error_line;

TEST(SimulateCli, DefaultsWriteTheDimApproachOfTheMeetingRoom) {
  REQUIRE_BIN();
  const fs::path dir = aeroptam::testing::temp_dir();
  const CliRun r = run("simulate --out '" + (dir / "a").string() + "' --size 160x90 --frames 6", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"frames.txt", "groundtruth.txt", "calib.yaml", "obstacles.yaml", "truth.csv", "flight.csv", "sim.yaml",
                        "images/000000.png", "images/000005.png"})
    EXPECT_TRUE(fs::exists(dir / "a" / f)) << f;
  EXPECT_FALSE(fs::exists(dir / "a" / "images/000006.png"));
  const std::string sim = slurp(dir / "a" / "sim.yaml");
  EXPECT_NE(sim.find("scene_name: \"meeting-room\""), std::string::npos) << sim;
  EXPECT_NE(sim.find("flight: \"approach-chairs\""), std::string::npos) << sim;
  EXPECT_NE(sim.find("light: dim"), std::string::npos) << sim;
  EXPECT_NE(r.out.find("6 frames"), std::string::npos) << r.out;

  // The same arguments give byte-identical files.
  const CliRun again = run("simulate --out '" + (dir / "b").string() + "' --size 160x90 --frames 6 --quiet", dir);
  ASSERT_EQ(again.code, 0) << again.err;
  for (const auto& e : fs::recursive_directory_iterator(dir / "a")) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), dir / "a");
    EXPECT_EQ(slurp(e.path()), slurp(dir / "b" / rel)) << rel;
  }
}

TEST(SimulateCli, OtherScenesLightsAndOptions) {
  REQUIRE_BIN();
  const fs::path dir = aeroptam::testing::temp_dir();
  const CliRun r = run("simulate --scene hallway --light normal --out '" + (dir / "h").string() +
                        "' --size 96x54 --rate 5 --frames 4 --camera-model atan --blur 2 --exposure-jitter 0.05 "
                        "--blackout 0.2:0.3 --seed 9 --quiet",
                    dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string calib = slurp(dir / "h" / "calib.yaml");
  EXPECT_NE(calib.find("distortion_model: atan"), std::string::npos) << calib;
  EXPECT_NE(calib.find("rate_hz: 5"), std::string::npos) << calib;
  EXPECT_NE(slurp(dir / "h" / "frames.txt").find("0.600000 images/000003.png"), std::string::npos);
  const CliRun list = run("simulate --list", dir);
  ASSERT_EQ(list.code, 0) << list.err;
  for (const char* s : {"meeting-room", "hallway", "atrium", "approach-chairs (default)", "corridor-corner", "pillars-pass"})
    EXPECT_NE(list.out.find(s), std::string::npos) << s;
}

TEST(SimulateCli, BadInputEndsWithOneErrorLine) {
  REQUIRE_BIN();
  const fs::path dir = aeroptam::testing::temp_dir();
  const std::string out = " --out '" + (dir / "x").string() + "'";
  EXPECT_TRUE(one_error_line(run("simulate --light bright" + out, dir), {"--light", "bright"}));
  EXPECT_TRUE(one_error_line(run("simulate --size 640by360" + out, dir), {"--size", "640by360"}));
  EXPECT_TRUE(one_error_line(run("simulate --scene basement" + out, dir), {"basement", "meeting-room"}));
  EXPECT_TRUE(one_error_line(run("simulate --flight barrel-roll" + out, dir), {"barrel-roll", "approach-chairs"}));
  EXPECT_TRUE(one_error_line(run("simulate --camera-model fisheye" + out, dir), {"--camera-model", "fisheye"}));
  EXPECT_TRUE(one_error_line(run("simulate --blackout 3" + out, dir), {"--blackout"}));
  EXPECT_TRUE(one_error_line(run("simulate --size 160x90", dir), {"--out"}));
  // A scene file with a negative size: the file, its line and the field.
  const fs::path bad = dir / "bad-scene.yaml";
  std::ofstream(bad) << "name: bad\nmaterials:\n  paint: {texture: paint}\nobjects:\n  - name: box\n    parts:\n"
                        "      - box: {centre: [0, 0, 0], size: [1, -1, 1]}\n        material: paint\n"
                        "lighting: {normal: {ambient: 0.1}, dim: {ambient: 0.01}}\n"
                        "flights: {hop: {start: {position: [2, 0, 0.05]}, steps: [{hover: 1}]}}\n";
  EXPECT_TRUE(one_error_line(run("simulate --scene-file '" + bad.string() + "'" + out, dir),
                             {"bad-scene.yaml", "line 7", "objects[0].parts[0].box.size[1]", "positive"}));
  // A flight of a trillion seconds: refused at once instead of checked for hours.
  std::string hover = slurp(bad);
  hover.replace(hover.find("[1, -1, 1]"), 10, "[1, 1, 1]");
  hover.replace(hover.find("{hover: 1}"), 10, "{hover: 1e12}");
  std::ofstream(dir / "long.yaml") << hover;
  EXPECT_TRUE(one_error_line(run("simulate --scene-file '" + (dir / "long.yaml").string() + "'" + out, dir),
                             {"long.yaml", "flights.hop", "expected at most 3600 s"}));
  // A folder of the user's is not written into; nothing in it is lost.
  fs::create_directories(dir / "mine");
  std::ofstream(dir / "mine" / "notes.txt") << "keep";
  EXPECT_TRUE(one_error_line(run("simulate --size 64x36 --frames 2 --quiet --out '" + (dir / "mine").string() + "'", dir),
                             {"mine", "expected a new or empty folder", "sim.yaml"}));
  EXPECT_EQ(slurp(dir / "mine" / "notes.txt"), "keep");
  EXPECT_FALSE(fs::exists(dir / "mine" / "frames.txt"));
}

TEST(SimulateCli, ASecondSimulationIntoTheSameFolderReplacesTheFirstWhole) {
  REQUIRE_BIN();
  const fs::path dir = aeroptam::testing::temp_dir();
  const std::string out = " --quiet --size 64x36 --out '" + (dir / "s").string() + "'";
  ASSERT_EQ(run("simulate --frames 5" + out, dir).code, 0);
  ASSERT_EQ(run("simulate --frames 2" + out, dir).code, 0);
  int images = 0;
  for (const auto& e : fs::directory_iterator(dir / "s" / "images")) images += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(images, 2);  // none of the first run's 5 stays beside the new frames.txt
}

}  // namespace
