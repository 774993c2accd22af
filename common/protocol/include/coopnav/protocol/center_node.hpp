// What a centre node is (the fusion-center process, or the team runner's centre): the centralized planar filter
// (fusion_center_node.hpp, Kia et al. Algorithm 1) or CEC-VIO's centering node (cec_vio_node.hpp, Zhu et al.
// Sec. III). Its algorithm's registry entry says how it is made (algorithm.hpp, make_center).
#pragma once

#include <map>
#include <string>

#include "coopnav/estimation/common.hpp"

#include "coopnav/data/run_input.hpp"
#include "coopnav/transport/bus.hpp"
#include "coopnav/transport/validation.hpp"

namespace coopnav::protocol {

class CenterNode {
public:
  virtual ~CenterNode() = default;
  /// The last step the centre completed.
  virtual long step() const = 0;
  virtual void peer_lost(int id) = 0;
  virtual std::string status() const = 0;
  /// True once every robot has left (Heartbeat done).
  virtual bool finished() const = 0;
  virtual long gate_rejections() const = 0;
  /// Per observer (the centralized filter gates every robot's readings): estimation::Gate::by_observer.
  virtual std::map<int, estimation::ObserverGateStats> gate_stats() const { return {}; }
};

/// What a centre factory is given; `input`, `bus` and `validator` outlive the node.
struct CenterSetup {
  const data::RunInput& input;
  long step0;
  double t0;
  transport::Bus& bus;
  transport::MessageValidator& validator;
  long joint_every = 0;  ///< centralized: publish the JointEstimate every this many steps (0: never)
};

}  // namespace coopnav::protocol
