// The brute-force reference for the cross-covariances of Indelman et al. (IJRR 2012): every node of the graph
// (section 3.3) is a linear function of independent zero-mean sources - the initial errors of each robot, the
// process noise omega of each transition (22), the measurement noise v of each update (23):
//   X_a = sum_s A_{a,s} xi_s,   so   E[X_c X_d^T] = sum_s A_{c,s} Cov(xi_s) A_{d,s}^T
// exactly, for any schedule, any robots and any time instances. It keeps every coefficient (memory grows with the
// history), so it is the oracle the on-demand graph calculation (Algorithms 1-3) is tested against, and the exact
// cross-covariance of an augmented covariance over all the involved time instances.
#pragma once

#include <Eigen/Dense>
#include <map>
#include <utility>
#include <vector>

namespace coopnav::graph {

class ErrorLedger {
public:
  using Node = int;

  /// A node with an error of its own, independent of everything before: X = xi, Cov(xi) = P0.
  Node add_root(const Eigen::MatrixXd& P0);
  /// (22): X_b = Phi X_a + omega, Cov(omega) = Q (omega independent of everything before; Q may be zero).
  Node add_transition(Node a, const Eigen::MatrixXd& Phi, const Eigen::MatrixXd& Q);
  /// (23)-(24): X_alpha = sum_i W_i X_{beta_i} + sum_i G_i v_i, with W_i the arc weights (I - K H_q for the updated
  /// robot, -K H_i for the others) and G_i = -K D_i, v_i independent with Cov(v_i) = R_i.
  Node add_update(const std::vector<std::pair<Node, Eigen::MatrixXd>>& weighted_parents,
                  const std::vector<std::pair<Eigen::MatrixXd, Eigen::MatrixXd>>& noise_gain_and_cov);
  /// E[X_c X_d^T].
  Eigen::MatrixXd covariance(Node c, Node d) const;
  int dim(Node a) const { return dims_.at(static_cast<std::size_t>(a)); }
  std::size_t nodes() const { return coefficients_.size(); }

private:
  int add_source(const Eigen::MatrixXd& cov);
  std::vector<Eigen::MatrixXd> source_cov_;
  std::vector<int> dims_;
  std::vector<std::map<int, Eigen::MatrixXd>> coefficients_;  ///< node -> (source -> A_{node,source})
};

}  // namespace coopnav::graph
