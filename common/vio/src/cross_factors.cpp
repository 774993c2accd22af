#include "coopnav/vio/cross_factors.hpp"

#include <stdexcept>
#include <string>
#include <vector>

namespace coopnav::vio {

void CrossFactors::set(int j, Eigen::MatrixXd sigma_ij) {
  if (sigma_ij.rows() != rows_)
    throw std::invalid_argument("cross factor for robot " + std::to_string(j) + ": " +
                                std::to_string(sigma_ij.rows()) + " rows, the state has " + std::to_string(rows_));
  if (!sigma_ij.allFinite()) throw std::invalid_argument("cross factor for robot " + std::to_string(j) + ": not finite");
  sigma_[j] = std::move(sigma_ij);
}

void CrossFactors::propagate(const Matrix15d& Phi) {
  for (auto& [j, s] : sigma_) s.topRows<15>() = (Phi * s.topRows<15>()).eval();
}

void CrossFactors::augment(const Eigen::MatrixXd& J) {
  if (J.cols() != rows_) throw std::invalid_argument("CrossFactors::augment: J has " + std::to_string(J.cols()) +
                                                     " columns, the state " + std::to_string(rows_));
  for (auto& [j, s] : sigma_) {
    Eigen::MatrixXd out(rows_ + J.rows(), s.cols());
    out.topRows(rows_) = s;
    out.bottomRows(J.rows()) = J * s;
    s = std::move(out);
  }
  rows_ += static_cast<int>(J.rows());
}

void CrossFactors::drop_rows(int offset, int count) {
  if (offset < 0 || count < 0 || offset + count > rows_) throw std::invalid_argument("CrossFactors::drop_rows: range");
  const int after = rows_ - offset - count;
  for (auto& [j, s] : sigma_) {
    Eigen::MatrixXd out(rows_ - count, s.cols());
    out.topRows(offset) = s.topRows(offset);
    out.bottomRows(after) = s.bottomRows(after);
    s = std::move(out);
  }
  rows_ -= count;
}

std::size_t CrossFactors::bytes() const {
  std::size_t b = 0;
  for (const auto& [j, s] : sigma_) b += static_cast<std::size_t>(s.size()) * sizeof(double);
  return b;
}

namespace {

/// The position k of the single 1 when row r of B is the unit vector e_k, else -1.
Eigen::Index unit_row(const Eigen::MatrixXd& B, Eigen::Index r) {
  Eigen::Index k = -1;
  for (Eigen::Index c = 0; c < B.cols(); ++c) {
    const double v = B(r, c);
    if (v == 0.0) continue;
    if (v != 1.0 || k >= 0) return -1;
    k = c;
  }
  return k;
}

/// A B^T. Most rows of a factor are unit rows: sigma_ji = I at the decomposition (13), and only its IMU rows (14)
/// and the rows of new clones (15) change until the next one. A unit row e_k of B gives the column A(:, k) of the
/// product, copied (+ 0.0: as the sum of products would, -0 becomes 0); the other rows go through one product.
/// The same numbers as the full product, in about a fifth of the time for the team factors of CEC-VIO.
Eigen::MatrixXd times_transpose(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  std::vector<Eigen::Index> dense, unit_of(static_cast<std::size_t>(B.rows()));
  for (Eigen::Index r = 0; r < B.rows(); ++r) {
    unit_of[static_cast<std::size_t>(r)] = unit_row(B, r);
    if (unit_of[static_cast<std::size_t>(r)] < 0) dense.push_back(r);
  }
  Eigen::MatrixXd out(A.rows(), B.rows());
  if (!dense.empty()) {
    const Eigen::MatrixXd B_dense = B(dense, Eigen::all);
    Eigen::MatrixXd prod(A.rows(), B_dense.rows());
    prod.noalias() = A * B_dense.transpose();
    for (std::size_t d = 0; d < dense.size(); ++d) out.col(dense[d]) = prod.col(static_cast<Eigen::Index>(d));
  }
  for (Eigen::Index r = 0; r < B.rows(); ++r) {
    const Eigen::Index k = unit_of[static_cast<std::size_t>(r)];
    if (k >= 0) out.col(r) = A.col(k).array() + 0.0;
  }
  return out;
}

}  // namespace

Eigen::MatrixXd cross_covariance(const CrossFactors& fi, int i, const CrossFactors& fj, int j) {
  const bool a = fi.has(j), b = fj.has(i);
  if (!a && !b) return Eigen::MatrixXd::Zero(fi.rows(), fj.rows());
  if (a != b)
    throw std::invalid_argument("cross covariance " + std::to_string(i) + "-" + std::to_string(j) +
                                ": only robot " + std::to_string(a ? i : j) + " holds a factor");
  const auto& s_ij = fi.of(j);
  const auto& s_ji = fj.of(i);
  if (s_ij.cols() != s_ji.cols())
    throw std::invalid_argument("cross covariance " + std::to_string(i) + "-" + std::to_string(j) +
                                ": factors of inner size " + std::to_string(s_ij.cols()) + " and " +
                                std::to_string(s_ji.cols()));
  // (13): P_ij = sigma_ij sigma_ji^T, with the unit rows on the right (the factor of the robot with the higher id).
  if (i < j) return times_transpose(s_ij, s_ji);
  return times_transpose(s_ji, s_ij).transpose();
}

}  // namespace coopnav::vio
