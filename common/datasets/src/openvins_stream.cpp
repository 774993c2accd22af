#include "coopnav/datasets/openvins_stream.hpp"

#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace coopnav::datasets {

namespace fs = std::filesystem;

namespace {

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

/// A CSV file with a header: columns are looked up by name, every error names file, line and column.
class CsvReader {
public:
  /// Opens `path` and reads the header; every name of `required` must be in it.
  CsvReader(std::string path, const std::vector<std::string>& required) : path_(std::move(path)), in_(path_) {
    if (!in_) throw DatasetError(path_, 0, "cannot open the file");
    std::string header;
    if (!read_line(header)) fail("empty file: expected a header line");
    header_ = split(header);
    for (std::size_t k = 0; k < header_.size(); ++k) {
      if (!index_.emplace(header_[k], k).second) fail("column '" + header_[k] + "' appears twice in the header");
    }
    for (const auto& name : required) {
      if (!index_.count(name)) fail("missing column '" + name + "' (header: " + header + ")");
    }
  }

  /// Next data row; false at the end. Throws on a wrong field count.
  bool next() {
    std::string raw;
    while (read_line(raw)) {
      if (raw.find_first_not_of(" \t") == std::string::npos) continue;
      fields_ = split(raw);
      if (fields_.size() != header_.size()) {
        fail("expected " + std::to_string(header_.size()) + " comma-separated fields (as the header), got " +
             std::to_string(fields_.size()));
      }
      ++rows_;
      return true;
    }
    if (in_.bad()) fail("read error");
    return false;
  }

  double number(const std::string& column) const {
    const std::string& f = field(column);
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(f.c_str(), &end);
    if (end == f.c_str() || *end != '\0') fail("column '" + column + "' is not a number: '" + f + "'");
    if (!std::isfinite(v) || (errno == ERANGE && std::abs(v) > 1.0)) {
      fail("column '" + column + "' is not finite: '" + f + "'");
    }
    return v;
  }

  long integer(const std::string& column, long min, long max) const {
    const std::string& f = field(column);
    errno = 0;
    char* end = nullptr;
    const long long v = std::strtoll(f.c_str(), &end, 10);
    if (end == f.c_str() || *end != '\0' || errno == ERANGE) fail("column '" + column + "' is not an integer: '" + f + "'");
    if (v < min || v > max) {
      fail("column '" + column + "' = " + f + " is out of range [" + std::to_string(min) + ", " + std::to_string(max) + "]");
    }
    return static_cast<long>(v);
  }

  Eigen::Vector3d vec3(const std::string& a, const std::string& b, const std::string& c) const {
    return {number(a), number(b), number(c)};
  }

  /// A unit quaternion [qx qy qz qw] from those columns (normalized after the check).
  vio::JplQuat quaternion() const {
    const vio::JplQuat q(number("qx"), number("qy"), number("qz"), number("qw"));
    if (std::abs(q.norm() - 1.0) > 1e-6) fail("quaternion qx,qy,qz,qw is not unit: norm " + fmt(q.norm()));
    return q.normalized();
  }

  /// The IMU state of a row: q, p, v, bg, ba columns (groundtruth, initial state and estimate share them).
  vio::ImuState imu_state() const {
    vio::ImuState imu;
    imu.q_I_G = quaternion();
    imu.p_G_I = vec3("px", "py", "pz");
    imu.v_G_I = vec3("vx", "vy", "vz");
    imu.b_g = vec3("bgx", "bgy", "bgz");
    imu.b_a = vec3("bax", "bay", "baz");
    return imu;
  }

  /// Column "t"; strictly increasing unless `allow_equal`.
  double time(bool allow_equal) {
    const double t = number("t");
    if (rows_ > 1 && (t < last_t_ || (!allow_equal && t == last_t_))) {
      fail("time " + fmt(t) + (t == last_t_ ? " repeats the previous row's" : " goes backwards after " + fmt(last_t_)) +
           (allow_equal ? "" : " (times must be strictly increasing)"));
    }
    last_t_ = t;
    return t;
  }

  [[noreturn]] void fail(const std::string& detail) const { throw DatasetError(path_, line_, detail); }
  int line() const { return line_; }
  long rows() const { return rows_; }
  const std::string& path() const { return path_; }

private:
  bool read_line(std::string& raw) {
    if (!std::getline(in_, raw)) return false;
    ++line_;
    if (!raw.empty() && raw.back() == '\r') raw.pop_back();
    return true;
  }

  static std::vector<std::string> split(const std::string& s) {
    std::vector<std::string> out;
    std::size_t i = 0;
    while (true) {
      const std::size_t j = s.find(',', i);
      std::string f = s.substr(i, j == std::string::npos ? std::string::npos : j - i);
      const auto a = f.find_first_not_of(" \t"), b = f.find_last_not_of(" \t");
      out.push_back(a == std::string::npos ? std::string() : f.substr(a, b - a + 1));
      if (j == std::string::npos) return out;
      i = j + 1;
    }
  }

  const std::string& field(const std::string& column) const {
    auto it = index_.find(column);
    if (it == index_.end()) fail("missing column '" + column + "'");
    return fields_[it->second];
  }

  std::string path_;
  std::ifstream in_;
  int line_ = 0;
  long rows_ = 0;
  std::vector<std::string> header_, fields_;
  std::map<std::string, std::size_t> index_;
  double last_t_ = 0.0;
};

// ---- camera.yaml ----

/// A yaml error naming the file and the node's line.
[[noreturn]] void yaml_fail(const std::string& path, const YAML::Node& node, const std::string& detail) {
  const int line = node.IsDefined() && node.Mark().line >= 0 ? node.Mark().line + 1 : 0;
  throw DatasetError(path, line, detail);
}

YAML::Node child(const std::string& path, const YAML::Node& parent, const std::string& key, const std::string& where) {
  if (!parent.IsMap()) yaml_fail(path, parent, "'" + where + "' must be a map");
  const YAML::Node n = parent[key];
  if (!n) yaml_fail(path, parent, "missing key '" + (where.empty() ? key : where + "." + key) + "'");
  return n;
}

double yaml_number(const std::string& path, const YAML::Node& n, const std::string& name) {
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    yaml_fail(path, n, "'" + name + "' is not a number");
  }
  if (!std::isfinite(v)) yaml_fail(path, n, "'" + name + "' is not finite");
  return v;
}

std::vector<double> yaml_numbers(const std::string& path, const YAML::Node& n, const std::string& name,
                                 std::size_t count) {
  if (!n.IsSequence() || n.size() != count) {
    yaml_fail(path, n, "'" + name + "' must be a list of " + std::to_string(count) + " numbers");
  }
  std::vector<double> out;
  for (std::size_t k = 0; k < count; ++k) out.push_back(yaml_number(path, n[k], name + "[" + std::to_string(k) + "]"));
  return out;
}

vio::CameraCalib read_camera(const std::string& path, const YAML::Node& cam, const std::string& key, double t_offset) {
  vio::CameraCalib c;
  const auto res = yaml_numbers(path, child(path, cam, "resolution", key), key + ".resolution", 2);
  for (double r : res) {  // checked before the cast (a double out of int's range is undefined behaviour)
    if (!(r >= 1 && r <= 1e6) || r != std::floor(r))
      yaml_fail(path, cam["resolution"], key + ".resolution must be two positive integers (at most 1e6)");
  }
  c.width = static_cast<int>(res[0]);
  c.height = static_cast<int>(res[1]);
  const auto k = yaml_numbers(path, child(path, cam, "intrinsics", key), key + ".intrinsics", 4);
  const auto model_node = child(path, cam, "distortion_model", key);
  const std::string model = model_node.as<std::string>("");
  if (model == "radtan") {
    c.model = vio::DistortionModel::kRadTan;
  } else if (model == "equidistant") {
    c.model = vio::DistortionModel::kEquidistant;
  } else {
    yaml_fail(path, model_node, key + ".distortion_model '" + model + "' is not radtan or equidistant");
  }
  const auto d = yaml_numbers(path, child(path, cam, "distortion_coeffs", key), key + ".distortion_coeffs", 4);
  c.zeta << k[0], k[1], k[2], k[3], d[0], d[1], d[2], d[3];
  if (k[0] <= 0 || k[1] <= 0) yaml_fail(path, cam["intrinsics"], key + ".intrinsics: focal lengths must be > 0");
  // JPL q_ItoC has the rotation matrix R_ItoC (p_C = R_ItoC p_I): coopnav's q_C_I as is (vio/quat.hpp).
  const auto q = yaml_numbers(path, child(path, cam, "q_ItoC_jpl_xyzw", key), key + ".q_ItoC_jpl_xyzw", 4);
  c.q_C_I = vio::JplQuat(q[0], q[1], q[2], q[3]);
  if (std::abs(c.q_C_I.norm() - 1.0) > 1e-6) yaml_fail(path, cam["q_ItoC_jpl_xyzw"], key + ".q_ItoC_jpl_xyzw is not unit");
  c.q_C_I.normalize();
  if (const YAML::Node R = cam["R_ItoC"]) {  // redundant: must say the same as the quaternion
    if (!R.IsSequence() || R.size() != 3) yaml_fail(path, R, key + ".R_ItoC must be 3 rows");
    Eigen::Matrix3d M;
    for (int i = 0; i < 3; ++i) {
      const auto row = yaml_numbers(path, R[i], key + ".R_ItoC[" + std::to_string(i) + "]", 3);
      for (int j = 0; j < 3; ++j) M(i, j) = row[j];
    }
    const double diff = (M - vio::jpl_to_rot(c.q_C_I)).cwiseAbs().maxCoeff();
    if (diff > 1e-6) {
      yaml_fail(path, R, key + ".R_ItoC is not the rotation of q_ItoC_jpl_xyzw read as a JPL quaternion (max difference " +
                             fmt(diff) + ")");
    }
  }
  const auto p = yaml_numbers(path, child(path, cam, "p_IinC", key), key + ".p_IinC", 3);
  c.p_C_I = Eigen::Vector3d(p[0], p[1], p[2]);
  c.t_offset = t_offset;
  return c;
}

}  // namespace

std::vector<vio::ImuSample> read_stream_imu(const std::string& path) {
  CsvReader r(path, {"t", "wx", "wy", "wz", "ax", "ay", "az"});
  std::vector<vio::ImuSample> out;
  while (r.next()) {
    vio::ImuSample s;
    s.t = r.time(false);
    s.w_m = r.vec3("wx", "wy", "wz");
    s.a_m = r.vec3("ax", "ay", "az");
    out.push_back(s);
  }
  if (out.empty()) r.fail("no IMU samples in the file");
  return out;
}

namespace {
StreamCalibration calibration_from_yaml(const std::string& path, const YAML::Node& root);
}  // namespace

StreamCalibration read_stream_calibration(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw DatasetError(path, 0, "cannot open the file");
  } catch (const YAML::Exception& e) {
    throw DatasetError(path, e.mark.line >= 0 ? e.mark.line + 1 : 0, "not valid YAML: " + e.msg);
  }
  if (!root.IsMap()) throw DatasetError(path, 0, "expected a map with cam0, imu, ...");
  try {
    return calibration_from_yaml(path, root);
  } catch (const YAML::Exception& e) {  // whatever the checks above missed is still this file's error
    throw DatasetError(path, e.mark.line >= 0 ? e.mark.line + 1 : 0, "unexpected YAML structure: " + e.msg);
  }
}

namespace {

StreamCalibration calibration_from_yaml(const std::string& path, const YAML::Node& root) {
  StreamCalibration c;
  const double t_offset =
      root["time_offset_cam_imu"] ? yaml_number(path, root["time_offset_cam_imu"], "time_offset_cam_imu") : 0.0;
  for (int k = 0; root["cam" + std::to_string(k)]; ++k) {
    const std::string key = "cam" + std::to_string(k);
    c.cams.push_back(read_camera(path, root[key], key, t_offset));
  }
  if (c.cams.empty()) throw DatasetError(path, 0, "missing key 'cam0'");
  c.pixel_sigma = yaml_number(path, child(path, root, "pixel_noise_sigma", ""), "pixel_noise_sigma");
  if (c.pixel_sigma <= 0) yaml_fail(path, root["pixel_noise_sigma"], "'pixel_noise_sigma' must be > 0");
  const YAML::Node imu = child(path, root, "imu", "");
  c.imu_rate_hz = yaml_number(path, child(path, imu, "rate_hz", "imu"), "imu.rate_hz");
  c.imu_noise.sigma_g = yaml_number(path, child(path, imu, "gyroscope_noise_density", "imu"), "imu.gyroscope_noise_density");
  c.imu_noise.sigma_wg = yaml_number(path, child(path, imu, "gyroscope_random_walk", "imu"), "imu.gyroscope_random_walk");
  c.imu_noise.sigma_a = yaml_number(path, child(path, imu, "accelerometer_noise_density", "imu"), "imu.accelerometer_noise_density");
  c.imu_noise.sigma_wa = yaml_number(path, child(path, imu, "accelerometer_random_walk", "imu"), "imu.accelerometer_random_walk");
  for (double s : {c.imu_noise.sigma_g, c.imu_noise.sigma_wg, c.imu_noise.sigma_a, c.imu_noise.sigma_wa}) {
    if (s <= 0) yaml_fail(path, imu, "imu noise densities must be > 0");
  }
  c.imu_noise.gravity = yaml_number(path, child(path, root, "gravity_mag", ""), "gravity_mag");
  if (root["camera_rate_hz"]) c.camera_rate_hz = yaml_number(path, root["camera_rate_hz"], "camera_rate_hz");
  if (root["features_per_frame_max"]) {
    const double n = yaml_number(path, root["features_per_frame_max"], "features_per_frame_max");
    if (!(n >= 0 && n <= 1e6) || n != std::floor(n))
      yaml_fail(path, root["features_per_frame_max"], "'features_per_frame_max' must be an integer in [0, 1e6]");
    c.max_features_per_frame = static_cast<int>(n);
  }
  return c;
}

}  // namespace

std::vector<StreamFrame> read_stream_features(const std::string& path, int num_cams) {
  CsvReader r(path, {"t", "cam", "id", "u", "v", "un", "vn"});
  std::vector<StreamFrame> out;
  std::set<std::uint64_t> ids;  // of the current frame
  while (r.next()) {
    const double t = r.time(true);
    const int cam = static_cast<int>(r.integer("cam", 0, std::numeric_limits<int>::max()));
    if (cam >= num_cams) {
      r.fail("column 'cam': camera " + std::to_string(cam) + " is not in camera.yaml (cameras 0.." +
             std::to_string(num_cams - 1) + ")");
    }
    StreamObservation o;
    o.id = static_cast<std::uint64_t>(r.integer("id", 0, std::numeric_limits<long>::max()));
    o.uv = {r.number("u"), r.number("v")};
    o.uv_norm = {r.number("un"), r.number("vn")};
    if (out.empty() || out.back().t_cam != t || out.back().cam != cam) {
      for (const auto& f : out) {  // a frame is one block of rows (a camera's rows at one time are together)
        if (f.t_cam == t && f.cam == cam) r.fail("frame t=" + fmt(t) + " cam " + std::to_string(cam) + " is split");
      }
      out.push_back({t, cam, {}, r.line()});
      ids.clear();
    }
    if (!ids.insert(o.id).second) r.fail("column 'id': feature " + std::to_string(o.id) + " twice in one frame");
    out.back().observations.push_back(o);
  }
  if (out.empty()) r.fail("no feature observations in the file");
  return out;
}

std::vector<StreamState> read_stream_truth(const std::string& path) {
  CsvReader r(path, {"t", "qx", "qy", "qz", "qw", "px", "py", "pz", "vx", "vy", "vz", "bgx", "bgy", "bgz", "bax", "bay",
                     "baz"});
  std::vector<StreamState> out;
  while (r.next()) {
    StreamState s;
    s.t = r.time(false);
    s.imu = r.imu_state();
    out.push_back(s);
  }
  if (out.empty()) r.fail("no ground truth in the file");
  return out;
}

StreamState read_stream_initial(const std::string& path, Eigen::Matrix<double, 15, 1>& variance) {
  const std::vector<std::string> var = {"Pth_x", "Pth_y", "Pth_z", "Pp_x",  "Pp_y",  "Pp_z",  "Pv_x", "Pv_y",
                                        "Pv_z",  "Pbg_x", "Pbg_y", "Pbg_z", "Pba_x", "Pba_y", "Pba_z"};
  std::vector<std::string> cols = {"t",  "qx", "qy", "qz",  "qw",  "px",  "py",  "pz",  "vx",
                                   "vy", "vz", "bgx", "bgy", "bgz", "bax", "bay", "baz"};
  cols.insert(cols.end(), var.begin(), var.end());
  CsvReader r(path, cols);
  if (!r.next()) r.fail("no initial state: expected one row after the header");
  StreamState s;
  s.t = r.number("t");
  s.imu = r.imu_state();
  for (int k = 0; k < 15; ++k) {
    variance(k) = r.number(var[k]);
    if (variance(k) <= 0) r.fail("column '" + var[k] + "': a prior variance must be > 0, got " + fmt(variance(k)));
  }
  if (r.next()) r.fail("more than one initial state: expected exactly one row after the header");
  return s;
}

std::vector<StreamEstimate> read_stream_estimate(const std::string& path) {
  CsvReader r(path, {"t",    "qx",   "qy",   "qz",   "qw",   "px",   "py",   "pz",   "Ppxx", "Ppxy",
                     "Ppxz", "Ppyy", "Ppyz", "Ppzz", "Pqxx", "Pqxy", "Pqxz", "Pqyy", "Pqyz", "Pqzz",
                     "vx",   "vy",   "vz",   "bgx",  "bgy",  "bgz",  "bax",  "bay",  "baz",  "updated"});
  const auto sym = [&](const std::string& p) {
    Eigen::Matrix3d M;
    const char* ax = "xyz";
    for (int i = 0; i < 3; ++i) {
      for (int j = i; j < 3; ++j) M(i, j) = M(j, i) = r.number(p + ax[i] + ax[j]);
    }
    return M;
  };
  std::vector<StreamEstimate> out;
  while (r.next()) {
    StreamEstimate e;
    e.t = r.time(false);
    e.imu = r.imu_state();
    e.P_pos = sym("Pp");
    e.P_theta = sym("Pq");
    e.updated = r.integer("updated", 0, 1) == 1;
    out.push_back(e);
  }
  if (out.empty()) r.fail("no estimates in the file");
  return out;
}

StreamTiming read_stream_timing(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw DatasetError(path, 0, "cannot open the file");
  std::map<std::string, double> kv;
  std::string key, value;
  while (in >> key) {
    if (!(in >> value)) throw DatasetError(path, 1, "key '" + key + "' has no value");
    char* end = nullptr;
    const double v = std::strtod(value.c_str(), &end);
    if (end == value.c_str() || *end != '\0' || !std::isfinite(v))
      throw DatasetError(path, 1, "value of '" + key + "' is not a number: '" + value + "'");
    kv[key] = v;
  }
  for (const char* k : {"frames", "imu", "feed_time_total_s", "per_frame_ms"}) {
    if (!kv.count(k)) throw DatasetError(path, 1, std::string("missing key '") + k + "'");
  }
  for (const char* k : {"frames", "imu"}) {  // counts, checked before the cast
    if (!(kv[k] >= 0 && kv[k] <= 1e15) || kv[k] != std::floor(kv[k]))
      throw DatasetError(path, 1, std::string("'") + k + "' must be a non-negative integer");
  }
  return {static_cast<long>(kv["frames"]), static_cast<long>(kv["imu"]), kv["feed_time_total_s"], kv["per_frame_ms"]};
}

std::size_t OpenVinsStream::observation_count() const {
  std::size_t n = 0;
  for (const auto& f : frames) n += f.observations.size();
  return n;
}

vio::CameraFrame OpenVinsStream::camera_frame(std::size_t k) const {
  const StreamFrame& f = frames.at(k);
  vio::CameraFrame c;
  c.t_cam = f.t_cam;
  c.cam = f.cam;
  c.observations.reserve(f.observations.size());
  for (const auto& o : f.observations) c.observations.push_back({o.id, o.uv});
  return c;
}

bool is_openvins_stream(const std::string& directory) {
  const fs::path d(directory);
  std::error_code ec;
  return fs::is_regular_file(d / "imu.csv", ec) && fs::is_regular_file(d / "features.csv", ec) &&
         fs::is_regular_file(d / "camera.yaml", ec);
}

OpenVinsStream read_openvins_stream(const std::string& directory) {
  const fs::path dir(directory);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw DatasetError(directory, 0, "not a directory");
  const auto file = [&](const char* name, bool required) {
    const fs::path p = dir / name;
    if (required && !fs::exists(p, ec)) {
      throw DatasetError(p.string(), 0, "missing: an OpenVINS stream directory needs imu.csv, features.csv, "
                                        "camera.yaml, groundtruth.csv and initial_state.csv");
    }
    return p.string();
  };
  OpenVinsStream s;
  s.directory = directory;
  s.name = fs::path(directory).lexically_normal().filename().string();
  if (s.name.empty()) s.name = fs::path(directory).lexically_normal().parent_path().filename().string();
  const std::string imu = file("imu.csv", true), features = file("features.csv", true),
                    camera = file("camera.yaml", true), truth = file("groundtruth.csv", true),
                    initial = file("initial_state.csv", true), estimate = file("openvins_estimate.csv", false),
                    timing = file("timing.txt", false);
  s.calibration = read_stream_calibration(camera);
  s.imu = read_stream_imu(imu);
  s.truth = read_stream_truth(truth);
  s.initial = read_stream_initial(initial, s.initial_variance);
  if (s.initial.t < s.imu.front().t || s.initial.t > s.imu.back().t) {
    throw DatasetError(initial, 2, "initial time " + fmt(s.initial.t) + " is outside the IMU samples of " + imu +
                                       " [" + fmt(s.imu.front().t) + ", " + fmt(s.imu.back().t) + "]");
  }
  // The frames are the camera times of the truth; features.csv lists their observations (a frame may have none).
  const auto observed = read_stream_features(features, static_cast<int>(s.calibration.cams.size()));
  std::map<double, std::size_t> frame_of;
  for (const auto& g : s.truth) {
    frame_of[g.t] = s.frames.size();
    s.frames.push_back({g.t, 0, {}, 0});
  }
  for (const auto& f : observed) {
    auto it = frame_of.find(f.t_cam);
    if (it == frame_of.end()) {
      throw DatasetError(features, f.line, "column 't': " + fmt(f.t_cam) + " is not a camera time (a row) of " + truth);
    }
    s.frames[it->second] = f;
  }
  if (fs::exists(estimate, ec)) s.openvins = read_stream_estimate(estimate);
  if (fs::exists(timing, ec)) s.timing = read_stream_timing(timing);
  return s;
}

}  // namespace coopnav::datasets
