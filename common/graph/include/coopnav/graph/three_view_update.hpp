// One update of robot q with the three-view measurement (79)-(89) of a partner's images at t1 < t2 and q's own at
// t3 (Indelman et al., IJRR 2012): the linearization (88)-(89) at the three navigation solutions, the gain for q
// alone (76)-(78) with the cross-covariances the caller computed (the graph, section 4, or zeros), the correction
// of q's error (the plain EKF, or iterated on q's state), and the errors-in-variables bias compensation (formation.hpp
// explains the bias). The in-process formation and the graph agent node both call it, so that a team of nodes over
// a Bus computes the same numbers as the in-process simulation.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <vector>

#include "coopnav/graph/cooperative_graph.hpp"
#include "coopnav/graph/three_view.hpp"

namespace coopnav::graph {

struct ThreeViewUpdateOptions {
  PinholeCamera camera;
  double pixel_sigma = 1.0;
  int iterations = 1;             ///< 1: the plain EKF; more: iterated on q's state (formation.hpp)
  bool bias_compensation = true;  ///< subtract the estimated E[K(v) z(v)]
  /// Diagnostics (formation.hpp, FormationConfig::linear_measurement); 2 and 3 need `truth`.
  int linear_measurement = 0;
};

/// The truth of the three views, for the diagnostics only.
struct ThreeViewTruth {
  std::array<NavState, 3> views;  ///< views 1, 2 (the partner's), 3 (q's)
  ThreeViewFeatures clean;        ///< the same features without pixel noise
};

struct ThreeViewUpdate {
  std::vector<UpdateInput> inputs;  ///< [0]: q at t3, [1], [2]: the partner at t1, t2 (H_i, D_i, R_i of (10))
  Eigen::MatrixXd K;                ///< (76)-(78), the last linearization's
  Eigen::VectorXd z;                ///< the residual the correction used
  Vector15d correction = Vector15d::Zero();         ///< K z minus the bias compensation (q's error estimate)
  Vector15d bias_compensation = Vector15d::Zero();  ///< subtracted from K z
  int iterations = 0;                               ///< linearizations used
  double innovation_nis = 0.0;  ///< z^T P_z^-1 z, P_z with every cross term passed in
};

/// nodes = {q's information set at t3, the partner's at t1, at t2}; P their covariances; cross[i][j] = E[X_i X_j^T]
/// (i != j; zeros to neglect them); partner = the partner's navigation solutions at t1, t2; prior = q's at t3;
/// features matched across the views (view 1 first).
ThreeViewUpdate three_view_update(const std::array<NodeId, 3>& nodes, const std::vector<Eigen::MatrixXd>& P,
                                  const std::vector<std::vector<Eigen::MatrixXd>>& cross,
                                  const std::array<NavState, 2>& partner, const NavState& prior,
                                  const ThreeViewFeatures& features, const ThreeViewUpdateOptions& options,
                                  const ThreeViewTruth* truth = nullptr);

/// The corrected solution: X estimates est - true (P, V), C_true = exp([dPsi]x) C_est, dd = d_true - d_est,
/// db = b_true - b_est, so the correction removes it.
NavState corrected_solution(const NavState& prior, const Vector15d& dX);

/// The smoother's counterpart (section 7.3): sigma^2 times the errors-in-variables mean of the correction of the
/// whole augmented state, for blocks blk of the three views, linearized at `at` (three_view_update.cpp).
Eigen::VectorXd smoother_bias_mean(const Eigen::MatrixXd& P, const std::array<int, 3>& blk,
                                   const std::array<NavState, 3>& at, const PinholeCamera& camera,
                                   const ThreeViewFeatures& features, double s2);

}  // namespace coopnav::graph
