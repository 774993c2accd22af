#include "coopnav/graph/inertial.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace coopnav::graph {

Eigen::Matrix3d skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d S;
  S << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return S;
}

Eigen::Matrix3d so3_exp(const Eigen::Vector3d& phi) {
  const double a = phi.norm();
  if (a < 1e-12) return Eigen::Matrix3d::Identity() + skew(phi);
  return Eigen::AngleAxisd(a, phi / a).toRotationMatrix();
}

Eigen::Matrix3d dcm_body_to_ned(const Eigen::Vector3d& e) {
  return (Eigen::AngleAxisd(e.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(e.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(e.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d euler_of(const Eigen::Matrix3d& C) {
  // C = Rz(psi) Ry(theta) Rx(phi): C(2,0) = -sin(theta), C(2,1) = cos(theta) sin(phi), C(1,0) = sin(psi) cos(theta).
  const double pitch = std::asin(std::clamp(-C(2, 0), -1.0, 1.0));
  return {std::atan2(C(2, 1), C(2, 2)), pitch, std::atan2(C(1, 0), C(0, 0))};
}

NavState strapdown_step(const NavState& x, const ImuReading& imu, double dt) {
  const Eigen::Vector3d w = imu.gyro - x.drift;
  const Eigen::Vector3d f = imu.accel - x.bias;
  const Eigen::Matrix3d C0 = dcm_body_to_ned(x.euler);
  const Eigen::Matrix3d C1 = C0 * so3_exp(w * dt);
  const Eigen::Matrix3d C_mid = C0 * so3_exp(w * (0.5 * dt));
  NavState out = x;
  out.v = x.v + (C_mid * f + kGravityNed) * dt;
  out.p = x.p + 0.5 * (x.v + out.v) * dt;
  out.euler = euler_of(C1);
  return out;
}

Matrix15d error_dynamics(const Eigen::Matrix3d& C, const Eigen::Vector3d& f_body) {
  using I = ErrorIndex;
  Matrix15d A = Matrix15d::Zero();
  A.block<3, 3>(I::kP, I::kV).setIdentity();
  A.block<3, 3>(I::kV, I::kPsi) = skew(C * f_body);  // A_s of (57)
  A.block<3, 3>(I::kV, I::kB) = C;
  A.block<3, 3>(I::kPsi, I::kD) = -C;
  return A;
}

Matrix15d error_transition(const Matrix15d& A, double dt) {
  const Matrix15d A2 = A * A;
  return Matrix15d::Identity() + A * dt + A2 * (0.5 * dt * dt) + (A2 * A) * (dt * dt * dt / 6.0);
}

Matrix15d error_process_noise(const Matrix15d& A, const Eigen::Matrix3d& C, const ImuNoiseDensity& noise, double dt) {
  using I = ErrorIndex;
  // White noise n_a on the specific force enters dV' through -C (dV = est - true, the estimate integrates it),
  // n_g on the rate enters dPsi' through +C; only G Qc G^T matters, and C C^T = I.
  Matrix15d Qg = Matrix15d::Zero();
  Qg.block<3, 3>(I::kV, I::kV) = (noise.accel * noise.accel) * (C * C.transpose());
  Qg.block<3, 3>(I::kPsi, I::kPsi) = (noise.gyro * noise.gyro) * (C * C.transpose());
  // Phi(s) = sum_k A^k s^k / k! for k <= 3 (A^4 = 0), so integral_0^dt Phi Qg Phi^T ds is a polynomial integrated
  // exactly.
  const Matrix15d A2 = A * A;
  const Matrix15d M[4] = {Matrix15d::Identity(), A, 0.5 * A2, A2 * A / 6.0};
  Matrix15d Q = Matrix15d::Zero();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) Q += (M[i] * Qg * M[j].transpose()) * (std::pow(dt, i + j + 1) / (i + j + 1));
  return Q;
}

Vector15d error_state(const NavState& est, const NavState& truth) {
  using I = ErrorIndex;
  Vector15d X;
  X.segment<3>(I::kP) = est.p - truth.p;
  X.segment<3>(I::kV) = est.v - truth.v;
  // C_true = (I + [dPsi]x) C_est: dPsi = Log(C_true C_est^T).
  const Eigen::AngleAxisd aa(dcm_body_to_ned(truth.euler) * dcm_body_to_ned(est.euler).transpose());
  X.segment<3>(I::kPsi) = aa.angle() * aa.axis();
  X.segment<3>(I::kD) = truth.drift - est.drift;
  X.segment<3>(I::kB) = truth.bias - est.bias;
  return X;
}

}  // namespace coopnav::graph
