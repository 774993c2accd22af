// The registration lines: one per algorithm (algorithm.hpp).
#include <stdexcept>

#include "coopnav/protocol/algorithm.hpp"
#include "coopnav/protocol/team_runner.hpp"

namespace coopnav::protocol {

const std::vector<AlgorithmSpec>& algorithm_registry() {
  static const std::vector<AlgorithmSpec> registry = {
      {"dead_reckoning", {}, "each robot alone, odometry only (16a)/(16b); no traffic", false,
       &make_dead_reckoning_node, nullptr, Sensors::Planar, true},
      {"centralized", {}, "Kia et al. Algorithm 1 in a fusion center (17)-(19)", true, &make_centralized_client_node,
       nullptr, Sensors::Planar, false, &make_fusion_center_node},
      {"imdcl", {}, "interim-master decentralized EKF, Kia et al. Algorithm 2: O(N^2) storage, O(1) messages", false,
       &make_imdcl_node, nullptr},
      // Algorithm 3 by what it keeps; "imdcl_alt", its name before, still works.
      {"imdcl_row", {"imdcl_alt"},
       "Kia et al. Algorithm 3: each agent keeps its own row of Pi, O(N) storage and messages", false,
       &make_imdcl_row_node, nullptr},
      {"naive", {}, "EKF that ignores the cross-covariances (one object, in process only)", false, nullptr,
       &run_naive_in_process},
      {"ci", {}, "covariance-intersection DCL (Carrillo-Arce et al. 2013)", false, &make_ci_node, nullptr},
      {"msckf", {"independent"}, "each robot its own MSCKF VIO, no messages (Zhu et al.'s OpenVINS baseline)", false,
       &make_msckf_node, nullptr, Sensors::VisualInertial, true},
      {"cec_vio", {}, "CEC-VIO (Zhu et al. Sec. III): centralized-equivalent cooperative VIO, the update at a centre",
       true, &make_cec_vio_node, nullptr, Sensors::VisualInertial, false, &make_cec_vio_centre_node},
      {"disc_vio", {}, "DISC-VIO (Zhu et al. Sec. IV): each robot its own state, covariance intersection with its "
       "neighbours' replies, no centre", false, &make_disc_vio_node, nullptr, Sensors::VisualInertial, false},
      {"graph", {"indelman"}, "graph-based cooperative navigation (Indelman et al. 2012): three-view updates, "
       "cross-covariances on demand from each robot's copy of the graph", false, &make_graph_node, nullptr,
       Sensors::Inertial, false},
      {"graph_neglect", {}, "the graph method with every cross-covariance taken as zero (Indelman et al. Figs. 11-12)",
       false, &make_graph_neglect_node, nullptr, Sensors::Inertial, false},
      {"ins", {}, "each robot its strapdown INS alone, no update (it still broadcasts its solution)", false,
       &make_ins_node, nullptr, Sensors::Inertial, false},
  };
  return registry;
}

std::vector<Algorithm> all_algorithms(Sensors sensors) {
  std::vector<Algorithm> out;
  for (const auto& spec : algorithm_registry()) {
    if (spec.sensors == sensors) out.emplace_back(spec);
  }
  return out;
}

Algorithm algorithm_from_string(const std::string& name) {
  std::string valid;
  for (const auto& spec : algorithm_registry()) {
    if (name == spec.name) return Algorithm(spec);
    for (const auto& alias : spec.aliases) {
      if (name == alias) return Algorithm(spec);
    }
    valid += (valid.empty() ? "" : ", ") + spec.name;
    for (std::size_t k = 0; k < spec.aliases.size(); ++k) valid += (k == 0 ? " (or " : ", ") + spec.aliases[k];
    if (!spec.aliases.empty()) valid += ")";
  }
  throw std::invalid_argument("unknown algorithm '" + name + "' (expected one of: " + valid + ")");
}

std::unique_ptr<AgentNode> make_agent_node(Algorithm algorithm, const TeamConfig& team, estimation::RobotInit self,
                                           long step0, double t0, transport::Bus& bus,
                                           transport::MessageValidator& validator, const data::VioRobot* vio,
                                           const data::InertialRobot* inertial) {
  if (!algorithm.distributed()) {
    throw std::invalid_argument("no distributed node for algorithm " + algorithm.name());
  }
  if (algorithm.sensors() == Sensors::VisualInertial && !vio) {
    throw std::invalid_argument(algorithm.name() + " is a visual-inertial algorithm: robot " + std::to_string(self.id) +
                                " has no visual-inertial start (a planar scenario?)");
  }
  if (algorithm.sensors() == Sensors::Inertial && !inertial) {
    throw std::invalid_argument(algorithm.name() + " is an inertial algorithm: robot " + std::to_string(self.id) +
                                " has no inertial start (not a `type: graph` scenario?)");
  }
  return algorithm.spec().make_node(NodeSetup{team, std::move(self), step0, t0, bus, validator, vio, inertial});
}

std::unique_ptr<CenterNode> make_center_node(Algorithm algorithm, CenterSetup setup) {
  if (!algorithm.needs_fusion_center() || !algorithm.spec().make_center) {
    throw std::invalid_argument("algorithm " + algorithm.name() + " has no centre");
  }
  return algorithm.spec().make_center(setup);
}

}  // namespace coopnav::protocol
