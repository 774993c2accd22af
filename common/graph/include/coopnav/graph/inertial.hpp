// The inertial navigation of each robot in Indelman et al. (IJRR 2012), section 7.2: a strapdown INS in a local
// NED frame (flat earth, constant gravity: the paper's short-horizon model, well below the 84 min Schuler period)
// and its 15-state error model.
//
// Navigation solution (53): x = [P V Psi], P and V in NED, Psi = Euler angles (roll, pitch, yaw; ZYX), so that
// C_NED^Body = Rz(yaw) Ry(pitch) Rx(roll) takes body vectors to NED. IMU errors (54): alpha = [d b], gyro drift d
// (rad/s) and accelerometer bias b (m/s^2), constant over a run.
//
// Error state (55) X = [dP dV dPsi dd db], with the signs that make (56) hold:
//   dP = P_est - P_true, dV = V_est - V_true,
//   dPsi: the small rotation, in NED, from the estimated attitude to the true one: C_true = (I + [dPsi]x) C_est
//         (the paper calls these the Euler-angle errors; the third row of (56), dPsi' = -C dd, is that of this
//         misalignment vector, which equals the Euler-angle error only for a level, north-pointing body),
//   dd = d_true - d_est, db = b_true - b_est (the residual drift and bias).
// Then dP' = dV, dV' = A_s dPsi + C db, dPsi' = -C dd, dd' = db' = 0 (56), A_s = [f_NED]x (57).
#pragma once

#include <Eigen/Dense>

namespace coopnav::graph {

using Matrix15d = Eigen::Matrix<double, 15, 15>;
using Vector15d = Eigen::Matrix<double, 15, 1>;

/// Offsets of the blocks of X (55).
struct ErrorIndex {
  static constexpr int kP = 0, kV = 3, kPsi = 6, kD = 9, kB = 12, kDim = 15;
};

/// Gravity in NED (down positive), m/s^2.
inline const Eigen::Vector3d kGravityNed(0.0, 0.0, 9.81);

/// (53) together with the current estimate of (54).
struct NavState {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();      ///< NED position, m
  Eigen::Vector3d v = Eigen::Vector3d::Zero();      ///< NED velocity, m/s
  Eigen::Vector3d euler = Eigen::Vector3d::Zero();  ///< roll, pitch, yaw, rad
  Eigen::Vector3d drift = Eigen::Vector3d::Zero();  ///< estimated gyro drift d, rad/s
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();   ///< estimated accelerometer bias b, m/s^2
};

/// One IMU reading over [t, t + dt]: body angular rate and specific force (f = a - g, in body axes).
struct ImuReading {
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   ///< rad/s
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  ///< m/s^2
};

/// [w]x: the cross-product matrix, [w]x v = w x v.
Eigen::Matrix3d skew(const Eigen::Vector3d& w);

/// exp([phi]x), Rodrigues (I + [phi]x below 1e-12 rad, where the two agree to the last bit).
Eigen::Matrix3d so3_exp(const Eigen::Vector3d& phi);

/// C_NED^Body of ZYX Euler angles [roll, pitch, yaw].
Eigen::Matrix3d dcm_body_to_ned(const Eigen::Vector3d& euler);
/// The Euler angles [roll, pitch, yaw] of a body-to-NED DCM (pitch in [-pi/2, pi/2]).
Eigen::Vector3d euler_of(const Eigen::Matrix3d& C_ned_body);

/// Strapdown mechanization over dt with a reading held constant: the estimated drift and bias are subtracted,
/// the attitude is advanced by the exact rotation of the compensated rate, the velocity by the specific force in
/// NED at the mid-interval attitude plus gravity, the position by the trapezoid of the velocities.
NavState strapdown_step(const NavState& x, const ImuReading& imu, double dt);

/// The continuous error dynamics A of (56): X' = A X, with C = C_NED^Body and f_NED = C f_body (57).
Matrix15d error_dynamics(const Eigen::Matrix3d& C_ned_body, const Eigen::Vector3d& f_body);

/// (56) is constant over a step; the discrete transition over dt is exp(A dt), here exact: A is nilpotent
/// (A^4 = 0: dd -> dPsi -> dV -> dP is the longest chain), so Phi = I + A dt + A^2 dt^2/2 + A^3 dt^3/6.
Matrix15d error_transition(const Matrix15d& A, double dt);

/// White IMU noise (continuous densities): gyro in rad/s/sqrt(Hz), accelerometer in m/s^2/sqrt(Hz). Table 2 of the
/// paper has none (its IMU errors are the constant drift and bias); the default is zero.
struct ImuNoiseDensity {
  double gyro = 0.0;
  double accel = 0.0;
};

/// Q_d = integral_0^dt Phi(s) G Qc G^T Phi(s)^T ds for the white noise entering dV (through C) and dPsi (through
/// -C), by the Van Loan matrix exponential.
Matrix15d error_process_noise(const Matrix15d& A, const Eigen::Matrix3d& C_ned_body, const ImuNoiseDensity& noise,
                              double dt);

/// The error state of an estimate against the truth, with the conventions of the file comment.
Vector15d error_state(const NavState& estimate, const NavState& truth_with_true_imu_errors);

}  // namespace coopnav::graph
