#pragma once
// Scenes of the simulator: rooms built from boxes and upright cylinders, their surface materials,
// their lamps for each lighting condition, and the flights defined in them.
//
// Responsible for: the scene data model, loading it from a YAML scene file (config/scenes/*.yaml,
// format documented in config/scenes/README.md) with one-line errors naming the file, line and
// field, and finding the built-in scenes by name.
// Not responsible for: drawing (renderer.hpp), trajectories (flight.hpp), ground-truth distances
// (truth.hpp) or writing sequences (sequence.hpp).
//
// World frame: z up, metres, floor at z = 0. Angles in the YAML files are degrees; in memory they
// are radians.
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "aeroptam/core/result.hpp"
#include "aeroptam/core/types.hpp"
#include "aeroptam/sim/geometry.hpp"

namespace aeroptam::sim {

/// Procedural texture families. Each is generated once per material, seeded, with detail at
/// several scales (see texture.cpp for the recipes).
enum class TextureKind {
  kPlain,       // flat albedo with faint noise
  kPaint,       // wall paint: low-contrast mottling at several scales, roller streaks
  kWood,        // planks with grain, rings and seams (grain along s)
  kCarpet,      // fibre noise, blotches, carpet-tile seams
  kFabric,      // woven upholstery
  kCurtain,     // heavy fabric with vertical folds
  kMetal,       // brushed metal
  kPaper,       // printed page or book cover: title, text lines, a picture
  kPoster,      // printed poster: big blocks, shapes, headline, text columns
  kSpines,      // a row of book spines of random widths, heights and tones
  kTiles,       // floor tiles with grout
  kCeiling,     // suspended-ceiling panels with perforations
  kMarble,      // polished stone with veins
  kWhiteboard,  // white board with frame, marker strokes
  kDoor,        // panelled door with frame, handle plate
  kScreen,      // monitor: dark screen with windows and text
  kDisplay,     // a display case's glass front: shelves with objects behind
  kConcrete,    // exposed concrete: pores, formwork joints
};

/// How texture coordinates are made from a face's metric surface coordinates (s, t).
enum class Mapping {
  kTile,  // repeat every `tile` metres (with a per-object random offset)
  kFit,   // stretch one copy over each face (posters, doors, book covers)
};

/// A surface material. Albedo is the mean linear reflectance in [0, 1].
struct Material {
  std::string name;
  TextureKind texture = TextureKind::kPlain;
  double albedo = 0.5;
  double contrast = 0.25;    // relative amplitude of the pattern (0 = flat)
  Vec2 tile{1.0, 1.0};       // metres per repeat along s and t (kTile)
  Mapping mapping = Mapping::kTile;
  std::uint32_t seed = 1;    // texture generator seed (fixed by the scene, not by --seed)
  int resolution = 512;      // texture size in texels (power of two, 32..2048)
};

/// One solid of an object, with the material index into Scene::materials. Boxes may override the
/// material per face: face_material[i] for faces +x, -x, +y, -y, +z, -z of the box's own frame
/// (cylinders use index 4 for the top, 5 for the bottom and 0 for the side); -1 keeps `material`.
struct Part {
  Shape shape;
  int material = 0;
  int face_material[6] = {-1, -1, -1, -1, -1, -1};
};

/// A scene object: one piece of furniture, a wall, a pillar... `type` is free text written to
/// obstacles.yaml ("chair", "table", "wall", "floor", ...). `obstacle` says whether obstacle truth
/// counts it: by default every type except floor and ceiling.
struct Object {
  std::string name;
  std::string type;
  bool obstacle = true;
  std::vector<Part> parts;
  Aabb bounds;  // of all parts (world)
};

/// A point lamp. Irradiance on a surface at distance r: intensity * cos(incidence) * f(angle) /
/// (r^2 + radius^2), where f = max(0, cos(angle to direction))^exponent for a directed lamp
/// (direction non-zero) and 1 for an omnidirectional one. Units are arbitrary but shared with
/// `ambient`; the camera's exposure is metered on the normal lighting (see SensorModel).
struct Lamp {
  Vec3 position = Vec3::Zero();
  double intensity = 1.0;
  Vec3 direction = Vec3::Zero();
  double exponent = 1.0;
  double radius = 0.1;  // softening of the 1/r^2 falloff near the lamp (m)
};

/// The camera's response in one lighting condition, from scene radiance to 8-bit grey:
///   v = radiance * exposure * gain * jitter * vignetting + veil   (linear, 1 = full scale)
///   electrons = v * full_well / gain; noise: shot (Poisson, as a Gaussian of variance electrons)
///   plus read noise; ISP denoise (Gaussian blur of sigma denoise_sigma pixels); sRGB gamma with
///   its linear toe; quantised to 8 bit.
/// exposure = key / (mean irradiance of the scene's surfaces under its NORMAL lighting): a fixed,
/// scene-metered exposure, so a dim room with the same camera settings is dark. The dim defaults
/// raise the gain as a camera at its exposure limit does, so noise grows as light falls.
struct SensorModel {
  double key = 0.30;           // linear mean exposure target of an albedo-1 surface
  double gain = 1.0;           // analog gain (brightness and noise)
  double full_well = 3000.0;   // electrons at full scale for gain 1
  double read_noise = 4.0;     // electrons (standard deviation)
  double veil = 0.0;           // stray light, linear offset (lowers contrast)
  double denoise_sigma = 0.0;  // ISP noise reduction, Gaussian sigma in pixels (0 = off)
  double vignetting = 0.25;    // relative fall-off at the image corner
  /// Fills `where` with the first bad field, e.g. "gain".
  Status validate(const std::string& where) const;
};

/// Lighting condition of a scene.
enum class LightMode { kNormal, kDim };
/// "normal" or "dim".
const char* to_string(LightMode mode);
Result<LightMode> parse_light_mode(const std::string& text);

/// Everything that lights the scene in one condition.
struct LightSetup {
  double ambient = 0.1;                 // uniform irradiance (same units as lamps)
  std::vector<Lamp> lamps;
  std::map<int, double> emissive;       // material index -> emitted radiance, in units of the
                                        // scene's normal mean irradiance (lamp panels, screens)
  SensorModel sensor;
};

/// One step of a scripted flight (see flight.hpp for how steps become a trajectory).
struct FlightStep {
  enum class Kind { kTakeoff, kHover, kMove, kApproach, kYaw, kLand };
  Kind kind = Kind::kHover;
  std::string phase;               // label in flight.csv; defaults to the kind's name
  double duration = 1.0;           // takeoff, hover, yaw, land (s)
  double height = 1.0;             // takeoff: body height reached (m)
  std::optional<Vec3> to;          // move: world target of the body (m)
  std::optional<Vec3> by;          // move: offset (forward, left, up) in the current heading frame
  double speed = 0.5;              // move, approach: cruise speed (m/s)
  double accel_time = 1.0;         // move, approach: time to reach the cruise speed (s)
  std::optional<double> yaw_to;    // yaw, move: final heading (rad, world, 0 = +x, CCW)
  std::optional<double> yaw_by;    // yaw, move: heading change (rad, CCW positive)
  std::string target;              // approach: name of the object flown at
  double stop_distance = 0.4;      // approach: camera centre to target surface at the stop (m)
};

/// A named flight of a scene.
struct FlightSpec {
  std::string name;
  std::string description;
  Vec3 start = Vec3::Zero();       // body position on the ground (m)
  double start_yaw = 0.0;          // rad
  double wobble = 0.015;           // hover wobble amplitude (m); attitude wobble scales with it
  std::vector<FlightStep> steps;
};

/// A loaded scene. Objects are indexed in file order; an object's index is its obstacle id.
struct Scene {
  std::string name;
  std::string description;
  std::string source_file;         // path it was loaded from ("" when built in code)
  std::vector<Material> materials;
  std::vector<Object> objects;
  LightSetup normal;
  LightSetup dim;
  std::vector<FlightSpec> flights;
  std::string default_flight;

  const LightSetup& lighting(LightMode mode) const { return mode == LightMode::kDim ? dim : normal; }
  /// Index of the object with that name, or -1.
  int find_object(const std::string& name) const;
  const FlightSpec* find_flight(const std::string& name) const;
  /// Union of all objects' bounds.
  Aabb bounds() const;
};

/// Loads and validates a scene file. Errors are one line: "<file>:<line>: <field>: <expected>".
Result<Scene> load_scene(const std::filesystem::path& path);
/// Parses scene YAML text; `file` names it in errors.
Result<Scene> parse_scene(const std::string& yaml_text, const std::string& file);

/// The folder holding the shipped configuration: $AEROPTAM_CONFIG_DIR if set, else a `config`
/// folder next to or above the running executable (installed layouts), else the source tree's
/// config/ (compiled in). nullopt when none exists.
std::optional<std::filesystem::path> config_dir();
/// config_dir()/scenes/<name>.yaml, with an error listing the built-in scenes when absent.
Result<std::filesystem::path> find_scene_file(const std::string& name);
/// Names of the scenes in config_dir()/scenes, sorted.
std::vector<std::string> builtin_scene_names();
/// find_scene_file + load_scene.
Result<Scene> load_builtin_scene(const std::string& name);

}  // namespace aeroptam::sim
