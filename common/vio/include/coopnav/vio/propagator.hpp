// IMU propagation, eqs. (5), (6), (10)-(12) of the C-VIO paper.
// Measurement model (5)-(6):  w_m = w + b_g + n_g,  a_m = a + R_I_G g + b_a + n_a,  g = [0 0 9.81] (G_g),
// biases are random walks  b_g' = n_wg, b_a' = n_wa.
// Mean (11), per IMU interval [t_k, t_k+1] of length dt, with the average w_hat = mean(w_m) - b_g and
// a_hat = mean(a_m) - b_a held constant over the interval (closed-form integration, no RK4 needed):
//   R_I_G'  = Exp(-w_hat dt) R_I_G
//   v'      = v + R_I_G^T Gamma1 a_hat - g dt,              Gamma1 = int_0^dt Exp(w_hat s) ds
//   p'      = p + v dt + R_I_G^T Gamma2 a_hat - g dt^2/2,   Gamma2 = int_0^dt int_0^s Exp(w_hat u) du ds
// Discrete state transition Phi of the error state (12) (orientation error as in quat.hpp). With FEJ the
// blocks are evaluated at the first estimates (old state: its FEJ value; new state: the propagated value),
// written in the observability-preserving form (Huang, Mourikis, Roumeliotis, "Observability-based rules for
// designing consistent EKF SLAM estimators", IJRR 2010; Li & Mourikis, IJRR 2013):
//   Phi_tt = R' R^T,   Phi_vt = -[v' - v + g dt]x R^T,   Phi_pt = -[p' - p - v dt + g dt^2/2]x R^T,
//   Phi_pv = dt I,     Phi_tbg = -J_l(-w_hat dt) dt,     Phi_vba = -R^T Gamma1,  Phi_pba = -R^T Gamma2,
//   Phi_vbg = R^T [a_hat]x dt^2/2,  Phi_pbg = R^T [a_hat]x dt^3/6   (first order in w_hat dt).
// Discrete noise Q_d = dt/2 (Phi G Qc G^T Phi^T + G Qc G^T) (trapezoid), G: dtheta <- -n_g, dv <- -R^T n_a,
// dbg <- n_wg, dba <- n_wa; Qc = diag(sigma_g^2, sigma_a^2, sigma_wg^2, sigma_wa^2) (continuous densities).
// The covariance (12) is applied once per image: P_II <- Phi P_II Phi^T + Q, P_IX <- Phi P_IX.
#pragma once

#include <Eigen/Dense>
#include <deque>
#include <vector>

#include "coopnav/vio/state.hpp"

namespace coopnav::vio {

using Matrix15d = Eigen::Matrix<double, 15, 15>;

/// Continuous-time IMU noise densities (Table I of the paper as defaults).
struct ImuNoise {
  double sigma_g = 1.6968e-04;   ///< gyro white noise, rad/s/sqrt(Hz)
  double sigma_wg = 1.9393e-05;  ///< gyro random walk, rad/s^2/sqrt(Hz)
  double sigma_a = 2.0000e-3;    ///< accel white noise, m/s^2/sqrt(Hz)
  double sigma_wa = 3.0000e-3;   ///< accel random walk, m/s^3/sqrt(Hz)
  double gravity = 9.81;         ///< |G_g|, G_g = [0 0 gravity]
};

struct ImuSample {
  double t = 0.0;  ///< IMU clock
  Eigen::Vector3d w_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_m = Eigen::Vector3d::Zero();
};

/// One closed-form mean step (11) with held w_m, a_m over dt; optional Phi and Q_d of that step.
/// `lin_old` is the linearization point of the old state (the FEJ value or the estimate itself).
ImuState propagate_imu_step(const ImuState& x, const ImuState& lin_old, const Eigen::Vector3d& w_m,
                            const Eigen::Vector3d& a_m, double dt, const ImuNoise& noise, Matrix15d* Phi = nullptr,
                            Matrix15d* Q = nullptr);

/// Buffers IMU samples and propagates a State to a target IMU time (10)-(12).
class Propagator {
public:
  Propagator(const ImuNoise& noise, bool use_fej) : noise_(noise), use_fej_(use_fej) {}
  void feed(const ImuSample& s);
  /// Propagates state.imu (mean, FEJ and covariance) from state.time to t_target (>= state.time).
  /// Returns the bias-corrected angular velocity at t_target (for the clone's time-offset Jacobian).
  /// `Phi_out`: the IMU block's transition of this propagation (12) (CEC-VIO propagates its factors with it, (14)).
  Eigen::Vector3d propagate(State& state, double t_target, Matrix15d* Phi_out = nullptr);
  /// Mean and accumulated Phi, Q (15x15) from x at t0 to t1 without touching a State (used by tests).
  ImuState propagate_mean(const ImuState& x, const ImuState& fej, double t0, double t1, Matrix15d* Phi,
                          Matrix15d* Q, ImuState* fej_out = nullptr) const;
  const ImuNoise& noise() const { return noise_; }
  /// The buffered samples with t0 < t <= t1.
  std::vector<ImuSample> samples(double t0, double t1) const;

private:
  ImuSample interpolate(double t) const;
  ImuNoise noise_;
  bool use_fej_;
  std::deque<ImuSample> buffer_;
};

}  // namespace coopnav::vio
