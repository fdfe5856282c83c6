// Scene files: YAML -> Scene, with one-line errors "<file>:line <n>: <field>: <what>".
// The format is documented in config/scenes/README.md.
#include "aeroptam/sim/scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

namespace aeroptam::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// Internal: thrown by the parser and turned into an Error at the top (never leaves this file).
struct ParseFailure {
  int line;  // 1-based, 0 = unknown
  std::string field;
  std::string what;
};

[[noreturn]] void fail(const YAML::Node& n, const std::string& field, const std::string& what) {
  const int line = n.IsDefined() ? n.Mark().line + 1 : 0;
  throw ParseFailure{line, field, what};
}

std::string join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}
std::string index(const std::string& path, std::size_t i) { return fmt::format("{}[{}]", path, i); }

void check_map(const YAML::Node& n, const std::string& path) {
  if (!n.IsMap()) fail(n, path, "expected a map of fields");
}

/// Rejects fields not in `allowed` (catches typos such as "heigth").
void check_keys(const YAML::Node& n, const std::string& path, std::initializer_list<const char*> allowed) {
  check_map(n, path);
  for (const auto& kv : n) {
    const auto key = kv.first.as<std::string>();
    if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; })) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      fail(kv.first, join(path, key), "unknown field (expected one of: " + list + ")");
    }
  }
}

YAML::Node required(const YAML::Node& n, const char* key, const std::string& path) {
  check_map(n, path);
  const YAML::Node c = n[key];
  if (!c.IsDefined() || c.IsNull()) fail(n, join(path, key), "missing required field");
  return c;
}

double as_number(const YAML::Node& n, const std::string& path) {
  double v = 0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v))
    fail(n, path, "expected a number");
  return v;
}

double number(const YAML::Node& parent, const char* key, const std::string& path, double fallback) {
  const YAML::Node c = parent[key];
  if (!c.IsDefined() || c.IsNull()) return fallback;
  return as_number(c, join(path, key));
}

double positive(const YAML::Node& parent, const char* key, const std::string& path, double fallback) {
  const double v = number(parent, key, path, fallback);
  if (!(v > 0)) fail(parent[key].IsDefined() ? parent[key] : parent, join(path, key), fmt::format("expected a positive number, got {}", v));
  return v;
}

double non_negative(const YAML::Node& parent, const char* key, const std::string& path, double fallback) {
  const double v = number(parent, key, path, fallback);
  if (v < 0) fail(parent[key], join(path, key), fmt::format("expected a number >= 0, got {}", v));
  return v;
}

double required_positive(const YAML::Node& parent, const char* key, const std::string& path) {
  required(parent, key, path);
  return positive(parent, key, path, 0.0);
}

int integer(const YAML::Node& n, const std::string& path) {
  long long v = 0;
  if (!n.IsScalar() || !YAML::convert<long long>::decode(n, v)) fail(n, path, "expected an integer");
  if (v < -2147483647LL || v > 2147483647LL) fail(n, path, "integer out of range");
  return static_cast<int>(v);
}

std::string text(const YAML::Node& n, const std::string& path) {
  if (!n.IsScalar()) fail(n, path, "expected a string");
  return n.as<std::string>();
}

Vec3 vec3(const YAML::Node& n, const std::string& path) {
  if (!n.IsSequence() || n.size() != 3) fail(n, path, "expected a list of 3 numbers [x, y, z]");
  return Vec3(as_number(n[0], index(path, 0)), as_number(n[1], index(path, 1)), as_number(n[2], index(path, 2)));
}

Vec3 positive_vec3(const YAML::Node& n, const std::string& path) {
  const Vec3 v = vec3(n, path);
  for (int i = 0; i < 3; ++i)
    if (!(v[i] > 0)) fail(n, index(path, static_cast<std::size_t>(i)), fmt::format("expected a positive size, got {}", v[i]));
  return v;
}

TextureKind texture_kind(const YAML::Node& n, const std::string& path) {
  static const std::pair<const char*, TextureKind> kKinds[] = {
      {"plain", TextureKind::kPlain},       {"paint", TextureKind::kPaint},
      {"wood", TextureKind::kWood},         {"carpet", TextureKind::kCarpet},
      {"fabric", TextureKind::kFabric},     {"curtain", TextureKind::kCurtain},
      {"metal", TextureKind::kMetal},       {"paper", TextureKind::kPaper},
      {"poster", TextureKind::kPoster},     {"spines", TextureKind::kSpines},
      {"tiles", TextureKind::kTiles},       {"ceiling", TextureKind::kCeiling},
      {"marble", TextureKind::kMarble},     {"whiteboard", TextureKind::kWhiteboard},
      {"door", TextureKind::kDoor},         {"screen", TextureKind::kScreen},
      {"display", TextureKind::kDisplay},   {"concrete", TextureKind::kConcrete},
  };
  const std::string s = text(n, path);
  for (const auto& [name, kind] : kKinds)
    if (s == name) return kind;
  std::string list;
  for (const auto& [name, kind] : kKinds) list += (list.empty() ? "" : ", ") + std::string(name);
  fail(n, path, "unknown texture '" + s + "' (expected one of: " + list + ")");
}

class SceneParser {
 public:
  explicit SceneParser(Scene& scene) : scene_(scene) {}

  void parse(const YAML::Node& root) {
    check_keys(root, "", {"name", "description", "default_flight", "materials", "room", "templates",
                          "objects", "lighting", "flights"});
    scene_.name = text(required(root, "name", ""), "name");
    if (root["description"]) scene_.description = text(root["description"], "description");
    parse_materials(required(root, "materials", ""));
    if (root["templates"]) parse_templates(root["templates"]);
    if (root["room"]) parse_room(root["room"]);
    const YAML::Node objects = required(root, "objects", "");
    if (!objects.IsSequence()) fail(objects, "objects", "expected a list of objects");
    for (std::size_t i = 0; i < objects.size(); ++i) parse_object(objects[i], index("objects", i));
    const YAML::Node lighting = required(root, "lighting", "");
    check_keys(lighting, "lighting", {"normal", "dim"});
    scene_.normal = parse_lighting(required(lighting, "normal", "lighting"), "lighting.normal", false);
    scene_.dim = parse_lighting(required(lighting, "dim", "lighting"), "lighting.dim", true);
    const YAML::Node flights = required(root, "flights", "");
    check_map(flights, "flights");
    for (const auto& kv : flights) parse_flight(kv.first.as<std::string>(), kv.second);
    if (scene_.flights.empty()) fail(flights, "flights", "expected at least one flight");
    if (root["default_flight"]) {
      scene_.default_flight = text(root["default_flight"], "default_flight");
      if (!scene_.find_flight(scene_.default_flight))
        fail(root["default_flight"], "default_flight", "no flight named '" + scene_.default_flight + "'");
    } else {
      scene_.default_flight = scene_.flights.front().name;
    }
    for (auto& o : scene_.objects) {
      o.bounds = Aabb{};
      for (const auto& p : o.parts) o.bounds.extend(sim::bounds(p.shape));
    }
  }

 private:
  struct Template {
    std::string type;
    std::vector<Part> parts;  // in the template's own frame
  };

  int material(const YAML::Node& n, const std::string& path) {
    const std::string name = text(n, path);
    for (std::size_t i = 0; i < scene_.materials.size(); ++i)
      if (scene_.materials[i].name == name) return static_cast<int>(i);
    fail(n, path, "unknown material '" + name + "' (not in materials)");
  }

  void parse_materials(const YAML::Node& n) {
    check_map(n, "materials");
    for (const auto& kv : n) {
      const std::string name = kv.first.as<std::string>();
      const std::string path = "materials." + name;
      const YAML::Node m = kv.second;
      check_keys(m, path, {"texture", "albedo", "contrast", "tile", "mapping", "seed", "resolution"});
      Material mat;
      mat.name = name;
      mat.texture = texture_kind(required(m, "texture", path), join(path, "texture"));
      mat.albedo = number(m, "albedo", path, mat.albedo);
      if (mat.albedo < 0 || mat.albedo > 1) fail(m["albedo"], join(path, "albedo"), "expected a reflectance in [0, 1]");
      mat.contrast = non_negative(m, "contrast", path, mat.contrast);
      if (const YAML::Node t = m["tile"]; t.IsDefined()) {
        if (t.IsSequence()) {
          if (t.size() != 2) fail(t, join(path, "tile"), "expected a number or [s, t] in metres");
          mat.tile = Vec2(as_number(t[0], join(path, "tile[0]")), as_number(t[1], join(path, "tile[1]")));
        } else {
          const double v = as_number(t, join(path, "tile"));
          mat.tile = Vec2(v, v);
        }
        if (!(mat.tile.x() > 0 && mat.tile.y() > 0)) fail(t, join(path, "tile"), "expected positive tile sizes in metres");
      }
      if (const YAML::Node mp = m["mapping"]; mp.IsDefined()) {
        const std::string s = text(mp, join(path, "mapping"));
        if (s == "tile") mat.mapping = Mapping::kTile;
        else if (s == "fit") mat.mapping = Mapping::kFit;
        else fail(mp, join(path, "mapping"), "expected 'tile' or 'fit'");
      }
      if (m["seed"]) mat.seed = static_cast<std::uint32_t>(integer(m["seed"], join(path, "seed")));
      if (m["resolution"]) {
        mat.resolution = integer(m["resolution"], join(path, "resolution"));
        const int r = mat.resolution;
        if (r < 32 || r > 2048 || (r & (r - 1)) != 0)
          fail(m["resolution"], join(path, "resolution"), "expected a power of two in 32..2048");
      }
      scene_.materials.push_back(mat);
    }
    if (scene_.materials.empty()) fail(n, "materials", "expected at least one material");
  }

  Part parse_part(const YAML::Node& n, const std::string& path) {
    check_keys(n, path, {"box", "cylinder", "material", "faces"});
    Part part;
    const bool has_box = n["box"].IsDefined(), has_cyl = n["cylinder"].IsDefined();
    if (has_box == has_cyl) fail(n, path, "expected exactly one of 'box' or 'cylinder'");
    if (has_box) {
      const std::string p = join(path, "box");
      const YAML::Node b = n["box"];
      check_keys(b, p, {"centre", "center", "size", "yaw", "min", "max"});
      Box box;
      if (b["min"] || b["max"]) {
        if (b["centre"] || b["center"] || b["size"] || b["yaw"])
          fail(b, p, "give either min/max or centre/size[/yaw], not both");
        const Vec3 lo = vec3(required(b, "min", p), join(p, "min"));
        const Vec3 hi = vec3(required(b, "max", p), join(p, "max"));
        for (int i = 0; i < 3; ++i)
          if (!(hi[i] > lo[i])) fail(b["max"], join(p, "max"), "expected max > min on every axis");
        box.centre = 0.5 * (lo + hi);
        box.size = hi - lo;
      } else {
        const YAML::Node c = b["centre"].IsDefined() ? b["centre"] : b["center"];
        if (!c.IsDefined()) fail(b, join(p, "centre"), "missing required field");
        box.centre = vec3(c, join(p, "centre"));
        box.size = positive_vec3(required(b, "size", p), join(p, "size"));
        box.yaw = number(b, "yaw", p, 0.0) * kDeg;
      }
      part.shape = box;
    } else {
      const std::string p = join(path, "cylinder");
      const YAML::Node c = n["cylinder"];
      check_keys(c, p, {"base", "radius", "height", "sides"});
      Cylinder cyl;
      cyl.base = vec3(required(c, "base", p), join(p, "base"));
      cyl.radius = required_positive(c, "radius", p);
      cyl.height = required_positive(c, "height", p);
      if (c["sides"]) {
        cyl.sides = integer(c["sides"], join(p, "sides"));
        if (cyl.sides < 3 || cyl.sides > 256) fail(c["sides"], join(p, "sides"), "expected 3..256");
      } else {
        cyl.sides = std::clamp(static_cast<int>(std::ceil(cyl.radius * 80.0)), 8, 48);
      }
      part.shape = cyl;
    }
    part.material = material(required(n, "material", path), join(path, "material"));
    if (const YAML::Node f = n["faces"]; f.IsDefined()) {
      const std::string p = join(path, "faces");
      check_keys(f, p, {"+x", "-x", "+y", "-y", "+z", "-z", "top", "bottom", "side"});
      static const std::pair<const char*, int> kFaces[] = {{"+x", 0}, {"-x", 1}, {"+y", 2}, {"-y", 3},
                                                           {"+z", 4}, {"-z", 5}, {"top", 4}, {"bottom", 5}};
      for (const auto& [key, i] : kFaces)
        if (f[key]) part.face_material[i] = material(f[key], join(p, key));
      if (f["side"]) {
        const int m = material(f["side"], join(p, "side"));
        for (int i = 0; i < 4; ++i) part.face_material[i] = m;
      }
    }
    return part;
  }

  std::vector<Part> parse_parts(const YAML::Node& n, const std::string& path) {
    if (!n.IsSequence() || n.size() == 0) fail(n, path, "expected a non-empty list of parts");
    std::vector<Part> parts;
    for (std::size_t i = 0; i < n.size(); ++i) parts.push_back(parse_part(n[i], index(path, i)));
    return parts;
  }

  void parse_templates(const YAML::Node& n) {
    check_map(n, "templates");
    for (const auto& kv : n) {
      const std::string name = kv.first.as<std::string>();
      const std::string path = "templates." + name;
      check_keys(kv.second, path, {"type", "parts"});
      Template t;
      t.type = kv.second["type"] ? text(kv.second["type"], join(path, "type")) : name;
      t.parts = parse_parts(required(kv.second, "parts", path), join(path, "parts"));
      templates_[name] = std::move(t);
    }
  }

  static Part place(const Part& local, const Vec3& position, double yaw) {
    Part p = local;
    const Mat3 R = yaw_rotation(yaw);
    if (auto* b = std::get_if<Box>(&p.shape)) {
      b->centre = position + R * b->centre;
      b->yaw += yaw;
    } else {
      auto& c = std::get<Cylinder>(p.shape);
      c.base = position + R * c.base;
    }
    return p;
  }

  void add_object(Object o, const YAML::Node& where, const std::string& path) {
    if (!names_.insert(o.name).second) fail(where, join(path, "name"), "duplicate object name '" + o.name + "'");
    scene_.objects.push_back(std::move(o));
  }

  void parse_object(const YAML::Node& n, const std::string& path) {
    check_keys(n, path, {"name", "type", "template", "parts", "position", "yaw", "repeat", "obstacle"});
    const std::string name = text(required(n, "name", path), join(path, "name"));
    const bool has_t = n["template"].IsDefined(), has_p = n["parts"].IsDefined();
    if (has_t == has_p) fail(n, path, "expected exactly one of 'template' or 'parts'");
    std::vector<Part> local;
    std::string type;
    if (has_t) {
      const std::string tn = text(n["template"], join(path, "template"));
      const auto it = templates_.find(tn);
      if (it == templates_.end()) fail(n["template"], join(path, "template"), "unknown template '" + tn + "'");
      local = it->second.parts;
      type = it->second.type;
    } else {
      local = parse_parts(n["parts"], join(path, "parts"));
      type = "furniture";
    }
    if (n["type"]) type = text(n["type"], join(path, "type"));
    const Vec3 position = n["position"] ? vec3(n["position"], join(path, "position")) : Vec3::Zero();
    const double yaw = number(n, "yaw", path, 0.0) * kDeg;
    bool obstacle = type != "floor" && type != "ceiling";
    if (n["obstacle"]) {
      if (!YAML::convert<bool>::decode(n["obstacle"], obstacle)) fail(n["obstacle"], join(path, "obstacle"), "expected true or false");
    }
    int count = 1;
    Vec3 step = Vec3::Zero();
    if (const YAML::Node r = n["repeat"]; r.IsDefined()) {
      const std::string rp = join(path, "repeat");
      check_keys(r, rp, {"count", "step"});
      count = integer(required(r, "count", rp), join(rp, "count"));
      if (count < 1 || count > 1000) fail(r["count"], join(rp, "count"), "expected 1..1000");
      step = vec3(required(r, "step", rp), join(rp, "step"));
    }
    for (int k = 0; k < count; ++k) {
      Object o;
      o.name = count == 1 ? name : fmt::format("{}-{}", name, k + 1);
      o.type = type;
      o.obstacle = obstacle;
      const Vec3 pos_k = position + static_cast<double>(k) * step;
      for (const auto& part : local) o.parts.push_back(place(part, pos_k, yaw));
      add_object(std::move(o), n["name"], path);
    }
  }

  void parse_room(const YAML::Node& n) {
    const std::string path = "room";
    check_keys(n, path, {"min", "max", "wall_thickness", "floor", "ceiling", "walls"});
    const Vec3 lo = vec3(required(n, "min", path), "room.min");
    const Vec3 hi = vec3(required(n, "max", path), "room.max");
    for (int i = 0; i < 3; ++i)
      if (!(hi[i] > lo[i])) fail(n["max"], "room.max", "expected max > min on every axis");
    const double t = positive(n, "wall_thickness", path, 0.2);
    const int floor_m = material(required(n, "floor", path), "room.floor");
    const int ceiling_m = material(required(n, "ceiling", path), "room.ceiling");
    int wall_m[4];
    const YAML::Node w = required(n, "walls", path);
    if (w.IsMap()) {
      check_keys(w, "room.walls", {"x-", "x+", "y-", "y+"});
      const char* keys[4] = {"x-", "x+", "y-", "y+"};
      for (int i = 0; i < 4; ++i) wall_m[i] = material(required(w, keys[i], "room.walls"), std::string("room.walls.") + keys[i]);
    } else {
      const int m = material(w, "room.walls");
      std::fill(wall_m, wall_m + 4, m);
    }
    auto slab = [&](const std::string& name, const std::string& type, Vec3 a, Vec3 b, int m) {
      Object o;
      o.name = name;
      o.type = type;
      o.obstacle = type == "wall";
      Box box;
      box.centre = 0.5 * (a + b);
      box.size = b - a;
      o.parts.push_back(Part{box, m, {-1, -1, -1, -1, -1, -1}});
      add_object(std::move(o), n, path);
    };
    slab("floor", "floor", Vec3(lo.x() - t, lo.y() - t, lo.z() - t), Vec3(hi.x() + t, hi.y() + t, lo.z()), floor_m);
    slab("ceiling", "ceiling", Vec3(lo.x() - t, lo.y() - t, hi.z()), Vec3(hi.x() + t, hi.y() + t, hi.z() + t), ceiling_m);
    slab("wall-x-", "wall", Vec3(lo.x() - t, lo.y() - t, lo.z()), Vec3(lo.x(), hi.y() + t, hi.z()), wall_m[0]);
    slab("wall-x+", "wall", Vec3(hi.x(), lo.y() - t, lo.z()), Vec3(hi.x() + t, hi.y() + t, hi.z()), wall_m[1]);
    slab("wall-y-", "wall", Vec3(lo.x(), lo.y() - t, lo.z()), Vec3(hi.x(), lo.y(), hi.z()), wall_m[2]);
    slab("wall-y+", "wall", Vec3(lo.x(), hi.y(), lo.z()), Vec3(hi.x(), hi.y() + t, hi.z()), wall_m[3]);
  }

  LightSetup parse_lighting(const YAML::Node& n, const std::string& path, bool dim) {
    check_keys(n, path, {"ambient", "lamps", "emissive", "sensor"});
    LightSetup l;
    l.ambient = non_negative(n, "ambient", path, l.ambient);
    if (const YAML::Node lamps = n["lamps"]; lamps.IsDefined()) {
      if (!lamps.IsSequence()) fail(lamps, join(path, "lamps"), "expected a list of lamps");
      for (std::size_t i = 0; i < lamps.size(); ++i) {
        const std::string p = index(join(path, "lamps"), i);
        const YAML::Node ln = lamps[i];
        check_keys(ln, p, {"position", "intensity", "direction", "exponent", "radius"});
        Lamp lamp;
        lamp.position = vec3(required(ln, "position", p), join(p, "position"));
        lamp.intensity = non_negative(ln, "intensity", p, lamp.intensity);
        if (ln["direction"]) {
          lamp.direction = vec3(ln["direction"], join(p, "direction"));
          if (lamp.direction.norm() < 1e-9) fail(ln["direction"], join(p, "direction"), "expected a non-zero direction");
          lamp.direction.normalize();
        }
        lamp.exponent = non_negative(ln, "exponent", p, lamp.exponent);
        lamp.radius = positive(ln, "radius", p, lamp.radius);
        l.lamps.push_back(lamp);
      }
    }
    if (const YAML::Node e = n["emissive"]; e.IsDefined()) {
      check_map(e, join(path, "emissive"));
      for (const auto& kv : e) {
        const std::string key = kv.first.as<std::string>();
        const int m = material(kv.first, join(path, "emissive"));
        const double v = as_number(kv.second, join(join(path, "emissive"), key));
        if (v < 0) fail(kv.second, join(join(path, "emissive"), key), "expected a radiance >= 0");
        l.emissive[m] = v;
      }
    }
    if (dim) {  // a camera at its exposure limit: high gain, ISP denoise, some stray light
      l.sensor.gain = 4.0;
      l.sensor.denoise_sigma = 1.2;
      l.sensor.veil = 0.005;
    }
    if (const YAML::Node s = n["sensor"]; s.IsDefined()) {
      const std::string p = join(path, "sensor");
      check_keys(s, p, {"key", "gain", "full_well", "read_noise", "veil", "denoise_sigma", "vignetting"});
      l.sensor.key = positive(s, "key", p, l.sensor.key);
      l.sensor.gain = positive(s, "gain", p, l.sensor.gain);
      l.sensor.full_well = positive(s, "full_well", p, l.sensor.full_well);
      l.sensor.read_noise = non_negative(s, "read_noise", p, l.sensor.read_noise);
      l.sensor.veil = non_negative(s, "veil", p, l.sensor.veil);
      l.sensor.denoise_sigma = non_negative(s, "denoise_sigma", p, l.sensor.denoise_sigma);
      l.sensor.vignetting = non_negative(s, "vignetting", p, l.sensor.vignetting);
      if (const Status st = l.sensor.validate(p); !st.ok()) fail(s, p, st.error().message);
    }
    return l;
  }

  void parse_flight(const std::string& name, const YAML::Node& n) {
    const std::string path = "flights." + name;
    check_keys(n, path, {"description", "start", "wobble", "steps"});
    FlightSpec f;
    f.name = name;
    if (n["description"]) f.description = text(n["description"], join(path, "description"));
    const YAML::Node start = required(n, "start", path);
    check_keys(start, join(path, "start"), {"position", "yaw"});
    f.start = vec3(required(start, "position", join(path, "start")), join(path, "start.position"));
    f.start_yaw = number(start, "yaw", join(path, "start"), 0.0) * kDeg;
    f.wobble = non_negative(n, "wobble", path, f.wobble);
    const YAML::Node steps = required(n, "steps", path);
    if (!steps.IsSequence() || steps.size() == 0) fail(steps, join(path, "steps"), "expected a non-empty list of steps");
    for (std::size_t i = 0; i < steps.size(); ++i) f.steps.push_back(parse_step(steps[i], index(join(path, "steps"), i)));
    scene_.flights.push_back(std::move(f));
  }

  FlightStep parse_step(const YAML::Node& n, const std::string& path) {
    if (!n.IsMap() || n.size() != 1)
      fail(n, path, "expected one of {takeoff: ..}, {hover: seconds}, {move: ..}, {approach: ..}, {yaw: ..}, {land: ..}");
    const std::string kind = n.begin()->first.as<std::string>();
    const YAML::Node v = n.begin()->second;
    const std::string p = join(path, kind);
    FlightStep s;
    s.phase = kind;
    auto common = [&](const YAML::Node& m) {
      if (m["phase"]) s.phase = text(m["phase"], join(p, "phase"));
    };
    auto yaw_fields = [&](const YAML::Node& m) {
      if (m["to"] && m["by"]) fail(m, p, "give 'to' or 'by', not both");
      if (m["to"]) s.yaw_to = as_number(m["to"], join(p, "to")) * kDeg;
      if (m["by"]) s.yaw_by = as_number(m["by"], join(p, "by")) * kDeg;
    };
    if (kind == "hover" || kind == "land") {
      s.kind = kind == "hover" ? FlightStep::Kind::kHover : FlightStep::Kind::kLand;
      if (v.IsScalar()) {
        s.duration = as_number(v, p);
        if (!(s.duration > 0)) fail(v, p, "expected a positive duration in seconds");
      } else {
        check_keys(v, p, {"duration", "phase"});
        s.duration = required_positive(v, "duration", p);
        common(v);
      }
    } else if (kind == "takeoff") {
      s.kind = FlightStep::Kind::kTakeoff;
      check_keys(v, p, {"height", "duration", "phase"});
      s.height = required_positive(v, "height", p);
      s.duration = positive(v, "duration", p, 2.5);
      common(v);
    } else if (kind == "yaw") {
      s.kind = FlightStep::Kind::kYaw;
      check_keys(v, p, {"to", "by", "duration", "phase"});
      yaw_fields(v);
      if (!s.yaw_to && !s.yaw_by) fail(v, p, "expected 'to' or 'by' (degrees)");
      s.duration = positive(v, "duration", p, 2.0);
      common(v);
    } else if (kind == "move") {
      s.kind = FlightStep::Kind::kMove;
      check_keys(v, p, {"to", "by", "speed", "accel_time", "yaw_to", "yaw_by", "phase"});
      if (v["to"].IsDefined() == v["by"].IsDefined()) fail(v, p, "expected exactly one of 'to' (world) or 'by' (forward, left, up)");
      if (v["to"]) s.to = vec3(v["to"], join(p, "to"));
      if (v["by"]) s.by = vec3(v["by"], join(p, "by"));
      s.speed = positive(v, "speed", p, s.speed);
      s.accel_time = positive(v, "accel_time", p, s.accel_time);
      if (v["yaw_to"] && v["yaw_by"]) fail(v, p, "give 'yaw_to' or 'yaw_by', not both");
      if (v["yaw_to"]) s.yaw_to = as_number(v["yaw_to"], join(p, "yaw_to")) * kDeg;
      if (v["yaw_by"]) s.yaw_by = as_number(v["yaw_by"], join(p, "yaw_by")) * kDeg;
      common(v);
    } else if (kind == "approach") {
      s.kind = FlightStep::Kind::kApproach;
      check_keys(v, p, {"target", "stop_distance", "speed", "accel_time", "phase"});
      s.target = text(required(v, "target", p), join(p, "target"));
      if (scene_.find_object(s.target) < 0) fail(v["target"], join(p, "target"), "no object named '" + s.target + "'");
      s.stop_distance = positive(v, "stop_distance", p, s.stop_distance);
      s.speed = positive(v, "speed", p, s.speed);
      s.accel_time = positive(v, "accel_time", p, s.accel_time);
      common(v);
    } else {
      fail(n, path, "unknown step '" + kind + "' (expected takeoff, hover, move, approach, yaw or land)");
    }
    return s;
  }

  Scene& scene_;
  std::map<std::string, Template> templates_;
  std::set<std::string> names_;
};

#ifndef AEROPTAM_CONFIG_DIR
#define AEROPTAM_CONFIG_DIR ""
#endif

}  // namespace

const char* to_string(LightMode mode) { return mode == LightMode::kDim ? "dim" : "normal"; }

Result<LightMode> parse_light_mode(const std::string& text) {
  if (text == "normal") return LightMode::kNormal;
  if (text == "dim") return LightMode::kDim;
  return make_error("", "light", "expected 'normal' or 'dim', got '" + text + "'");
}

Status SensorModel::validate(const std::string& where) const {
  const std::string w = where.empty() ? "" : where + ".";
  if (!(key > 0 && std::isfinite(key))) return make_error("", w + "key", "expected a positive number");
  if (!(gain > 0 && std::isfinite(gain))) return make_error("", w + "gain", "expected a positive number");
  if (!(full_well > 0 && std::isfinite(full_well))) return make_error("", w + "full_well", "expected a positive number");
  if (!(read_noise >= 0 && std::isfinite(read_noise))) return make_error("", w + "read_noise", "expected a number >= 0");
  if (!(veil >= 0 && veil < 1)) return make_error("", w + "veil", "expected a number in [0, 1)");
  if (!(denoise_sigma >= 0 && denoise_sigma <= 10)) return make_error("", w + "denoise_sigma", "expected 0..10 pixels");
  if (!(vignetting >= 0 && vignetting < 1)) return make_error("", w + "vignetting", "expected a number in [0, 1)");
  return Status::success();
}

int Scene::find_object(const std::string& n) const {
  for (std::size_t i = 0; i < objects.size(); ++i)
    if (objects[i].name == n) return static_cast<int>(i);
  return -1;
}

const FlightSpec* Scene::find_flight(const std::string& n) const {
  for (const auto& f : flights)
    if (f.name == n) return &f;
  return nullptr;
}

Aabb Scene::bounds() const {
  Aabb b;
  for (const auto& o : objects) b.extend(o.bounds);
  return b;
}

Result<Scene> parse_scene(const std::string& yaml_text, const std::string& file) {
  Scene scene;
  scene.source_file = file;
  try {
    const YAML::Node root = YAML::Load(yaml_text);
    if (!root.IsMap()) return make_error(file, "", "expected a YAML map (a scene file)");
    SceneParser(scene).parse(root);
  } catch (const ParseFailure& f) {
    return make_error(file, f.line > 0 ? fmt::format("line {}", f.line) : "",
                      f.field.empty() ? f.what : f.field + ": " + f.what);
  } catch (const YAML::Exception& e) {
    return make_error(file, fmt::format("line {}", e.mark.line + 1), "YAML syntax error: " + e.msg);
  }
  return scene;
}

Result<Scene> load_scene(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(path.string(), "", "cannot open the scene file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_scene(ss.str(), path.string());
}

std::optional<std::filesystem::path> config_dir() {
  namespace fs = std::filesystem;
  std::error_code ec;
  auto good = [&](const fs::path& p) { return !p.empty() && fs::is_directory(p / "scenes", ec); };
  if (const char* env = std::getenv("AEROPTAM_CONFIG_DIR"); env && *env) {
    if (good(env)) return fs::path(env);
  }
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path dir = exe.parent_path();
    for (const fs::path& c : {dir / "config", dir / ".." / "config", dir / ".." / "share" / "aeroptam" / "config"})
      if (good(c)) return fs::weakly_canonical(c, ec);
  }
  if (good(AEROPTAM_CONFIG_DIR)) return fs::path(AEROPTAM_CONFIG_DIR);
  return std::nullopt;
}

std::vector<std::string> builtin_scene_names() {
  std::vector<std::string> names;
  const auto dir = config_dir();
  if (!dir) return names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(*dir / "scenes", ec))
    if (e.path().extension() == ".yaml") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

Result<std::filesystem::path> find_scene_file(const std::string& name) {
  const auto dir = config_dir();
  if (!dir) return make_error("", "scene", "no config folder found (set AEROPTAM_CONFIG_DIR to the repository's config/)");
  const auto path = *dir / "scenes" / (name + ".yaml");
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec)) return path;
  std::string list;
  for (const auto& n : builtin_scene_names()) list += (list.empty() ? "" : ", ") + n;
  return make_error("", "scene", "no built-in scene '" + name + "' (available: " + list + ")");
}

Result<Scene> load_builtin_scene(const std::string& name) {
  auto path = find_scene_file(name);
  if (!path) return path.error();
  return load_scene(*path);
}

}  // namespace aeroptam::sim
