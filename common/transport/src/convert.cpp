#include "coopnav/transport/convert.hpp"

#include <stdexcept>
#include <string>

namespace coopnav::transport {

bool well_formed(const msg::Matrix& m) {
  return static_cast<unsigned long long>(m.rows()) * m.cols() == m.data().size();
}

Eigen::MatrixXd to_eigen(const msg::Matrix& m) {
  if (!well_formed(m)) {
    throw std::invalid_argument("Matrix of " + std::to_string(m.rows()) + "x" +
                                std::to_string(m.cols()) + " carries " +
                                std::to_string(m.data().size()) + " values");
  }
  return Eigen::Map<const Eigen::MatrixXd>(m.data().data(), m.rows(), m.cols());
}

msg::Matrix to_msg(const Eigen::MatrixXd& m) {
  msg::Matrix out;
  out.rows(static_cast<uint32_t>(m.rows()));
  out.cols(static_cast<uint32_t>(m.cols()));
  out.data().assign(m.data(), m.data() + m.size());
  return out;
}

Eigen::VectorXd to_eigen(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

std::vector<double> to_std(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

}  // namespace coopnav::transport
