// Seeded random matrices of the VIO tests (models::Rng), and the relative difference they compare with.
#pragma once

#include <Eigen/Dense>
#include <algorithm>

#include "coopnav/models/random.hpp"

namespace coopnav::vio_test {

/// rows x cols of independent N(0, 1), filled column by column.
inline Eigen::MatrixXd randn(models::Rng& rng, int rows, int cols) {
  Eigen::MatrixXd A(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) A(i, j) = rng.normal();
  return A;
}

/// scale * (A A^T / n + floor I), A = randn(n, n): symmetric positive definite, eigenvalues >= floor * scale.
inline Eigen::MatrixXd random_spd(models::Rng& rng, int n, double scale, double floor) {
  const Eigen::MatrixXd A = randn(rng, n, n);
  Eigen::MatrixXd P = scale * (A * A.transpose() / n);
  P.diagonal().array() += floor * scale;
  return P;
}

/// |a - b| / |b| (Frobenius).
inline double rel(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / std::max(1e-300, b.norm());
}

}  // namespace coopnav::vio_test
