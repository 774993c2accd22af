// Central-difference Jacobian checker (the GTSAM / Basalt habit: every analytic Jacobian is compared
// against numeric differentiation through the same retraction and the same error (difference) the filter uses).
//
//   auto r = test_jacobian("d_h_d_xa relative_pose", J, [&](const Eigen::VectorXd& x) { return h(x); }, x0,
//                          JacobianCheckOptions{}.with_difference(residual));
//   EXPECT_TRUE(r.ok(1e-6)) << r.report;
//
// Numeric column j = diff(f(retract(x0, +eps e_j)), f(retract(x0, -eps e_j))) / (2 eps).
// With diff = the wrapped residual, outputs that cross +-pi are differenced correctly.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>
#include <string>

namespace coopnav::models {

using VectorFunction = std::function<Eigen::VectorXd(const Eigen::VectorXd&)>;
/// a (-) b in the output's tangent space (e.g. MeasurementModel::residual, MotionModel::difference).
using DifferenceFunction = std::function<Eigen::VectorXd(const Eigen::VectorXd& a, const Eigen::VectorXd& b)>;
/// x (+) delta on the input (default: x + delta, right for planar poses since f wraps its angles).
using RetractFunction = std::function<Eigen::VectorXd(const Eigen::VectorXd& x, const Eigen::VectorXd& delta)>;

struct JacobianCheckOptions {
  double eps = 1e-6;             ///< central-difference step
  DifferenceFunction difference;  ///< empty: a - b
  RetractFunction retract;        ///< empty: x + delta

  JacobianCheckOptions& with_difference(DifferenceFunction d) { difference = std::move(d); return *this; }
  JacobianCheckOptions& with_retract(RetractFunction r) { retract = std::move(r); return *this; }
  JacobianCheckOptions& with_eps(double e) { eps = e; return *this; }
};

struct JacobianCheckResult {
  std::string name;
  Eigen::MatrixXd analytic;
  Eigen::MatrixXd numeric;
  double max_abs_error = 0.0;  ///< max_ij |J - J_num|
  double max_rel_error = 0.0;  ///< max_abs_error / max(max_ij |J_num|, 1): relative to the matrix scale
  bool size_ok = true;         ///< J has the size of the numeric Jacobian
  std::string report;          ///< human-readable summary (both matrices) for test failure messages

  bool ok(double abs_tol, double rel_tol = -1.0) const {
    if (!size_ok) return false;
    if (max_abs_error <= abs_tol) return true;
    return rel_tol >= 0.0 && max_rel_error <= rel_tol;
  }
};

/// Compares J with the central-difference Jacobian of f at x0 (see the file comment).
inline JacobianCheckResult test_jacobian(const std::string& name, const Eigen::MatrixXd& J, const VectorFunction& f,
                                         const Eigen::VectorXd& x0, const JacobianCheckOptions& options = {}) {
  const auto diff = options.difference
                        ? options.difference
                        : DifferenceFunction([](const Eigen::VectorXd& a, const Eigen::VectorXd& b) -> Eigen::VectorXd {
                            return a - b;
                          });
  const auto retract = options.retract
                           ? options.retract
                           : RetractFunction([](const Eigen::VectorXd& x, const Eigen::VectorXd& d) -> Eigen::VectorXd {
                               return x + d;
                             });
  JacobianCheckResult r;
  r.name = name;
  r.analytic = J;
  const Eigen::Index n = x0.size();
  const Eigen::Index m = f(x0).size();
  r.numeric.setZero(m, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    Eigen::VectorXd delta = Eigen::VectorXd::Zero(n);
    delta(j) = options.eps;
    const Eigen::VectorXd fp = f(retract(x0, delta));
    const Eigen::VectorXd fm = f(retract(x0, -delta));
    r.numeric.col(j) = diff(fp, fm) / (2.0 * options.eps);
  }
  std::ostringstream os;
  os << "Jacobian check '" << name << "' at x0 = [" << x0.transpose() << "]\n";
  if (J.rows() != m || J.cols() != n) {
    r.size_ok = false;
    r.max_abs_error = r.max_rel_error = INFINITY;
    os << "  size mismatch: analytic " << J.rows() << "x" << J.cols() << ", numeric " << m << "x" << n << "\n";
  } else if (m * n > 0) {
    r.max_abs_error = (J - r.numeric).cwiseAbs().maxCoeff();
    r.max_rel_error = r.max_abs_error / std::max(r.numeric.cwiseAbs().maxCoeff(), 1.0);
  }
  os << "  max abs error " << r.max_abs_error << ", max rel error " << r.max_rel_error << "\n"
     << "  analytic:\n" << J << "\n  numeric:\n" << r.numeric << "\n";
  r.report = os.str();
  return r;
}

}  // namespace coopnav::models
