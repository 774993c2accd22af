// Covariance operations on a State (the OpenVINS "StateHelper" role): stochastic cloning (15), marginalization
// of the oldest clone, and the EKF update with a linearized system (19), over the whole state or over a list of
// named blocks (StateVariable) as the cooperative updates of Zhu et al. (ICRA 2021) need: the CI update of
// DISC-VIO and the stacked update of CEC-VIO touch only a few clones and calibrations of each robot.
#pragma once

#include <Eigen/Dense>
#include <optional>
#include <vector>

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

/// EKF update (19) with r = H dx + n, n ~ N(0, sigma2 I): K = P H^T S^-1, x <- x (+) K r, P <- P - K S K^T,
/// computed as S = L L^T, W = L^-1 H P, K r = W^T L^-1 r, P - W^T W (a symmetric downdate: half the product).
/// A square upper triangular H (the R of compress_measurements) is multiplied as triangular. Returns K r.
Eigen::VectorXd ekf_update(State& state, const Eigen::MatrixXd& H, const Eigen::VectorXd& r, double sigma2);

/// A contiguous block [offset, offset + size) of the error state in the current ordering of State (the role of
/// OpenVINS' ov_type::Type id()/size()). Offsets of clones move when clones are added or marginalized, so a
/// variable is only valid until the next augment_clone / marginalize_oldest_clone: take it fresh from the helpers.
struct StateVariable {
  int offset = 0;
  int size = 0;
  int end() const { return offset + size; }
  bool operator==(const StateVariable& o) const { return offset == o.offset && size == o.size; }
  bool operator!=(const StateVariable& o) const { return !(*this == o); }
};

/// The IMU block [dtheta dp dv dbg dba] (15), and its parts: pose [dtheta dp] (6), velocity (3), biases [dbg dba] (6).
StateVariable imu_variable(const State& state);
StateVariable imu_pose_variable(const State& state);
StateVariable imu_velocity_variable(const State& state);
StateVariable imu_bias_variable(const State& state);

/// Clone [dtheta dp] (6) with camera time stamp t_cam (State::find_clone), or nullopt if there is none.
std::optional<StateVariable> clone_variable(const State& state, double t_cam);

/// The estimated calibration of camera `cam`: the parts switched on in its CameraOptions, contiguous in the order
/// [dt dtheta_C_I dp_C_I dzeta]; nullopt if all of it is fixed. The parts alone: time offset (1), extrinsics
/// [dtheta_C_I dp_C_I] (6), intrinsics (8), nullopt if that part is fixed. std::out_of_range for a bad `cam`.
std::optional<StateVariable> calib_variable(const State& state, int cam);
std::optional<StateVariable> time_offset_variable(const State& state, int cam);
std::optional<StateVariable> extrinsics_variable(const State& state, int cam);
std::optional<StateVariable> intrinsics_variable(const State& state, int cam);

/// Every block in state order: IMU, the calibration of each camera that has one, the clones oldest first. They
/// tile [0, size()) exactly.
std::vector<StateVariable> all_variables(const State& state);

/// P_small: the covariance of the listed variables, in the listed order (OpenVINS' get_marginal_covariance).
/// std::invalid_argument for a variable that is empty or outside the state.
Eigen::MatrixXd marginal_covariance(const State& state, const std::vector<StateVariable>& vars);

/// EKF update (19) with a Jacobian over some variables only: r = H dx_order + n, n ~ N(0, R), where H (m x sum
/// of the sizes) has the columns of the variables of `order`, in that order, and R (m x m) is a full symmetric
/// positive definite covariance. As OpenVINS' StateHelper::EKFUpdate: M_a = P[:, order] H^T (only those columns
/// of P are read), S = H P_small H^T + R, K = M_a S^-1 (Cholesky solve), P <- P - K M_a^T, x <- x (+) K r.
/// Throws std::invalid_argument (state untouched) for wrong sizes, an empty, out-of-range or overlapping
/// variable, non-finite H, r, R or P, or an R that is not symmetric positive definite; std::runtime_error
/// (state untouched) if S is not positive definite (P not positive semi-definite).
void ekf_update(State& state, const std::vector<StateVariable>& order, const Eigen::MatrixXd& H,
                const Eigen::VectorXd& r, const Eigen::MatrixXd& R);

}  // namespace coopnav::vio
