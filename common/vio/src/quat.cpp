#include "coopnav/vio/quat.hpp"

#include <cmath>

namespace coopnav::vio {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

Eigen::Matrix3d exp_so3(const Eigen::Vector3d& phi) {
  const double t = phi.norm();
  const Eigen::Matrix3d K = skew(phi);
  if (t < 1e-8) return Eigen::Matrix3d::Identity() + K + 0.5 * K * K;
  return Eigen::Matrix3d::Identity() + std::sin(t) / t * K + (1.0 - std::cos(t)) / (t * t) * K * K;
}

Eigen::Vector3d log_so3(const Eigen::Matrix3d& R) {
  // Through the quaternion: robust near 0 and near pi.
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;
  const double angle = 2.0 * std::atan2(s, q.w());
  return angle / s * v;
}

Eigen::Matrix3d jl_so3(const Eigen::Vector3d& phi) {
  const double t = phi.norm();
  const Eigen::Matrix3d K = skew(phi);
  if (t < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * K + K * K / 6.0;
  return Eigen::Matrix3d::Identity() + (1.0 - std::cos(t)) / (t * t) * K + (t - std::sin(t)) / (t * t * t) * K * K;
}

Eigen::Matrix3d jpl_to_rot(const JplQuat& q_in) {
  const JplQuat q = q_in.normalized();
  const Eigen::Vector3d qv = q.head<3>();
  const double qw = q(3);
  return (2.0 * qw * qw - 1.0) * Eigen::Matrix3d::Identity() - 2.0 * qw * skew(qv) + 2.0 * qv * qv.transpose();
}

JplQuat rot_to_jpl(const Eigen::Matrix3d& R) {
  // JPL q of R == Hamilton q of R^T (same numbers).
  Eigen::Quaterniond h(Eigen::Matrix3d(R.transpose()));
  h.normalize();
  JplQuat q(h.x(), h.y(), h.z(), h.w());
  if (q(3) < 0.0) q = -q;
  return q;
}

JplQuat jpl_multiply(const JplQuat& q, const JplQuat& p) {
  const Eigen::Vector3d qv = q.head<3>(), pv = p.head<3>();
  const double q4 = q(3), p4 = p(3);
  JplQuat r;
  r.head<3>() = q4 * pv + p4 * qv - qv.cross(pv);
  r(3) = q4 * p4 - qv.dot(pv);
  return r;
}

JplQuat jpl_retract(const JplQuat& q, const Eigen::Vector3d& dtheta) {
  // Exact form of [dtheta/2; 1]: [sin(|d|/2) d/|d|; cos(|d|/2)], so that R(result) = Exp(-dtheta) R(q) exactly.
  const double a = dtheta.norm();
  JplQuat dq;
  if (a < 1e-10) dq << 0.5 * dtheta, 1.0;
  else dq << std::sin(0.5 * a) / a * dtheta, std::cos(0.5 * a);
  JplQuat r = jpl_multiply(dq, q).normalized();
  if (r(3) < 0.0) r = -r;
  return r;
}

Eigen::Vector3d jpl_error(const JplQuat& q, const JplQuat& q_hat) {
  return -log_so3(jpl_to_rot(q) * jpl_to_rot(q_hat).transpose());
}

}  // namespace coopnav::vio
