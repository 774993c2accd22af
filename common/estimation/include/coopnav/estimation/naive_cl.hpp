// Naive cooperative localization that ignores past correlations (the blue curves of Kia et al. Fig. 3):
// each robot keeps only x^i, P^i. A relative measurement z_ab updates a and b jointly as if P_ab = 0:
//   S = R + H~_a P^a H~_a^T + H~_b P^b H~_b^T        ((17) with the cross terms dropped)
//   K_a = -P^a H~_a^T S^-1, K_b = P^b H~_b^T S^-1     ((19) with P_ab = P_ba = 0)
//   x^i+ = x^i- + K_i r,  P^i+ = P^i- - K_i S K_i^T   ((18a), (18b)); the cross term (18c) is discarded.
// Absolute measurements: the ordinary EKF update of a alone. Over-confident by design.
// One single-robot filter (robot_filter.hpp, no Phi) per robot; the gate is the team's, one for all.
#pragma once

#include <vector>

#include "coopnav/estimation/common.hpp"
#include "coopnav/estimation/robot_filter.hpp"

namespace coopnav::estimation {

class NaiveCl {
public:
  explicit NaiveCl(std::vector<RobotInit> robots, long step0 = 0, double t0 = 0.0, GateOptions gate = {});

  /// (16a), (16b) of the robot of `odometry` (no cross terms kept).
  void propagate(const OdometrySample& odometry);
  void propagate(const std::vector<OdometrySample>& odometry);
  /// See the file comment. False if gated.
  bool update(const MeasurementSample& measurement, const MeasurementModel& model);
  /// Sequential updates in canonical order (models made with models::make_measurement_model).
  int update(std::vector<MeasurementSample> measurements);
  void remove_robot(int id);

  bool has_robot(int id) const;
  std::vector<int> robots() const;
  const Eigen::VectorXd& x(int id) const;
  const Eigen::MatrixXd& P(int id) const;
  long gate_rejections() const { return gate_.rejections(); }
  const Gate& gate() const { return gate_; }

private:
  RobotFilter& robot(int id);
  const RobotFilter& robot(int id) const;

  std::vector<RobotFilter> robots_;  ///< ascending id; their own gates are unused
  Gate gate_;
};

}  // namespace coopnav::estimation
