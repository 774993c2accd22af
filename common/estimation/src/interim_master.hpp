// Internal: the interim master's computations shared by Algorithms 2 and 3 (Kia et al.):
// (24a)/(31a) r^a, (24b)/(31b) S_ab, (24c)/(31c) Gamma_a and Gamma_b, and the two factors
// A_b := Phi^bT H~_b^T S^-1/2 and A_a := Phi^aT H~_a^T S^-1/2 of (25)/(26)/(31d).
#pragma once

#include <optional>

#include "coopnav/estimation/common.hpp"

namespace coopnav::estimation::detail {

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
                                        const Eigen::MatrixXd* Pi_ab, Gate& gate);

}  // namespace coopnav::estimation::detail
