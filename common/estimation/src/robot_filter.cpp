#include "coopnav/estimation/robot_filter.hpp"

#include <stdexcept>
#include <utility>

namespace coopnav::estimation {

RobotFilter::RobotFilter(RobotInit init, long step0, double t0, Transition transition, GateOptions gate,
                         const std::string& owner)
    : id_(init.id),
      motion_(std::move(init.motion)),
      transition_(transition),
      x_(std::move(init.x0)),
      P_(std::move(init.P0)),
      gate_(gate) {
  if (!motion_) throw std::invalid_argument(owner + ": no motion model");
  const int n = motion_->state_dim();
  if (x_.size() != n || P_.rows() != n || P_.cols() != n) {
    throw std::invalid_argument(owner + ": x0/P0 do not match the motion model's state size");
  }
  if (transition_ == Transition::Tracked) Phi_ = Eigen::MatrixXd::Identity(n, n);  // (20)/(28) Phi^i(0) = I
  clock_.step = step0;
  clock_.t = t0;
}

void RobotFilter::propagate(const OdometrySample& odometry) {
  const double dt = clock_.advance(odometry, id_);
  PropagationResult p = propagate_robot(*motion_, x_, P_, odometry, dt);  // (16a), (16b)
  x_ = std::move(p.x);
  P_ = std::move(p.P);
  if (transition_ == Transition::Tracked) Phi_ = p.F * Phi_;  // (21)/(29) Phi^i(k+1) = F^i(k) Phi^i(k)
  // Gate recovery (common.hpp): independent extra noise on P^i only; Phi and Pi stay, exactly as (16b)'s Q.
  Eigen::MatrixXd Q_extra;
  if (gate_.take_recovery_noise(id_, dim(), &Q_extra)) add_process_noise(Q_extra);
}

void RobotFilter::add_process_noise(const Eigen::MatrixXd& Q_extra) { P_ += Q_extra; }

bool RobotFilter::gate_own(const OwnReading& reading) {
  return gate_.accept(reading, id_, clock_.step, clock_.t);
}

LandmarkMessage RobotFilter::landmark_message(int master) const {
  LandmarkMessage m;  // (23)/(30) (x^b-, Phi^b, P^b-); Phi empty if not kept
  m.robot = id_;
  m.master = master;
  m.step = clock_.step;
  m.x = x_;
  m.Phi = Phi_;
  m.P = P_;
  return m;
}

void RobotFilter::correct(const Eigen::MatrixXd& Gamma, const Eigen::VectorXd& r_bar) {
  x_.noalias() += Gamma * r_bar;               // K r = Gamma r_bar
  P_.noalias() -= Gamma * Gamma.transpose();  // K S K^T = Gamma Gamma^T
}

void RobotFilter::correct_decoupled(const Eigen::MatrixXd& Gamma_i, const Eigen::VectorXd& r_bar) {
  if (transition_ != Transition::Tracked) throw std::logic_error("RobotFilter::correct_decoupled: Phi is not kept");
  x_.noalias() += Phi_ * (Gamma_i * r_bar);  // (27a)/(33a)
  const Eigen::MatrixXd PhiGi = Phi_ * Gamma_i;
  P_.noalias() -= PhiGi * PhiGi.transpose();  // (27b)/(33b)
}

void RobotFilter::set_estimate(Eigen::VectorXd x, Eigen::MatrixXd P) {
  x_ = std::move(x);
  P_ = std::move(P);
}

}  // namespace coopnav::estimation
