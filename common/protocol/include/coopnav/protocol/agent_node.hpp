// What every agent node is: a plain object driven by explicit events. It is given its own sensor data for a
// step (start_frame: a planar step or a visual-inertial frame, data/sensor_frame.hpp) and the samples the Bus delivers (through the validation layer); it publishes what its
// algorithm says, and tells when the step is done. The same nodes run on the in-process Bus (unit tests, Monte
// Carlo) and on Fast DDS (agent processes), so the two can be compared number for number. The protocol of each
// algorithm, message by message, with sequence diagrams: docs/protocol.md. The algorithms: algorithm.hpp.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "coopnav/data/run_input.hpp"
#include "coopnav/estimation/common.hpp"
#include "coopnav/transport/bus.hpp"
#include "coopnav/transport/validation.hpp"

namespace coopnav::protocol {

using data::TeamConfig;  // what every node of a team knows (data/run_input.hpp)
using data::PlanarStep;
using data::SensorFrame;
using data::VisualInertialFrame;

/// The estimate of one robot at the end of a step.
struct StepEstimate {
  long step = 0;
  double t = 0.0;
  Eigen::VectorXd x;
  Eigen::MatrixXd P;
};

class AgentNode {
public:
  virtual ~AgentNode() = default;
  virtual int id() const = 0;
  /// Begins the next step with this robot's own sensor data for it. A node takes the kind its algorithm runs on
  /// and throws std::invalid_argument for the other.
  virtual void start_frame(SensorFrame frame) = 0;
  /// Planar shorthand: step k = odometry.step, own odometry u(k-1) and own measurements taken at k (any order).
  void start_step(const models::OdometrySample& odometry, std::vector<models::MeasurementSample> measurements) {
    start_frame(PlanarStep{odometry, std::move(measurements)});
  }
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
  /// Per observer, what the gate held by this node saw of its readings (estimation::Gate::by_observer; the
  /// interim-master and CI agents: this robot's own; empty where another node gates).
  virtual std::map<int, estimation::ObserverGateStats> gate_stats() const { return {}; }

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
  /// Off (empty) by default; only the interim-master nodes (IMDCL, IMDCL-row, CI) call it.
  struct SlotTrace {
    std::function<void(long step, long order)> published, applied;
  };
  void set_slot_trace(SlotTrace trace) { trace_ = std::move(trace); }

protected:
  /// The planar step in `frame`, or std::invalid_argument naming this node's robot and what it got.
  PlanarStep& planar(SensorFrame& frame) const {
    if (auto* p = std::get_if<PlanarStep>(&frame)) return *p;
    throw std::invalid_argument("robot " + std::to_string(id()) + " runs a planar algorithm; its sensors gave a " +
                                data::frame_kind(frame));
  }
  SlotTrace trace_;
};

}  // namespace coopnav::protocol
