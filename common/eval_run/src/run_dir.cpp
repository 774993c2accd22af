#include "coopnav/eval_run/run_dir.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "coopnav/eval/metrics.hpp"
#include "coopnav/eval_run/plotting.hpp"
#include "coopnav/io/results.hpp"

namespace coopnav::eval_run {

namespace fs = std::filesystem;

FormatError::FormatError(const fs::path& file, long line, const std::string& message)
    : std::runtime_error(file.string() + ":" + std::to_string(line) + ": " + message), file_(file), line_(line) {}

namespace {

constexpr double kPi = 3.14159265358979323846;
double rad2deg(double r) { return r * 180.0 / kPi; }

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(trim(cur));
  return out;
}

std::vector<std::string> split_ws(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

/// A finite double, or FormatError naming the column.
double parse_double(const std::string& text, const fs::path& file, long line, const std::string& column) {
  if (text.empty()) throw FormatError(file, line, "empty field in column '" + column + "'");
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE) {
    throw FormatError(file, line, "column '" + column + "': '" + text + "' is not a number");
  }
  if (!std::isfinite(v)) throw FormatError(file, line, "column '" + column + "': non-finite value '" + text + "'");
  return v;
}

long parse_long(const std::string& text, const fs::path& file, long line, const std::string& column) {
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE) {
    throw FormatError(file, line, "column '" + column + "': '" + text + "' is not an integer");
  }
  return v;
}

double wrap_pi(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a <= 0.0) a += 2.0 * kPi;
  return a - kPi;  // (-pi, pi]
}

}  // namespace

std::vector<StateRow> read_state_csv(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  std::string text;
  if (!std::getline(in, text)) throw FormatError(path, 1, "empty file (expected the header t,step,x0,...)");
  const auto header = split(trim(text), ',');
  // header: t, step, x0..x{n-1}, P0_0..P{n-1}_{n-1}  ->  2 + n + n^2 columns
  const long cols = static_cast<long>(header.size());
  long n = 0;
  while (2 + n + n * n < cols) ++n;
  if (cols < 2 || header[0] != "t" || header[1] != "step" || 2 + n + n * n != cols) {
    throw FormatError(path, 1, "bad header: expected 't,step,x0..x{n-1},P0_0..P{n-1}_{n-1}', got " +
                                   std::to_string(cols) + " columns");
  }
  if (n < 3) throw FormatError(path, 1, "state of size " + std::to_string(n) + ": need a planar pose (n >= 3)");
  for (long i = 0; i < n; ++i) {
    if (header[static_cast<std::size_t>(2 + i)] != "x" + std::to_string(i)) {
      throw FormatError(path, 1, "bad header: column " + std::to_string(3 + i) + " should be 'x" + std::to_string(i) + "'");
    }
  }
  std::vector<StateRow> rows;
  long line = 1;
  while (std::getline(in, text)) {
    ++line;
    if (trim(text).empty()) continue;
    const auto f = split(trim(text), ',');
    if (static_cast<long>(f.size()) != cols) {
      throw FormatError(path, line, "expected " + std::to_string(cols) + " comma-separated fields, got " +
                                        std::to_string(f.size()));
    }
    StateRow r;
    r.line = line;
    r.t = parse_double(f[0], path, line, "t");
    r.step = parse_long(f[1], path, line, "step");
    r.x.resize(n);
    r.P.resize(n, n);
    for (long i = 0; i < n; ++i) r.x(i) = parse_double(f[static_cast<std::size_t>(2 + i)], path, line, header[static_cast<std::size_t>(2 + i)]);
    for (long i = 0; i < n; ++i)
      for (long j = 0; j < n; ++j) {
        const auto c = static_cast<std::size_t>(2 + n + i * n + j);
        r.P(i, j) = parse_double(f[c], path, line, header[c]);
      }
    rows.push_back(std::move(r));
  }
  return rows;
}

std::vector<TumPose2> read_tum_pose2(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  static const char* names[] = {"t", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};
  std::vector<TumPose2> out;
  std::string text;
  long line = 0;
  while (std::getline(in, text)) {
    ++line;
    const auto s = trim(text);
    if (s.empty() || s[0] == '#') continue;
    const auto f = split_ws(s);
    if (f.size() != 8) {
      throw FormatError(path, line, "expected 8 fields 't tx ty tz qx qy qz qw', got " + std::to_string(f.size()));
    }
    double v[8];
    for (int i = 0; i < 8; ++i) v[i] = parse_double(f[static_cast<std::size_t>(i)], path, line, names[i]);
    const double qx = v[4], qy = v[5], qz = v[6], qw = v[7];
    const double norm = std::sqrt(qx * qx + qy * qy + qz * qz + qw * qw);
    if (std::abs(norm - 1.0) > 1e-6) {
      throw FormatError(path, line, "quaternion of norm " + io::format17(norm) + " (expected a unit quaternion)");
    }
    TumPose2 p;
    p.line = line;
    p.t = v[0];
    // yaw (z-axis rotation) of the quaternion (ZYX Euler angles)
    p.pose << v[1], v[2], std::atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz));
    out.push_back(p);
  }
  return out;
}

namespace {

std::vector<std::pair<int, fs::path>> agent_dirs(const fs::path& run_dir) {
  if (!fs::is_directory(run_dir)) throw std::runtime_error(run_dir.string() + ": not a directory");
  std::vector<std::pair<int, fs::path>> out;
  for (const auto& e : fs::directory_iterator(run_dir)) {
    const auto name = e.path().filename().string();
    if (!e.is_directory() || name.rfind("agent_", 0) != 0) continue;
    const auto id_text = name.substr(6);
    char* end = nullptr;
    const long id = std::strtol(id_text.c_str(), &end, 10);
    if (id_text.empty() || *end != '\0') continue;
    out.emplace_back(static_cast<int>(id), e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

nlohmann::json evaluate_agent(int id, const fs::path& dir, const fs::path& run_dir, const EvalOptions& o) {
  const auto state_path = dir / "state.csv";
  const auto truth_path = dir / "truth.tum";
  const auto rows = read_state_csv(state_path);
  auto truth = read_tum_pose2(truth_path);
  if (rows.empty()) throw std::runtime_error(state_path.string() + ": no state rows");
  std::stable_sort(truth.begin(), truth.end(), [](const TumPose2& a, const TumPose2& b) { return a.t < b.t; });

  std::unique_ptr<io::LineFile> errors;
  if (o.write_errors_csv) {
    errors = std::make_unique<io::LineFile>(run_dir / "eval" / ("agent_" + std::to_string(id) + "_errors.csv"));
    errors->write_line(
        "t,step,err_x,err_y,err_heading_deg,sigma_x,sigma_y,sigma_heading_deg,nees,x,y,heading,x_true,y_true,"
        "heading_true,P_xx,P_xy,P_yy");
  }
  eval::RunMetrics m;
  const auto step_bounds = eval::anees_bounds(3, 1, o.confidence);
  std::size_t inside = 0;
  double max_pos = 0.0, last_pos = 0.0;
  for (const auto& r : rows) {
    // truth line with the nearest stamp
    auto it = std::lower_bound(truth.begin(), truth.end(), r.t, [](const TumPose2& a, double t) { return a.t < t; });
    const TumPose2* best = nullptr;
    if (it != truth.end()) best = &*it;
    if (it != truth.begin() && (!best || std::abs(std::prev(it)->t - r.t) < std::abs(best->t - r.t))) best = &*std::prev(it);
    if (!best || std::abs(best->t - r.t) > o.time_tolerance) {
      throw std::runtime_error(state_path.string() + ":" + std::to_string(r.line) + ": no truth in " +
                               truth_path.string() + " at t = " + io::format17(r.t) + " (tolerance " +
                               io::format17(o.time_tolerance) + " s)");
    }
    Eigen::VectorXd x_true = r.x;  // extra state components (if any) are not evaluated
    x_true.head<3>() = best->pose;
    const Eigen::Matrix3d P = r.P.topLeftCorner<3, 3>();
    const Eigen::Vector3d e = eval::planar_pose_error(x_true, r.x);
    double nees = 0.0;
    try {
      nees = eval::nees(e, P);
    } catch (const std::invalid_argument&) {
      throw FormatError(state_path, r.line, "pose covariance is not positive definite");
    }
    m.add(x_true, r.x, r.P);
    if (step_bounds.contains(nees)) ++inside;
    last_pos = e.head<2>().norm();
    max_pos = std::max(max_pos, last_pos);
    if (errors) {
      const auto f = [](double v) { return io::format17(v); };
      errors->write_line(f(r.t) + "," + std::to_string(r.step) + "," + f(e(0)) + "," + f(e(1)) + "," +
                         f(rad2deg(e(2))) + "," + f(std::sqrt(P(0, 0))) + "," + f(std::sqrt(P(1, 1))) + "," +
                         f(rad2deg(std::sqrt(P(2, 2)))) + "," + f(nees) + "," + f(r.x(0)) + "," + f(r.x(1)) + "," +
                         f(wrap_pi(r.x(2))) + "," + f(best->pose(0)) + "," + f(best->pose(1)) + "," +
                         f(best->pose(2)) + "," + f(P(0, 0)) + "," + f(P(0, 1)) + "," + f(P(1, 1)));
    }
  }
  const int K = static_cast<int>(m.count());
  const auto bounds = eval::anees_bounds(3, K, o.confidence);
  nlohmann::json j;
  j["steps"] = K;
  j["t_first"] = rows.front().t;
  j["t_last"] = rows.back().t;
  j["position_rmse_m"] = m.position_rmse();
  j["heading_rmse_deg"] = m.heading_rmse_deg();
  j["anees"] = m.mean_nees();
  j["anees_bounds"] = {bounds.lower, bounds.upper};
  j["anees_inside"] = bounds.contains(m.mean_nees());
  j["nees_step_bounds"] = {step_bounds.lower, step_bounds.upper};
  j["nees_inside_fraction"] = static_cast<double>(inside) / K;
  j["max_position_error_m"] = max_pos;
  j["final_position_error_m"] = last_pos;
  j["state_dim"] = rows.front().x.size();
  return j;
}

}  // namespace

nlohmann::json evaluate_run_dir(const fs::path& run_dir, const EvalOptions& o) {
  const auto agents = agent_dirs(run_dir);
  if (agents.empty()) throw std::runtime_error(run_dir.string() + ": no agent_<id> directories");
  nlohmann::json metrics;
  metrics["robots"] = nlohmann::json::object();
  metrics["robots_without_truth"] = nlohmann::json::array();
  for (const auto& [id, dir] : agents) {
    if (!fs::exists(dir / "state.csv")) throw std::runtime_error((dir / "state.csv").string() + ": missing");
    if (!fs::exists(dir / "truth.tum")) {
      spdlog::warn("{}: no truth.tum, robot {} not evaluated", dir.string(), id);
      metrics["robots_without_truth"].push_back(id);
      continue;
    }
    metrics["robots"][std::to_string(id)] = evaluate_agent(id, dir, run_dir, o);
  }
  if (metrics["robots"].empty()) throw std::runtime_error(run_dir.string() + ": no agent has a truth.tum");
  metrics["nees_dof"] = 3;
  metrics["confidence"] = o.confidence;
  metrics["time_tolerance_s"] = o.time_tolerance;
  metrics["error_convention"] = "truth - estimate, heading wrapped to (-180, 180] deg";
  metrics["anees_bounds_definition"] = "chi2_{3K}((1-c)/2)/K, chi2_{3K}((1+c)/2)/K over the K steps of the run";

  if (o.plots && o.write_errors_csv && run_plot_script("plot_run.py", {run_dir.string()})) {
    std::vector<std::string> names;
    if (fs::is_directory(run_dir / "plots")) {
      for (const auto& e : fs::directory_iterator(run_dir / "plots"))
        if (e.path().extension() == ".png") names.push_back("plots/" + e.path().filename().string());
    }
    std::sort(names.begin(), names.end());
    metrics["plots"] = names;
  }

  if (o.update_summary) {
    const auto path = run_dir / "summary.json";
    nlohmann::json summary = nlohmann::json::object();
    if (fs::exists(path)) {
      std::ifstream in(path);
      try {
        summary = nlohmann::json::parse(in);
      } catch (const nlohmann::json::exception& e) {
        throw std::runtime_error(path.string() + ": not valid JSON (" + e.what() + "); not overwritten");
      }
      if (!summary.is_object()) throw std::runtime_error(path.string() + ": not a JSON object; not overwritten");
    }
    summary["metrics"] = metrics;
    io::write_json_atomic(path, summary);
  }
  return metrics;
}

nlohmann::json evaluate_run_dir(const fs::path& run_dir, bool plots) {
  EvalOptions o;
  o.plots = plots;
  return evaluate_run_dir(run_dir, o);
}

void print_table(const nlohmann::json& j, std::ostream& out) {
  const nlohmann::json& m = j.contains("metrics") ? j.at("metrics") : j;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-6s %7s %13s %16s %10s %22s %12s\n", "robot", "steps", "pos RMSE [m]",
                "head RMSE [deg]", "ANEES", "95% bounds (1 run)", "NEES inside");
  out << buf;
  for (const auto& [id, r] : m.at("robots").items()) {
    std::snprintf(buf, sizeof buf, "%-6s %7d %13.4f %16.3f %10.3f   [%7.3f, %7.3f]%s %11.1f%%\n", id.c_str(),
                  r.at("steps").get<int>(), r.at("position_rmse_m").get<double>(),
                  r.at("heading_rmse_deg").get<double>(), r.at("anees").get<double>(),
                  r.at("anees_bounds")[0].get<double>(), r.at("anees_bounds")[1].get<double>(),
                  r.at("anees_inside").get<bool>() ? " " : "!", 100.0 * r.at("nees_inside_fraction").get<double>());
    out << buf;
  }
  if (m.contains("robots_without_truth") && !m.at("robots_without_truth").empty())
    out << "robots without truth: " << m.at("robots_without_truth").dump() << "\n";
}

void print_table(const nlohmann::json& metrics) { print_table(metrics, std::cout); }

}  // namespace coopnav::eval_run
