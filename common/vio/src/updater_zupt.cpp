#include "coopnav/vio/updater_zupt.hpp"

#include <unordered_map>

#include "coopnav/vio/state_helper.hpp"
#include "coopnav/vio/updater_msckf.hpp"

namespace coopnav::vio {

bool imu_is_static(const State& state, const std::vector<ImuSample>& samples, const ImuNoise& noise,
                   double confidence) {
  if (samples.size() < 2) return false;
  const double dt = (samples.back().t - samples.front().t) / static_cast<double>(samples.size() - 1);
  if (dt <= 0.0) return false;
  const Eigen::Matrix3d R_I_G = state.imu.R_I_G();
  const Eigen::Vector3d Rg = R_I_G * Eigen::Vector3d(0.0, 0.0, noise.gravity);
  const Eigen::Matrix3d P_th = state.P.block<3, 3>(State::kTheta, State::kTheta);
  const Eigen::Matrix3d S_w = noise.sigma_g * noise.sigma_g / dt * Eigen::Matrix3d::Identity() +
                              state.P.block<3, 3>(State::kBg, State::kBg);
  const Eigen::Matrix3d S_a = noise.sigma_a * noise.sigma_a / dt * Eigen::Matrix3d::Identity() +
                              state.P.block<3, 3>(State::kBa, State::kBa) + skew(Rg) * P_th * skew(Rg).transpose();
  const Eigen::LLT<Eigen::Matrix3d> lw(S_w), la(S_a);
  double d2 = 0.0;
  for (const auto& s : samples) {
    const Eigen::Vector3d rw = s.w_m - state.imu.b_g;
    const Eigen::Vector3d ra = s.a_m - state.imu.b_a - Rg;
    d2 += rw.dot(lw.solve(rw)) + ra.dot(la.solve(ra));
  }
  return d2 < chi2_threshold(6 * static_cast<int>(samples.size()), confidence);
}

double mean_disparity(const CameraFrame& previous, const CameraFrame& current) {
  std::unordered_map<std::uint64_t, Eigen::Vector2d> prev;
  for (const auto& o : previous.observations) prev[o.id] = o.uv;
  double sum = 0.0;
  int n = 0;
  for (const auto& o : current.observations) {
    auto it = prev.find(o.id);
    if (it == prev.end()) continue;
    sum += (o.uv - it->second).norm();
    ++n;
  }
  return n >= 10 ? sum / n : 1e9;
}

bool zero_velocity_update(State& state, double sigma_v, double confidence) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(3, state.size());
  H.block<3, 3>(0, State::kVel).setIdentity();
  const Eigen::VectorXd r = -state.imu.v_G_I;  // 0 - v_hat
  Eigen::Matrix3d S = state.P.block<3, 3>(State::kVel, State::kVel);
  S.diagonal().array() += sigma_v * sigma_v;
  if (!(r.dot(S.llt().solve(r)) < chi2_threshold(3, confidence))) return false;
  ekf_update(state, H, r, sigma_v * sigma_v);
  return true;
}

}  // namespace coopnav::vio
