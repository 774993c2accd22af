// One run of a whole team in this process, through the in-process Bus and the same protocol nodes the
// agent processes use (agent_node.hpp). Used by `coopnav mc` (thousands of runs) and by the tests that
// compare the processes over DDS with the in-process result.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <vector>

#include "coopnav/protocol/agent_node.hpp"
#include "coopnav/protocol/algorithm.hpp"
#include "coopnav/protocol/fusion_center_node.hpp"
#include "coopnav/sim/simulator.hpp"
#include "coopnav/transport/inprocess_bus.hpp"

namespace coopnav::protocol {

/// Everything one run of a team consumes, whether it comes from the simulator or a dataset reader
/// (data/run_input.hpp).
using data::RunInput;

/// The input of Monte Carlo run `run` of a simulated scenario.
RunInput simulated_run(const sim::Simulator& sim, std::uint64_t run);

struct RobotTrack {
  int id = 0;
  std::vector<StepEstimate> estimates;  ///< steps 0.. while the robot is in the team
};

/// Faults for runs in this process (tests of the loss repair and of the membership agreement).
struct InProcessFaults {
  /// Drops a delivery (sender robot, receiver robot, topic) when true; see InProcessNetwork::set_drop_filter.
  transport::InProcessNetwork::DropFilter drop;
  /// step -> (observer, peer): at that step, right after every agent started it, the observer's liveliness
  /// monitor reports the peer lost although it is not (a false liveliness loss).
  std::multimap<long, std::pair<int, int>> false_losses;
  /// While some agent has not finished a step, rounds of request_repair() on every unfinished agent.
  int max_repair_rounds = 0;
  /// Called at every step after the deliveries and the repair rounds, before the step must be complete: a
  /// test may hold or release deliveries (a partition and its heal) and report liveliness losses to the
  /// nodes (by robot id); the network then runs until idle again.
  std::function<void(long step, transport::InProcessNetwork& network, const std::map<int, AgentNode*>& nodes)>
      after_delivery;
  /// A robot dies (SIGKILL) in the middle of step `step`: the first `whole` samples it publishes in that step
  /// reach every peer, the next one only the robots in `partial` (killed in the middle of a publish), none
  /// after; it is not driven again. After the step's deliveries every survivor's liveliness monitor reports it
  /// lost, in `loss_order` (robots not listed after, ascending), the network running until idle after each.
  struct Death {
    long step = -1;
    int robot = 0;
    std::size_t whole = 0;
    std::set<int> partial;
    std::vector<int> loss_order;
  };
  std::optional<Death> death;
  /// Every sample the dying robot published in its last step, with the robots it reached (tests build their
  /// reference from what got out).
  std::function<void(const transport::TopicInfo& topic, const void* sample, const std::set<int>& reached)>
      on_dying_sample;
};

struct TeamRunResult {
  Algorithm algorithm = protocol::algorithm("imdcl");
  std::map<int, RobotTrack> robots;
  std::map<int, transport::TrafficCounter> sent;      ///< per agent: messages and CDR bytes published
  std::map<int, transport::TrafficCounter> received;  ///< per agent
  transport::TrafficCounter center_sent;              ///< fusion center (centralized mode)
  long gate_rejections = 0;
  /// Per robot as observer: what the chi-square gate saw of its readings and the recovery events (gate_report.hpp).
  std::map<int, estimation::ObserverGateStats> gate_by_robot;
  std::size_t rejected_messages = 0;  ///< by the validation layer (0 in a clean run)
  std::size_t dropped = 0;            ///< deliveries the fault filter dropped
  long repair_rounds = 0;             ///< rounds of request_repair() the run needed
  long repairs_requested = 0, repairs_answered = 0;
  std::size_t sequence_gaps = 0;      ///< samples missed, by the receivers' sequence numbers
  /// Per agent: its membership events (lost, cut_off, admitted, ...), as AgentNode::membership().
  std::map<int, std::vector<AgentNode::MembershipEvent>> membership;
};

/// The team as the protocol sees it: every robot's id and state size, gate and CI options from the
/// scenario's algorithm_options (`gate: {enabled, probability}`, `ci_weight: optimize|<number>`,
/// `ci_criterion: trace|determinant`, `ci_relative_update: per_robot|joint_bound`, see ci_agent.hpp).
TeamConfig team_config(const sim::Simulator& sim);
/// Reads those options into `team` (throws std::invalid_argument naming the bad option).
void apply_algorithm_options(const nlohmann::json& options, TeamConfig& team);

/// Initial estimates of every robot in Monte Carlo run `run`.
std::vector<estimation::RobotInit> initial_robots(const sim::Simulator& sim, std::uint64_t run);

/// The validator's view of the team (robot ids, state sizes, landmark ids).
transport::TeamDescription team_description(const sim::Simulator& sim);

/// Called after every step of every robot with the robot's node, its estimate for the step just recorded (an
/// evaluation reads more of the node, e.g. MsckfNode::state()).
using StepObserver = std::function<void(int robot, const AgentNode& node)>;

/// Runs `algorithm` over the whole input (planar steps or visual-inertial frames: the algorithm's kind). An
/// algorithm with no distributed form (naive CL) runs as one object (its run_joint); every other runs as nodes
/// on an in-process Bus, each robot given its own sensor frame of every step (RunInput::frame).
/// Throws std::runtime_error naming what a node waits for if a step cannot complete (a protocol bug), and
/// std::invalid_argument when the algorithm takes the other kind of frame.
TeamRunResult run_team_in_process(const RunInput& input, Algorithm algorithm, const InProcessFaults& faults = {},
                                  const StepObserver& observe = {});
/// The naive CL (estimation::NaiveCl) over the whole input, as one object: the run_joint of "naive".
TeamRunResult run_naive_in_process(const RunInput& input);
/// Shorthand: run_team_in_process(simulated_run(sim, run)) with `team` as the team configuration.
TeamRunResult run_team_in_process(const sim::Simulator& sim, Algorithm algorithm, std::uint64_t run,
                                  const TeamConfig& team);

}  // namespace coopnav::protocol
