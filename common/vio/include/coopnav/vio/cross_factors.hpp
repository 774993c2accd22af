// The cross-covariance factors of CEC-VIO (Zhu, Yang, Ren, Huang, "Cooperative Visual-Inertial Odometry",
// ICRA 2021, Sec. III; the split of Roumeliotis & Bekey and Kia et al.). Robot i never holds a cross-covariance
// P_ij; it keeps a factor sigma_ij, one row per entry of its own error state, such that
//   P_ij = sigma_ij sigma_ji^T                                                        (13)
// Everything robot i does alone to its state acts on its own factors alone, with no message:
//   propagation (12), (14):        sigma_ij <- Phi_i sigma_ij   (Phi_i = I outside the IMU block)
//   stochastic cloning (15):       sigma_ij <- [sigma_ij; J_i sigma_ij]
//   marginalization of a clone:    its rows of sigma_ij are dropped.
// At an update the centre reproduces every P_ij by (16), updates the joint state (17)-(19) and decomposes the new
// P_ij again by (13): sigma_ij = P_ij (at the robot with the lower id), sigma_ji = I (cec_vio.hpp).
// Storage: one factor per other robot, O(N) in the team size (bytes()).
#pragma once

#include <Eigen/Dense>
#include <cstddef>
#include <map>

#include "coopnav/vio/propagator.hpp"

namespace coopnav::vio {

class CrossFactors {
public:
  /// Factors of a robot whose error state has `rows` entries, correlated with no one yet (P_ij = 0).
  explicit CrossFactors(int rows = 0) : rows_(rows) {}

  int rows() const { return rows_; }
  /// sigma_ij; std::out_of_range if robot j has none.
  const Eigen::MatrixXd& of(int j) const { return sigma_.at(j); }
  bool has(int j) const { return sigma_.count(j) > 0; }
  const std::map<int, Eigen::MatrixXd>& all() const { return sigma_; }
  /// Sets sigma_ij (rows() rows, any number of columns). std::invalid_argument for wrong rows or non-finite entries.
  void set(int j, Eigen::MatrixXd sigma_ij);
  /// Robot j left the team: its factor goes.
  void erase(int j) { sigma_.erase(j); }

  /// (14): the IMU rows (first 15) of every factor <- Phi * them.
  void propagate(const Matrix15d& Phi);
  /// (15): appends the rows J * sigma_ij; J has rows() columns (state_helper.hpp clone_jacobian).
  void augment(const Eigen::MatrixXd& J);
  /// Drops rows [offset, offset + count) (marginalization of a clone).
  void drop_rows(int offset, int count);

  /// Bytes of factor entries held (doubles).
  std::size_t bytes() const;

private:
  int rows_;
  std::map<int, Eigen::MatrixXd> sigma_;
};

/// (13)/(16): P_ij = sigma_ij sigma_ji^T from robot i's and robot j's factors; zero (n_i x n_j) when neither holds
/// one. std::invalid_argument when only one does, or the factors' inner sizes differ.
Eigen::MatrixXd cross_covariance(const CrossFactors& i_side, int i, const CrossFactors& j_side, int j);

}  // namespace coopnav::vio
