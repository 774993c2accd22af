#include "coopnav/vio_sim/bspline_se3.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "coopnav/vio/quat.hpp"

namespace coopnav::vio_sim {

using vio::exp_so3;
using vio::log_so3;

std::vector<TumPose> read_tum(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("read_tum: cannot open " + path);
  std::vector<TumPose> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    TumPose p;
    double qx, qy, qz, qw;
    if (!(ss >> p.t >> p.p_G_I.x() >> p.p_G_I.y() >> p.p_G_I.z() >> qx >> qy >> qz >> qw)) continue;
    p.q_G_I = Eigen::Quaterniond(qw, qx, qy, qz).normalized();
    if (!out.empty() && p.t <= out.back().t) continue;
    out.push_back(p);
  }
  if (out.size() < 4) throw std::runtime_error("read_tum: too few poses in " + path);
  return out;
}

BsplineSE3::BsplineSE3(const std::vector<TumPose>& poses, double knot_dt)
    : origin_(poses.front().t), t0_(0.0), dt_(knot_dt) {
  std::size_t j = 0;
  Eigen::Quaterniond q_prev = poses.front().q_G_I;
  for (long k = 0;; ++k) {
    const double t = poses.front().t + static_cast<double>(k) * dt_;  // absolute time of knot k
    if (t > poses.back().t) break;
    while (j + 2 < poses.size() && poses[j + 1].t < t) ++j;
    const TumPose& a = poses[j];
    const TumPose& b = poses[std::min(j + 1, poses.size() - 1)];
    const double s = b.t > a.t ? std::clamp((t - a.t) / (b.t - a.t), 0.0, 1.0) : 0.0;
    Eigen::Quaterniond q = a.q_G_I.slerp(s, b.q_G_I);
    if (q.dot(q_prev) < 0.0) q.coeffs() = -q.coeffs();
    q_prev = q;
    R_.push_back(q.toRotationMatrix());
    p_.push_back((1.0 - s) * a.p_G_I + s * b.p_G_I);
  }
  if (R_.size() < 4) throw std::runtime_error("BsplineSE3: trajectory too short");
}

SplineSample BsplineSE3::evaluate(double t) const {
  const double tt = std::clamp(t, t_min(), t_max());
  const double x = (tt - t0_) / dt_;
  std::size_t i = static_cast<std::size_t>(std::floor(x));
  i = std::clamp<std::size_t>(i, 1, R_.size() - 3);
  const double u = x - static_cast<double>(i);
  const double u2 = u * u, u3 = u2 * u;
  const double B1 = (5.0 + 3.0 * u - 3.0 * u2 + u3) / 6.0, B2 = (1.0 + 3.0 * u + 3.0 * u2 - 2.0 * u3) / 6.0,
               B3 = u3 / 6.0;
  const double dB1 = (3.0 - 6.0 * u + 3.0 * u2) / 6.0 / dt_, dB2 = (3.0 + 6.0 * u - 6.0 * u2) / 6.0 / dt_,
               dB3 = 3.0 * u2 / 6.0 / dt_;
  const double ddB1 = (-6.0 + 6.0 * u) / 6.0 / (dt_ * dt_), ddB2 = (6.0 - 12.0 * u) / 6.0 / (dt_ * dt_),
               ddB3 = u / (dt_ * dt_);
  const Eigen::Vector3d dp1 = p_[i] - p_[i - 1], dp2 = p_[i + 1] - p_[i], dp3 = p_[i + 2] - p_[i + 1];
  const Eigen::Vector3d W1 = log_so3(R_[i - 1].transpose() * R_[i]);
  const Eigen::Vector3d W2 = log_so3(R_[i].transpose() * R_[i + 1]);
  const Eigen::Vector3d W3 = log_so3(R_[i + 1].transpose() * R_[i + 2]);
  const Eigen::Matrix3d A1 = exp_so3(B1 * W1), A2 = exp_so3(B2 * W2), A3 = exp_so3(B3 * W3);
  SplineSample s;
  s.R_G_I = R_[i - 1] * A1 * A2 * A3;
  s.p_G_I = p_[i - 1] + B1 * dp1 + B2 * dp2 + B3 * dp3;
  s.v_G_I = dB1 * dp1 + dB2 * dp2 + dB3 * dp3;
  s.a_G_I = ddB1 * dp1 + ddB2 * dp2 + ddB3 * dp3;
  s.w_I = A3.transpose() * A2.transpose() * (dB1 * W1) + A3.transpose() * (dB2 * W2) + dB3 * W3;
  return s;
}

}  // namespace coopnav::vio_sim
