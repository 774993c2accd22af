#include "coopnav/vio/cross_factors.hpp"

#include <stdexcept>
#include <string>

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
  return s_ij * s_ji.transpose();  // (13)
}

}  // namespace coopnav::vio
