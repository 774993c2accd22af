#include "coopnav/estimation/dead_reckoning.hpp"

#include <stdexcept>

namespace coopnav::estimation {

DeadReckoning::DeadReckoning(RobotInit init, long step0, double t0)
    : id_(init.id), motion_(std::move(init.motion)), x_(std::move(init.x0)), P_(std::move(init.P0)) {
  if (!motion_) throw std::invalid_argument("DeadReckoning: no motion model");
  if (x_.size() != motion_->state_dim() || P_.rows() != x_.size() || P_.cols() != x_.size()) {
    throw std::invalid_argument("DeadReckoning: x0/P0 do not match the motion model's state size");
  }
  clock_.step = step0;
  clock_.t = t0;
}

void DeadReckoning::propagate(const OdometrySample& odometry) {
  const double dt = clock_.advance(odometry, id_);
  PropagationResult p = propagate_robot(*motion_, x_, P_, odometry, dt);  // (16a), (16b)
  x_ = std::move(p.x);
  P_ = std::move(p.P);
}

}  // namespace coopnav::estimation
