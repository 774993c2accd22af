// The comparison method of Indelman et al. (IJRR 2012), section 7.3: a fixed-lag centralized smoother. One filter
// holds the errors (55) of every robot at the current time and at its past image times, (61)-(62):
//   X(t_k) = [X_I(t_k); X_II(t_k)],  X_i(t_k) = [X_i(t_k); X_i(t_{k-1}); ...; X_i(t_{k-w+1})],
// and the covariance of all of it, of dimension 15 w M (63). A multi-robot measurement with blocks at any of these
// time instances is then a standard EKF update of the augmented state, which corrects every robot and every clone:
// the optimal linearized solution the graph method (which updates only one robot, (76)-(78)) is compared with.
//
// Our choices: the clones are taken at the robots' image times (not at every IMU step); each robot keeps at most
// `window` clones (the oldest is marginalized: its rows and columns deleted); Q = 0 (formation.hpp), so the current
// blocks propagate as P_cc <- Phi P_cc Phi^T, P_c,clones <- Phi P_c,clones with the per-IMU-step Phi, accumulated and
// applied when the covariance is next needed (exact: with Q = 0 the product of the per-step Phi is the transition).
#pragma once

#include <Eigen/Dense>
#include <array>
#include <vector>

#include "coopnav/graph/inertial.hpp"

namespace coopnav::graph {

class FixedLagSmoother {
public:
  /// One 15-state block of the augmented state: robot `robot`'s current error (clone = false) or its error at the
  /// image at IMU step `step` (clone = true), with the navigation solution it is the error of.
  struct Block {
    int robot = 0;
    bool clone = false;
    long step = 0;
    NavState nav;
  };
  /// The part of a measurement z = sum_b H_b X_b + D v, v ~ N(0, R) that touches block `block` (an index into
  /// blocks()).
  struct Term {
    int block = 0;
    Eigen::MatrixXd H;
  };

  /// Robots 0..n-1 with their current solutions and covariances (independent at the start), at most `window`
  /// clones per robot.
  FixedLagSmoother(const std::vector<NavState>& nav, const std::vector<Matrix15d>& P0, int window);

  /// One IMU step of robot r: its current solution is now `nav` (the strapdown step), its error transition Phi.
  void propagate(int robot, const Matrix15d& Phi, const NavState& nav);
  /// Clones robot r's current error at IMU step `step` (a new block, fully correlated with the current one); when
  /// robot r then has more than `window` clones the oldest is marginalized. A second clone at the same step is
  /// ignored.
  void clone(int robot, long step);
  /// The block index of robot r's clone at `step`; throws std::out_of_range when the window does not contain it (the
  /// lag must be known a priori, section 7.3).
  int clone_block(int robot, long step) const;
  /// The block index of robot r's current error.
  int current_block(int robot) const { return robot; }

  /// The EKF update of the whole augmented state with z, its terms and the noise covariance D R D^T:
  /// K = P H^T (H P H^T + D R D^T)^-1, dX = K z - dX_extra, P <- P - K S K^T. Every block's solution is corrected
  /// with its part of dX (error-state reset, the conventions of formation.cpp: p -= dp, v -= dv,
  /// C <- exp([dpsi]x) C, d += dd, b += db). `bias_correction` (may be empty) is subtracted from K z first.
  /// Returns dX (15 per block, in the order of blocks() before the call).
  Eigen::VectorXd update(const Eigen::VectorXd& z, const std::vector<Term>& terms, const Eigen::MatrixXd& DRDt,
                         const Eigen::VectorXd& bias_correction = Eigen::VectorXd());
  /// K of the last update (rows: the augmented state, before the reset), for the tests.
  const Eigen::MatrixXd& last_gain() const { return last_gain_; }

  /// The augmented covariance (61) with the pending propagation applied.
  const Eigen::MatrixXd& covariance();
  const std::vector<Block>& blocks() const { return blocks_; }
  /// Robot r's current solution and the marginal covariance of its current error.
  const NavState& current(int robot) const { return blocks_[static_cast<std::size_t>(robot)].nav; }
  Matrix15d current_covariance(int robot);
  int clones(int robot) const;

  /// Applies the 15-state correction dX to a solution (the error-state reset).
  static NavState corrected(const NavState& nav, const Vector15d& dX);

private:
  void flush();
  void remove_block(int b);

  int window_;
  std::vector<Block> blocks_;           ///< robots' current blocks first (index = robot), then the clones
  Eigen::MatrixXd P_;                   ///< (61): 15 blocks().size() square
  std::vector<Matrix15d> pending_;      ///< per robot: Phi accumulated since the last flush
  Eigen::MatrixXd last_gain_;
};

}  // namespace coopnav::graph
