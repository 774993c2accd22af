// Covariance operations on a State (the OpenVINS "StateHelper" role): stochastic cloning (15), marginalization
// of the oldest clone, and the EKF update with a linearized system (19).
#pragma once

#include <Eigen/Dense>

#include "coopnav/vio/state.hpp"

namespace coopnav::vio {

/// Clone Jacobian J of (15) for an image of camera `cam` at camera time t_cam: the clone is the IMU pose at the
/// true IMU time t_cam + C_t_I; the IMU state sits at the estimated time t_cam + C_t_I_hat, so
///   dtheta_clone = dtheta_I + w_hat dt,   dp_clone = dp_I + v_hat dt   (dt: time-offset error)
/// with w_hat the bias-corrected angular velocity at that instant. Returns the 6 x size() Jacobian.
Eigen::MatrixXd clone_jacobian(const State& state, int cam, const Eigen::Vector3d& w_hat);

/// Stochastic cloning (15): appends the current IMU pose as a clone with time stamp t_cam and augments P.
void augment_clone(State& state, int cam, double t_cam, const Eigen::Vector3d& w_hat);

/// Removes the oldest clone and its rows/columns of P (marginalization of a Gaussian).
void marginalize_oldest_clone(State& state);

/// EKF update with r = H dx + n, n ~ N(0, sigma2 I): K = P H^T S^-1, x <- x (+) K r, P <- P - K S K^T.
void ekf_update(State& state, const Eigen::MatrixXd& H, const Eigen::VectorXd& r, double sigma2);

}  // namespace coopnav::vio
