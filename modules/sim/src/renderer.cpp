// Renderer: multisampled z-buffer rasteriser with deferred, once-per-pixel shading.
//
// Per frame:
//  1. Faces are moved into the camera frame, back faces and faces outside the view are culled,
//     the rest clipped at the near plane and projected into a z-buffer of ss x ss samples per
//     pixel of an intermediate pinhole camera (same focal length as the output camera, wide
//     enough to cover it). Each sample stores 1/z (affine in screen coordinates for a plane) and
//     the face id. Sample (i, j) of the fine grid sits at pinhole pixel ((i - (ss-1)/2) / ss, ...).
//  2. Resolve: a pixel whose samples all see one face is shaded once at its centre; an edge pixel
//     shades each distinct face at one of its samples and weights it by coverage (MSAA).
//     Shading intersects the pixel ray with the face plane: z = h / (n.d), s = z (e_s.d) - e_s.o,
//     t likewise, with d = ((x - cx)/fx, (y - cy)/fy, 1). Texture level of detail comes from the
//     analytic derivatives ds/dx = z (e_s.x/fx - (e_s.d)(n.x/fx)/(n.d)) etc. Radiance =
//     albedo(s, t) * (baked irradiance(s, t) + emission).
//  3. The linear image is remapped into the output camera (distortion), then the sensor model
//     (scene.hpp SensorModel) turns it into 8-bit grey.
#include "aeroptam/sim/renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <numbers>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "aeroptam/core/hash.hpp"
#include "texture.hpp"

namespace aeroptam::sim {
namespace {

constexpr int kNoFace = -1;

struct Face {
  Vec3 o, es, et, n;       // world: origin corner, unit surface axes, outward unit normal
  double S = 0, T = 0;     // extents along es, et (m)
  std::vector<Vec3> poly;  // convex outline (world)
  int material = 0;
  int object = 0;
  int part = 0;            // global part index (its own shadows are skipped)
  float ks = 1, kt = 1;    // texels per metre along s, t
  float s0 = 0, t0 = 0;    // texel offsets
  int lm_off = 0, lm_nx = 2, lm_ny = 2;
  float lm_ks = 1, lm_kt = 1;  // lightmap cells per metre
  bool radial = false;     // a cylinder side: light it with the true (smooth) normal
  Vec3 axis = Vec3::Zero();  // cylinder base (radial faces)
  double sagitta = 0;      // how far the flat side lies inside the true cylinder
};

/// A face in the camera frame for the current frame (float, per-pixel use).
struct FaceFrame {
  float nA, nB, nC;  // n.d = nA x + nB y + nC  (x, y: intermediate pinhole pixels)
  float sA, sB, sC;  // e_s.d
  float tA, tB, tC;  // e_t.d
  float h;           // n.o (negative when the face looks at the camera)
  float so, to;      // e_s.o, e_t.o
  float n_x, n_y, n_z;  // camera-frame normal (for depth along arbitrary bearings)
};

struct PartRef {
  Shape shape;
  int object = 0;
};

/// Sutherland-Hodgman clip of a polygon (camera frame) against z >= near.
void clip_near(const std::vector<Vec3>& in, double near, std::vector<Vec3>& out) {
  out.clear();
  const std::size_t n = in.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& a = in[i];
    const Vec3& b = in[(i + 1) % n];
    const bool ain = a.z() >= near, bin = b.z() >= near;
    if (ain) out.push_back(a);
    if (ain != bin) {
      const double t = (near - a.z()) / (b.z() - a.z());
      out.push_back(a + t * (b - a));
    }
  }
}

/// log2 to about 0.02 (plenty for a mip level), continuous and monotonic; x > 0.
inline float fast_log2(float x) {
  std::uint32_t i;
  std::memcpy(&i, &x, sizeof i);
  const float e = static_cast<float>(static_cast<int>(i >> 23) - 127);
  i = (i & 0x007FFFFFu) | 0x3F800000u;
  float m;
  std::memcpy(&m, &i, sizeof m);
  const float p = m - 1.0f;
  return e + p * (1.4142136f - 0.4142136f * p);
}

/// sRGB transfer curve (with its linear toe), linear [0, 1] -> [0, 255].
double srgb(double v) {
  v = std::clamp(v, 0.0, 1.0);
  return 255.0 * (v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055);
}

}  // namespace

Status RenderOptions::validate() const {
  if (supersample < 1 || supersample > 4) return make_error("", "supersample", "expected 1..4");
  if (!(near > 0 && near < 1)) return make_error("", "near", "expected a distance in (0, 1) m");
  if (!(max_half_fov_deg >= 30 && max_half_fov_deg <= 85)) return make_error("", "max_half_fov_deg", "expected 30..85 degrees");
  if (!(lightmap_cell >= 0.01 && lightmap_cell <= 2)) return make_error("", "lightmap_cell", "expected 0.01..2 m");
  return Status::success();
}

struct Renderer::Impl {
  RenderOptions options;
  Camera camera;  // output camera
  // Intermediate pinhole (1x) and the fine raster.
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int W = 0, H = 0;
  int ss = 2, W2 = 0, H2 = 0;
  bool identity_map = true;
  cv::Mat map_x, map_y;        // float maps output -> intermediate
  cv::Mat map_fixed1, map_fixed2;  // the same, fixed point for cv::remap
  std::vector<Vec3> bearings;  // per output pixel (camera frame, z = 1 where defined, 0 = none)
  cv::Mat radius2;             // normalised squared distance from the principal point (output)

  std::vector<Face> faces;
  std::vector<PartRef> parts;
  std::vector<Aabb> object_bounds;
  std::vector<std::pair<int, int>> object_parts;  // [first, last) into parts
  std::vector<std::pair<int, int>> object_faces;  // [first, last) into faces
  std::vector<detail::MipTexture> textures;       // per material
  std::array<std::vector<float>, 2> lightmaps;    // per light mode
  std::array<std::vector<float>, 2> emission;     // per light mode, per material
  std::array<SensorModel, 2> sensors;
  double mean_irradiance = 1.0;  // normal lighting, area-weighted over all faces

  // Scratch.
  std::vector<float> zbuf;
  std::vector<int> idbuf;
  std::vector<FaceFrame> frame_faces;
  std::vector<Vec3> poly_c, clipped;
  cv::Mat linear, accum, remapped, noise;

  static int mode_index(LightMode m) { return m == LightMode::kDim ? 1 : 0; }

  // ---- construction ---------------------------------------------------------------------------

  void add_face(Face f, const Scene& scene, int object, int part, int material) {
    const Material& m = scene.materials[static_cast<std::size_t>(material)];
    const auto& tex = textures[static_cast<std::size_t>(material)];
    f.material = material;
    f.object = object;
    f.part = part;
    const double n = tex.size();
    if (m.mapping == Mapping::kFit) {
      f.ks = static_cast<float>(n / f.S);
      f.kt = static_cast<float>(n / f.T);
    } else {
      f.ks = static_cast<float>(n / m.tile.x());
      f.kt = static_cast<float>(n / m.tile.y());
      const std::uint64_t h = splitmix64(static_cast<std::uint64_t>(object) * 1315423911ULL + static_cast<std::uint64_t>(material));
      f.s0 += static_cast<float>((h & 0xFFFF) / 65536.0 * n);
      f.t0 += static_cast<float>(((h >> 16) & 0xFFFF) / 65536.0 * n);
    }
    faces.push_back(std::move(f));
  }

  void build_faces(const Scene& scene) {
    for (std::size_t oi = 0; oi < scene.objects.size(); ++oi) {
      const Object& obj = scene.objects[oi];
      const int object = static_cast<int>(oi);
      const int first_part = static_cast<int>(parts.size());
      const int first_face = static_cast<int>(faces.size());
      for (const Part& part : obj.parts) {
        const int pi = static_cast<int>(parts.size());
        parts.push_back(PartRef{part.shape, object});
        auto mat_of = [&](int i) { return part.face_material[i] >= 0 ? part.face_material[i] : part.material; };
        if (const auto* b = std::get_if<Box>(&part.shape)) {
          const Mat3 R = yaw_rotation(b->yaw);
          const Vec3 h = 0.5 * b->size;
          for (int k = 0; k < 3; ++k)
            for (int sgn = 0; sgn < 2; ++sgn) {
              Face f;
              const double sg = sgn == 0 ? 1.0 : -1.0;
              f.n = sg * R.col(k);
              const Vec3 fc = b->centre + f.n * h[k];
              if (k < 2) {
                f.es = Vec3::UnitZ().cross(f.n).normalized();
                f.et = -Vec3::UnitZ();
                f.S = b->size[1 - k];
                f.T = b->size.z();
              } else {
                f.es = R.col(0);
                f.et = sg * R.col(1);
                f.S = b->size.x();
                f.T = b->size.y();
              }
              f.o = fc - 0.5 * f.S * f.es - 0.5 * f.T * f.et;
              f.poly = {f.o, f.o + f.S * f.es, f.o + f.S * f.es + f.T * f.et, f.o + f.T * f.et};
              add_face(std::move(f), scene, object, pi, mat_of(2 * k + sgn));
            }
        } else {
          const auto& c = std::get<Cylinder>(part.shape);
          const int N = c.sides;
          const double step = 2.0 * std::numbers::pi / N;
          std::vector<Vec3> ring(static_cast<std::size_t>(N));
          for (int k = 0; k < N; ++k)
            ring[static_cast<std::size_t>(k)] = c.base + c.radius * Vec3(std::cos(k * step), std::sin(k * step), 0.0);
          const double chord = 2.0 * c.radius * std::sin(step / 2);
          for (int k = 0; k < N; ++k) {
            Face f;
            const double th = (k + 0.5) * step;
            f.n = Vec3(std::cos(th), std::sin(th), 0.0);
            f.es = Vec3::UnitZ().cross(f.n);
            f.et = -Vec3::UnitZ();
            f.S = chord;
            f.T = c.height;
            f.o = ring[static_cast<std::size_t>(k)] + Vec3(0, 0, c.height);
            f.poly = {f.o, f.o + f.S * f.es, f.o + f.S * f.es + f.T * f.et, f.o + f.T * f.et};
            f.radial = true;
            f.axis = c.base;
            f.sagitta = c.radius * (1.0 - std::cos(step / 2));
            const int m = mat_of(0);
            const auto& tex = textures[static_cast<std::size_t>(m)];
            f.s0 = static_cast<float>(k * chord * tex.size() / scene.materials[static_cast<std::size_t>(m)].tile.x());
            add_face(std::move(f), scene, object, pi, m);
          }
          for (int cap = 0; cap < 2; ++cap) {
            Face f;
            const bool top = cap == 0;
            f.n = top ? Vec3::UnitZ() : Vec3(-Vec3::UnitZ());
            f.es = Vec3::UnitX();
            f.et = top ? Vec3::UnitY() : Vec3(-Vec3::UnitY());
            f.S = f.T = 2.0 * c.radius;
            const Vec3 lift(0, 0, top ? c.height : 0.0);
            f.o = c.base + lift - c.radius * f.es - c.radius * f.et;
            for (const Vec3& v : ring) f.poly.push_back(v + lift);
            add_face(std::move(f), scene, object, pi, mat_of(top ? 4 : 5));
          }
        }
      }
      object_parts.emplace_back(first_part, static_cast<int>(parts.size()));
      object_faces.emplace_back(first_face, static_cast<int>(faces.size()));
      object_bounds.push_back(obj.bounds);
    }
  }

  /// True when the segment q -> q + dir (lambda in (0, 1)) hits any solid other than `skip`.
  bool occluded(const Vec3& q, const Vec3& dir, int skip) const {
    const Vec3 inv = dir.cwiseInverse();
    for (std::size_t o = 0; o < object_bounds.size(); ++o) {
      if (!ray_hits_aabb(object_bounds[o], q, inv, 1.0)) continue;
      for (int p = object_parts[o].first; p < object_parts[o].second; ++p) {
        if (p == skip) continue;
        const auto l = ray_intersect(parts[static_cast<std::size_t>(p)].shape, q, dir);
        if (l && *l < 1.0) return true;
      }
    }
    return false;
  }

  /// Fraction of unoccluded ambient light at q (normal n): 12 cosine-distributed rays of 0.6 m,
  /// near hits counting more.
  double ambient_visibility(const Vec3& q, const Vec3& n, int skip) const {
    constexpr int kRays = 12;
    constexpr double kLength = 0.6;
    Vec3 u = std::abs(n.z()) < 0.9 ? Vec3(n.cross(Vec3::UnitZ()).normalized()) : Vec3(n.cross(Vec3::UnitX()).normalized());
    const Vec3 v = n.cross(u);
    double occlusion = 0;
    for (int k = 0; k < kRays; ++k) {
      const double r = std::sqrt((k + 0.5) / kRays);
      const double phi = k * 2.399963229728653;  // golden angle
      const Vec3 d = (r * std::cos(phi)) * u + (r * std::sin(phi)) * v + std::sqrt(1.0 - r * r) * n;
      const Vec3 dir = kLength * d;
      const Vec3 inv = dir.cwiseInverse();
      double nearest = 1.0;
      for (std::size_t o = 0; o < object_bounds.size(); ++o) {
        if (!ray_hits_aabb(object_bounds[o], q, inv, nearest)) continue;
        for (int p = object_parts[o].first; p < object_parts[o].second; ++p) {
          if (p == skip) continue;
          const auto l = ray_intersect(parts[static_cast<std::size_t>(p)].shape, q, dir);
          if (l && *l < nearest) nearest = *l;
        }
      }
      occlusion += 1.0 - nearest;
    }
    return 1.0 - 0.85 * occlusion / kRays;
  }

  void bake_lightmaps(const Scene& scene) {
    std::size_t total = 0;
    for (Face& f : faces) {
      f.lm_nx = std::clamp(static_cast<int>(std::ceil(f.S / options.lightmap_cell)) + 1, 2, 48);
      f.lm_ny = std::clamp(static_cast<int>(std::ceil(f.T / options.lightmap_cell)) + 1, 2, 48);
      f.lm_off = static_cast<int>(total);
      f.lm_ks = static_cast<float>((f.lm_nx - 1) / f.S);
      f.lm_kt = static_cast<float>((f.lm_ny - 1) / f.T);
      total += static_cast<std::size_t>(f.lm_nx) * static_cast<std::size_t>(f.lm_ny);
    }
    for (auto& lm : lightmaps) lm.assign(total, 0.0f);
    const LightSetup* setups[2] = {&scene.normal, &scene.dim};
    double area_sum = 0, weighted = 0;
    for (const Face& f : faces) {
      double face_sum = 0;
      for (int j = 0; j < f.lm_ny; ++j)
        for (int i = 0; i < f.lm_nx; ++i) {
          const double inset_s = std::min(0.003, f.S / 4), inset_t = std::min(0.003, f.T / 4);
          const double s = std::clamp(f.S * i / (f.lm_nx - 1), inset_s, f.S - inset_s);
          const double t = std::clamp(f.T * j / (f.lm_ny - 1), inset_t, f.T - inset_t);
          const Vec3 p = f.o + s * f.es + t * f.et;
          Vec3 n = f.n;
          double lift = 0.003;
          if (f.radial) {
            const Vec3 r(p.x() - f.axis.x(), p.y() - f.axis.y(), 0.0);
            if (r.norm() > 1e-9) n = r.normalized();
            lift += f.sagitta;
          }
          const Vec3 q = p + lift * n;
          const double ao = options.ambient_occlusion ? ambient_visibility(q, n, f.part) : 1.0;
          for (int mode = 0; mode < 2; ++mode) {
            const LightSetup& ls = *setups[mode];
            double E = ls.ambient * ao;
            for (const Lamp& lamp : ls.lamps) {
              const Vec3 to = lamp.position - q;
              const double r2 = to.squaredNorm();
              const double r = std::sqrt(r2);
              const double cos_in = n.dot(to) / r;
              if (cos_in <= 0) continue;
              double dir_gain = 1.0;
              if (lamp.direction.squaredNorm() > 0) {
                const double c = std::max(0.0, -lamp.direction.dot(to) / r);
                dir_gain = std::pow(c, lamp.exponent);
                if (dir_gain <= 0) continue;
              }
              const double e = lamp.intensity * cos_in * dir_gain / (r2 + lamp.radius * lamp.radius);
              if (e < 1e-6 * (ls.ambient + 1e-3)) continue;
              if (occluded(q, to, f.part)) continue;
              E += e;
            }
            lightmaps[static_cast<std::size_t>(mode)][static_cast<std::size_t>(f.lm_off + j * f.lm_nx + i)] = static_cast<float>(E);
            if (mode == 0) face_sum += E;
          }
        }
      const double area = f.S * f.T;
      area_sum += area;
      weighted += area * face_sum / (f.lm_nx * f.lm_ny);
    }
    mean_irradiance = area_sum > 0 ? std::max(weighted / area_sum, 1e-9) : 1.0;
    for (int mode = 0; mode < 2; ++mode) {
      auto& em = emission[static_cast<std::size_t>(mode)];
      em.assign(scene.materials.size(), 0.0f);
      for (const auto& [m, value] : setups[mode]->emissive)
        em[static_cast<std::size_t>(m)] = static_cast<float>(value * mean_irradiance);
    }
  }

  void build_camera_maps() {
    const int w = camera.width(), h = camera.height();
    bearings.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), Vec3::Zero());
    fx = camera.fx();
    fy = camera.fy();
    identity_map = camera.model_name() == "pinhole";
    const double lim = std::tan(options.max_half_fov_deg * std::numbers::pi / 180.0);
    const double cos_lim = std::cos(options.max_half_fov_deg * std::numbers::pi / 180.0);
    if (identity_map) {
      cx = camera.cx();
      cy = camera.cy();
      W = w;
      H = h;
      for (int v = 0; v < h; ++v)
        for (int u = 0; u < w; ++u)
          bearings[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u)] =
              Vec3((u - cx) / fx, (v - cy) / fy, 1.0);
    } else {
      double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
      for (int v = 0; v < h; ++v)
        for (int u = 0; u < w; ++u) {
          const Vec3 b = camera.unproject(Vec2(u, v));
          if (!(b.z() > cos_lim * b.norm()) || !b.allFinite()) continue;
          const Vec3 bz = b / b.z();
          bearings[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u)] = bz;
          xmin = std::min(xmin, bz.x());
          xmax = std::max(xmax, bz.x());
          ymin = std::min(ymin, bz.y());
          ymax = std::max(ymax, bz.y());
        }
      xmin = std::max(xmin, -lim);
      xmax = std::min(xmax, lim);
      ymin = std::max(ymin, -lim);
      ymax = std::min(ymax, lim);
      cx = -xmin * fx + 2.0;
      cy = -ymin * fy + 2.0;
      W = static_cast<int>(std::ceil((xmax - xmin) * fx)) + 5;
      H = static_cast<int>(std::ceil((ymax - ymin) * fy)) + 5;
      map_x.create(h, w, CV_32F);
      map_y.create(h, w, CV_32F);
      for (int v = 0; v < h; ++v)
        for (int u = 0; u < w; ++u) {
          const Vec3& b = bearings[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u)];
          const bool ok = b.z() > 0;
          map_x.at<float>(v, u) = ok ? static_cast<float>(fx * b.x() + cx) : -10.0f;
          map_y.at<float>(v, u) = ok ? static_cast<float>(fy * b.y() + cy) : -10.0f;
        }
      cv::convertMaps(map_x, map_y, map_fixed1, map_fixed2, CV_16SC2);
    }
    ss = options.supersample;
    W2 = W * ss;
    H2 = H * ss;
    zbuf.resize(static_cast<std::size_t>(W2) * static_cast<std::size_t>(H2));
    idbuf.resize(zbuf.size());
    radius2.create(h, w, CV_32F);
    const double ccx = camera.cx(), ccy = camera.cy();
    const double rc2 = std::max({ccx * ccx + ccy * ccy, (w - 1 - ccx) * (w - 1 - ccx) + ccy * ccy,
                                 ccx * ccx + (h - 1 - ccy) * (h - 1 - ccy),
                                 (w - 1 - ccx) * (w - 1 - ccx) + (h - 1 - ccy) * (h - 1 - ccy)});
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u)
        radius2.at<float>(v, u) = static_cast<float>(((u - ccx) * (u - ccx) + (v - ccy) * (v - ccy)) / rc2);
  }

  // ---- per frame ------------------------------------------------------------------------------

  /// Rasterises all faces seen from T_w_c into zbuf / idbuf and fills frame_faces.
  void rasterise(const SE3& T_w_c) {
    std::fill(zbuf.begin(), zbuf.end(), 0.0f);
    std::fill(idbuf.begin(), idbuf.end(), kNoFace);
    frame_faces.resize(faces.size());
    const SE3 T_c_w = T_w_c.inverse();
    const Mat3 R = T_c_w.rotation();
    const Vec3 tr = T_c_w.translation();
    const double xlo = -cx / fx, xhi = (W - 1 - cx) / fx, ylo = -cy / fy, yhi = (H - 1 - cy) / fy;
    const double fx2 = fx * ss, fy2 = fy * ss;
    const double cx2 = cx * ss + 0.5 * (ss - 1), cy2 = cy * ss + 0.5 * (ss - 1);
    const double near = options.near;
    for (std::size_t oi = 0; oi < object_bounds.size(); ++oi) {
      // Frustum test of the object's bounding box.
      const Aabb& bb = object_bounds[oi];
      bool out[5] = {true, true, true, true, true};
      for (int k = 0; k < 8; ++k) {
        const Vec3 pw((k & 1) ? bb.max.x() : bb.min.x(), (k & 2) ? bb.max.y() : bb.min.y(), (k & 4) ? bb.max.z() : bb.min.z());
        const Vec3 p = R * pw + tr;
        out[0] = out[0] && p.z() < near;
        out[1] = out[1] && p.x() < xlo * p.z() - 1e-6;
        out[2] = out[2] && p.x() > xhi * p.z() + 1e-6;
        out[3] = out[3] && p.y() < ylo * p.z() - 1e-6;
        out[4] = out[4] && p.y() > yhi * p.z() + 1e-6;
      }
      if (out[0] || out[1] || out[2] || out[3] || out[4]) continue;
      for (int fi = object_faces[oi].first; fi < object_faces[oi].second; ++fi) {
        const Face& f = faces[static_cast<std::size_t>(fi)];
        const Vec3 o = R * f.o + tr;
        const Vec3 n = R * f.n;
        const double h = n.dot(o);
        if (h >= -1e-9) continue;  // back face (or edge-on)
        poly_c.clear();
        for (const Vec3& v : f.poly) poly_c.push_back(R * v + tr);
        clip_near(poly_c, near, clipped);
        if (clipped.size() < 3) continue;
        // Project into the fine raster.
        double ymin = 1e300, ymax = -1e300, xmin = 1e300, xmax = -1e300;
        std::array<Vec2, 64> pts;
        const std::size_t np = std::min<std::size_t>(clipped.size(), pts.size());
        for (std::size_t k = 0; k < np; ++k) {
          const Vec3& p = clipped[k];
          pts[k] = Vec2(fx2 * p.x() / p.z() + cx2, fy2 * p.y() / p.z() + cy2);
          ymin = std::min(ymin, pts[k].y());
          ymax = std::max(ymax, pts[k].y());
          xmin = std::min(xmin, pts[k].x());
          xmax = std::max(xmax, pts[k].x());
        }
        if (xmax < 0 || xmin > W2 - 1 || ymax < 0 || ymin > H2 - 1) continue;
        const int j0 = std::max(0, static_cast<int>(std::ceil(ymin)));
        const int j1 = std::min(H2 - 1, static_cast<int>(std::ceil(ymax)) - 1);
        if (j1 < j0) continue;
        // Plane: 1/z = (n.d) / h with d = ((X - cx2)/fx2, (Y - cy2)/fy2, 1).
        const double A = n.x() / (fx2 * h), B = n.y() / (fy2 * h);
        const double C = (n.z() - n.x() * cx2 / fx2 - n.y() * cy2 / fy2) / h;
        // Per-frame shading data in intermediate-pinhole pixels.
        const Vec3 es = R * f.es, et = R * f.et;
        FaceFrame& ff = frame_faces[static_cast<std::size_t>(fi)];
        auto affine = [&](const Vec3& a, float& ka, float& kb, float& kc) {
          ka = static_cast<float>(a.x() / fx);
          kb = static_cast<float>(a.y() / fy);
          kc = static_cast<float>(a.z() - a.x() * cx / fx - a.y() * cy / fy);
        };
        affine(n, ff.nA, ff.nB, ff.nC);
        affine(es, ff.sA, ff.sB, ff.sC);
        affine(et, ff.tA, ff.tB, ff.tC);
        ff.h = static_cast<float>(h);
        ff.so = static_cast<float>(es.dot(o));
        ff.to = static_cast<float>(et.dot(o));
        ff.n_x = static_cast<float>(n.x());
        ff.n_y = static_cast<float>(n.y());
        ff.n_z = static_cast<float>(n.z());
        const float Af = static_cast<float>(A);
        for (int j = j0; j <= j1; ++j) {
          double xl = 1e300, xr = -1e300;
          for (std::size_t k = 0; k < np; ++k) {
            const Vec2* a = &pts[k];
            const Vec2* b = &pts[(k + 1) % np];
            if (a->y() > b->y()) std::swap(a, b);
            if (!(j >= a->y() && j < b->y())) continue;
            const double x = a->x() + (j - a->y()) * (b->x() - a->x()) / (b->y() - a->y());
            xl = std::min(xl, x);
            xr = std::max(xr, x);
          }
          if (xr < xl) continue;
          const int i0 = std::max(0, static_cast<int>(std::ceil(xl)));
          const int i1 = std::min(W2 - 1, static_cast<int>(std::ceil(xr)) - 1);
          if (i1 < i0) continue;
          const float row = static_cast<float>(B * j + C);
          float* z = zbuf.data() + static_cast<std::size_t>(j) * static_cast<std::size_t>(W2);
          int* id = idbuf.data() + static_cast<std::size_t>(j) * static_cast<std::size_t>(W2);
          for (int i = i0; i <= i1; ++i) {
            const float iz = row + Af * static_cast<float>(i);
            if (iz > z[i]) {
              z[i] = iz;
              id[i] = fi;
            }
          }
        }
      }
    }
  }

  /// Radiance of face fi seen through intermediate-pinhole pixel position (x, y).
  float shade(int fi, float x, float y, const float* lightmap, const float* emit) const {
    const Face& f = faces[static_cast<std::size_t>(fi)];
    const FaceFrame& ff = frame_faces[static_cast<std::size_t>(fi)];
    const float nd = ff.nA * x + ff.nB * y + ff.nC;
    if (nd >= 0.0f) return 0.0f;
    const float inv_nd = 1.0f / nd;
    const float z = ff.h * inv_nd;
    const float sd = ff.sA * x + ff.sB * y + ff.sC;
    const float td = ff.tA * x + ff.tB * y + ff.tC;
    const float s = z * sd - ff.so;
    const float t = z * td - ff.to;
    // Texture footprint of one pixel (texels), for the mip level.
    const float dsx = z * (ff.sA - sd * ff.nA * inv_nd) * f.ks, dtx = z * (ff.tA - td * ff.nA * inv_nd) * f.kt;
    const float dsy = z * (ff.sB - sd * ff.nB * inv_nd) * f.ks, dty = z * (ff.tB - td * ff.nB * inv_nd) * f.kt;
    const float rho2 = std::max(dsx * dsx + dtx * dtx, dsy * dsy + dty * dty);
    const float lod = rho2 > 1.0f ? 0.5f * fast_log2(rho2) : 0.0f;
    const auto& tex = textures[static_cast<std::size_t>(f.material)];
    const float albedo = tex.sample(s * f.ks + f.s0, t * f.kt + f.t0, lod);
    // Lightmap (bilinear, clamped).
    const float gs = std::clamp(s * f.lm_ks, 0.0f, static_cast<float>(f.lm_nx - 1));
    const float gt = std::clamp(t * f.lm_kt, 0.0f, static_cast<float>(f.lm_ny - 1));
    const int i0 = std::min(static_cast<int>(gs), f.lm_nx - 2), j0 = std::min(static_cast<int>(gt), f.lm_ny - 2);
    const float as = gs - static_cast<float>(i0), at = gt - static_cast<float>(j0);
    const float* L = lightmap + f.lm_off + j0 * f.lm_nx + i0;
    const float top = L[0] + as * (L[1] - L[0]);
    const float bot = L[f.lm_nx] + as * (L[f.lm_nx + 1] - L[f.lm_nx]);
    const float E = top + at * (bot - top);
    return albedo * (E + emit[f.material]);
  }

  /// Resolves the multisampled buffers into `out` (intermediate size, CV_32F radiance).
  void resolve(LightMode light, cv::Mat& out) {
    out.create(H, W, CV_32F);
    const int mode = mode_index(light);
    const float* lm = lightmaps[static_cast<std::size_t>(mode)].data();
    const float* em = emission[static_cast<std::size_t>(mode)].data();
    const int n = ss * ss;
    const float inv_ss = 1.0f / static_cast<float>(ss);
    const float off = 0.5f * static_cast<float>(ss - 1);
    std::array<int, 16> ids{};
    std::array<float, 16> vals{};
    for (int y = 0; y < H; ++y) {
      float* row = out.ptr<float>(y);
      for (int x = 0; x < W; ++x) {
        bool same = true;
        for (int sj = 0; sj < ss; ++sj)
          for (int si = 0; si < ss; ++si) {
            const int k = sj * ss + si;
            ids[static_cast<std::size_t>(k)] =
                idbuf[static_cast<std::size_t>(y * ss + sj) * static_cast<std::size_t>(W2) + static_cast<std::size_t>(x * ss + si)];
            same = same && ids[static_cast<std::size_t>(k)] == ids[0];
          }
        if (same) {
          row[x] = ids[0] == kNoFace ? 0.0f : shade(ids[0], static_cast<float>(x), static_cast<float>(y), lm, em);
          continue;
        }
        float sum = 0;
        for (int k = 0; k < n; ++k) {
          const int id = ids[static_cast<std::size_t>(k)];
          float v = 0;
          if (id != kNoFace) {
            int prev = -1;
            for (int q = 0; q < k; ++q)
              if (ids[static_cast<std::size_t>(q)] == id) {
                prev = q;
                break;
              }
            if (prev >= 0) {
              v = vals[static_cast<std::size_t>(prev)];
            } else {
              const int si = k % ss, sj = k / ss;
              const float px = static_cast<float>(x) + (static_cast<float>(si) - off) * inv_ss;
              const float py = static_cast<float>(y) + (static_cast<float>(sj) - off) * inv_ss;
              v = shade(id, px, py, lm, em);
            }
          }
          vals[static_cast<std::size_t>(k)] = v;
          sum += v;
        }
        row[x] = sum / static_cast<float>(n);
      }
    }
  }

  void to_output(const cv::Mat& lin, cv::Mat& out) {
    if (identity_map) {
      out = lin;
      return;
    }
    cv::remap(lin, out, map_fixed1, map_fixed2, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  }

  cv::Mat depth_image() const {
    const int w = camera.width(), h = camera.height();
    cv::Mat depth(h, w, CV_32F, cv::Scalar(0));
    const float off = 0.5f * static_cast<float>(ss - 1);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const Vec3& b = bearings[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u)];
        if (!(b.z() > 0)) continue;
        const double xr = identity_map ? u : fx * b.x() + cx;
        const double yr = identity_map ? v : fy * b.y() + cy;
        const long X = static_cast<long>(std::floor(xr * ss + off + 0.5)), Y = static_cast<long>(std::floor(yr * ss + off + 0.5));
        if (X < 0 || Y < 0 || X >= W2 || Y >= H2) continue;
        const int id = idbuf[static_cast<std::size_t>(Y) * static_cast<std::size_t>(W2) + static_cast<std::size_t>(X)];
        if (id == kNoFace) continue;
        const FaceFrame& ff = frame_faces[static_cast<std::size_t>(id)];
        const double nb = ff.n_x * b.x() + ff.n_y * b.y() + ff.n_z * b.z();
        if (nb >= 0) continue;
        depth.at<float>(v, u) = static_cast<float>(ff.h / nb * b.z());
      }
    return depth;
  }

  cv::Mat sensor(const cv::Mat& L, const FrameSettings& fs) {
    const SensorModel& sm = sensors[static_cast<std::size_t>(mode_index(fs.light))];
    const double exposure = sm.key / mean_irradiance * sm.gain * fs.exposure_scale;
    const int w = L.cols, h = L.rows;
    noise.create(h, w, CV_32F);
    cv::RNG rng(splitmix64(fs.noise_seed ^ 0xA5A5A5A5ULL));
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
    cv::Mat v(h, w, CV_32F);
    const float fw = static_cast<float>(sm.full_well / sm.gain);  // electrons per unit v
    const float rn2 = static_cast<float>(sm.read_noise * sm.read_noise);
    const float veil = fs.blackout ? 0.0f : static_cast<float>(sm.veil);
    const float ex = fs.blackout ? 0.0f : static_cast<float>(exposure);
    const float vig = static_cast<float>(sm.vignetting);
    for (int y = 0; y < h; ++y) {
      const float* l = L.ptr<float>(y);
      const float* r2 = radius2.ptr<float>(y);
      const float* nz = noise.ptr<float>(y);
      float* o = v.ptr<float>(y);
      for (int x = 0; x < w; ++x) {
        const float sig = std::min(1.2f, l[x] * ex * (1.0f - vig * r2[x]) + veil);
        const float e = sig * fw;
        o[x] = sig + std::sqrt(std::max(e, 0.0f) + rn2) / fw * nz[x];
      }
    }
    if (sm.denoise_sigma > 0) cv::GaussianBlur(v, v, cv::Size(0, 0), sm.denoise_sigma, sm.denoise_sigma, cv::BORDER_REFLECT);
    static const std::vector<std::uint8_t> lut = [] {
      std::vector<std::uint8_t> t(16385);
      for (int i = 0; i <= 16384; ++i) t[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(std::lround(srgb(i / 16384.0)));
      return t;
    }();
    cv::Mat out(h, w, CV_8U);
    for (int y = 0; y < h; ++y) {
      const float* s = v.ptr<float>(y);
      std::uint8_t* o = out.ptr<std::uint8_t>(y);
      for (int x = 0; x < w; ++x) {
        const int i = static_cast<int>(std::clamp(s[x], 0.0f, 1.0f) * 16384.0f + 0.5f);
        o[x] = lut[static_cast<std::size_t>(i)];
      }
    }
    return out;
  }
};

Renderer::Renderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

Result<Renderer> Renderer::create(const Scene& scene, const Camera& camera, const RenderOptions& options) {
  if (const Status s = options.validate(); !s.ok()) return make_error("", "render options", s.error().message);
  if (camera.width() <= 0 || camera.height() <= 0) return make_error("", "camera", "expected a camera with a positive size");
  if (scene.objects.empty()) return make_error(scene.source_file, "objects", "the scene has no objects to draw");
  for (int m = 0; m < 2; ++m) {
    const LightSetup& ls = m == 0 ? scene.normal : scene.dim;
    if (const Status s = ls.sensor.validate(m == 0 ? "lighting.normal.sensor" : "lighting.dim.sensor"); !s.ok())
      return make_error(scene.source_file, "", s.error().message);
  }
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->camera = camera;
  impl->sensors = {scene.normal.sensor, scene.dim.sensor};
  for (const Material& m : scene.materials) impl->textures.push_back(detail::make_texture(m));
  impl->build_faces(scene);
  impl->bake_lightmaps(scene);
  impl->build_camera_maps();
  return Renderer(std::move(impl));
}

RenderOutput Renderer::render(const SE3& T_w_c, const FrameSettings& settings) {
  return render_blurred({T_w_c}, settings);
}

RenderOutput Renderer::render_blurred(const std::vector<SE3>& poses, const FrameSettings& settings) {
  AEROPTAM_CHECK(!poses.empty(), "render_blurred needs at least one pose");
  Impl& m = *impl_;
  RenderOutput out;
  // Render the middle pose last so that the depth belongs to it.
  const std::size_t mid = poses.size() / 2;
  if (poses.size() == 1) {
    m.rasterise(poses[0]);
    m.resolve(settings.light, m.linear);
  } else {
    m.accum = cv::Mat::zeros(m.H, m.W, CV_32F);
    for (std::size_t k = 0; k < poses.size(); ++k) {
      if (k == mid) continue;
      m.rasterise(poses[k]);
      m.resolve(settings.light, m.linear);
      m.accum += m.linear;
    }
    m.rasterise(poses[mid]);
    m.resolve(settings.light, m.linear);
    m.accum += m.linear;
    m.linear = m.accum / static_cast<double>(poses.size());
  }
  m.to_output(m.linear, m.remapped);
  out.image = m.sensor(m.remapped, settings);
  if (settings.want_depth) out.depth = m.depth_image();
  return out;
}

cv::Mat Renderer::radiance(const SE3& T_w_c, LightMode light) {
  Impl& m = *impl_;
  m.rasterise(T_w_c);
  m.resolve(light, m.linear);
  cv::Mat out;
  m.to_output(m.linear, out);
  return out.clone();
}

const Camera& Renderer::camera() const { return impl_->camera; }

double Renderer::exposure(LightMode light) const {
  const SensorModel& sm = impl_->sensors[static_cast<std::size_t>(Impl::mode_index(light))];
  return sm.key / impl_->mean_irradiance * sm.gain;
}

std::size_t Renderer::face_count() const { return impl_->faces.size(); }

}  // namespace aeroptam::sim
