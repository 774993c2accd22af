#include "coopnav/graph/error_ledger.hpp"

#include <stdexcept>
#include <string>

namespace coopnav::graph {

int ErrorLedger::add_source(const Eigen::MatrixXd& cov) {
  if (cov.rows() != cov.cols() || cov.rows() == 0) throw std::invalid_argument("ErrorLedger: a source covariance must be square");
  source_cov_.push_back(cov);
  return static_cast<int>(source_cov_.size()) - 1;
}

ErrorLedger::Node ErrorLedger::add_root(const Eigen::MatrixXd& P0) {
  const int s = add_source(P0);
  coefficients_.push_back({{s, Eigen::MatrixXd::Identity(P0.rows(), P0.rows())}});
  dims_.push_back(static_cast<int>(P0.rows()));
  return static_cast<Node>(coefficients_.size()) - 1;
}

ErrorLedger::Node ErrorLedger::add_transition(Node a, const Eigen::MatrixXd& Phi, const Eigen::MatrixXd& Q) {
  if (Phi.cols() != dim(a) || Q.rows() != Phi.rows() || Q.cols() != Phi.rows()) {
    throw std::invalid_argument("ErrorLedger::add_transition: Phi must be n_b x " + std::to_string(dim(a)) + ", Q n_b x n_b");
  }
  std::map<int, Eigen::MatrixXd> c;
  for (const auto& [s, A] : coefficients_[static_cast<std::size_t>(a)]) c[s] = Phi * A;
  if (!Q.isZero(0.0)) c[add_source(Q)] = Eigen::MatrixXd::Identity(Q.rows(), Q.rows());
  coefficients_.push_back(std::move(c));
  dims_.push_back(static_cast<int>(Phi.rows()));
  return static_cast<Node>(coefficients_.size()) - 1;
}

ErrorLedger::Node ErrorLedger::add_update(const std::vector<std::pair<Node, Eigen::MatrixXd>>& parents,
                                          const std::vector<std::pair<Eigen::MatrixXd, Eigen::MatrixXd>>& noises) {
  if (parents.empty()) throw std::invalid_argument("ErrorLedger::add_update: no parent");
  const Eigen::Index n = parents.front().second.rows();
  std::map<int, Eigen::MatrixXd> c;
  for (const auto& [a, W] : parents) {
    if (W.rows() != n || W.cols() != dim(a)) throw std::invalid_argument("ErrorLedger::add_update: weight of the wrong size");
    for (const auto& [s, A] : coefficients_[static_cast<std::size_t>(a)]) {
      auto it = c.find(s);
      if (it == c.end()) c.emplace(s, W * A);
      else it->second += W * A;
    }
  }
  for (const auto& [G, R] : noises) {
    if (G.rows() != n || G.cols() != R.rows()) throw std::invalid_argument("ErrorLedger::add_update: noise gain of the wrong size");
    c[add_source(R)] = G;
  }
  coefficients_.push_back(std::move(c));
  dims_.push_back(static_cast<int>(n));
  return static_cast<Node>(coefficients_.size()) - 1;
}

Eigen::MatrixXd ErrorLedger::covariance(Node c, Node d) const {
  const auto& Ac = coefficients_.at(static_cast<std::size_t>(c));
  const auto& Ad = coefficients_.at(static_cast<std::size_t>(d));
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(dim(c), dim(d));
  for (const auto& [s, A] : Ac) {
    auto it = Ad.find(s);
    if (it != Ad.end()) out += A * source_cov_[static_cast<std::size_t>(s)] * it->second.transpose();
  }
  return out;
}

}  // namespace coopnav::graph
