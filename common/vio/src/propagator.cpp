#include "coopnav/vio/propagator.hpp"

#include <cmath>
#include <stdexcept>
#include <vector>

namespace coopnav::vio {
namespace {

// Gamma1 = int_0^dt Exp(w s) ds, Gamma2 = int_0^dt int_0^s Exp(w u) du ds (closed forms, see the header).
void gammas(const Eigen::Vector3d& w, double dt, Eigen::Matrix3d& G1, Eigen::Matrix3d& G2) {
  const Eigen::Vector3d phi = w * dt;
  const double t = phi.norm();
  const Eigen::Matrix3d K = skew(phi);
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  if (t < 1e-5) {
    G1 = dt * (I + 0.5 * K + K * K / 6.0);
    G2 = dt * dt * (0.5 * I + K / 6.0 + K * K / 24.0);
    return;
  }
  const double t2 = t * t, t3 = t2 * t, t4 = t2 * t2;
  G1 = dt * (I + (1.0 - std::cos(t)) / t2 * K + (t - std::sin(t)) / t3 * K * K);
  G2 = dt * dt * (0.5 * I + (t - std::sin(t)) / t3 * K + (0.5 * t2 - 1.0 + std::cos(t)) / t4 * K * K);
}

}  // namespace

ImuState propagate_imu_step(const ImuState& x, const ImuState& lin_old, const Eigen::Vector3d& w_m,
                            const Eigen::Vector3d& a_m, double dt, const ImuNoise& noise, Matrix15d* Phi,
                            Matrix15d* Q) {
  const Eigen::Vector3d g(0.0, 0.0, noise.gravity);
  const Eigen::Vector3d w_hat = w_m - x.b_g;
  const Eigen::Vector3d a_hat = a_m - x.b_a;
  Eigen::Matrix3d G1, G2;
  gammas(w_hat, dt, G1, G2);
  const Eigen::Matrix3d R = x.R_I_G();
  const Eigen::Matrix3d dR = exp_so3(-w_hat * dt);
  ImuState y = x;
  const Eigen::Matrix3d R_new = dR * R;
  y.q_I_G = rot_to_jpl(R_new);
  y.v_G_I = x.v_G_I + R.transpose() * (G1 * a_hat) - g * dt;
  y.p_G_I = x.p_G_I + x.v_G_I * dt + R.transpose() * (G2 * a_hat) - 0.5 * g * dt * dt;

  if (Phi || Q) {
    using S = State;
    const Eigen::Matrix3d Rl = lin_old.R_I_G();
    const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
    Matrix15d F = Matrix15d::Identity();
    F.block<3, 3>(S::kTheta, S::kTheta) = R_new * Rl.transpose();
    F.block<3, 3>(S::kTheta, S::kBg) = -jl_so3(-w_hat * dt) * dt;
    F.block<3, 3>(S::kVel, S::kTheta) = -skew(y.v_G_I - lin_old.v_G_I + g * dt) * Rl.transpose();
    F.block<3, 3>(S::kVel, S::kBg) = Rl.transpose() * skew(a_hat) * (0.5 * dt * dt);
    F.block<3, 3>(S::kVel, S::kBa) = -Rl.transpose() * G1;
    F.block<3, 3>(S::kPos, S::kTheta) =
        -skew(y.p_G_I - lin_old.p_G_I - lin_old.v_G_I * dt + 0.5 * g * dt * dt) * Rl.transpose();
    F.block<3, 3>(S::kPos, S::kVel) = I * dt;
    F.block<3, 3>(S::kPos, S::kBg) = Rl.transpose() * skew(a_hat) * (dt * dt * dt / 6.0);
    F.block<3, 3>(S::kPos, S::kBa) = -Rl.transpose() * G2;
    if (Phi) *Phi = F;
    if (Q) {
      Eigen::Matrix<double, 15, 12> G = Eigen::Matrix<double, 15, 12>::Zero();
      G.block<3, 3>(S::kTheta, 0) = -I;
      G.block<3, 3>(S::kVel, 3) = -Rl.transpose();
      G.block<3, 3>(S::kBg, 6) = I;
      G.block<3, 3>(S::kBa, 9) = I;
      Eigen::Matrix<double, 12, 1> qc;
      qc << Eigen::Vector3d::Constant(noise.sigma_g * noise.sigma_g),
          Eigen::Vector3d::Constant(noise.sigma_a * noise.sigma_a),
          Eigen::Vector3d::Constant(noise.sigma_wg * noise.sigma_wg),
          Eigen::Vector3d::Constant(noise.sigma_wa * noise.sigma_wa);
      const Matrix15d GQG = G * qc.asDiagonal() * G.transpose();
      *Q = 0.5 * dt * (F * GQG * F.transpose() + GQG);
    }
  }
  return y;
}

std::vector<ImuSample> Propagator::samples(double t0, double t1) const {
  std::vector<ImuSample> out;
  for (const auto& s : buffer_)
    if (s.t > t0 && s.t <= t1) out.push_back(s);
  return out;
}

void Propagator::feed(const ImuSample& s) {
  if (!buffer_.empty() && s.t <= buffer_.back().t) throw std::invalid_argument("Propagator::feed: time not increasing");
  buffer_.push_back(s);
}

ImuSample Propagator::interpolate(double t) const {
  if (buffer_.empty()) throw std::runtime_error("Propagator: no IMU data");
  if (t <= buffer_.front().t) return ImuSample{t, buffer_.front().w_m, buffer_.front().a_m};
  if (t >= buffer_.back().t) return ImuSample{t, buffer_.back().w_m, buffer_.back().a_m};
  // Binary search for the bracketing pair.
  std::size_t lo = 0, hi = buffer_.size() - 1;
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    (buffer_[mid].t <= t ? lo : hi) = mid;
  }
  const ImuSample& a = buffer_[lo];
  const ImuSample& b = buffer_[hi];
  const double s = (t - a.t) / (b.t - a.t);
  return ImuSample{t, (1.0 - s) * a.w_m + s * b.w_m, (1.0 - s) * a.a_m + s * b.a_m};
}

ImuState Propagator::propagate_mean(const ImuState& x0, const ImuState& fej0, double t0, double t1, Matrix15d* Phi,
                                    Matrix15d* Q, ImuState* fej_out) const {
  if (t1 < t0) throw std::invalid_argument("Propagator: backwards propagation");
  std::vector<ImuSample> pts;
  pts.push_back(interpolate(t0));
  for (const auto& s : buffer_)
    if (s.t > t0 + 1e-9 && s.t < t1 - 1e-9) pts.push_back(s);
  pts.push_back(interpolate(t1));
  ImuState x = x0;
  ImuState lin = use_fej_ ? fej0 : x0;
  Matrix15d Phi_tot = Matrix15d::Identity(), Q_tot = Matrix15d::Zero();
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    const double dt = pts[i + 1].t - pts[i].t;
    if (dt <= 0.0) continue;
    const Eigen::Vector3d w = 0.5 * (pts[i].w_m + pts[i + 1].w_m);
    const Eigen::Vector3d a = 0.5 * (pts[i].a_m + pts[i + 1].a_m);
    Matrix15d F, Qk;
    x = propagate_imu_step(x, use_fej_ ? lin : x, w, a, dt, noise_, &F, &Qk);
    lin = x;  // the propagated value is the first estimate of the new state
    Phi_tot = F * Phi_tot;
    Q_tot = F * Q_tot * F.transpose() + Qk;
  }
  if (Phi) *Phi = Phi_tot;
  if (Q) *Q = Q_tot;
  if (fej_out) *fej_out = x;
  return x;
}

Eigen::Vector3d Propagator::propagate(State& state, double t_target, Matrix15d* Phi_out) {
  Matrix15d Phi, Q;
  ImuState fej_new;
  const ImuState x_new = propagate_mean(state.imu, state.imu_fej, state.time, t_target, &Phi, &Q, &fej_new);
  // (12): P <- Phi P Phi^T + Q, with Phi = I on the calibration and clone blocks.
  const int n = state.size();
  const int r = State::kImuSize;
  Eigen::MatrixXd& P = state.P;
  if (n > r) {
    P.block(0, r, r, n - r) = Phi * P.block(0, r, r, n - r);
    P.block(r, 0, n - r, r) = P.block(0, r, r, n - r).transpose();
  }
  P.block<15, 15>(0, 0) = Phi * P.block<15, 15>(0, 0) * Phi.transpose() + Q;
  P = 0.5 * (P + P.transpose()).eval();
  if (Phi_out) *Phi_out = Phi;
  state.imu = x_new;
  state.imu_fej = fej_new;
  state.time = t_target;
  // Drop samples that no future propagation can need.
  while (buffer_.size() > 2 && buffer_[1].t < t_target - 0.5) buffer_.pop_front();
  return interpolate(t_target).w_m - x_new.b_g;
}

}  // namespace coopnav::vio
