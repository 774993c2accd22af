// Rotation helpers of the VIO: the ONE quaternion convention of coopnav_vio.
//
// Convention (as in the C-VIO paper, Sec. II-A, and Trawny & Roumeliotis, "Indirect Kalman Filter for 3D
// Attitude Estimation", 2005 [22] of the paper):
//   * q_A_B is a JPL unit quaternion [qx qy qz qw] (vector first, scalar last) of the rotation R_A_B that maps
//     vectors from frame B into frame A:  x_A = R_A_B x_B.  (So q_I_G rotates global vectors into the IMU.)
//   * JPL product:  R(q (x) p) = R(q) R(p).
//   * Numerically, the JPL quaternion of R_A_B has the same four numbers as the Hamilton quaternion of
//     R_B_A = R_A_B^T; a TUM line "qx qy qz qw" (Hamilton, of R_G_I) is therefore the JPL q_I_G as is.
//   * Orientation error (paper Sec. II-A):  q = [dtheta/2; 1] (x) q_hat,  i.e.
//       R_A_B = Exp(-dtheta) R_hat_A_B   (first order: (I - [dtheta]x) R_hat_A_B);
//     dtheta is expressed in frame A (for q_I_G: the IMU frame). Every Jacobian w.r.t. an orientation in
//     coopnav_vio is w.r.t. this dtheta, and retract() below is the retraction the filter and tests use.
#pragma once

#include <Eigen/Dense>

namespace coopnav::vio {

using JplQuat = Eigen::Vector4d;  ///< [qx qy qz qw], JPL (see the file comment)

/// [v]x, the cross-product matrix.
Eigen::Matrix3d skew(const Eigen::Vector3d& v);
/// SO(3) exponential (Rodrigues), Exp(phi) = I + sin|phi|/|phi| [phi]x + (1-cos|phi|)/|phi|^2 [phi]x^2.
Eigen::Matrix3d exp_so3(const Eigen::Vector3d& phi);
/// SO(3) logarithm, inverse of exp_so3 for angles in [0, pi].
Eigen::Vector3d log_so3(const Eigen::Matrix3d& R);
/// Left Jacobian of SO(3): J_l(phi) = I + (1-cos t)/t^2 [phi]x + (t - sin t)/t^3 [phi]x^2, t = |phi|.
Eigen::Matrix3d jl_so3(const Eigen::Vector3d& phi);

/// R(q) of a JPL quaternion (Trawny eq. 62): R = (2 qw^2 - 1) I - 2 qw [qv]x + 2 qv qv^T.
Eigen::Matrix3d jpl_to_rot(const JplQuat& q);
/// JPL quaternion of a rotation matrix, normalized, qw >= 0.
JplQuat rot_to_jpl(const Eigen::Matrix3d& R);
/// JPL product q (x) p (Trawny eq. 8), R(q (x) p) = R(q) R(p).
JplQuat jpl_multiply(const JplQuat& q, const JplQuat& p);
/// Retraction of the orientation error: dq (x) q with dq = [sin(|d|/2) d/|d|; cos(|d|/2)] ~ [dtheta/2; 1];
/// R(result) = Exp(-dtheta) R(q) exactly.
JplQuat jpl_retract(const JplQuat& q, const Eigen::Vector3d& dtheta);
/// Inverse of jpl_retract: the dtheta with R(q) = Exp(-dtheta) R(q_hat), i.e. -Log(R(q) R(q_hat)^T).
Eigen::Vector3d jpl_error(const JplQuat& q, const JplQuat& q_hat);

}  // namespace coopnav::vio
