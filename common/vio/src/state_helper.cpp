#include "coopnav/vio/state_helper.hpp"

#include <stdexcept>

namespace coopnav::vio {

Eigen::MatrixXd clone_jacobian(const State& state, int cam, const Eigen::Vector3d& w_hat) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(State::kCloneSize, state.size());
  J.block<3, 3>(0, state.imu_index() + State::kTheta).setIdentity();
  J.block<3, 3>(3, state.imu_index() + State::kPos).setIdentity();
  const int it = state.time_offset_index(cam);
  if (it >= 0) {
    J.block<3, 1>(0, it) = w_hat;
    J.block<3, 1>(3, it) = state.imu.v_G_I;
  }
  return J;
}

void augment_clone(State& state, int cam, double t_cam, const Eigen::Vector3d& w_hat) {
  const Eigen::MatrixXd J = clone_jacobian(state, cam, w_hat);
  const int n = state.size();
  Eigen::MatrixXd P_new(n + 6, n + 6);
  const Eigen::MatrixXd JP = J * state.P;  // 6 x n
  P_new.topLeftCorner(n, n) = state.P;
  P_new.bottomLeftCorner(6, n) = JP;
  P_new.topRightCorner(n, 6) = JP.transpose();
  P_new.bottomRightCorner(6, 6) = JP * J.transpose();
  state.P = std::move(P_new);
  Clone c;
  c.t_cam = t_cam;
  c.q_I_G = c.q_I_G_fej = state.imu.q_I_G;
  c.p_G_I = c.p_G_I_fej = state.imu.p_G_I;
  state.clones.push_back(c);
}

void marginalize_oldest_clone(State& state) {
  if (state.clones.empty()) return;
  const int i = state.clone_index(0);
  const int n = state.size();
  const int m = n - i - 6;  // rows after the removed block
  Eigen::MatrixXd P_new(n - 6, n - 6);
  P_new.topLeftCorner(i, i) = state.P.topLeftCorner(i, i);
  P_new.topRightCorner(i, m) = state.P.topRightCorner(i, m);
  P_new.bottomLeftCorner(m, i) = state.P.bottomLeftCorner(m, i);
  P_new.bottomRightCorner(m, m) = state.P.bottomRightCorner(m, m);
  state.P = std::move(P_new);
  state.clones.pop_front();
}

void ekf_update(State& state, const Eigen::MatrixXd& H, const Eigen::VectorXd& r, double sigma2) {
  if (H.cols() != state.size() || H.rows() != r.size()) throw std::invalid_argument("ekf_update: sizes");
  if (H.rows() == 0) return;
  const Eigen::MatrixXd PHt = state.P * H.transpose();
  Eigen::MatrixXd S = H * PHt;
  S.diagonal().array() += sigma2;
  const Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success) throw std::runtime_error("ekf_update: S not positive definite");
  const Eigen::MatrixXd Kt = llt.solve(PHt.transpose());  // K^T = S^-1 H P
  const Eigen::VectorXd dx = Kt.transpose() * r;
  state.P -= PHt * Kt;  // P - K S K^T = P - P H^T S^-1 H P
  state.P = 0.5 * (state.P + state.P.transpose()).eval();
  state.boxplus(dx);
}

}  // namespace coopnav::vio
