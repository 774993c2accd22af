// Internal: the interim master's computations shared by Algorithms 2 and 3 (Kia et al.):
// (24a)/(31a) r^a, (24b)/(31b) S_ab, (24c)/(31c) Gamma_a and Gamma_b, and the two factors
// A_b := Phi^bT H~_b^T S^-1/2 and A_a := Phi^aT H~_a^T S^-1/2 of (25)/(26)/(31d).
#pragma once

#include <functional>
#include <optional>
#include <stdexcept>

#include "coopnav/estimation/common.hpp"

namespace coopnav::estimation::detail {

/// The master's gate on its own reading: RobotFilter::gate_own (true: use it).
using GateFn = std::function<bool(const OwnReading& reading)>;

struct MasterTerms {
  Linearization lin;
  Whitened w;
  Eigen::MatrixXd A_a;      ///< Phi^aT H~_a^T S^-1/2 (zero for absolute)
  Eigen::MatrixXd A_b;      ///< Phi^bT H~_b^T S^-1/2
  Eigen::MatrixXd Gamma_a;  ///< (24c)
  Eigen::MatrixXd Gamma_b;  ///< (24c); == Gamma_a for absolute measurements
};

/// Own (a) and landmark (b) quantities; for absolute kinds pass b == nullptr quantities (xb, Pb, Phib, Pi_ab null).
/// Returns nullopt if the gate rejects.
std::optional<MasterTerms> master_terms(const MeasurementSample& m, const MeasurementModel& model,
                                        const Eigen::VectorXd& xa, const Eigen::MatrixXd& Pa,
                                        const Eigen::MatrixXd& Phia, const Eigen::VectorXd* xb,
                                        const Eigen::MatrixXd* Pb, const Eigen::MatrixXd* Phib,
                                        const Eigen::MatrixXd* Pi_ab, const GateFn& gate);

/// (27c)/(33c) Pi -= G1 G2^T for the small blocks of one pair (n^j x n_z times n_z x n^l).
/// Same arithmetic, in the same order, as Eigen's `Pi.noalias() -= G1 * G2.transpose()` for these sizes (its
/// coefficient-based lazy product: each coefficient is the sum over k = 0.. of G1(r,k) G2(c,k), accumulated from
/// 0 in ascending k, then subtracted), so the results are bit for bit those of that expression, but without its
/// per-call dispatch on dynamic sizes, which cost ~570 instructions per 3x3 block (callgrind, BENCHMARKS.md).
template <int Rows, int Cols, int Depth>
inline void subtract_outer_fixed(double* out, const double* a, const double* b, Eigen::Index rows, Eigen::Index cols,
                                 Eigen::Index depth) {
  const Eigen::Index R = Rows > 0 ? Rows : rows, C = Cols > 0 ? Cols : cols, D = Depth > 0 ? Depth : depth;
  for (Eigen::Index c = 0; c < C; ++c) {
    for (Eigen::Index r = 0; r < R; ++r) {
      double s = 0.0;
      for (Eigen::Index k = 0; k < D; ++k) s += a[r + k * R] * b[c + k * C];
      out[r + c * R] -= s;
    }
  }
}

inline void subtract_outer(Eigen::MatrixXd& pi, const Eigen::MatrixXd& g1, const Eigen::MatrixXd& g2) {
  const Eigen::Index rows = g1.rows(), cols = g2.rows(), depth = g1.cols();
  if (pi.rows() != rows || pi.cols() != cols || g2.cols() != depth) {
    throw std::invalid_argument("subtract_outer: sizes do not match");
  }
  double* out = pi.data();
  const double* a = g1.data();
  const double* b = g2.data();
  if (rows == 3 && cols == 3) {  // planar robots: unrolled by the compiler for n_z = 1, 2, 3
    if (depth == 3) return subtract_outer_fixed<3, 3, 3>(out, a, b, rows, cols, depth);
    if (depth == 2) return subtract_outer_fixed<3, 3, 2>(out, a, b, rows, cols, depth);
    if (depth == 1) return subtract_outer_fixed<3, 3, 1>(out, a, b, rows, cols, depth);
  }
  subtract_outer_fixed<0, 0, 0>(out, a, b, rows, cols, depth);
}

}  // namespace coopnav::estimation::detail
