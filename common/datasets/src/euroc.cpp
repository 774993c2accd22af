#include "coopnav/datasets/euroc.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace coopnav::datasets {

namespace fs = std::filesystem;

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

/// Rows of an ASL csv: '#' header/comment lines and blank lines skipped, CRLF tolerated; fields by position (the
/// header names differ between EuRoC and TUM VI, and carry units).
class AslCsv {
public:
  explicit AslCsv(std::string path) : path_(std::move(path)), in_(path_) {
    if (!in_) throw DatasetError(path_, 0, "cannot open the file");
  }

  /// Next data row, split at commas and trimmed; false at the end.
  bool next(std::vector<std::string>& fields) {
    std::string raw;
    while (std::getline(in_, raw)) {
      ++line_;
      const std::string t = trim(raw);
      if (t.empty() || t[0] == '#') continue;
      fields.clear();
      std::stringstream ss(t);
      std::string f;
      while (std::getline(ss, f, ',')) fields.push_back(trim(f));
      if (!t.empty() && t.back() == ',') fields.emplace_back();
      return true;
    }
    if (in_.bad()) fail("read error");
    return false;
  }

  void expect_fields(const std::vector<std::string>& fields, std::size_t min, std::size_t max) const {
    if (fields.size() < min || fields.size() > max) {
      fail("expected " + (min == max ? std::to_string(min) : std::to_string(min) + " to " + std::to_string(max)) +
           " comma-separated fields, got " + std::to_string(fields.size()));
    }
  }

  std::int64_t timestamp(const std::string& f) const {
    std::int64_t v = 0;
    const auto r = std::from_chars(f.data(), f.data() + f.size(), v);
    if (r.ec != std::errc() || r.ptr != f.data() + f.size() || v < 0) {
      fail("timestamp is not a non-negative integer of nanoseconds: '" + f + "'");
    }
    return v;
  }

  double number(const std::string& f, int column) const {
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(f.c_str(), &end);
    if (f.empty() || end == f.c_str() || *end != '\0') {
      fail("field " + std::to_string(column + 1) + " is not a number: '" + f + "'");
    }
    if (!std::isfinite(v)) fail("field " + std::to_string(column + 1) + " is not finite: '" + f + "'");
    return v;
  }

  /// Strictly increasing time, or an error naming the line.
  void check_increasing(std::int64_t t) {
    if (have_last_ && t <= last_t_) {
      fail("timestamp " + std::to_string(t) + " is not after the previous row's " + std::to_string(last_t_));
    }
    last_t_ = t;
    have_last_ = true;
  }

  [[noreturn]] void fail(const std::string& detail) const { throw DatasetError(path_, line_, detail); }
  int line() const { return line_; }
  const std::string& path() const { return path_; }

private:
  std::string path_;
  std::ifstream in_;
  int line_ = 0;
  std::int64_t last_t_ = 0;
  bool have_last_ = false;
};

int yaml_line(const YAML::Node& n, int offset) { return n.Mark().line >= 0 ? n.Mark().line + 1 + offset : 0; }

/// Loads a yaml file, skipping a first line "%YAML:1.0" (OpenCV FileStorage) that yaml-cpp rejects. *offset
/// receives the number of lines skipped, so that errors name the line of the file.
YAML::Node load_yaml(const std::string& path, int* offset) {
  std::ifstream in(path);
  if (!in) throw DatasetError(path, 0, "cannot open the file");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  *offset = 0;
  if (text.rfind("%YAML:", 0) == 0) {
    const auto nl = text.find('\n');
    text = nl == std::string::npos ? std::string() : text.substr(nl + 1);
    *offset = 1;
  }
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw DatasetError(path, e.mark.line >= 0 ? e.mark.line + 1 + *offset : 0, "not valid YAML: " + e.msg);
  }
}

class YamlMap {
public:
  YamlMap(YAML::Node node, std::string path, int offset) : node_(std::move(node)), path_(std::move(path)), off_(offset) {
    if (!node_.IsMap()) throw DatasetError(path_, yaml_line(node_, off_), "expected a map of keys");
  }
  bool has(const std::string& key) const { return static_cast<bool>(node_[key]); }
  YAML::Node get(const std::string& key) const {
    const YAML::Node n = node_[key];
    if (!n) throw DatasetError(path_, yaml_line(node_, off_), "missing key '" + key + "'");
    return n;
  }
  double number(const YAML::Node& n, const std::string& what) const {
    double v = 0.0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      throw DatasetError(path_, yaml_line(n, off_), what + " is not a number");
    }
    if (!std::isfinite(v)) throw DatasetError(path_, yaml_line(n, off_), what + " is not finite");
    return v;
  }
  double number(const std::string& key) const { return number(get(key), "'" + key + "'"); }
  std::vector<double> numbers(const std::string& key, std::size_t count) const {
    const YAML::Node n = get(key);
    if (!n.IsSequence() || n.size() != count) {
      throw DatasetError(path_, yaml_line(n, off_),
                         "'" + key + "' must be a list of " + std::to_string(count) + " numbers");
    }
    std::vector<double> v;
    for (std::size_t k = 0; k < count; ++k) v.push_back(number(n[k], "'" + key + "'[" + std::to_string(k) + "]"));
    return v;
  }
  std::string text(const std::string& key) const {
    const YAML::Node n = get(key);
    try {
      return n.as<std::string>();
    } catch (const YAML::Exception&) {
      throw DatasetError(path_, yaml_line(n, off_), "'" + key + "' is not a string");
    }
  }
  /// T_BS: {rows: 4, cols: 4, data: [16 numbers, row-major]}.
  Eigen::Matrix4d transform(const std::string& key) const {
    const YamlMap t(get(key), path_, off_);
    if (t.number("rows") != 4 || t.number("cols") != 4) {
      throw DatasetError(path_, yaml_line(get(key), off_), "'" + key + "' must have rows: 4 and cols: 4");
    }
    const std::vector<double> d = t.numbers("data", 16);
    Eigen::Matrix4d T;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) T(r, c) = d[static_cast<std::size_t>(4 * r + c)];
    const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
    // The published calibrations hold R to ~1e-9; 1e-6 catches a mistyped entry.
    if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0.0 ||
        (T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-12) {
      throw DatasetError(path_, yaml_line(t.get("data"), off_), "'" + key + "' is not a rigid transform");
    }
    return T;
  }
  const std::string& path() const { return path_; }
  int offset() const { return off_; }
  const YAML::Node& node() const { return node_; }

private:
  YAML::Node node_;
  std::string path_;
  int off_;
};

EurocCameraCalib camera_calib(const YamlMap& m) {
  EurocCameraCalib c;
  c.source = m.path();
  c.T_B_C = m.transform("T_BS");
  c.rate_hz = m.has("rate_hz") ? m.number("rate_hz") : 0.0;
  const std::vector<double> res = m.numbers("resolution", 2);
  c.width = static_cast<int>(res[0]);
  c.height = static_cast<int>(res[1]);
  if (c.width <= 0 || c.height <= 0 || c.width != res[0] || c.height != res[1]) {
    throw DatasetError(m.path(), yaml_line(m.get("resolution"), m.offset()), "'resolution' must be two positive integers");
  }
  const std::string cam_model = m.text("camera_model");
  if (cam_model != "pinhole") {
    throw DatasetError(m.path(), yaml_line(m.get("camera_model"), m.offset()),
                       "camera_model '" + cam_model + "' is not supported (only pinhole)");
  }
  const std::vector<double> k = m.numbers("intrinsics", 4);
  const std::string dist = m.text("distortion_model");
  if (dist == "radial-tangential" || dist == "radtan") {
    c.model = vio::DistortionModel::kRadTan;
  } else if (dist == "equidistant" || dist == "fisheye") {
    c.model = vio::DistortionModel::kEquidistant;
  } else {
    throw DatasetError(m.path(), yaml_line(m.get("distortion_model"), m.offset()),
                       "distortion_model '" + dist + "' is not supported (radial-tangential or equidistant)");
  }
  const std::vector<double> d = m.numbers("distortion_coefficients", 4);
  c.zeta << k[0], k[1], k[2], k[3], d[0], d[1], d[2], d[3];
  if (k[0] <= 0.0 || k[1] <= 0.0) {
    throw DatasetError(m.path(), yaml_line(m.get("intrinsics"), m.offset()), "focal lengths must be positive");
  }
  return c;
}

}  // namespace

EurocCameraCalib read_euroc_camera_yaml(const std::string& path) {
  int off = 0;
  YAML::Node root = load_yaml(path, &off);
  return camera_calib(YamlMap(root, path, off));
}

EurocCameraCalib read_camera_calibration_file(const std::string& path, const std::string& name) {
  int off = 0;
  YAML::Node root = load_yaml(path, &off);
  const YamlMap top(root, path, off);
  const YamlMap cams(top.get("cameras"), path, off);
  if (!cams.has(name)) throw DatasetError(path, yaml_line(cams.node(), off), "no camera '" + name + "' under 'cameras'");
  return camera_calib(YamlMap(cams.get(name), path, off));
}

std::vector<EurocImage> read_euroc_images(const std::string& csv, const std::string& data_dir, bool skip_missing,
                                          std::vector<int>* skipped_lines) {
  AslCsv in(csv);
  std::vector<EurocImage> images;
  std::vector<std::string> f;
  while (in.next(f)) {
    in.expect_fields(f, 2, 2);
    EurocImage im;
    im.t_ns = in.timestamp(f[0]);
    in.check_increasing(im.t_ns);
    if (f[1].empty()) in.fail("empty file name");
    im.path = (fs::path(data_dir) / f[1]).string();
    im.line = in.line();
    std::error_code ec;
    if (!fs::is_regular_file(im.path, ec)) {
      if (!skip_missing) in.fail("image file " + im.path + " does not exist");
      if (skipped_lines) skipped_lines->push_back(in.line());
      continue;
    }
    images.push_back(std::move(im));
  }
  return images;
}

std::vector<EurocImuSample> read_euroc_imu(const std::string& csv) {
  AslCsv in(csv);
  std::vector<EurocImuSample> out;
  std::vector<std::string> f;
  while (in.next(f)) {
    in.expect_fields(f, 7, 7);
    EurocImuSample s;
    s.t_ns = in.timestamp(f[0]);
    in.check_increasing(s.t_ns);
    for (int k = 0; k < 3; ++k) {
      s.w_S[k] = in.number(f[static_cast<std::size_t>(1 + k)], 1 + k);
      s.a_S[k] = in.number(f[static_cast<std::size_t>(4 + k)], 4 + k);
    }
    out.push_back(s);
  }
  if (out.empty()) in.fail("no IMU samples");
  return out;
}

std::vector<EurocGroundTruth> read_euroc_ground_truth(const std::string& csv) {
  AslCsv in(csv);
  std::vector<EurocGroundTruth> out;
  std::vector<std::string> f;
  std::size_t width = 0;
  while (in.next(f)) {
    // EuRoC: 17 columns; TUM VI mocap: 8. Every row of a file the same.
    if (f.size() != 8 && f.size() != 17) in.expect_fields(f, 8, 8);
    if (width == 0) width = f.size();
    if (f.size() != width) in.expect_fields(f, width, width);
    EurocGroundTruth g;
    g.t_ns = in.timestamp(f[0]);
    in.check_increasing(g.t_ns);
    double v[17];
    for (std::size_t k = 1; k < f.size(); ++k) v[k] = in.number(f[k], static_cast<int>(k));
    g.p_W_B = Eigen::Vector3d(v[1], v[2], v[3]);
    const Eigen::Quaterniond q(v[4], v[5], v[6], v[7]);
    if (std::abs(q.norm() - 1.0) > 1e-3) in.fail("quaternion (fields 5-8) is not unit: norm " + std::to_string(q.norm()));
    g.q_W_B = q.normalized();
    if (f.size() == 17) {
      g.has_velocity_biases = true;
      g.v_W_B = Eigen::Vector3d(v[8], v[9], v[10]);
      g.b_w = Eigen::Vector3d(v[11], v[12], v[13]);
      g.b_a = Eigen::Vector3d(v[14], v[15], v[16]);
    }
    out.push_back(g);
  }
  if (out.empty()) in.fail("no ground-truth rows");
  return out;
}

EurocSequence read_euroc(const std::string& root_in, const EurocOptions& options) {
  fs::path root(root_in);
  std::error_code ec;
  if (fs::is_directory(root / "mav0", ec)) root /= "mav0";
  if (!fs::is_directory(root, ec)) throw DatasetError(root_in, 0, "not a directory");
  EurocSequence seq;
  seq.root = root.string();

  for (int k = 0;; ++k) {
    const std::string name = "cam" + std::to_string(k);
    const fs::path dir = root / name;
    if (!fs::is_directory(dir, ec)) break;
    EurocCamera cam;
    cam.name = name;
    cam.images = read_euroc_images((dir / "data.csv").string(), (dir / "data").string(), options.skip_missing_images,
                                   &cam.skipped_lines);
    if (options.camera_calibration) {
      cam.calib = read_camera_calibration_file(*options.camera_calibration, name);
    } else if (fs::is_regular_file(dir / "sensor.yaml", ec)) {
      cam.calib = read_euroc_camera_yaml((dir / "sensor.yaml").string());
    } else {
      throw DatasetError((dir / "sensor.yaml").string(), 0,
                         "missing, and no camera calibration file was given (EurocOptions::camera_calibration, e.g. "
                         "configs/datasets/euroc_cameras.yaml)");
    }
    seq.cameras.push_back(std::move(cam));
  }
  if (seq.cameras.empty()) throw DatasetError((root / "cam0").string(), 0, "missing: no camera directory");

  const fs::path imu = root / "imu0";
  seq.imu.samples = read_euroc_imu((imu / "data.csv").string());
  if (fs::is_regular_file(imu / "sensor.yaml", ec)) {
    int off = 0;
    const std::string path = (imu / "sensor.yaml").string();
    const YamlMap m(load_yaml(path, &off), path, off);
    seq.imu.T_B_S = m.transform("T_BS");
    seq.imu.rate_hz = m.number("rate_hz");
    // TUM VI's imu0/sensor.yaml has the same noise keys; absent keys stay 0.
    if (m.has("gyroscope_noise_density")) seq.imu.gyroscope_noise_density = m.number("gyroscope_noise_density");
    if (m.has("gyroscope_random_walk")) seq.imu.gyroscope_random_walk = m.number("gyroscope_random_walk");
    if (m.has("accelerometer_noise_density")) seq.imu.accelerometer_noise_density = m.number("accelerometer_noise_density");
    if (m.has("accelerometer_random_walk")) seq.imu.accelerometer_random_walk = m.number("accelerometer_random_walk");
  }

  std::optional<std::string> gt = options.ground_truth;
  if (!gt) {
    for (const char* sub : {"state_groundtruth_estimate0", "mocap0"}) {
      if (fs::is_regular_file(root / sub / "data.csv", ec)) {
        gt = (root / sub / "data.csv").string();
        break;
      }
    }
  }
  if (gt) {
    seq.ground_truth = read_euroc_ground_truth(*gt);
    seq.ground_truth_source = *gt;
  }
  return seq;
}

std::optional<Eigen::Isometry3d> interpolate_pose(const std::vector<EurocGroundTruth>& gt, std::int64_t t_ns,
                                                  std::int64_t max_gap_ns) {
  if (gt.empty() || t_ns < gt.front().t_ns || t_ns > gt.back().t_ns) return std::nullopt;
  const auto it = std::lower_bound(gt.begin(), gt.end(), t_ns,
                                   [](const EurocGroundTruth& g, std::int64_t t) { return g.t_ns < t; });
  const EurocGroundTruth& b = *it;
  const EurocGroundTruth& a = it == gt.begin() ? b : *(it - 1);
  if (b.t_ns - a.t_ns > max_gap_ns) return std::nullopt;
  const double s = b.t_ns == a.t_ns ? 0.0 : static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = a.q_W_B.slerp(s, b.q_W_B).toRotationMatrix();
  T.translation() = (1.0 - s) * a.p_W_B + s * b.p_W_B;
  return T;
}

}  // namespace coopnav::datasets
