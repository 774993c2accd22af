#include "coopnav/datasets/mrclam.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <regex>
#include <set>
#include <sstream>

namespace coopnav::datasets {

namespace fs = std::filesystem;

namespace {

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(15);
  s << v;
  return s.str();
}

/// Data lines of a whitespace-separated text file, each split into fields, with their line numbers.
/// Skips blank lines and comment lines; strips CR.
class LineReader {
public:
  LineReader(std::string path, std::vector<const char*> field_names)
      : path_(std::move(path)), names_(std::move(field_names)), in_(path_) {
    if (!in_) throw DatasetError(path_, 0, "cannot open the file");
  }

  /// Next data line; false at the end of the file. Throws on a wrong field count.
  bool next() {
    std::string raw;
    while (std::getline(in_, raw)) {
      ++line_;
      if (!raw.empty() && raw.back() == '\r') raw.pop_back();
      fields_.clear();
      std::size_t i = 0;
      const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\v' || c == '\f' || c == '\r'; };
      while (i < raw.size() && blank(raw[i])) ++i;
      if (i == raw.size() || raw[i] == '#') continue;
      while (i < raw.size()) {
        std::size_t j = i;
        while (j < raw.size() && !blank(raw[j])) ++j;
        fields_.push_back(raw.substr(i, j - i));
        while (j < raw.size() && blank(raw[j])) ++j;
        i = j;
      }
      if (fields_.size() != names_.size()) {
        std::string expected;
        for (std::size_t k = 0; k < names_.size(); ++k) expected += (k ? ", " : "") + std::string(names_[k]);
        fail("expected " + std::to_string(names_.size()) + " fields (" + expected + "), got " +
             std::to_string(fields_.size()));
      }
      return true;
    }
    if (in_.bad()) fail("read error");
    return false;
  }

  double number(std::size_t k) const {
    const std::string& f = fields_.at(k);
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(f.c_str(), &end);
    if (end == f.c_str() || *end != '\0') fail(field(k) + " is not a number: '" + f + "'");
    if (!std::isfinite(v) || (errno == ERANGE && std::abs(v) > 1.0)) fail(field(k) + " is not finite: '" + f + "'");
    return v;
  }

  int integer(std::size_t k) const {
    const std::string& f = fields_.at(k);
    errno = 0;
    char* end = nullptr;
    const long v = std::strtol(f.c_str(), &end, 10);
    if (end == f.c_str() || *end != '\0' || errno == ERANGE || v < std::numeric_limits<int>::min() ||
        v > std::numeric_limits<int>::max()) {
      fail(field(k) + " is not an integer: '" + f + "'");
    }
    return static_cast<int>(v);
  }

  /// Checks non-decreasing time (field 0).
  double time() {
    const double t = number(0);
    if (have_time_ && t < last_time_) fail("time goes backwards: " + fmt(t) + " after " + fmt(last_time_));
    have_time_ = true;
    last_time_ = t;
    return t;
  }

  [[noreturn]] void fail(const std::string& detail) const { throw DatasetError(path_, line_, detail); }
  int line() const { return line_; }
  const std::string& path() const { return path_; }

private:
  std::string field(std::size_t k) const {
    return "field " + std::to_string(k + 1) + " (" + names_.at(k) + ")";
  }

  std::string path_;
  std::vector<const char*> names_;
  std::ifstream in_;
  int line_ = 0;
  std::vector<std::string> fields_;
  bool have_time_ = false;
  double last_time_ = 0.0;
};

}  // namespace

std::map<int, int> read_barcodes(const std::string& path) {
  LineReader r(path, {"subject", "barcode"});
  std::map<int, int> out;
  std::set<int> subjects;
  while (r.next()) {
    const int subject = r.integer(0), barcode = r.integer(1);
    if (subject <= 0) r.fail("subject must be a positive integer, got " + std::to_string(subject));
    if (!subjects.insert(subject).second) r.fail("subject " + std::to_string(subject) + " is listed twice");
    if (!out.emplace(barcode, subject).second) {
      r.fail("barcode " + std::to_string(barcode) + " is listed twice (subjects " +
             std::to_string(out.at(barcode)) + " and " + std::to_string(subject) + ")");
    }
  }
  if (out.empty()) r.fail("no barcodes in the file");
  return out;
}

std::map<int, Landmark> read_landmarks(const std::string& path) {
  LineReader r(path, {"subject", "x", "y", "x std-dev", "y std-dev"});
  std::map<int, Landmark> out;
  while (r.next()) {
    Landmark l;
    l.subject = r.integer(0);
    l.position = {r.number(1), r.number(2)};
    l.sigma = {r.number(3), r.number(4)};
    if (l.sigma.minCoeff() < 0.0) r.fail("a standard deviation must be >= 0");
    if (!out.emplace(l.subject, l).second) r.fail("landmark " + std::to_string(l.subject) + " is listed twice");
  }
  return out;
}

std::vector<OdometryRecord> read_odometry(const std::string& path) {
  LineReader r(path, {"time", "forward velocity", "angular velocity"});
  std::vector<OdometryRecord> out;
  while (r.next()) out.push_back({r.time(), r.number(1), r.number(2)});
  if (out.empty()) r.fail("no odometry in the file");
  return out;
}

std::vector<PoseRecord> read_groundtruth(const std::string& path) {
  LineReader r(path, {"time", "x", "y", "orientation"});
  std::vector<PoseRecord> out;
  while (r.next()) out.push_back({r.time(), r.number(1), r.number(2), r.number(3)});
  if (out.empty()) r.fail("no ground truth in the file");
  return out;
}

void read_measurements(const std::string& path, const std::map<int, int>& barcode_to_subject, RobotData& robot) {
  LineReader r(path, {"time", "barcode", "range", "bearing"});
  while (r.next()) {
    MeasurementRecord m;
    m.t = r.time();
    m.barcode = r.integer(1);
    m.range = r.number(2);
    m.bearing = r.number(3);
    m.line = r.line();
    if (m.range < 0.0) r.fail("range must be >= 0, got " + fmt(m.range));
    auto it = barcode_to_subject.find(m.barcode);
    if (it == barcode_to_subject.end()) {
      ++robot.ignored_measurements;
      ++robot.ignored_by_barcode[m.barcode];
      continue;
    }
    m.subject = it->second;
    robot.measurements.push_back(m);
  }
}

std::vector<int> Dataset::robot_ids() const {
  std::vector<int> ids;
  for (const auto& [id, _] : robots) ids.push_back(id);
  return ids;
}

double Dataset::time_origin() const {
  double t = std::numeric_limits<double>::infinity();
  for (const auto& [_, r] : robots) {
    if (!r.odometry.empty()) t = std::min(t, r.odometry.front().t);
    if (!r.groundtruth.empty()) t = std::min(t, r.groundtruth.front().t);
    if (!r.measurements.empty()) t = std::min(t, r.measurements.front().t);
  }
  return t;
}

double Dataset::time_end() const {
  double t = -std::numeric_limits<double>::infinity();
  for (const auto& [_, r] : robots) {
    if (!r.odometry.empty()) t = std::max(t, r.odometry.back().t);
    if (!r.groundtruth.empty()) t = std::max(t, r.groundtruth.back().t);
    if (!r.measurements.empty()) t = std::max(t, r.measurements.back().t);
  }
  return t;
}

long Dataset::ignored_measurements() const {
  long n = 0;
  for (const auto& [_, r] : robots) n += r.ignored_measurements;
  return n;
}

std::size_t Dataset::measurement_count() const {
  std::size_t n = 0;
  for (const auto& [_, r] : robots) n += r.measurements.size();
  return n;
}

Dataset read_mrclam(const std::string& directory) {
  const fs::path dir(directory);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw DatasetError(directory, 0, "not a directory");
  Dataset d;
  d.directory = directory;
  const std::string barcodes = (dir / "Barcodes.dat").string();
  const std::string landmarks = (dir / "Landmark_Groundtruth.dat").string();
  d.barcode_to_subject = read_barcodes(barcodes);
  for (const auto& [b, s] : d.barcode_to_subject) d.subject_to_barcode[s] = b;
  d.landmarks = read_landmarks(landmarks);
  for (const auto& [s, _] : d.landmarks) {
    if (!d.subject_to_barcode.count(s)) {
      throw DatasetError(landmarks, 0, "landmark " + std::to_string(s) + " has no barcode in " + barcodes);
    }
  }

  // Robots by file name. Sorted names, so errors are reported deterministically.
  const std::regex robot_file(R"(Robot([0-9]+)_(Odometry|Measurement|Groundtruth)\.dat)");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  std::map<int, std::set<std::string>> files;
  for (const auto& name : names) {
    const std::string path = (dir / name).string();
    if (name.rfind("Robot", 0) != 0) continue;
    std::smatch m;
    if (!std::regex_match(name, m, robot_file)) {
      throw DatasetError(path, 0,
                         "unknown robot file (expected RobotN_Odometry.dat, RobotN_Measurement.dat or "
                         "RobotN_Groundtruth.dat)");
    }
    if (m[1].length() > 6) {  // std::stoi would throw out_of_range (found by fuzz_mrclam)
      throw DatasetError(path, 0, "unknown robot file: robot number " + m[1].str() + " is out of range");
    }
    const int id = std::stoi(m[1].str());
    if (!d.subject_to_barcode.count(id)) {
      throw DatasetError(path, 0, "unknown robot file: robot " + std::to_string(id) + " has no barcode in " + barcodes);
    }
    if (d.landmarks.count(id)) {
      throw DatasetError(path, 0,
                         "unknown robot file: subject " + std::to_string(id) + " is a landmark in " + landmarks);
    }
    files[id].insert(m[2].str());
  }
  if (files.empty()) throw DatasetError(directory, 0, "no RobotN_*.dat files in the directory");
  for (const auto& [id, kinds] : files) {
    for (const char* kind : {"Odometry", "Measurement", "Groundtruth"}) {
      if (!kinds.count(kind)) {
        throw DatasetError((dir / ("Robot" + std::to_string(id) + "_" + kind + ".dat")).string(), 0,
                           "missing: robot " + std::to_string(id) + " has other files but not this one");
      }
    }
  }
  for (const auto& [id, _] : files) {
    RobotData r;
    r.id = id;
    const std::string base = (dir / ("Robot" + std::to_string(id) + "_")).string();
    r.odometry = read_odometry(base + "Odometry.dat");
    r.groundtruth = read_groundtruth(base + "Groundtruth.dat");
    read_measurements(base + "Measurement.dat", d.barcode_to_subject, r);
    d.robots.emplace(id, std::move(r));
  }
  return d;
}

}  // namespace coopnav::datasets
