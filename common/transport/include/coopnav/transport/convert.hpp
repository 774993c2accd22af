// The one place where IDL sequences and Eigen matrices meet (DESIGN.md: "one vocabulary").
// Every other file converts through these functions.
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "Common.h"

namespace coopnav::transport {

/// Column-major copy. Throws std::invalid_argument if rows * cols != data.size().
Eigen::MatrixXd to_eigen(const msg::Matrix& m);
/// Column-major copy of any Eigen matrix expression.
msg::Matrix to_msg(const Eigen::MatrixXd& m);

Eigen::VectorXd to_eigen(const std::vector<double>& v);
std::vector<double> to_std(const Eigen::VectorXd& v);

/// True when the matrix is well formed: rows * cols == data.size() (no throw).
bool well_formed(const msg::Matrix& m);

}  // namespace coopnav::transport
