// Every algorithm on one run input and its figures (mrclam_validation.hpp).
#include "coopnav/datasets/mrclam_validation.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <sstream>

#include "coopnav/protocol/team_runner.hpp"

namespace coopnav::datasets {

double AlgorithmFigures::max_position_rmse() const {
  double m = 0.0;
  for (const auto& r : robots) m = std::max(m, r.position_rmse);
  return m;
}
double AlgorithmFigures::max_heading_rmse_deg() const {
  double m = 0.0;
  for (const auto& r : robots) m = std::max(m, r.heading_rmse_deg);
  return m;
}
double AlgorithmFigures::max_anees() const {
  double m = 0.0;
  for (const auto& r : robots) m = std::max(m, r.anees);
  return m;
}
double AlgorithmFigures::min_anees() const {
  double m = robots.empty() ? 0.0 : robots.front().anees;
  for (const auto& r : robots) m = std::min(m, r.anees);
  return m;
}

std::vector<protocol::Algorithm> validation_algorithms() {
  std::vector<protocol::Algorithm> a;
  for (const char* n : {"dead_reckoning", "centralized", "imdcl", "ci", "naive"}) a.push_back(protocol::algorithm(n));
  return a;
}

std::vector<AlgorithmFigures> evaluate_algorithms(const data::RunInput& input,
                                                  const std::vector<protocol::Algorithm>& algorithms) {
  std::vector<AlgorithmFigures> out;
  for (const protocol::Algorithm alg : algorithms) {
    std::map<int, long> gated;
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = protocol::run_team_in_process(
        input, alg, {}, [&](int robot, const protocol::AgentNode& node) { gated[robot] = node.gate_rejections(); });
    AlgorithmFigures f;
    f.algorithm = protocol::to_string(alg);
    f.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    f.gate_rejections = r.gate_rejections;
    long own = 0;
    for (const auto& [_, n] : gated) own += n;
    for (const auto& [id, track] : r.robots) {
      eval::RunMetrics m;
      for (const auto& e : track.estimates) m.add(input.truth.at(id).at(static_cast<std::size_t>(e.step)), e.x, e.P);
      RobotFigures rf{id, m.position_rmse(), m.heading_rmse_deg(), m.mean_nees(), -1};
      // Per robot only where the robots' own nodes do all the gating (not the fusion center, not the joint naive).
      if (own == r.gate_rejections && gated.count(id)) rf.gated = gated.at(id);
      f.robots.push_back(rf);
    }
    out.push_back(std::move(f));
  }
  return out;
}

std::string markdown_table(const std::vector<AlgorithmFigures>& figures) {
  std::ostringstream s;
  if (figures.empty()) return "";
  s << "| algorithm |";
  for (const auto& r : figures.front().robots) s << " robot " << r.id << " |";
  s << " gated |\n|---|";
  for (std::size_t i = 0; i < figures.front().robots.size(); ++i) s << "---|";
  s << "---|\n";
  char buf[128];
  for (const auto& f : figures) {
    s << "| " << f.algorithm << " |";
    for (const auto& r : f.robots) {
      std::snprintf(buf, sizeof buf, " %.3f m / %.1f° / %.3g |", r.position_rmse, r.heading_rmse_deg, r.anees);
      s << buf;
    }
    s << " " << f.gate_rejections << " |\n";
  }
  return s.str();
}

}  // namespace coopnav::datasets
