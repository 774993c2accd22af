// CEC-VIO (Zhu, Yang, Ren, Huang, "Cooperative Visual-Inertial Odometry", ICRA 2021, Sec. III) as nodes on a Bus:
// every robot propagates and clones its own state and cross-covariance factors, the centre (the fusion-center
// process, or the team runner's centre) collects every robot's features of each image and updates the joint state,
// in lockstep per image (docs/cec_vio.md, "CEC-VIO as processes"):
//   1. robot i: propagation (12), (14) and cloning (15) of its state and factors, then FeatureFrame (the image's
//      features) and CecVioState (its state, P_ii and factors sigma_ij), both for step k;
//   2. centre, once every live robot's pair of step k is in: the trigger rules (cec_centre.hpp), (16)-(19) and (13)
//      (cec_vio.hpp), then CecVioCorrection of step k to every robot: its new state, P_ii and factors;
//   3. robot i applies its correction and marginalizes; its step k is done.
// A robot that imaged nothing in step k (an image before the filter's start) still takes part: its state is
// correlated with the others' and is updated with them. The messages carry the full state (vio_convert.hpp) and
// doubles travel exactly, so the nodes equal vio_sim::run_cec_team to the last bit.
// A robot that loses the centre goes on as an independent MSCKF from its last state, and logs it.
#pragma once

#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>

#include "coopnav/protocol/center_node.hpp"
#include "coopnav/protocol/msckf_node.hpp"
#include "coopnav/protocol/stamped_publisher.hpp"
#include "coopnav/vio/cec_centre.hpp"
#include "coopnav/vio/cross_factors.hpp"
#include "coopnav/vio/propagator.hpp"

namespace coopnav::protocol {

class CecVioNode final : public VioNode {
public:
  CecVioNode(const TeamConfig& team, int id, const data::VioRobot& start, long step0, transport::Bus& bus,
             transport::MessageValidator& validator);
  int id() const override { return id_; }
  void start_frame(SensorFrame frame) override;
  void leave(long step, double t) override;
  bool step_done() const override { return !waiting_; }
  StepEstimate estimate() const override { return imu_estimate(state(), step_); }
  void peer_lost(int id) override;
  /// Best-effort QoS: still waiting for the correction, it sends this step's FeatureFrame and CecVioState again;
  /// the centre answers a step it has done with the robot's correction again, and stores the others.
  void request_repair() override;
  RepairStats repair_stats() const override { return repair_; }
  std::string status() const override;
  long gate_rejections() const override { return 0; }  // the centre gates

  long step() const override { return step_; }
  const vio::State& state() const override { return fallback_ ? fallback_->state() : state_; }
  const std::optional<vio::FrameResult>& last_frame() const override { return last_; }
  const vio::CrossFactors& factors() const { return factors_; }
  /// Corrections refused (malformed, for other clones than this robot holds), with the reason logged.
  long rejected_corrections() const { return rejected_; }

private:
  void on_correction(const msg::CecVioCorrection& c);
  bool apply(const msg::CecVioCorrection& c);

  int id_;
  TeamConfig team_;
  data::VioRobot start_;
  StampedPublisher out_;
  transport::MessageValidator& validator_;
  vio::State state_;
  vio::CrossFactors factors_;
  vio::Propagator propagator_;
  std::deque<vio::ImuSample> imu_;
  long step_;
  bool waiting_ = false;
  bool imaged_ = false;  ///< this step's image was cloned (marginalize and record after the correction)
  std::optional<vio::FrameResult> last_;
  double ms_propagation_ = 0.0;
  std::map<long, msg::CecVioCorrection> early_;  ///< corrections for steps not started yet
  std::unique_ptr<vio::VioEstimator> fallback_;   ///< the centre is lost: an independent MSCKF from the last state
  long rejected_ = 0;
  msg::FeatureFrame sent_features_;  ///< this step's messages, for a repair
  msg::CecVioState sent_state_;
  RepairStats repair_;
};

/// The centering node of CEC-VIO: robots' states are rebuilt on the layout of their start (input.vio_robots).
class CecVioCentreNode final : public CenterNode {
public:
  CecVioCentreNode(const data::RunInput& input, long step0, transport::Bus& bus, transport::MessageValidator& validator);
  long step() const override { return step_; }
  void peer_lost(int id) override;
  std::string status() const override;
  bool finished() const override { return live_.empty(); }
  long gate_rejections() const override { return rejected_chi2_; }
  /// Robot messages refused after validation (a state that does not fit the robot's layout), reason logged.
  long rejected_states() const { return rejected_states_; }

private:
  struct Pending {
    std::optional<msg::FeatureFrame> features;
    std::optional<msg::CecVioState> state;
  };
  void advance();

  TeamConfig team_;
  std::map<int, vio::State> layout_;  ///< each robot's start: its cameras and calibration options
  vio::VioOptions options_;
  StampedPublisher out_;
  transport::MessageValidator& validator_;
  long step_;
  std::set<int> live_;
  std::map<long, std::map<int, Pending>> pending_;  ///< step -> robot -> its messages
  std::map<long, std::set<int>> leaving_;
  std::map<int, msg::CecVioCorrection> sent_;  ///< each robot's correction of the last step done, for a repair
  vio::CecFeatureCentre features_;
  long rejected_chi2_ = 0;
  long rejected_states_ = 0;
};

}  // namespace coopnav::protocol
