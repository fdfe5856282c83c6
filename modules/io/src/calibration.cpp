#include "aeroptam/io/calibration.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <yaml-cpp/yaml.h>

#include "aeroptam/io/sinks.hpp"
#include "text.hpp"

namespace aeroptam::io {
namespace {

using detail::trim;

// ------------------------------------------------------------------------------- YAML helpers

/// A YAML map plus the file it came from, so that every error can name file, line and field.
struct YamlDoc {
  std::string file;
  YAML::Node root;

  bool has(const std::string& key) const { return root[key].IsDefined() && !root[key].IsNull(); }

  std::string where(const YAML::Node& n) const {
    const auto m = n.Mark();
    return m.line >= 0 ? std::to_string(m.line + 1) : std::string();
  }
  Error error(const YAML::Node& n, const std::string& key, const std::string& what) const {
    return make_error(file, n.IsDefined() ? where(n) : "", key + ": " + what);
  }
  Error missing(const std::string& key, const std::string& what) const {
    return make_error(file, "", key + ": missing, expected " + what);
  }

  static Result<double> scalar_double(const YamlDoc& d, const YAML::Node& n, const std::string& key) {
    if (!n.IsScalar()) return d.error(n, key, "expected a number");
    const std::string s = n.Scalar();
    std::string_view v = trim(s);
    if (!v.empty() && v.front() == '+') v.remove_prefix(1);
    double x = 0;
    const auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
    std::string lower(v);
    std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
    if (lower == ".nan" || lower == ".inf" || lower == "-.inf") x = std::nan("");
    else if (ec != std::errc() || p != v.data() + v.size()) {
      return d.error(n, key, "expected a number, got '" + s + "'");
    }
    if (!std::isfinite(x)) return d.error(n, key, "expected a finite number, got '" + s + "'");
    return x;
  }

  /// Camera::create names the field ("fx: ..."); add the line where the file sets it.
  Error camera_error(const std::string& message, std::initializer_list<const char*> keys = {}) const {
    const auto colon = message.find(':');
    const std::string field = colon == std::string::npos ? std::string() : message.substr(0, colon);
    for (const char* k : keys) {
      if (field == k && has(k)) return make_error(file, where(root[k]), message);
    }
    return make_error(file, "", message);
  }

  Result<double> number(const std::string& key) const {
    if (!has(key)) return missing(key, "a number");
    return scalar_double(*this, root[key], key);
  }

  Result<int> integer(const std::string& key) const {
    auto v = number(key);
    if (!v) return v.error();
    if (*v != std::floor(*v) || std::abs(*v) > 1e9) {
      return error(root[key], key, "expected an integer, got '" + root[key].Scalar() + "'");
    }
    return static_cast<int>(*v);
  }

  Result<std::string> text(const std::string& key) const {
    if (!has(key)) return missing(key, "a string");
    if (!root[key].IsScalar()) return error(root[key], key, "expected a string");
    return root[key].Scalar();
  }

  /// A flow or block sequence of numbers, or an OpenCV matrix {rows, cols, data}.
  Result<std::vector<double>> numbers(const YAML::Node& n, const std::string& key) const {
    if (n.IsMap() && !n["data"].IsDefined()) return error(n, key, "expected a list of numbers or {rows, cols, data}");
    // Initialised, never assigned: assigning a YAML::Node writes through to the node it refers to.
    const YAML::Node seq = n.IsMap() ? n["data"] : n;
    if (!seq.IsSequence()) return error(n, key, "expected a list of numbers");
    std::vector<double> out;
    for (size_t i = 0; i < seq.size(); ++i) {
      auto v = scalar_double(*this, seq[i], key + "[" + std::to_string(i) + "]");
      if (!v) return v.error();
      out.push_back(*v);
    }
    if (n.IsMap() && n["rows"].IsDefined() && n["cols"].IsDefined()) {
      auto rows = scalar_double(*this, n["rows"], key + ".rows");
      auto cols = scalar_double(*this, n["cols"], key + ".cols");
      if (!rows) return rows.error();
      if (!cols) return cols.error();
      if (static_cast<double>(out.size()) != *rows * *cols) {
        return error(n, key, "data has " + std::to_string(out.size()) + " values, expected rows*cols = " +
                                 std::to_string(static_cast<int>(*rows * *cols)));
      }
    }
    return out;
  }
  Result<std::vector<double>> numbers(const std::string& key) const {
    if (!has(key)) return missing(key, "a list of numbers");
    return numbers(root[key], key);
  }
};

// ------------------------------------------------------------------------------ model helpers

Result<Camera> make_camera(const std::string& file, int width, int height, const CameraParams& params) {
  auto cam = Camera::create(width, height, params);
  if (!cam) return make_error(file, "", cam.error().message);
  return cam;
}

/// Radial-tangential (OpenCV order k1 k2 p1 p2 [k3 [k4 k5 k6 [s1..s4 [tx ty]]]]). Terms beyond k3
/// must be zero: the camera models have no rational or thin-prism terms.
Result<CameraParams> radtan_params(const std::string& file, const std::string& field, double fx, double fy,
                                   double cx, double cy, const std::vector<double>& d) {
  if (d.size() < 4) {
    return make_error(file, "", field + ": expected 4 or 5 coefficients k1 k2 p1 p2 [k3], got " +
                                    std::to_string(d.size()));
  }
  for (size_t i = 5; i < d.size(); ++i) {
    if (d[i] != 0.0) {
      return make_error(file, "", field + ": coefficient " + std::to_string(i + 1) +
                                      " is non-zero; only k1 k2 p1 p2 k3 are supported (no rational model)");
    }
  }
  RadTanParams p;
  p.fx = fx, p.fy = fy, p.cx = cx, p.cy = cy;
  p.k1 = d[0], p.k2 = d[1], p.p1 = d[2], p.p2 = d[3], p.k3 = d.size() > 4 ? d[4] : 0.0;
  return CameraParams{p};
}

bool all_zero(const std::vector<double>& d) {
  return std::all_of(d.begin(), d.end(), [](double v) { return v == 0.0; });
}

/// Row-major 4x4 -> SE3, checking that it is a rigid transform.
Result<SE3> se3_from_row_major(const std::string& file, const std::string& where, const std::string& field,
                               const std::vector<double>& v) {
  if (v.size() != 16) {
    return make_error(file, where, field + ": expected 16 numbers (row-major 4x4), got " + std::to_string(v.size()));
  }
  Mat4 T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = v[static_cast<size_t>(4 * r + c)];
  if ((T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-6) {
    return make_error(file, where, field + ": last row must be 0 0 0 1");
  }
  const Mat3 R = T.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Mat3::Identity()).norm() > 1e-3 || R.determinant() < 0) {
    return make_error(file, where, field + ": the 3x3 block is not a rotation matrix");
  }
  return SE3::from_matrix(T);
}

Error size_needed(const std::string& file, const std::string& what) {
  return make_error(file, "image size",
                    what + " has no image size; pass it (it is taken from the first frame when the "
                           "calibration is opened together with an input)");
}

// ------------------------------------------------------------------------------------- readers

Result<Calibration> read_ptam_cfg(const std::string& file, const std::string& text,
                                  std::optional<ImageSize> size_hint) {
  const auto lines = detail::split_lines(text);
  for (size_t i = 0; i < lines.size(); ++i) {
    std::string_view line = lines[i];
    if (const auto c = line.find("//"); c != std::string_view::npos) line = line.substr(0, c);
    const auto key = line.find("Camera.Parameters");
    if (key == std::string_view::npos) continue;
    const std::string where = detail::line_ref(i + 1);
    const auto eq = line.find('=', key);
    const auto open = line.find('[', key);
    const auto close = line.rfind(']');
    if (eq == std::string_view::npos || open == std::string_view::npos || close == std::string_view::npos ||
        close < open) {
      return make_error(file, where, "Camera.Parameters: expected 'Camera.Parameters=[ fx/W fy/H cx/W cy/H w ]'");
    }
    std::vector<double> v;
    for (auto f : detail::split_fields(line.substr(open + 1, close - open - 1), true)) {
      auto x = detail::parse_double(f);
      if (!x) return make_error(file, where, "Camera.Parameters: expected a finite number, got '" + std::string(f) + "'");
      v.push_back(*x);
    }
    if (v.size() != 5 && v.size() != 4) {
      return make_error(file, where, "Camera.Parameters: expected 5 values [fx/W fy/H cx/W cy/H w], got " +
                                         std::to_string(v.size()));
    }
    if (!size_hint) return size_needed(file, "PTAM camera.cfg");
    const double W = size_hint->width, H = size_hint->height;
    const double fx = W * v[0], fy = H * v[1];
    const double cx = W * v[2] - 0.5, cy = H * v[3] - 0.5;  // PTAM's pixel-centre offset
    CameraParams params;
    if (v.size() == 5 && v[4] != 0.0) {
      params = AtanParams{fx, fy, cx, cy, v[4]};
    } else {
      params = PinholeParams{fx, fy, cx, cy};
    }
    auto cam = make_camera(file, size_hint->width, size_hint->height, params);
    if (!cam) return cam.error();
    return Calibration{*cam, 0.0, std::nullopt, "ptam-cfg", file};
  }
  return make_error(file, "", "Camera.Parameters: not found");
}

/// 3x3 camera matrix from JSON: nested [[..],[..],[..]], a flat [9] or {rows, cols, data}.
Result<std::vector<double>> json_numbers(const std::string& file, const nlohmann::json& j, const std::string& key) {
  std::vector<double> out;
  const nlohmann::json* arr = &j;
  if (j.is_object()) {
    if (!j.contains("data")) return make_error(file, key, "expected an array or {rows, cols, data}");
    arr = &j["data"];
  }
  if (!arr->is_array()) return make_error(file, key, "expected an array of numbers");
  for (const auto& e : *arr) {
    if (e.is_array()) {
      for (const auto& x : e) {
        if (!x.is_number()) return make_error(file, key, "expected numbers");
        out.push_back(x.get<double>());
      }
    } else if (e.is_number()) {
      out.push_back(e.get<double>());
    } else {
      return make_error(file, key, "expected numbers");
    }
  }
  for (double x : out) {
    if (!std::isfinite(x)) return make_error(file, key, "expected finite numbers");
  }
  return out;
}

Result<Calibration> read_opencv_values(const std::string& file, const std::string& format,
                                       const std::vector<double>& K, const std::string& k_field,
                                       const std::vector<double>& dist, const std::string& d_field,
                                       std::optional<ImageSize> size, double rate_hz) {
  if (K.size() != 9) {
    return make_error(file, "", k_field + ": expected a 3x3 matrix, got " + std::to_string(K.size()) + " values");
  }
  if (K[1] != 0.0 || K[3] != 0.0 || K[6] != 0.0 || K[7] != 0.0 || K[8] != 1.0) {
    return make_error(file, "", k_field + ": expected [fx 0 cx; 0 fy cy; 0 0 1] (no skew)");
  }
  if (!size) return size_needed(file, format + " file");
  const double fx = K[0], fy = K[4], cx = K[2], cy = K[5];
  CameraParams params = PinholeParams{fx, fy, cx, cy};
  if (!dist.empty() && !all_zero(dist)) {
    auto p = radtan_params(file, d_field, fx, fy, cx, cy, dist);
    if (!p) return p.error();
    params = *p;
  }
  auto cam = make_camera(file, size->width, size->height, params);
  if (!cam) return cam.error();
  return Calibration{*cam, rate_hz, std::nullopt, format, file};
}

Result<Calibration> read_opencv_json(const std::string& file, const std::string& text,
                                     std::optional<ImageSize> size_hint) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    return make_error(file, "", std::string("invalid JSON: ") + e.what());
  }
  if (!j.is_object()) return make_error(file, "", "expected a JSON object");
  const auto pick = [&](std::initializer_list<const char*> keys) -> std::string {
    for (const char* k : keys)
      if (j.contains(k)) return k;
    return {};
  };
  const std::string k_key = pick({"CameraMatrix", "camera_matrix", "K"});
  if (k_key.empty()) {
    return make_error(file, "", "unknown calibration format: JSON without CameraMatrix / camera_matrix");
  }
  auto K = json_numbers(file, j[k_key], k_key);
  if (!K) return K.error();
  const std::string d_key = pick({"DistortionCoefficients", "distortion_coefficients", "dist_coeffs", "D"});
  std::vector<double> dist;
  if (!d_key.empty()) {
    auto d = json_numbers(file, j[d_key], d_key);
    if (!d) return d.error();
    dist = *d;
  }
  std::optional<ImageSize> size = size_hint;
  const std::string w_key = pick({"image_width", "width", "ImageWidth"});
  const std::string h_key = pick({"image_height", "height", "ImageHeight"});
  if (!w_key.empty() && !h_key.empty()) {
    if (!j[w_key].is_number_integer()) return make_error(file, w_key, "expected an integer");
    if (!j[h_key].is_number_integer()) return make_error(file, h_key, "expected an integer");
    size = ImageSize{j[w_key].get<int>(), j[h_key].get<int>()};
  }
  return read_opencv_values(file, "opencv-json", *K, k_key, dist, d_key, size, 0.0);
}

Result<Calibration> read_opencv_xml(const std::string& file, std::optional<ImageSize> size_hint) {
  cv::FileStorage fs;
  try {
    if (!fs.open(file, cv::FileStorage::READ)) return make_error(file, "", "cannot parse as OpenCV XML");
  } catch (const cv::Exception& e) {
    return make_error(file, "", std::string("cannot parse as OpenCV XML: ") + e.err);
  }
  cv::Mat K, D;
  fs["camera_matrix"] >> K;
  fs["distortion_coefficients"] >> D;
  if (K.empty()) return make_error(file, "camera_matrix", "missing, expected a 3x3 opencv-matrix");
  std::vector<double> k, d;
  K.convertTo(K, CV_64F);
  k.assign(K.begin<double>(), K.end<double>());
  if (!D.empty()) {
    D.convertTo(D, CV_64F);
    d.assign(D.begin<double>(), D.end<double>());
  }
  std::optional<ImageSize> size = size_hint;
  if (!fs["image_width"].empty() && !fs["image_height"].empty()) {
    size = ImageSize{static_cast<int>(fs["image_width"]), static_cast<int>(fs["image_height"])};
  }
  return read_opencv_values(file, "opencv-xml", k, "camera_matrix", d, "distortion_coefficients", size, 0.0);
}

Result<Calibration> read_opencv_yaml(const YamlDoc& d, std::optional<ImageSize> size_hint) {
  auto K = d.numbers("camera_matrix");
  if (!K) return K.error();
  std::vector<double> dist;
  if (d.has("distortion_coefficients")) {
    auto v = d.numbers("distortion_coefficients");
    if (!v) return v.error();
    dist = *v;
  }
  std::optional<ImageSize> size = size_hint;
  if (d.has("image_width") || d.has("image_height")) {
    auto w = d.integer("image_width");
    if (!w) return w.error();
    auto h = d.integer("image_height");
    if (!h) return h.error();
    size = ImageSize{*w, *h};
  }
  return read_opencv_values(d.file, "opencv-yaml", *K, "camera_matrix", dist, "distortion_coefficients", size, 0.0);
}

// The optional distortion_model (default "none") and coefficient list (key `coeffs_key`, default
// empty) shared by EuRoC's sensor.yaml and the sequence calib.yaml.
struct Distortion {
  std::string model = "none";
  std::vector<double> coeffs;
};
Result<Distortion> read_distortion(const YamlDoc& d, const char* coeffs_key) {
  Distortion out;
  if (d.has("distortion_model")) {
    auto m = d.text("distortion_model");
    if (!m) return m.error();
    out.model = *m;
  }
  if (d.has(coeffs_key)) {
    auto v = d.numbers(coeffs_key);
    if (!v) return v.error();
    out.coeffs = *v;
  }
  return out;
}

Result<Calibration> read_euroc_yaml(const YamlDoc& d) {
  if (d.has("camera_model")) {
    auto m = d.text("camera_model");
    if (!m) return m.error();
    if (*m != "pinhole") return d.error(d.root["camera_model"], "camera_model", "expected pinhole, got '" + *m + "'");
  }
  auto intr = d.numbers("intrinsics");
  if (!intr) return intr.error();
  if (intr->size() != 4) {
    return d.error(d.root["intrinsics"], "intrinsics", "expected 4 values [fu fv cu cv], got " + std::to_string(intr->size()));
  }
  auto res = d.numbers("resolution");
  if (!res) return res.error();
  if (res->size() != 2 || (*res)[0] != std::floor((*res)[0]) || (*res)[1] != std::floor((*res)[1])) {
    return d.error(d.root["resolution"], "resolution", "expected [width, height] in pixels");
  }
  const double fx = (*intr)[0], fy = (*intr)[1], cx = (*intr)[2], cy = (*intr)[3];
  auto distortion = read_distortion(d, "distortion_coefficients");
  if (!distortion) return distortion.error();
  const std::string model = distortion->model;
  const std::vector<double> dist = distortion->coeffs;
  CameraParams params = PinholeParams{fx, fy, cx, cy};
  if (model == "radial-tangential" || model == "radtan" || model == "plumb_bob") {
    auto p = radtan_params(d.file, "distortion_coefficients", fx, fy, cx, cy, dist);
    if (!p) return p.error();
    params = *p;
  } else if (model == "equidistant") {
    if (dist.size() != 4) return d.missing("distortion_coefficients", "4 equidistant coefficients k1..k4");
    params = EquidistantParams{fx, fy, cx, cy, dist[0], dist[1], dist[2], dist[3]};
  } else if (model != "none") {
    return d.error(d.root["distortion_model"], "distortion_model",
                   "expected radial-tangential, equidistant or none, got '" + model + "'");
  }
  auto cam = make_camera(d.file, static_cast<int>((*res)[0]), static_cast<int>((*res)[1]), params);
  if (!cam) return cam.error();
  Calibration calib{*cam, 0.0, std::nullopt, "euroc-yaml", d.file};
  if (d.has("rate_hz")) {
    auto r = d.number("rate_hz");
    if (!r) return r.error();
    calib.rate_hz = *r;
  }
  if (d.has("T_BS")) {
    auto v = d.numbers("T_BS");
    if (!v) return v.error();
    auto T = se3_from_row_major(d.file, d.where(d.root["T_BS"]), "T_BS", *v);
    if (!T) return T.error();
    calib.T_body_cam = *T;
  }
  return calib;
}

Result<Calibration> read_sequence_yaml(const YamlDoc& d) {
  if (d.has("camera_model")) {
    auto m = d.text("camera_model");
    if (!m) return m.error();
    if (*m != "pinhole") {
      return d.error(d.root["camera_model"], "camera_model", "expected pinhole, got '" + *m + "'");
    }
  }
  auto w = d.integer("width");
  if (!w) return w.error();
  auto h = d.integer("height");
  if (!h) return h.error();
  double k[4];
  const char* names[4] = {"fx", "fy", "cx", "cy"};
  for (int i = 0; i < 4; ++i) {
    auto v = d.number(names[i]);
    if (!v) return v.error();
    k[i] = *v;
  }
  auto distortion = read_distortion(d, "distortion_coeffs");
  if (!distortion) return distortion.error();
  const std::string model = distortion->model;
  const std::vector<double> dist = distortion->coeffs;
  const YAML::Node dm = d.root["distortion_model"];
  CameraParams params = PinholeParams{k[0], k[1], k[2], k[3]};
  if (model == "none") {
    if (!all_zero(dist)) {
      return d.error(d.root["distortion_coeffs"], "distortion_coeffs",
                     "distortion_model is none but the coefficients are not all zero");
    }
  } else if (model == "radtan" || model == "radial-tangential" || model == "plumb_bob") {
    auto p = radtan_params(d.file, "distortion_coeffs", k[0], k[1], k[2], k[3], dist);
    if (!p) return p.error();
    params = *p;
  } else if (model == "equidistant" || model == "fisheye") {
    if (dist.size() != 4) {
      return d.error(d.root["distortion_coeffs"], "distortion_coeffs",
                     "expected 4 equidistant coefficients k1 k2 k3 k4, got " + std::to_string(dist.size()));
    }
    params = EquidistantParams{k[0], k[1], k[2], k[3], dist[0], dist[1], dist[2], dist[3]};
  } else if (model == "atan" || model == "fov") {
    if (dist.size() != 1) {
      return d.error(d.root["distortion_coeffs"], "distortion_coeffs",
                     "expected 1 coefficient [w] for the atan model, got " + std::to_string(dist.size()));
    }
    params = AtanParams{k[0], k[1], k[2], k[3], dist[0]};
  } else {
    return d.error(dm, "distortion_model", "expected none, radtan, equidistant or atan, got '" + model + "'");
  }
  auto cam = Camera::create(*w, *h, params);
  if (!cam) return d.camera_error(cam.error().message, {"width", "height", "fx", "fy", "cx", "cy"});
  Calibration calib{*cam, 0.0, std::nullopt, "sequence-yaml", d.file};
  if (d.has("rate_hz")) {
    auto r = d.number("rate_hz");
    if (!r) return r.error();
    if (*r < 0) return d.error(d.root["rate_hz"], "rate_hz", "expected a non-negative rate in Hz");
    calib.rate_hz = *r;
  }
  for (const char* key : {"T_body_cam", "T_body_cam0", "T_BS"}) {
    if (!d.has(key)) continue;
    auto v = d.numbers(key);
    if (!v) return v.error();
    auto T = se3_from_row_major(d.file, d.where(d.root[key]), key, *v);
    if (!T) return T.error();
    calib.T_body_cam = *T;
    break;
  }
  if (d.has("shutter")) {
    auto text = d.text("shutter");
    if (!text) return text.error();
    // The first word; the rest is a remark ("rolling (analog CMOS FPV camera)").
    const std::string word = text->substr(0, text->find_first_of(" \t("));
    if (word == "global") {
      calib.shutter = Shutter::kGlobal;
    } else if (word == "rolling") {
      calib.shutter = Shutter::kRolling;
    } else if (word != "unknown") {
      return d.error(d.root["shutter"], "shutter", "expected global, rolling or unknown, got '" + *text + "'");
    }
  }
  return calib;
}

/// OpenCV's FileStorage writes "%YAML:1.0", which is not valid YAML: blank such directive lines
/// (keeping line numbers) before handing the text to yaml-cpp.
std::string strip_opencv_directive(std::string text) {
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    if (text.compare(pos, 6, "%YAML:") == 0) {
      for (size_t i = pos; i < end; ++i) text[i] = ' ';
      text[pos] = '#';
    }
    pos = end + 1;
  }
  return text;
}

}  // namespace

Result<Calibration> load_calibration(const std::filesystem::path& path, std::optional<ImageSize> size_hint) {
  const std::string file = path.string();
  auto text = detail::read_text_file(path);
  if (!text) return text.error();
  const std::string_view body = trim(*text);
  if (body.empty()) return make_error(file, "", "empty file, expected a calibration");

  if (text->find("Camera.Parameters") != std::string::npos) return read_ptam_cfg(file, *text, size_hint);
  if (body.front() == '{') return read_opencv_json(file, *text, size_hint);
  if (body.front() == '<') return read_opencv_xml(file, size_hint);

  YamlDoc doc{file, {}};
  try {
    doc.root = YAML::Load(strip_opencv_directive(*text));
  } catch (const YAML::Exception& e) {
    return make_error(file, e.mark.line >= 0 ? std::to_string(e.mark.line + 1) : "",
                      "invalid YAML (" + e.msg + "); expected a calibration: calib.yaml, EuRoC sensor.yaml, OpenCV "
                      "YAML/XML/JSON or PTAM camera.cfg");
  }
  if (!doc.root.IsMap()) {
    return make_error(file, "",
                      "unknown calibration format: expected calib.yaml (fx fy cx cy width height), EuRoC "
                      "sensor.yaml (intrinsics, resolution), OpenCV (camera_matrix) or PTAM camera.cfg "
                      "(Camera.Parameters)");
  }
  try {
    if (doc.has("intrinsics") && doc.has("resolution")) return read_euroc_yaml(doc);
    if (doc.has("camera_matrix")) return read_opencv_yaml(doc, size_hint);
    if (doc.has("fx") || doc.has("fy")) return read_sequence_yaml(doc);
  } catch (const YAML::Exception& e) {
    return make_error(file, e.mark.line >= 0 ? std::to_string(e.mark.line + 1) : "", "invalid YAML: " + e.msg);
  }
  return make_error(file, "",
                    "unknown calibration format: expected calib.yaml (fx fy cx cy width height), EuRoC "
                    "sensor.yaml (intrinsics, resolution), OpenCV (camera_matrix) or PTAM camera.cfg "
                    "(Camera.Parameters)");
}

namespace {
struct ModelText {
  std::string name;
  std::vector<double> coeffs;
};
ModelText model_text(const Camera& camera) {
  return std::visit(
      [](const auto& p) -> ModelText {
        using P = std::decay_t<decltype(p)>;
        if constexpr (std::is_same_v<P, PinholeParams>) {
          return {"none", {}};
        } else if constexpr (std::is_same_v<P, RadTanParams>) {
          return {"radtan", {p.k1, p.k2, p.p1, p.p2, p.k3}};
        } else if constexpr (std::is_same_v<P, AtanParams>) {
          return {"atan", {p.w}};
        } else {
          return {"equidistant", {p.k1, p.k2, p.k3, p.k4}};
        }
      },
      camera.params());
}
std::string list(const std::vector<double>& v, bool exact) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) {
    if (i) s += ", ";
    s += exact ? detail::exact(v[i]) : detail::shortest(v[i]);
  }
  return s + "]";
}
}  // namespace

Status save_calib_yaml(const std::filesystem::path& path, const Calibration& calib, const std::string& notes) {
  const Camera& c = calib.camera;
  std::ostringstream out;
  if (!notes.empty()) {
    std::istringstream in(notes);
    std::string line;
    while (std::getline(in, line)) out << "# " << line << "\n";
  }
  const ModelText m = model_text(c);
  out << "camera_model: pinhole\n";
  out << "width: " << c.width() << "\n";
  out << "height: " << c.height() << "\n";
  out << "fx: " << detail::shortest(c.fx()) << "\n";
  out << "fy: " << detail::shortest(c.fy()) << "\n";
  out << "cx: " << detail::shortest(c.cx()) << "\n";
  out << "cy: " << detail::shortest(c.cy()) << "\n";
  out << "distortion_model: " << m.name << "\n";
  out << "distortion_coeffs: " << list(m.coeffs, false) << "\n";
  out << "rate_hz: " << detail::shortest(calib.rate_hz) << "\n";
  if (calib.shutter != Shutter::kUnknown) out << "shutter: " << shutter_name(calib.shutter) << "\n";
  if (calib.T_body_cam) {
    const Mat4 T = calib.T_body_cam->matrix();
    std::vector<double> v;
    for (int r = 0; r < 4; ++r)
      for (int col = 0; col < 4; ++col) v.push_back(T(r, col));
    out << "# pose of the camera in the body frame, p_body = T_body_cam * p_cam, row-major 4x4\n";
    out << "T_body_cam: " << list(v, false) << "\n";
  }
  return write_text_atomic(path, out.str());
}

const char* shutter_name(Shutter s) {
  switch (s) {
    case Shutter::kGlobal: return "global";
    case Shutter::kRolling: return "rolling";
    case Shutter::kUnknown: break;
  }
  return "unknown";
}

std::string describe(const Camera& camera) {
  const ModelText m = model_text(camera);
  std::string s = camera.model_name() + " " + std::to_string(camera.width()) + "x" + std::to_string(camera.height()) +
                  " fx=" + detail::shortest(camera.fx()) + " fy=" + detail::shortest(camera.fy()) +
                  " cx=" + detail::shortest(camera.cx()) + " cy=" + detail::shortest(camera.cy());
  if (!m.coeffs.empty()) s += " dist=" + list(m.coeffs, false);
  return s;
}

}  // namespace aeroptam::io
