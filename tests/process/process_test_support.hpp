// Helpers of the multi-process tests: launch a team of real processes over DDS and read their files.
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "coopnav/io/scenario.hpp"
#include "coopnav/process/launcher.hpp"
#include "coopnav/process/process.hpp"
#include "coopnav/protocol/team_runner.hpp"
#include "../support/child_process.hpp"
#include "../support/test_dir.hpp"

namespace coopnav::test {

inline std::string scenario_path(const std::string& name) {
  return std::string(COOPNAV_SOURCE_DIR) + "/configs/scenarios/" + name;
}
inline std::string qos(const std::string& profile) {
  return std::string(COOPNAV_SOURCE_DIR) + "/configs/qos/profiles.xml:" + profile;
}
inline int private_domain(int offset) { return 1 + (static_cast<int>(::getpid()) * 31 + 7 * offset) % 230; }

struct StateRow {
  double t = 0;
  long step = 0;
  Eigen::VectorXd x;
  Eigen::MatrixXd P;
};

/// Reads an agent's state.csv (throws on a malformed line).
inline std::vector<StateRow> read_state(const std::filesystem::path& file, int n) {
  std::ifstream f(file);
  if (!f) throw std::runtime_error("no file " + file.string());
  std::vector<StateRow> rows;
  std::string line;
  std::getline(f, line);  // header
  while (std::getline(f, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    for (std::string tok; std::getline(ss, tok, ',');) v.push_back(std::stod(tok));
    if (static_cast<int>(v.size()) != 2 + n + n * n) throw std::runtime_error("bad line in " + file.string());
    StateRow r;
    r.t = v[0];
    r.step = static_cast<long>(v[1]);
    r.x = Eigen::Map<Eigen::VectorXd>(v.data() + 2, n);
    r.P = Eigen::Map<Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(v.data() + 2 + n, n, n);
    rows.push_back(r);
  }
  return rows;
}

inline double rel(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

inline process::LaunchSpec team_spec(const std::string& scenario, const std::string& algorithm,
                                     const std::string& profile, const std::filesystem::path& out, int domain) {
  const sim::Simulator sim(io::load_scenario(scenario_path(scenario)));
  process::LaunchSpec spec;
  spec.bin_dir = std::string(COOPNAV_BINARY_DIR) + "/bin";
  spec.scenario = scenario_path(scenario);
  spec.algorithm = algorithm;
  spec.robots = sim.robot_ids();
  spec.fusion_center = protocol::needs_fusion_center(protocol::algorithm_from_string(algorithm));
  spec.out_dir = out;
  spec.qos = qos(profile);
  spec.domain = domain;
  spec.log_level = "warn";
  spec.timeout = std::chrono::seconds(240);
  return spec;
}

inline std::string failure_report(const process::LaunchResult& r, const std::filesystem::path& out) {
  std::string s;
  for (const auto& p : r.processes) {
    s += p.name + " exit " + std::to_string(p.exit_code) + "\n";
    std::ifstream f(out / p.name / "stderr.log");
    std::stringstream t;
    t << f.rdbuf();
    if (p.exit_code != 0) s += t.str().substr(0, 2000) + "\n";
  }
  return s;
}

}  // namespace coopnav::test
