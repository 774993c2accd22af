#include "coopnav/io/results.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>
#include <stdexcept>

namespace coopnav::io {

LineFile::LineFile(const std::filesystem::path& path, bool append) : path_(path) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  file_ = std::fopen(path.c_str(), append ? "a" : "w");
  if (!file_) throw std::runtime_error("cannot write " + path.string());
}

LineFile::~LineFile() {
  if (file_) std::fclose(file_);
}

void LineFile::write_line(const std::string& line) {
  std::fputs(line.c_str(), file_);
  std::fputc('\n', file_);
  std::fflush(file_);  // complete lines survive a SIGKILL
}

std::string format17(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

void TumWriter::write_pose2(double t, const Eigen::Vector3d& pose) {
  // Yaw about z as a unit quaternion (qx qy qz qw) = (0, 0, sin(phi/2), cos(phi/2)).
  const double h = 0.5 * pose(2);
  std::string line = format17(t) + " " + format17(pose(0)) + " " + format17(pose(1)) + " 0 0 0 " +
                     format17(std::sin(h)) + " " + format17(std::cos(h));
  file_.write_line(line);
}

void TumWriter::write_pose3(double t, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  file_.write_line(format17(t) + " " + format17(p.x()) + " " + format17(p.y()) + " " + format17(p.z()) + " " +
                   format17(q.x()) + " " + format17(q.y()) + " " + format17(q.z()) + " " + format17(q.w()));
}

StateCsvWriter::StateCsvWriter(const std::filesystem::path& path, int state_dim, bool append)
    : file_(path, append), n_(state_dim) {
  if (append) return;
  std::string header = "t,step";
  for (int i = 0; i < n_; ++i) header += ",x" + std::to_string(i);
  for (int i = 0; i < n_; ++i)
    for (int j = 0; j < n_; ++j) header += ",P" + std::to_string(i) + "_" + std::to_string(j);
  file_.write_line(header);
}

void StateCsvWriter::write(double t, long step, const Eigen::VectorXd& x, const Eigen::MatrixXd& P) {
  if (x.size() != n_ || P.rows() != n_ || P.cols() != n_) {
    throw std::invalid_argument("state.csv: state of size " + std::to_string(x.size()) + ", expected " +
                                std::to_string(n_));
  }
  std::string line = format17(t) + "," + std::to_string(step);
  for (int i = 0; i < n_; ++i) line += "," + format17(x(i));
  for (int i = 0; i < n_; ++i)
    for (int j = 0; j < n_; ++j) line += "," + format17(P(i, j));
  file_.write_line(line);
}

std::filesystem::path agent_dir(const std::filesystem::path& run_dir, int robot_id) {
  return run_dir / ("agent_" + std::to_string(robot_id));
}

AgentFiles::AgentFiles(const std::filesystem::path& run_dir, int robot_id, int state_dim, bool with_truth, bool append)
    : dir(agent_dir(run_dir, robot_id)),
      estimate(dir / "estimate.tum", append),
      state(dir / "state.csv", state_dim, append),
      truth(with_truth ? std::make_unique<TumWriter>(dir / "truth.tum", append) : nullptr) {}

namespace {
/// The complete lines of a file (a last line without its newline is torn: dropped).
std::vector<std::string> complete_lines(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(f, line)) {
    if (f.eof()) break;  // no newline after it
    lines.push_back(line);
  }
  return lines;
}
void rewrite(const std::filesystem::path& p, const std::vector<std::string>& lines, std::size_t keep) {
  const auto tmp = p.string() + ".tmp";
  {
    std::ofstream f(tmp);
    for (std::size_t i = 0; i < std::min(keep, lines.size()); ++i) f << lines[i] << "\n";
    if (!f) throw std::runtime_error("cannot write " + tmp);
  }
  std::filesystem::rename(tmp, p);
}
}  // namespace

ResumePoint prepare_resume(const std::filesystem::path& run_dir, int robot_id, int n) {
  const auto dir = agent_dir(run_dir, robot_id);
  const auto state = dir / "state.csv";
  const auto lines = complete_lines(state);
  if (lines.size() < 2) throw std::runtime_error(state.string() + ": no complete state line to resume from");
  ResumePoint r;
  std::vector<double> v;
  std::stringstream ss(lines.back());
  for (std::string tok; std::getline(ss, tok, ',');) {
    try {
      v.push_back(std::stod(tok));
    } catch (const std::exception&) {
      throw std::runtime_error(state.string() + ":" + std::to_string(lines.size()) + ": not a number: '" + tok + "'");
    }
  }
  if (static_cast<int>(v.size()) != 2 + n + n * n) {
    throw std::runtime_error(state.string() + ":" + std::to_string(lines.size()) + ": expected " +
                             std::to_string(2 + n + n * n) + " values, got " + std::to_string(v.size()));
  }
  r.t = v[0];
  r.step = static_cast<long>(v[1]);
  r.x = Eigen::Map<Eigen::VectorXd>(v.data() + 2, n);
  r.P = Eigen::Map<Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(v.data() + 2 + n, n, n);
  r.rows = static_cast<long>(lines.size()) - 1;
  rewrite(state, lines, lines.size());
  for (const char* name : {"estimate.tum", "truth.tum"}) {
    if (std::filesystem::exists(dir / name)) rewrite(dir / name, complete_lines(dir / name), static_cast<std::size_t>(r.rows));
  }
  return r;
}

void write_json_atomic(const std::filesystem::path& path, const nlohmann::json& j) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  const auto tmp = path.string() + ".tmp";
  {
    std::ofstream f(tmp);
    if (!f) throw std::runtime_error("cannot write " + tmp);
    // Strings from user files (scenario names, options) might not be valid UTF-8: replace such bytes (U+FFFD)
    // rather than throw after a whole run (nlohmann's default).
    f << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    if (!f) throw std::runtime_error("write failed: " + tmp);
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace coopnav::io
