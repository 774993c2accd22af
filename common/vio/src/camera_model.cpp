#include "coopnav/vio/camera_model.hpp"

#include <cmath>

namespace coopnav::vio {

Eigen::Vector2d distort(DistortionModel model, const Intrinsics& zeta, const Eigen::Vector2d& uv,
                        Eigen::Matrix2d* d_z_d_uv, Eigen::Matrix<double, 2, 8>* d_z_d_zeta) {
  const double fx = zeta(0), fy = zeta(1), cx = zeta(2), cy = zeta(3);
  const double u = uv(0), v = uv(1);
  Eigen::Vector2d d;            // distorted normalized point
  Eigen::Matrix2d d_d_d_uv;     // d(d)/d(uv)
  Eigen::Matrix<double, 2, 4> d_d_d_k;  // d(d)/d(distortion params)
  if (model == DistortionModel::kRadTan) {
    const double k1 = zeta(4), k2 = zeta(5), p1 = zeta(6), p2 = zeta(7);
    const double r2 = u * u + v * v;
    const double s = 1.0 + k1 * r2 + k2 * r2 * r2;
    d << u * s + 2.0 * p1 * u * v + p2 * (r2 + 2.0 * u * u), v * s + p1 * (r2 + 2.0 * v * v) + 2.0 * p2 * u * v;
    const double ds_dr2 = k1 + 2.0 * k2 * r2;
    // d r2 / du = 2u, d r2 / dv = 2v
    d_d_d_uv(0, 0) = s + u * ds_dr2 * 2.0 * u + 2.0 * p1 * v + p2 * (2.0 * u + 4.0 * u);
    d_d_d_uv(0, 1) = u * ds_dr2 * 2.0 * v + 2.0 * p1 * u + p2 * 2.0 * v;
    d_d_d_uv(1, 0) = v * ds_dr2 * 2.0 * u + p1 * 2.0 * u + 2.0 * p2 * v;
    d_d_d_uv(1, 1) = s + v * ds_dr2 * 2.0 * v + p1 * (2.0 * v + 4.0 * v) + 2.0 * p2 * u;
    d_d_d_k << u * r2, u * r2 * r2, 2.0 * u * v, r2 + 2.0 * u * u,  //
        v * r2, v * r2 * r2, r2 + 2.0 * v * v, 2.0 * u * v;
  } else {
    const double k1 = zeta(4), k2 = zeta(5), k3 = zeta(6), k4 = zeta(7);
    const double r = std::sqrt(u * u + v * v);
    if (r < 1e-10) {
      d = uv;
      d_d_d_uv.setIdentity();
      d_d_d_k.setZero();
    } else {
      const double th = std::atan(r);
      const double t2 = th * th, t4 = t2 * t2, t6 = t4 * t2, t8 = t4 * t4;
      const double thd = th * (1.0 + k1 * t2 + k2 * t4 + k3 * t6 + k4 * t8);
      const double dthd_dth = 1.0 + 3.0 * k1 * t2 + 5.0 * k2 * t4 + 7.0 * k3 * t6 + 9.0 * k4 * t8;
      const double dth_dr = 1.0 / (1.0 + r * r);
      const double f = thd / r;  // d = f uv
      const double df_dr = (dthd_dth * dth_dr * r - thd) / (r * r);
      const Eigen::Vector2d dr_duv = uv / r;
      d = f * uv;
      d_d_d_uv = f * Eigen::Matrix2d::Identity() + uv * (df_dr * dr_duv.transpose());
      const double th3 = th * t2;
      d_d_d_k.col(0) = th3 / r * uv;
      d_d_d_k.col(1) = th3 * t2 / r * uv;
      d_d_d_k.col(2) = th3 * t4 / r * uv;
      d_d_d_k.col(3) = th3 * t6 / r * uv;
    }
  }
  const Eigen::Vector2d z(fx * d(0) + cx, fy * d(1) + cy);
  if (d_z_d_uv) {
    *d_z_d_uv = Eigen::Vector2d(fx, fy).asDiagonal() * d_d_d_uv;
  }
  if (d_z_d_zeta) {
    d_z_d_zeta->setZero();
    (*d_z_d_zeta)(0, 0) = d(0);
    (*d_z_d_zeta)(1, 1) = d(1);
    (*d_z_d_zeta)(0, 2) = 1.0;
    (*d_z_d_zeta)(1, 3) = 1.0;
    d_z_d_zeta->block<1, 4>(0, 4) = fx * d_d_d_k.row(0);
    d_z_d_zeta->block<1, 4>(1, 4) = fy * d_d_d_k.row(1);
  }
  return z;
}

Eigen::Vector2d undistort(DistortionModel model, const Intrinsics& zeta, const Eigen::Vector2d& pixel) {
  Eigen::Vector2d uv((pixel(0) - zeta(2)) / zeta(0), (pixel(1) - zeta(3)) / zeta(1));
  for (int it = 0; it < 20; ++it) {
    Eigen::Matrix2d J;
    const Eigen::Vector2d e = distort(model, zeta, uv, &J) - pixel;
    const Eigen::Vector2d step = J.lu().solve(e);
    uv -= step;
    if (step.squaredNorm() < 1e-24) break;
  }
  return uv;
}

Eigen::Vector2d project(const JplQuat& q_I_G, const Eigen::Vector3d& p_G_I, const JplQuat& q_C_I,
                        const Eigen::Vector3d& p_C_I, DistortionModel model, const Intrinsics& zeta,
                        const Eigen::Vector3d& p_G_f, ProjectionJacobians* jac, double* depth) {
  const Eigen::Matrix3d R_I_G = jpl_to_rot(q_I_G);
  const Eigen::Matrix3d R_C_I = jpl_to_rot(q_C_I);
  const Eigen::Vector3d p_I_f = R_I_G * (p_G_f - p_G_I);  // feature in the IMU frame
  const Eigen::Vector3d p_C_f = R_C_I * p_I_f + p_C_I;     // (9)
  if (depth) *depth = p_C_f.z();
  const double iz = 1.0 / p_C_f.z();
  const Eigen::Vector2d uv(p_C_f.x() * iz, p_C_f.y() * iz);  // Pi
  Eigen::Matrix2d d_z_d_uv;
  Eigen::Matrix<double, 2, 8> d_z_d_zeta;
  const Eigen::Vector2d z = distort(model, zeta, uv, jac ? &d_z_d_uv : nullptr, jac ? &d_z_d_zeta : nullptr);
  if (jac) {
    Eigen::Matrix<double, 2, 3> d_uv_d_pc;
    d_uv_d_pc << iz, 0.0, -p_C_f.x() * iz * iz, 0.0, iz, -p_C_f.y() * iz * iz;
    const Eigen::Matrix<double, 2, 3> d_z_d_pc = d_z_d_uv * d_uv_d_pc;
    // R = Exp(-dtheta) R_hat  =>  R x = x_hat - [dtheta]x x_hat = x_hat + [x_hat]x dtheta
    jac->d_z_d_theta_I = d_z_d_pc * R_C_I * skew(p_I_f);
    jac->d_z_d_p_G_I = -d_z_d_pc * R_C_I * R_I_G;
    jac->d_z_d_p_f = d_z_d_pc * R_C_I * R_I_G;
    jac->d_z_d_theta_C_I = d_z_d_pc * skew(R_C_I * p_I_f);
    jac->d_z_d_p_C_I = d_z_d_pc;
    jac->d_z_d_zeta = d_z_d_zeta;
  }
  return z;
}

}  // namespace coopnav::vio
