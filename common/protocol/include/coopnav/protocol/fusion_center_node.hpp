// The fusion center of the centralized mode (Kia et al. Algorithm 1), docs/protocol.md.
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

#include "coopnav/estimation/centralized_ekf.hpp"
#include "coopnav/protocol/agent_node.hpp"
#include "coopnav/protocol/center_node.hpp"
#include "coopnav/protocol/stamped_publisher.hpp"

namespace coopnav::protocol {

/// The fusion center of the centralized mode (Algorithm 1). Agents send Odometry and a MeasurementSet
/// every step; when every live robot's are in, the center propagates all robots (16), updates with all
/// measurements in canonical order (17)-(19), and publishes every robot's Estimate (and every
/// `joint_every` steps the JointEstimate, so agents can take over if the center dies).
class FusionCenterNode final : public CenterNode {
public:
  FusionCenterNode(const TeamConfig& team, std::vector<estimation::RobotInit> robots, long step0, double t0,
                   transport::Bus& bus, transport::MessageValidator& validator, long joint_every = 0);
  long step() const override { return step_; }
  const estimation::CentralizedEkf& filter() const { return ekf_; }
  void peer_lost(int id) override;
  std::string status() const override;
  /// True once every robot has left (Heartbeat done).
  bool finished() const override { return live_.empty(); }
  long gate_rejections() const override { return ekf_.gate_rejections(); }
  std::map<int, estimation::ObserverGateStats> gate_stats() const override { return ekf_.gate().by_observer(); }

private:
  void advance();

  TeamConfig team_;
  estimation::CentralizedEkf ekf_;
  StampedPublisher out_;
  transport::MessageValidator& validator_;
  long step_;
  long joint_every_;
  std::set<int> live_;
  std::size_t recoveries_logged_ = 0;  ///< gate recovery events of ekf_ already logged
  std::map<long, std::map<int, models::OdometrySample>> odometry_;             // step -> robot -> u
  std::map<long, std::map<int, std::vector<models::MeasurementSample>>> sets_;  // step -> robot -> z
  std::map<long, std::set<int>> leaving_;                                        // step -> robots leaving
};

}  // namespace coopnav::protocol
