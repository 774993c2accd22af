#include "coopnav/eval/alignment.hpp"

#include <cmath>
#include <stdexcept>

namespace coopnav::eval {

namespace {

constexpr double kDeg = 180.0 / 3.14159265358979323846;

/// Angle of a rotation matrix, accurate for small angles too (acos is not).
double rotation_angle(const Eigen::Matrix3d& R) {
  const Eigen::Vector3d w(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  return std::atan2(0.5 * w.norm(), 0.5 * (R.trace() - 1.0));
}

double horizontal_spread(const std::vector<Eigen::Vector3d>& p) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& x : p) c += x.head<2>();
  c /= static_cast<double>(p.size());
  double s = 0.0;
  for (const auto& x : p) s += (x.head<2>() - c).squaredNorm();
  return std::sqrt(s / static_cast<double>(p.size()));
}

}  // namespace

Pose3 YawAlignment::apply(const Pose3& est) const {
  const Eigen::Matrix3d Rz = R();
  Pose3 out;
  out.p_G_I = Rz * est.p_G_I + t;
  out.q_G_I = Eigen::Quaterniond(Rz * est.q_G_I.toRotationMatrix()).normalized();
  return out;
}

double yaw_of(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

YawAlignment align_position_yaw(const std::vector<Eigen::Vector3d>& p_true, const std::vector<Eigen::Vector3d>& p_est) {
  if (p_true.size() != p_est.size()) throw std::invalid_argument("align_position_yaw: truth and estimate sizes differ");
  if (p_true.empty()) throw std::invalid_argument("align_position_yaw: no poses");
  const double n = static_cast<double>(p_true.size());
  Eigen::Vector3d c_true = Eigen::Vector3d::Zero(), c_est = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < p_true.size(); ++i) c_true += p_true[i], c_est += p_est[i];
  c_true /= n, c_est /= n;
  double s = 0.0, c = 0.0;  // sum of the cross and dot products of the horizontal centered points
  for (std::size_t i = 0; i < p_true.size(); ++i) {
    const Eigen::Vector3d g = p_true[i] - c_true, e = p_est[i] - c_est;
    s += g.y() * e.x() - g.x() * e.y();
    c += g.x() * e.x() + g.y() * e.y();
  }
  YawAlignment a;
  a.method = "position_yaw";
  a.yaw = std::atan2(s, c);
  a.t = c_true - a.R() * c_est;
  a.horizontal_spread_m = horizontal_spread(p_true);
  return a;
}

YawAlignment align_first_pose(const Pose3& truth, const Pose3& est) {
  YawAlignment a;
  a.method = "first_pose";
  a.yaw = yaw_of(truth.q_G_I.toRotationMatrix() * est.q_G_I.toRotationMatrix().transpose());
  a.t = truth.p_G_I - a.R() * est.p_G_I;
  return a;
}

AteResult absolute_trajectory_error(const std::vector<Pose3>& truth, const std::vector<Pose3>& est,
                                    double min_horizontal_spread_m) {
  if (truth.size() != est.size()) throw std::invalid_argument("absolute_trajectory_error: truth and estimate sizes differ");
  if (truth.empty()) throw std::invalid_argument("absolute_trajectory_error: no poses");
  std::vector<Eigen::Vector3d> pt, pe;
  for (std::size_t i = 0; i < truth.size(); ++i) pt.push_back(truth[i].p_G_I), pe.push_back(est[i].p_G_I);
  AteResult r;
  r.alignment = align_position_yaw(pt, pe);
  if (r.alignment.horizontal_spread_m < min_horizontal_spread_m) {
    const double spread = r.alignment.horizontal_spread_m;
    r.alignment = align_first_pose(truth.front(), est.front());
    r.alignment.horizontal_spread_m = spread;
  }
  double sp = 0.0, so = 0.0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const Pose3 a = r.alignment.apply(est[i]);
    const double dp = (truth[i].p_G_I - a.p_G_I).norm();
    const double dth = rotation_angle(truth[i].q_G_I.toRotationMatrix().transpose() * a.q_G_I.toRotationMatrix()) * kDeg;
    r.position_m.push_back(dp);
    r.orientation_deg.push_back(dth);
    sp += dp * dp, so += dth * dth;
  }
  r.rmse_position_m = std::sqrt(sp / static_cast<double>(truth.size()));
  r.rmse_orientation_deg = std::sqrt(so / static_cast<double>(truth.size()));
  return r;
}

}  // namespace coopnav::eval
