#include "coopnav/graph/fixed_lag_smoother.hpp"

#include "coopnav/graph/three_view_update.hpp"

#include <Eigen/Geometry>
#include <stdexcept>
#include <string>

namespace coopnav::graph {

namespace {
using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using I = ErrorIndex;
constexpr Index kN = ErrorIndex::kDim;
}  // namespace

FixedLagSmoother::FixedLagSmoother(const std::vector<NavState>& nav, const std::vector<Matrix15d>& P0, int window)
    : window_(window) {
  if (nav.size() != P0.size() || nav.empty()) throw std::invalid_argument("FixedLagSmoother: one solution and P0 per robot");
  if (window < 1) throw std::invalid_argument("FixedLagSmoother: the window must hold at least one clone");
  const auto n = static_cast<Index>(nav.size());
  P_ = MatrixXd::Zero(kN * n, kN * n);
  for (std::size_t r = 0; r < nav.size(); ++r) {
    blocks_.push_back({static_cast<int>(r), false, 0, nav[r]});
    P_.block(kN * static_cast<Index>(r), kN * static_cast<Index>(r), kN, kN) = P0[r];
    pending_.push_back(Matrix15d::Identity());
  }
}

void FixedLagSmoother::propagate(int robot, const Matrix15d& Phi, const NavState& nav) {
  const auto r = static_cast<std::size_t>(robot);
  pending_[r] = Phi * pending_[r];
  blocks_[r].nav = nav;
}

void FixedLagSmoother::flush() {
  // P_cc <- Phi P_cc Phi^T and P_c,other <- Phi P_c,other: the rows of the current block, then its columns.
  for (std::size_t r = 0; r < pending_.size(); ++r) {
    if (pending_[r].isIdentity(0.0)) continue;
    const Index o = kN * static_cast<Index>(r);
    const MatrixXd rows = pending_[r] * P_.middleRows(o, kN);
    P_.middleRows(o, kN) = rows;
    const MatrixXd cols = P_.middleCols(o, kN) * pending_[r].transpose();
    P_.middleCols(o, kN) = cols;
    pending_[r].setIdentity();
  }
  P_ = 0.5 * (P_ + P_.transpose()).eval();
}

const MatrixXd& FixedLagSmoother::covariance() {
  flush();
  return P_;
}

Matrix15d FixedLagSmoother::current_covariance(int robot) {
  flush();
  const Index o = kN * robot;
  return P_.block(o, o, kN, kN);
}

int FixedLagSmoother::clones(int robot) const {
  int n = 0;
  for (const Block& b : blocks_) n += (b.clone && b.robot == robot) ? 1 : 0;
  return n;
}

int FixedLagSmoother::clone_block(int robot, long step) const {
  for (std::size_t b = 0; b < blocks_.size(); ++b)
    if (blocks_[b].clone && blocks_[b].robot == robot && blocks_[b].step == step) return static_cast<int>(b);
  throw std::out_of_range("FixedLagSmoother: robot " + std::to_string(robot) + " has no clone at IMU step " + std::to_string(step) +
                          " in its lag window of " + std::to_string(window_) +
                          " images (a fixed-lag smoother needs the measurement schedule a priori, section 7.3)");
}

void FixedLagSmoother::remove_block(int b) {
  // Marginalization of a Gaussian: delete the block's rows and columns.
  const Index n = P_.rows(), o = kN * b, tail = n - o - kN;
  MatrixXd Q(n - kN, n - kN);
  Q.topLeftCorner(o, o) = P_.topLeftCorner(o, o);
  Q.topRightCorner(o, tail) = P_.topRightCorner(o, tail);
  Q.bottomLeftCorner(tail, o) = P_.bottomLeftCorner(tail, o);
  Q.bottomRightCorner(tail, tail) = P_.bottomRightCorner(tail, tail);
  P_ = std::move(Q);
  blocks_.erase(blocks_.begin() + b);
}

void FixedLagSmoother::clone(int robot, long step) {
  for (const Block& b : blocks_)
    if (b.clone && b.robot == robot && b.step == step) return;
  flush();
  const Index n = P_.rows(), o = kN * robot;
  P_.conservativeResize(n + kN, n + kN);
  P_.bottomLeftCorner(kN, n) = P_.block(o, 0, kN, n);
  P_.topRightCorner(n, kN) = P_.block(0, o, n, kN);
  P_.bottomRightCorner(kN, kN) = P_.block(o, o, kN, kN);
  blocks_.push_back({robot, true, step, blocks_[static_cast<std::size_t>(robot)].nav});
  if (clones(robot) > window_) {
    for (std::size_t b = 0; b < blocks_.size(); ++b)
      if (blocks_[b].clone && blocks_[b].robot == robot) {  // the oldest: clones are appended in time order
        remove_block(static_cast<int>(b));
        break;
      }
  }
}

NavState FixedLagSmoother::corrected(const NavState& nav, const Vector15d& dX) { return corrected_solution(nav, dX); }

VectorXd FixedLagSmoother::update(const VectorXd& z, const std::vector<Term>& terms, const MatrixXd& DRDt,
                                  const VectorXd& bias_correction) {
  flush();
  const Index n = P_.rows(), m = z.size();
  // P H^T (n x m) and H P H^T from the touched blocks only.
  MatrixXd PHt = MatrixXd::Zero(n, m);
  for (const Term& t : terms) {
    if (t.H.rows() != m || t.H.cols() != kN) throw std::invalid_argument("FixedLagSmoother: H blocks must be m x 15");
    PHt += P_.middleCols(kN * t.block, kN) * t.H.transpose();
  }
  MatrixXd S = DRDt;
  for (const Term& t : terms) S += t.H * PHt.middleRows(kN * t.block, kN);
  S = 0.5 * (S + S.transpose()).eval();
  const Eigen::LDLT<MatrixXd> ldlt(S);
  last_gain_ = ldlt.solve(PHt.transpose()).transpose();  // K = P H^T S^-1
  VectorXd dX = last_gain_ * z;
  if (bias_correction.size() == dX.size()) dX -= bias_correction;
  // P <- P - K S K^T = P - K (P H^T)^T.
  P_ -= last_gain_ * PHt.transpose();
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  for (std::size_t b = 0; b < blocks_.size(); ++b)
    blocks_[b].nav = corrected(blocks_[b].nav, dX.segment<15>(kN * static_cast<Index>(b)));
  return dX;
}

}  // namespace coopnav::graph
