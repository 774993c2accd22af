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

namespace {

bool is_square_upper_triangular(const Eigen::MatrixXd& H) {
  if (H.rows() != H.cols()) return false;
  for (Eigen::Index c = 0; c < H.cols(); ++c)
    if (!H.col(c).tail(H.rows() - c - 1).isZero(0.0)) return false;
  return true;
}

}  // namespace

Eigen::VectorXd ekf_update(State& state, const Eigen::MatrixXd& H, const Eigen::VectorXd& r, double sigma2) {
  const Eigen::Index n = state.size(), m = H.rows();
  if (H.cols() != n || m != r.size()) throw std::invalid_argument("ekf_update: sizes");
  if (m == 0) return Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd HP(m, n), S(m, m);
  if (is_square_upper_triangular(H)) {
    const auto U = H.triangularView<Eigen::Upper>();
    HP.noalias() = U * state.P;
    S.noalias() = HP * U.transpose();
  } else {
    HP.noalias() = H * state.P;
    S.noalias() = HP * H.transpose();
  }
  S.diagonal().array() += sigma2;
  const Eigen::LLT<Eigen::MatrixXd> llt(S);  // reads S's lower triangle
  if (llt.info() != Eigen::Success) throw std::runtime_error("ekf_update: S not positive definite");
  llt.matrixL().solveInPlace(HP);  // W = L^-1 H P
  const Eigen::VectorXd dx = HP.transpose() * llt.matrixL().solve(r);  // K r = P H^T S^-1 r
  state.P.selfadjointView<Eigen::Lower>().rankUpdate(HP.transpose(), -1.0);  // P - P H^T S^-1 H P
  state.P.triangularView<Eigen::StrictlyUpper>() = state.P.transpose();
  state.boxplus(dx);
  return dx;
}

}  // namespace coopnav::vio
