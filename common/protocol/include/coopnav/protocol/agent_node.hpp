// The message protocol of every cooperative-localization algorithm, as plain objects driven by explicit
// events: a node is given its own sensor data for a step (start_step) and the samples the Bus delivers
// (through the validation layer); it publishes what the algorithm says, and tells when the step is done.
// The same nodes run on the in-process Bus (unit tests, Monte Carlo) and on Fast DDS (agent processes),
// so the two can be compared number for number.
//
// Interim-master protocol (Kia et al., Algorithms 2 and 3, Fig. 6) for IMDCL, IMDCL-alt and CI, one step k:
//   1. every agent propagates with its own odometry (21)/(29) - no message needed;
//   2. every agent publishes a Heartbeat(step k, updates = number of its own measurements at k);
//   3. once every live member's Heartbeat for k is in, every agent knows the global order of the step's
//      updates: masters by ascending id, each master's measurements in canonical order. Slot o of the
//      order belongs to one master a and one measurement;
//   4. slot o: if it needs the landmark robot b, master a sends a LandmarkRequest(order o); b answers with
//      its landmark-message (23)/(30) once it has applied slots 0..o-1. a computes (24)/(31) and
//      broadcasts the update-message (25)/(32) (CI: the CiMessage for b); every agent applies slot o
//      (27)/(33) (CI: b only) and moves to o+1. A gated-out measurement is broadcast as an empty update,
//      so every agent still counts the slot;
//   5. the step is done when every slot is applied.
// Messages per step and agent: 1 Heartbeat (52 bytes of CDR); per relative measurement: 1 request
// (40 B), 1 landmark-message, 1 update-message; per absolute measurement: 1 update-message.
// A member that leaves for good publishes Heartbeat(done) for the first step it does not take part in;
// every agent then drops it at that step (estimator remove_robot), as the centralized filter does.
// Membership agreement: a lost liveliness is only a suspicion. The leader (lowest live id whose every lower
// id is suspected; normally robot 1) drops robots for everyone: it lists them in `removed` of its Heartbeat
// of the current step (sent again mid-step), a call. A false liveliness loss seen by one agent alone changes
// nothing; one seen by the leader drops that robot for everyone (it then rejoins). A robot that dies in the
// middle of a step may have reached some agents and not others (its Heartbeat, an update slot), so every
// member answers the call with a DropReport of what it holds of the dropped robots, and from then on takes
// nothing more of theirs first-hand; the leader's decision is the union of the reports. Every member then
// counts exactly that: the dropped robot's Heartbeat (its slots in the step's order) and the listed slots,
// fetched from any holder if missing; its other slots are skipped by all (idl/Runtime.idl, DropReport).
// Best-effort loss: a node without progress asks again (request_repair); the sender answers from its cache.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "coopnav/estimation/centralized_ekf.hpp"
#include "coopnav/estimation/ci_agent.hpp"
#include "coopnav/estimation/common.hpp"
#include "coopnav/estimation/imdcl_agent.hpp"
#include "coopnav/transport/bus.hpp"
#include "coopnav/transport/validation.hpp"

namespace coopnav::protocol {

enum class Algorithm { DeadReckoning, Centralized, Imdcl, ImdclAlt, Naive, Ci };

const char* to_string(Algorithm a);
/// "dead_reckoning", "centralized", "imdcl", "imdcl_alt", "naive", "ci"; throws std::invalid_argument naming
/// the valid names.
Algorithm algorithm_from_string(const std::string& name);
std::vector<Algorithm> all_algorithms();
bool needs_fusion_center(Algorithm a);

/// What every node of a team knows.
struct TeamConfig {
  std::vector<estimation::TeamMember> members;  ///< ascending id
  estimation::GateOptions gate;
  estimation::CiOptions ci;
  std::uint32_t fusion_center_id = 0;
  /// This process's incarnation, stamped into every sequence number it sends (StampedPublisher); 0 in-process.
  std::uint32_t incarnation = 0;
};

/// The estimate of one robot at the end of a step.
struct StepEstimate {
  long step = 0;
  double t = 0.0;
  Eigen::VectorXd x;
  Eigen::MatrixXd P;
};

/// Stamps sender, per-topic sequence number, step and time on every message it publishes. The sequence
/// number is (incarnation << 32) | counter, the counter starting at 1 per topic: a restarted process (a
/// higher incarnation, e.g. its start time in Unix seconds) is told apart from a replay of its previous
/// life by every receiver's validator (transport/validation.hpp).
class StampedPublisher {
public:
  StampedPublisher(transport::Bus& bus, std::uint32_t sender, std::uint32_t incarnation = 0)
      : bus_(bus), sender_(sender), incarnation_(incarnation) {}
  template <class T>
  void publish(T message, long long step, double stamp) {
    message.sender(sender_);
    message.seq((static_cast<std::uint64_t>(incarnation_) << 32) | ++seq_[std::string(transport::topic_info<T>().name)]);
    message.step(step);
    message.stamp(stamp);
    bus_.publish(message);
  }
  std::uint32_t sender() const { return sender_; }
  template <class T>
  void prepare() {
    bus_.prepare<T>();
  }

private:
  transport::Bus& bus_;
  std::uint32_t sender_;
  std::uint32_t incarnation_;
  std::map<std::string, std::uint64_t> seq_;
};

class AgentNode {
public:
  virtual ~AgentNode() = default;
  virtual int id() const = 0;
  /// Begins step k = odometry.step: own odometry u(k-1) and own measurements taken at k (any order).
  virtual void start_step(const models::OdometrySample& odometry,
                          std::vector<models::MeasurementSample> measurements) = 0;
  /// Leaves the team for good: announces it for step `step` and stops.
  virtual void leave(long step, double t) = 0;
  /// True when the current step is complete and estimate() is final for it.
  virtual bool step_done() const = 0;
  virtual StepEstimate estimate() const = 0;
  /// Liveliness lost for a peer. In the interim-master nodes this is a suspicion only: the team's leader
  /// in this node's view (the lowest live id not suspected) drops it for everyone through its Heartbeat
  /// (`removed`), so that all agents agree on the members of every step; other nodes wait for that.
  virtual void peer_lost(int id) = 0;
  /// Best-effort QoS: nothing has arrived for a while; ask again for what this node waits for (a peer's
  /// Heartbeat, an update slot, the landmark-message of its own slot). Peers answer from their caches.
  virtual void request_repair() {}
  struct RepairStats {
    long requested = 0;  ///< repair requests this node sent (RepairRequest, or a repeated LandmarkRequest)
    long answered = 0;   ///< messages it sent again for others
  };
  virtual RepairStats repair_stats() const { return {}; }
  /// What the node is waiting for (for diagnostics on a timeout).
  virtual std::string status() const = 0;
  /// Measurements rejected by the chi-square gate (as master).
  virtual long gate_rejections() const = 0;

  // --- Rejoin (partition and heal, restart; RELIABILITY.md) ---------------------------------
  /// A change of the team as this node saw it: "lost", "cut_off" (this node lost the majority and waits
  /// to be admitted), "admitted" (a robot, or this node, is a member again from `step`), "gave_up".
  struct MembershipEvent {
    long step;
    int robot;
    std::string event;
  };
  /// True while this node waits to be (re)admitted to the team.
  virtual bool joining() const { return false; }
  /// Starts as a joiner (a restarted agent): dead reckoning from its estimate, asking to be admitted.
  virtual void rejoin() {}
  /// No admission came: go on alone (dead reckoning) for the rest of the run.
  virtual void give_up_joining() {}
  /// Called about every 0.5 s by the process: a joiner repeats its request.
  virtual void idle() {}
  /// Robots readmitted since the last call (the process tells its liveliness monitor).
  virtual std::vector<int> take_readmitted() { return {}; }
  virtual std::vector<MembershipEvent> membership() const { return {}; }

  /// Opt-in trace of the ordered updates, for the update-latency benchmark (process::SlotLatencyLog):
  /// `published(step, order)` just before this node, as interim master, publishes the update-message of
  /// slot (step, order); `applied(step, order)` just after it applied (or counted, if empty) that slot.
  /// Off (empty) by default; only the interim-master nodes (IMDCL, IMDCL-alt, CI) call it.
  struct SlotTrace {
    std::function<void(long step, long order)> published, applied;
  };
  void set_slot_trace(SlotTrace trace) { trace_ = std::move(trace); }

protected:
  SlotTrace trace_;
};

/// A node for `algorithm` (every Algorithm except Naive, which has no distributed form here).
/// Subscribes on `bus` through `validator`; both must outlive the node.
std::unique_ptr<AgentNode> make_agent_node(Algorithm algorithm, const TeamConfig& team,
                                           estimation::RobotInit self, long step0, double t0,
                                           transport::Bus& bus, transport::MessageValidator& validator);

/// The fusion center of the centralized mode (Algorithm 1). Agents send Odometry and a MeasurementSet
/// every step; when every live robot's are in, the center propagates all robots (16), updates with all
/// measurements in canonical order (17)-(19), and publishes every robot's Estimate (and every
/// `joint_every` steps the JointEstimate, so agents can take over if the center dies).
class FusionCenterNode {
public:
  FusionCenterNode(const TeamConfig& team, std::vector<estimation::RobotInit> robots, long step0, double t0,
                   transport::Bus& bus, transport::MessageValidator& validator, long joint_every = 0);
  long step() const { return step_; }
  const estimation::CentralizedEkf& filter() const { return ekf_; }
  void peer_lost(int id);
  std::string status() const;
  /// True once every robot has left (Heartbeat done).
  bool finished() const { return live_.empty(); }

private:
  void advance();

  TeamConfig team_;
  estimation::CentralizedEkf ekf_;
  StampedPublisher out_;
  transport::MessageValidator& validator_;
  long step_;
  long joint_every_;
  std::set<int> live_;
  std::map<long, std::map<int, models::OdometrySample>> odometry_;             // step -> robot -> u
  std::map<long, std::map<int, std::vector<models::MeasurementSample>>> sets_;  // step -> robot -> z
  std::map<long, std::set<int>> leaving_;                                        // step -> robots leaving
};

}  // namespace coopnav::protocol
