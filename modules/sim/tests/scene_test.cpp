// Scene files: the built-in scenes load, and bad files give one clear line naming file, line and
// field.
#include <algorithm>
#include <numbers>
#include <string>

#include <gtest/gtest.h>

#include "aeroptam/sim/scene.hpp"

namespace aeroptam::sim {
namespace {

const char* kMinimal = R"(
name: tiny
materials:
  paint: {texture: paint, albedo: 0.6}
objects:
  - name: block
    parts:
      - box: {centre: [1, 0, 0.5], size: [1, 1, 1]}
        material: paint
lighting:
  normal: {ambient: 0.2}
  dim: {ambient: 0.01}
flights:
  hop:
    start: {position: [-1, 0, 0.05]}
    steps:
      - takeoff: {height: 1.0}
)";

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

::testing::AssertionResult fails_with(const std::string& yaml, std::initializer_list<const char*> parts) {
  auto r = parse_scene(yaml, "bad.yaml");
  if (r.ok()) return ::testing::AssertionFailure() << "scene was accepted";
  const std::string& m = r.error().message;
  if (m.find('\n') != std::string::npos) return ::testing::AssertionFailure() << "not one line: " << m;
  if (m.rfind("bad.yaml:", 0) != 0) return ::testing::AssertionFailure() << "does not start with the file: " << m;
  for (const char* p : parts)
    if (m.find(p) == std::string::npos) return ::testing::AssertionFailure() << "'" << p << "' missing in: " << m;
  return ::testing::AssertionSuccess() << m;
}

TEST(Scene, MinimalSceneParses) {
  auto r = parse_scene(kMinimal, "tiny.yaml");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->objects.size(), 1u);
  EXPECT_EQ(r->objects[0].type, "furniture");
  EXPECT_TRUE(r->objects[0].obstacle);
  EXPECT_NEAR(r->objects[0].bounds.min.x(), 0.5, 1e-12);
  EXPECT_NEAR(r->objects[0].bounds.max.z(), 1.0, 1e-12);
  EXPECT_EQ(r->default_flight, "hop");
  EXPECT_EQ(r->dim.sensor.gain, 4.0);  // dim defaults raise the gain
  EXPECT_EQ(r->normal.sensor.gain, 1.0);
}

TEST(Scene, TemplatesRepeatAndYawPlaceParts) {
  const std::string yaml = replace(kMinimal, "objects:\n", R"(templates:
  stick:
    type: stick
    parts:
      - box: {centre: [1, 0, 0.5], size: [0.2, 0.2, 1], yaw: 10}
        material: paint
objects:
  - {name: row, template: stick, position: [0, 2, 0], yaw: 90, repeat: {count: 3, step: [1, 0, 0]}}
)");
  auto r = parse_scene(yaml, "t.yaml");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->objects.size(), 4u);
  EXPECT_EQ(r->objects[1].name, "row-2");
  EXPECT_EQ(r->objects[1].type, "stick");
  const Box& b = std::get<Box>(r->objects[1].parts[0].shape);
  // local (1, 0) turned by 90 deg -> (0, 1), plus position (0, 2) and one step (1, 0).
  EXPECT_NEAR(b.centre.x(), 1.0, 1e-12);
  EXPECT_NEAR(b.centre.y(), 3.0, 1e-12);
  EXPECT_NEAR(b.yaw, 100.0 * std::numbers::pi / 180.0, 1e-12);
}

TEST(Scene, RoomMakesFloorCeilingAndWalls) {
  const std::string yaml = replace(kMinimal, "objects:\n", R"(room: {min: [0, 0, 0], max: [4, 3, 2.5], floor: paint, ceiling: paint, walls: paint}
objects:
)");
  auto r = parse_scene(yaml, "t.yaml");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->objects.size(), 7u);
  EXPECT_FALSE(r->objects[r->find_object("floor")].obstacle);
  EXPECT_FALSE(r->objects[r->find_object("ceiling")].obstacle);
  EXPECT_TRUE(r->objects[r->find_object("wall-x+")].obstacle);
  EXPECT_EQ(r->objects[r->find_object("wall-x+")].type, "wall");
  // The x+ wall's inner face is at x = 4.
  EXPECT_NEAR(r->objects[r->find_object("wall-x+")].bounds.min.x(), 4.0, 1e-12);
}

TEST(Scene, MissingFieldIsNamed) {
  EXPECT_TRUE(fails_with(replace(kMinimal, "  paint: {texture: paint, albedo: 0.6}", "  paint: {albedo: 0.6}"),
                         {"line 4", "materials.paint.texture", "missing"}));
  EXPECT_TRUE(fails_with(replace(kMinimal, "        material: paint\n", ""), {"objects[0].parts[0].material", "missing"}));
}

TEST(Scene, WrongTypeIsNamed) {
  EXPECT_TRUE(fails_with(replace(kMinimal, "size: [1, 1, 1]", "size: [1, abc, 1]"),
                         {"line 8", "objects[0].parts[0].box.size[1]", "expected a number"}));
  EXPECT_TRUE(fails_with(replace(kMinimal, "size: [1, 1, 1]", "size: 3"), {"objects[0].parts[0].box.size", "list of 3"}));
  EXPECT_TRUE(fails_with(replace(kMinimal, "albedo: 0.6", "albedo: bright"), {"materials.paint.albedo", "number"}));
}

TEST(Scene, NegativeSizeIsNamed) {
  EXPECT_TRUE(fails_with(replace(kMinimal, "size: [1, 1, 1]", "size: [1, -2, 1]"),
                         {"objects[0].parts[0].box.size[1]", "positive", "-2"}));
  EXPECT_TRUE(fails_with(replace(kMinimal, "      - box: {centre: [1, 0, 0.5], size: [1, 1, 1]}",
                                 "      - cylinder: {base: [1, 0, 0], radius: -0.5, height: 1}"),
                         {"objects[0].parts[0].cylinder.radius", "positive"}));
}

TEST(Scene, OtherMistakesAreNamed) {
  EXPECT_TRUE(fails_with(replace(kMinimal, "material: paint", "material: gold"), {"objects[0].parts[0].material", "unknown material 'gold'"}));
  EXPECT_TRUE(fails_with(replace(kMinimal, "{height: 1.0}", "{heigth: 1.0}"), {"flights.hop.steps[0].takeoff.heigth", "unknown field"}));
  EXPECT_TRUE(fails_with(replace(kMinimal, "texture: paint,", "texture: velvet,"), {"materials.paint.texture", "unknown texture"}));
  EXPECT_TRUE(fails_with(replace(kMinimal, "- takeoff: {height: 1.0}", "- approach: {target: nothing}"),
                         {"flights.hop.steps[0].approach.target", "no object named 'nothing'"}));
  EXPECT_TRUE(fails_with(replace(kMinimal, "  normal: {ambient: 0.2}", "  normal: {ambient: 0.2, sensor: {gain: 0}}"),
                         {"lighting.normal.sensor.gain", "positive"}));
  EXPECT_TRUE(fails_with(replace(kMinimal, "name: tiny", "name: tiny\nname: [unclosed"), {"line", "YAML"}));
}

TEST(Scene, MissingFileIsNamed) {
  auto r = load_scene("/nonexistent/scene.yaml");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("/nonexistent/scene.yaml"), std::string::npos);
}

TEST(Scene, BuiltinScenesLoad) {
  const auto names = builtin_scene_names();
  for (const char* expected : {"meeting-room", "hallway", "atrium"})
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  for (const auto& n : names) {
    auto s = load_builtin_scene(n);
    ASSERT_TRUE(s.ok()) << s.error().message;
    EXPECT_EQ(s->name, n);
    EXPECT_GE(s->flights.size(), 1u);
    EXPECT_NE(s->find_flight(s->default_flight), nullptr);
    EXPECT_GT(s->objects.size(), 10u);
  }
  auto bad = find_scene_file("no-such-scene");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("meeting-room"), std::string::npos);  // lists what exists
}

TEST(Scene, MeetingRoomHasTheFurnitureOfTheIssue) {
  auto s = load_builtin_scene("meeting-room");
  ASSERT_TRUE(s.ok()) << s.error().message;
  int chairs = 0, desks = 0;
  for (const auto& o : s->objects) {
    chairs += o.type == "chair";
    desks += o.type == "desk";
  }
  EXPECT_GE(chairs, 8);
  EXPECT_GE(desks, 2);
  for (const char* n : {"table", "bookshelf", "curtains", "whiteboard", "door", "books-desk-1"}) EXPECT_GE(s->find_object(n), 0) << n;
  const Aabb b = s->bounds();
  // About 8 x 6 x 3 m inside (walls are outside that).
  EXPECT_NEAR(s->objects[s->find_object("wall-x+")].bounds.min.x() - s->objects[s->find_object("wall-x-")].bounds.max.x(), 8.0, 1e-9);
  EXPECT_NEAR(s->objects[s->find_object("wall-y+")].bounds.min.y() - s->objects[s->find_object("wall-y-")].bounds.max.y(), 6.0, 1e-9);
  EXPECT_NEAR(s->objects[s->find_object("ceiling")].bounds.min.z(), 3.0, 1e-9);
  EXPECT_LT(b.min.z(), 0.0);
}

TEST(Scene, LightModeParsing) {
  EXPECT_EQ(parse_light_mode("dim").value(), LightMode::kDim);
  EXPECT_EQ(parse_light_mode("normal").value(), LightMode::kNormal);
  auto bad = parse_light_mode("bright");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("bright"), std::string::npos);
}

}  // namespace
}  // namespace aeroptam::sim
