// Dead reckoning of one robot: only the propagation (16a), (16b) of Algorithm 1, no exteroceptive updates
// (the black curves of Kia et al. Figs. 3 and 7).
#pragma once

#include "coopnav/estimation/common.hpp"

namespace coopnav::estimation {

class DeadReckoning {
public:
  /// The filter starts at step `step0`, time `t0`.
  explicit DeadReckoning(RobotInit init, long step0 = 0, double t0 = 0.0);

  /// (16a) x^- = f(x^+, u_m), (16b) P^- = F P^+ F^T + G Q G^T.
  void propagate(const OdometrySample& odometry);

  int id() const { return id_; }
  long step() const { return clock_.step; }
  double time() const { return clock_.t; }
  const Eigen::VectorXd& x() const { return x_; }
  const Eigen::MatrixXd& P() const { return P_; }

private:
  int id_;
  std::shared_ptr<const MotionModel> motion_;
  Eigen::VectorXd x_;
  Eigen::MatrixXd P_;
  StepClock clock_;
};

}  // namespace coopnav::estimation
