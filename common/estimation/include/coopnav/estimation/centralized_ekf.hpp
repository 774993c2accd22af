// Centralized EKF cooperative localization, Kia et al. Algorithm 1, in its agent-wise form:
//   propagation (16a) x^i-, (16b) P^i-, (16c) P_ij^- = F^i P_ij^+ F^jT;
//   update of one measurement z_ab: (17) S_ab, (19) K_i, (18a) x^i+, (18b) P^i+, (18c) P_ij^+.
// Several measurements of a step are processed one after the other (sequential updating), in the
// canonical order of models::canonical_less. The joint state is the stack of the robots' blocks in
// ascending id order; each robot's block is named once (RobotBlock) and reached through accessors.
#pragma once

#include <map>
#include <vector>

#include "coopnav/estimation/common.hpp"

namespace coopnav::estimation {

class CentralizedEkf {
public:
  /// All robots start at step `step0`, time `t0`, with P_ij^+(0) = 0 (Algorithm 1 initialization).
  explicit CentralizedEkf(std::vector<RobotInit> robots, long step0 = 0, double t0 = 0.0, GateOptions gate = {});

  /// (16a)-(16c) for the robot of `odometry`. Every robot must be propagated once per step before the
  /// measurements of that step are processed.
  void propagate(const OdometrySample& odometry);
  /// Convenience: propagate every sample.
  void propagate(const std::vector<OdometrySample>& odometry);

  /// (17)-(19) for one measurement; returns false if the chi-square gate rejected it.
  bool update(const MeasurementSample& measurement, const MeasurementModel& model);
  /// Sequential updating of all measurements of one step in canonical order; models are made with
  /// models::make_measurement_model. Returns the number of accepted measurements.
  int update(std::vector<MeasurementSample> measurements);

  /// A robot leaves the team for good: its blocks are marginalized out (rows/columns removed).
  void remove_robot(int id);
  /// A robot (re)joins at `step`, time `t`, with its own estimate and zero cross-covariance to everyone
  /// (what the decentralized filters promise after a rejoin: see RELIABILITY.md).
  void add_robot(const RobotInit& robot, long step, double t);

  bool has_robot(int id) const;
  std::vector<int> robots() const;  ///< ids, ascending (the block order of the joint state)
  long step(int id) const;
  Eigen::VectorXd x(int id) const;
  Eigen::MatrixXd P(int id) const;
  /// P_ij (n^i x n^j); P_ji = P_ij^T.
  Eigen::MatrixXd cross_covariance(int i, int j) const;
  const Eigen::VectorXd& joint_x() const { return x_; }
  const Eigen::MatrixXd& joint_P() const { return P_; }
  long gate_rejections() const { return gate_.rejections(); }
  /// Per-observer counts, lockout stretches and recovery events (common.hpp).
  const Gate& gate() const { return gate_; }
  /// Gate rejections by the measuring robot (the observer), for per-robot summaries.
  const std::map<int, long>& gate_rejections_by_observer() const { return rejected_by_observer_; }

private:
  struct RobotBlock {
    int id;
    int offset;  ///< first row of the robot in the joint state
    int dim;     ///< n^i
    std::shared_ptr<const MotionModel> motion;
    StepClock clock;
  };
  const RobotBlock& block(int id) const;
  RobotBlock& block(int id);
  void recompute_offsets();

  std::vector<RobotBlock> blocks_;  ///< ascending id
  Eigen::VectorXd x_;
  Eigen::MatrixXd P_;
  Gate gate_;
  std::map<int, long> rejected_by_observer_;
};

}  // namespace coopnav::estimation
