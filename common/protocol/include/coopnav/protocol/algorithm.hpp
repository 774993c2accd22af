// The algorithms of coopnav, as a registry: each algorithm registers one entry (its name, whether it needs a
// fusion center, how its agent node is made) in common/protocol/src/algorithms.cpp, and everything else (the
// team runner, the agent process, `coopnav run` / `coopnav mc`) asks the registry. Adding an algorithm: an
// estimator, a node file (protocol/src/<name>_node.cpp), its messages in idl/, a test, and one registration line.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "coopnav/protocol/agent_node.hpp"
#include "coopnav/protocol/center_node.hpp"

namespace coopnav::protocol {

struct TeamRunResult;

/// The sensor frames an algorithm's nodes take (data/sensor_frame.hpp).
enum class Sensors { Planar, VisualInertial, Inertial };
/// The kind of a run's input.
inline const char* to_string(Sensors s) {
  return s == Sensors::Planar ? "planar" : s == Sensors::VisualInertial ? "visual-inertial" : "inertial";
}

/// What a node factory is given. `bus`, `validator` and `vio` outlive the node.
struct NodeSetup {
  const TeamConfig& team;
  estimation::RobotInit self;  ///< planar: the robot's initial estimate; visual-inertial: its id (and IMU block)
  long step0;
  double t0;
  transport::Bus& bus;
  transport::MessageValidator& validator;
  const data::VioRobot* vio = nullptr;  ///< visual-inertial: the filter's start and options
  const data::InertialRobot* inertial = nullptr;  ///< inertial: the INS start
};

struct AlgorithmSpec {
  std::string name;                  ///< as on the command line and in result files
  std::vector<std::string> aliases;  ///< other accepted names
  std::string summary;               ///< one line, for --help and errors
  bool needs_fusion_center = false;  ///< the team runner and the launcher start a FusionCenterNode / process
  /// The agent node; null for an algorithm with no distributed form (it runs as one object, run_joint).
  std::unique_ptr<AgentNode> (*make_node)(NodeSetup) = nullptr;
  /// In process without nodes (an algorithm that exists only as one joint filter, e.g. the naive CL).
  TeamRunResult (*run_joint)(const data::RunInput&) = nullptr;
  Sensors sensors = Sensors::Planar;
  bool standalone = false;  ///< sends and needs no message (the process skips the start-up barrier and the farewell)
  /// The centre (needs_fusion_center): the fusion-center process and the team runner make it through this.
  std::unique_ptr<CenterNode> (*make_center)(CenterSetup) = nullptr;
};

/// A registered algorithm (a handle to its registry entry; compares by identity).
class Algorithm {
public:
  explicit Algorithm(const AlgorithmSpec& spec) : spec_(&spec) {}
  const AlgorithmSpec& spec() const { return *spec_; }
  const std::string& name() const { return spec_->name; }
  bool needs_fusion_center() const { return spec_->needs_fusion_center; }
  /// True if it runs as one node per robot (agent processes); false: only in process, as one object.
  bool distributed() const { return spec_->make_node != nullptr; }
  Sensors sensors() const { return spec_->sensors; }
  bool standalone() const { return spec_->standalone; }
  friend bool operator==(Algorithm a, Algorithm b) { return a.spec_ == b.spec_; }
  friend bool operator!=(Algorithm a, Algorithm b) { return a.spec_ != b.spec_; }

private:
  const AlgorithmSpec* spec_;
};

/// Every registered algorithm, in registration order (algorithms.cpp).
const std::vector<AlgorithmSpec>& algorithm_registry();
/// The registered algorithms that take these sensor frames, in registration order.
std::vector<Algorithm> all_algorithms(Sensors sensors = Sensors::Planar);
/// By name or alias; throws std::invalid_argument naming the valid names.
Algorithm algorithm_from_string(const std::string& name);
inline Algorithm algorithm(const std::string& name) { return algorithm_from_string(name); }
inline const char* to_string(Algorithm a) { return a.name().c_str(); }
inline bool needs_fusion_center(Algorithm a) { return a.needs_fusion_center(); }

/// The agent node of `algorithm`; throws std::invalid_argument for one with no distributed form, or for a
/// visual-inertial algorithm without `vio`.
std::unique_ptr<AgentNode> make_agent_node(Algorithm algorithm, const TeamConfig& team, estimation::RobotInit self,
                                           long step0, double t0, transport::Bus& bus,
                                           transport::MessageValidator& validator,
                                           const data::VioRobot* vio = nullptr,
                                           const data::InertialRobot* inertial = nullptr);

/// The centre of an algorithm that needs one; std::invalid_argument for one that does not.
std::unique_ptr<CenterNode> make_center_node(Algorithm algorithm, CenterSetup setup);

// The node factories of the algorithm files (one per file in common/protocol/src/).
std::unique_ptr<AgentNode> make_dead_reckoning_node(NodeSetup setup);
std::unique_ptr<AgentNode> make_centralized_client_node(NodeSetup setup);
std::unique_ptr<AgentNode> make_imdcl_node(NodeSetup setup);
std::unique_ptr<AgentNode> make_imdcl_row_node(NodeSetup setup);
std::unique_ptr<AgentNode> make_ci_node(NodeSetup setup);
std::unique_ptr<AgentNode> make_msckf_node(NodeSetup setup);
std::unique_ptr<AgentNode> make_cec_vio_node(NodeSetup setup);
std::unique_ptr<AgentNode> make_disc_vio_node(NodeSetup setup);
std::unique_ptr<AgentNode> make_graph_node(NodeSetup setup);
std::unique_ptr<AgentNode> make_graph_neglect_node(NodeSetup setup);
std::unique_ptr<AgentNode> make_ins_node(NodeSetup setup);
std::unique_ptr<CenterNode> make_fusion_center_node(CenterSetup setup);
std::unique_ptr<CenterNode> make_cec_vio_centre_node(CenterSetup setup);

}  // namespace coopnav::protocol
