// The node of "msckf": one robot's own MSCKF (vio::VioEstimator) on its visual-inertial frames, no messages (the
// "OpenVINS" baseline of Zhu et al.). It runs under the same runner, Bus and process as every planar node; the
// cooperative VIO nodes (CEC-VIO, DISC-VIO) build on it. Public so that an evaluation can read the full filter
// state and the last frame's statistics after each step (vio_sim::FrameEvaluator).
#pragma once

#include <deque>
#include <optional>

#include "coopnav/protocol/agent_node.hpp"
#include "coopnav/vio/vio_estimator.hpp"

namespace coopnav::protocol {

/// What the visual-inertial nodes report as a step's estimate (state.csv): x = [Log(R_G_I) (3), p_G_I (3),
/// v_G_I (3), b_g (3), b_a (3)] in the order of the IMU error state, P = the 15x15 IMU block of the filter
/// covariance (dtheta: JPL error in the IMU frame, vio/quat.hpp).
StepEstimate imu_estimate(const vio::State& state, long step);

/// What every visual-inertial node shows an evaluation after a step (vio_sim::FrameEvaluator): its full filter
/// state and the result of this step's image.
/// The visual-inertial frame of a step; std::invalid_argument naming the robot and algorithm for the other kind.
VisualInertialFrame& visual_inertial_frame(SensorFrame& frame, int robot, const char* algorithm);

class VioNode : public AgentNode {
public:
  virtual long step() const = 0;
  virtual const vio::State& state() const = 0;
  /// The result of this step's image; empty when it was skipped.
  virtual const std::optional<vio::FrameResult>& last_frame() const = 0;
};

class MsckfNode final : public VioNode {
public:
  /// The IMU samples a frame carries may reach past what the filter integrates before that image (up to
  /// t_cam + t_offset + kImuLead); the node keeps the rest for the next image.
  static constexpr double kImuLead = 0.02;

  MsckfNode(int id, const data::VioRobot& start, long step0);
  int id() const override { return id_; }
  /// Buffers the frame's IMU samples, integrates those up to the image's IMU time (camera time + the estimated
  /// time offset, eq. (7)) + kImuLead, and processes the image (clone, MSCKF update (17)-(19), marginalization).
  /// An image at or before the initial state's time is skipped (no estimate change; last_frame() empty).
  void start_frame(SensorFrame frame) override;
  void leave(long, double) override {}
  bool step_done() const override { return true; }
  StepEstimate estimate() const override { return imu_estimate(estimator_.state(), step_); }
  void peer_lost(int) override {}
  std::string status() const override;
  long gate_rejections() const override { return rejected_chi2_; }

  long step() const override { return step_; }
  const vio::State& state() const override { return estimator_.state(); }
  const std::optional<vio::FrameResult>& last_frame() const override { return last_; }

private:
  int id_;
  vio::VioEstimator estimator_;
  double initial_time_;
  long step_;
  std::deque<vio::ImuSample> imu_;
  std::optional<vio::FrameResult> last_;
  long rejected_chi2_ = 0;
};

}  // namespace coopnav::protocol
