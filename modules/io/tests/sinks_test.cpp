#include "aeroptam/io/sinks.hpp"

#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "aeroptam/io/groundtruth.hpp"
#include "aeroptam/testing/data.hpp"

namespace aeroptam::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> lines_of(const fs::path& p) {
  std::vector<std::string> out;
  std::ifstream in(p);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

TEST(Sinks, TumWriterRoundTripsThroughTheReaderWhileOpen) {
  const auto p = testing::temp_dir() / "out" / "trajectory.txt";  // parent folder is created
  auto w = TumTrajectoryWriter::open(p);
  ASSERT_TRUE(w.ok()) << w.error().message;
  std::vector<StampedPose> truth;
  for (int i = 0; i < 20; ++i) {
    const double t = 1300000102.175304 + 0.033 * i;
    const SE3 T(SO3::exp(Vec3(0.1 * i, -0.05 * i, 0.02)), Vec3(0.01 * i, -1.0 + 0.1 * i, 2.5));
    ASSERT_TRUE((*w)->on_pose(t, T).ok());
    truth.push_back({t, T});
  }
  EXPECT_EQ((*w)->lines_written(), 20u);
  // The writer is still open: every line is already flushed (what a killed run leaves).
  auto back = load_tum_trajectory(p);
  ASSERT_TRUE(back.ok()) << back.error().message;
  ASSERT_EQ(back->size(), truth.size());
  for (size_t i = 0; i < truth.size(); ++i) {
    EXPECT_NEAR((*back)[i].t, truth[i].t, 1e-6);
    EXPECT_NEAR(((*back)[i].T_w_c.matrix() - truth[i].T_w_c.matrix()).norm(), 0, 1e-8);
  }
  const auto l = lines_of(p);
  ASSERT_EQ(l.size(), 21u);
  EXPECT_EQ(l[0][0], '#');
  // "%.9f" columns.
  EXPECT_THAT(l[1], ::testing::MatchesRegex("1300000102\\.17530[0-9]{4}( -?[0-9]+\\.[0-9]{9}){7}"));
}

TEST(Sinks, OpenErrorsNameTheFile) {
  const auto dir = testing::temp_dir();
  std::ofstream(dir / "plain_file") << "x";
  const auto bad = dir / "plain_file" / "trajectory.txt";  // parent is a file
  auto w = TumTrajectoryWriter::open(bad);
  ASSERT_FALSE(w.ok());
  EXPECT_THAT(w.error().message, HasSubstr("plain_file"));
  auto j = JsonlWriter::open(bad);
  ASSERT_FALSE(j.ok());
  auto c = CsvWriter::open(bad, {"a"});
  ASSERT_FALSE(c.ok());
  auto s = write_json_atomic(bad, nlohmann::json{{"a", 1}});
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.error().message, HasSubstr("plain_file"));
}

TEST(Sinks, PlyHeaderCountMatchesAndSnapshotsReplaceAtomically) {
  const auto p = testing::temp_dir() / "map.ply";
  PointCloud cloud;
  PointCloud::Property level{"level", true, {}};
  PointCloud::Property score{"score", false, {}};
  for (int i = 0; i < 50; ++i) {
    cloud.xyz.emplace_back(0.1 * i, -0.25 * i, 1.0 + 0.01 * i);
    cloud.rgb.push_back({static_cast<uint8_t>(i), static_cast<uint8_t>(2 * i), static_cast<uint8_t>(255 - i)});
    level.values.push_back(i % 4);
    score.values.push_back(0.5 * i);
  }
  cloud.properties = {level, score};
  PlyWriter writer(p);
  ASSERT_TRUE(writer.write(cloud).ok());
  const std::string text = slurp(p);
  EXPECT_THAT(text, HasSubstr("element vertex 50\n"));
  EXPECT_THAT(text, HasSubstr("property int level\nproperty float score\nend_header\n"));
  auto back = read_ply(p);
  ASSERT_TRUE(back.ok()) << back.error().message;
  ASSERT_EQ(back->xyz.size(), 50u);
  ASSERT_EQ(back->rgb.size(), 50u);
  ASSERT_EQ(back->properties.size(), 2u);
  EXPECT_EQ(back->properties[0].name, "level");
  for (size_t i = 0; i < 50; ++i) {
    EXPECT_NEAR((back->xyz[i] - cloud.xyz[i]).norm(), 0, 1e-5);
    EXPECT_EQ(back->rgb[i], cloud.rgb[i]);
    EXPECT_EQ(back->properties[0].values[i], cloud.properties[0].values[i]);
    EXPECT_NEAR(back->properties[1].values[i], cloud.properties[1].values[i], 1e-5);
  }
  // A later, smaller snapshot replaces the file whole; no temporary is left behind.
  PointCloud small;
  small.xyz = {Vec3(1, 2, 3), Vec3(4, 5, 6)};
  ASSERT_TRUE(writer.write(small).ok());
  EXPECT_EQ(writer.snapshots_written(), 2u);
  auto again = read_ply(p);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->xyz.size(), 2u);
  EXPECT_TRUE(again->rgb.empty());
  EXPECT_FALSE(fs::exists(p.string() + ".tmp"));
  // An empty map is still a valid file.
  ASSERT_TRUE(writer.write(PointCloud{}).ok());
  auto empty = read_ply(p);
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty->xyz.empty());
}

TEST(Sinks, ReadPlyRejectsATruncatedFile) {
  const auto p = testing::temp_dir() / "cut.ply";
  std::ofstream(p) << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                      "property float z\nend_header\n1 2 3\n4 5 6\n";
  auto r = read_ply(p);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(r.error().message, HasSubstr("cut.ply: header promises 3 vertices, file has 2"));
}

TEST(Sinks, JsonlOneFlushedObjectPerLine) {
  const auto p = testing::temp_dir() / "events.jsonl";
  auto w = JsonlWriter::open(p);
  ASSERT_TRUE(w.ok());
  ASSERT_TRUE((*w)->write({{"type", "keyframe"}, {"t", 1.5}, {"id", 3}}).ok());
  EventSink& sink = **w;
  ASSERT_TRUE(sink.on_event({{"type", "warning"}, {"text", "line1\nline2"}, {"level", 2}}).ok());
  const auto l = lines_of(p);  // read while the writer is open
  ASSERT_EQ(l.size(), 2u);
  const auto a = nlohmann::json::parse(l[0]);
  const auto b = nlohmann::json::parse(l[1]);
  EXPECT_EQ(a["type"], "keyframe");
  EXPECT_EQ(a["id"], 3);
  EXPECT_EQ(b["text"], "line1\nline2");
}

TEST(Sinks, CsvHeaderRowsAndQuoting) {
  const auto p = testing::temp_dir() / "frames.csv";
  auto w = CsvWriter::open(p, {"frame", "t", "state"});
  ASSERT_TRUE(w.ok());
  ASSERT_TRUE((*w)->write_row({int64_t{0}, 0.125, std::string("ok")}).ok());
  ASSERT_TRUE((*w)->write_row({int64_t{1}, 1400000273.262142976, std::string("lost, \"badly\"")}).ok());
  const auto l = lines_of(p);
  ASSERT_EQ(l.size(), 3u);
  EXPECT_EQ(l[0], "frame,t,state");
  EXPECT_EQ(l[1], "0,0.125,ok");
  const std::string row2 = l[2];
  const auto c1 = row2.find(','), c2 = row2.find(',', c1 + 1);
  EXPECT_EQ(std::stod(row2.substr(c1 + 1, c2 - c1 - 1)), 1400000273.262142976);  // no digits lost
  EXPECT_EQ(row2.substr(c2 + 1), "\"lost, \"\"badly\"\"\"");
}

TEST(Sinks, JsonSummaryIsWrittenAtomically) {
  const auto p = testing::temp_dir() / "summary.json";
  ASSERT_TRUE(write_json_atomic(p, {{"frames", 91}, {"tracked_fraction", 0.75}}).ok());
  ASSERT_TRUE(write_json_atomic(p, {{"frames", 92}}).ok());
  const auto j = nlohmann::json::parse(slurp(p));
  EXPECT_EQ(j["frames"], 92);
  EXPECT_FALSE(j.contains("tracked_fraction"));
  EXPECT_FALSE(fs::exists(p.string() + ".tmp"));
}

}  // namespace
}  // namespace aeroptam::io
