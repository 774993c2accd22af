// The single-robot filter every planar estimator is built on (Kia, Rounds, Martinez, IEEE CSM 2016): what
// robot i holds and does alike in dead reckoning, IMDCL (Algorithm 2), Algorithm 3 (ImdclRowAgent), the naive CL
// and the covariance-intersection baseline, so that each of them adds only what its own equations add.
//
//  * state: id, motion model, x^i, P^i, the step clock (common.hpp) and the chi-square gate (common.hpp);
//    optionally Phi^i, the transition matrix of the decoupling (Phi^i(k) = F^i(k-1) ... F^i(0), (20)/(28)):
//    kept by the IMDCL agents, not by dead reckoning, the naive CL or CI, which need none;
//  * propagate:    (16a) x^- = f(x^+, u), (16b) P^- = F P^+ F^T + G Q G^T, and if Phi is kept Phi <- F Phi
//                  ((21) of Algorithm 2, (29) of Algorithm 3); plus the gate's recovery noise on P when due;
//  * landmark_message: the fields (x^b-, Phi^b, P^b-) every landmark-message carries ((23); (30) adds the Pi row,
//                  the CI baseline sends Phi empty);
//  * correct:      x += Gamma r_bar, P -= Gamma Gamma^T: an EKF update in the square-root form of common.hpp
//                  (K = Gamma W^T, K r = Gamma r_bar, K S K^T = Gamma Gamma^T);
//  * correct_decoupled: (27a)/(27b) = (33a)/(33b): x += Phi Gamma_i r_bar, P -= (Phi Gamma_i)(Phi Gamma_i)^T.
// Every operation is the one the estimators did before they shared this class, in the same order and with the same
// temporaries, so their results are the same to the bit (bench/estimate_digest.cpp).
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include "coopnav/estimation/common.hpp"
#include "coopnav/estimation/messages.hpp"

namespace coopnav::estimation {

class RobotFilter {
public:
  /// Whether the filter keeps Phi^i (Algorithms 2 and 3: Phi^i(0) = I, (20)/(28)) or not.
  enum class Transition { None, Tracked };

  /// x^i(0) = init.x0, P^i(0) = init.P0 at step `step0`, time `t0`. `owner` names the estimator in the errors.
  /// Throws std::invalid_argument without a motion model or with x0/P0 not of its state size.
  RobotFilter(RobotInit init, long step0, double t0, Transition transition, GateOptions gate = {},
              const std::string& owner = "RobotFilter");

  /// (16a), (16b); Phi <- F Phi ((21)/(29)) if Phi is kept. Throws on odometry out of sequence (StepClock).
  void propagate(const OdometrySample& odometry);

  /// The base fields of the landmark-message for the interim master `master`: robot, master, step and
  /// (x^b-, Phi^b, P^b-) of (23)/(30); Phi empty if not kept.
  LandmarkMessage landmark_message(int master) const;

  /// EKF update in square-root form: x += Gamma r_bar, P -= Gamma Gamma^T (common.hpp).
  void correct(const Eigen::MatrixXd& Gamma, const Eigen::VectorXd& r_bar);
  /// (27a)/(33a) x += Phi (Gamma_i r_bar), (27b)/(33b) P -= (Phi Gamma_i)(Phi Gamma_i)^T. Needs Phi.
  void correct_decoupled(const Eigen::MatrixXd& Gamma_i, const Eigen::VectorXd& r_bar);
  /// P += Q_extra: process noise independent of everything else (the gate's recovery noise, common.hpp).
  void add_process_noise(const Eigen::MatrixXd& Q_extra);
  /// The gate on one of this robot's own readings (as observer), with the lockout bookkeeping (common.hpp).
  bool gate_own(const OwnReading& reading);
  /// Replaces the estimate (CI fusion, adopting the master's update). Phi and the clock are unchanged.
  void set_estimate(Eigen::VectorXd x, Eigen::MatrixXd P);

  /// Throws std::invalid_argument unless a measurement / message of `step` is for the current step.
  void require_step(long step) const { clock_.require_step(step, id_); }

  int id() const { return id_; }
  int dim() const { return static_cast<int>(x_.size()); }
  long step() const { return clock_.step; }
  double time() const { return clock_.t; }
  const MotionModel& motion() const { return *motion_; }
  const std::shared_ptr<const MotionModel>& motion_ptr() const { return motion_; }
  const Eigen::VectorXd& x() const { return x_; }
  const Eigen::MatrixXd& P() const { return P_; }
  /// Phi^i; empty if not kept.
  const Eigen::MatrixXd& Phi() const { return Phi_; }
  bool tracks_transition() const { return transition_ == Transition::Tracked; }
  Gate& gate() { return gate_; }
  const Gate& gate() const { return gate_; }

  /// Doubles held (x, P, and Phi if kept) x 8 bytes.
  std::size_t storage_bytes() const { return doubles_bytes(x_) + doubles_bytes(P_) + doubles_bytes(Phi_); }

private:
  int id_;
  std::shared_ptr<const MotionModel> motion_;
  Transition transition_;
  Eigen::VectorXd x_;
  Eigen::MatrixXd P_;
  Eigen::MatrixXd Phi_;  ///< empty unless Transition::Tracked
  StepClock clock_;
  Gate gate_;
};

}  // namespace coopnav::estimation
