// Camera model w(., zeta) of the measurement function (8) of the C-VIO paper, and the full projection (8)-(9):
//   C_p_f = R_C_I R_I_G (G_p_f - G_p_I) + C_p_I                                              (9)
//   z     = w(Pi(C_p_f), zeta),  Pi([x y z]) = [x/z, y/z]                                         (8)
// Intrinsics zeta = [fx fy cx cy d0 d1 d2 d3]:
//   radial-tangential: d = [k1 k2 p1 p2] (OpenCV "plumb bob" without k3),
//     r2 = u^2 + v^2, s = 1 + k1 r2 + k2 r2^2,
//     ud = u s + 2 p1 u v + p2 (r2 + 2 u^2),  vd = v s + p1 (r2 + 2 v^2) + 2 p2 u v;
//   equidistant (Kannala-Brandt, OpenCV fisheye): d = [k1 k2 k3 k4],
//     r = |[u v]|, th = atan(r), thd = th (1 + k1 th^2 + k2 th^4 + k3 th^6 + k4 th^8), [ud vd] = thd / r [u v];
//   pixel = [fx ud + cx, fy vd + cy].
// All Jacobians are analytic and are checked against central differences in tests/vio/test_vio_models.cpp.
#pragma once

#include <Eigen/Dense>

#include "coopnav/vio/quat.hpp"

namespace coopnav::vio {

enum class DistortionModel { kRadTan, kEquidistant };

using Intrinsics = Eigen::Matrix<double, 8, 1>;  ///< [fx fy cx cy d0 d1 d2 d3]

/// Pixel of a normalized image point uv: z = w(uv, zeta); optional Jacobians d_z_d_uv (2x2), d_z_d_zeta (2x8).
Eigen::Vector2d distort(DistortionModel model, const Intrinsics& zeta, const Eigen::Vector2d& uv,
                        Eigen::Matrix2d* d_z_d_uv = nullptr, Eigen::Matrix<double, 2, 8>* d_z_d_zeta = nullptr);
/// Inverse of distort() by Gauss-Newton from the undistorted-by-K guess (converges for the usual distortions).
Eigen::Vector2d undistort(DistortionModel model, const Intrinsics& zeta, const Eigen::Vector2d& pixel);

/// Jacobians of one pixel measurement (8)-(9) w.r.t. every block (orientation errors as in quat.hpp).
struct ProjectionJacobians {
  Eigen::Matrix<double, 2, 3> d_z_d_theta_I;   ///< clone orientation error (IMU frame)
  Eigen::Matrix<double, 2, 3> d_z_d_p_G_I;     ///< clone position
  Eigen::Matrix<double, 2, 3> d_z_d_p_f;       ///< feature position G_p_f
  Eigen::Matrix<double, 2, 3> d_z_d_theta_C_I; ///< extrinsic rotation error (camera frame)
  Eigen::Matrix<double, 2, 3> d_z_d_p_C_I;     ///< extrinsic translation C_p_I
  Eigen::Matrix<double, 2, 8> d_z_d_zeta;      ///< intrinsics
};

/// Predicted pixel of feature p_G_f seen from IMU pose (q_I_G, p_G_I) through extrinsics (q_C_I, p_C_I) and the
/// camera (model, zeta); eqs. (8)-(9). Optional Jacobians. *depth (if given) receives the z of C_p_f.
Eigen::Vector2d project(const JplQuat& q_I_G, const Eigen::Vector3d& p_G_I, const JplQuat& q_C_I,
                        const Eigen::Vector3d& p_C_I, DistortionModel model, const Intrinsics& zeta,
                        const Eigen::Vector3d& p_G_f, ProjectionJacobians* jac = nullptr, double* depth = nullptr);

}  // namespace coopnav::vio
