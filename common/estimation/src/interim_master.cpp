#include "interim_master.hpp"

#include <stdexcept>

namespace coopnav::estimation::detail {

std::optional<MasterTerms> master_terms(const MeasurementSample& m, const MeasurementModel& model,
                                        const Eigen::VectorXd& xa, const Eigen::MatrixXd& Pa,
                                        const Eigen::MatrixXd& Phia, const Eigen::VectorXd* xb,
                                        const Eigen::MatrixXd* Pb, const Eigen::MatrixXd* Phib,
                                        const Eigen::MatrixXd* Pi_ab, const GateFn& gate) {
  MasterTerms t;
  const bool relative = models::is_relative(m.kind);
  if (relative && (!xb || !Pb || !Phib || !Pi_ab)) {
    throw std::invalid_argument("interim master: relative measurement needs the landmark-message and Pi_ab");
  }
  t.lin = linearize(m, model, xa, relative ? xb : nullptr);  // (24a) r^a, (6) H~_a, H~_b
  const Eigen::MatrixXd& Ha = t.lin.Ht_a;
  const Eigen::MatrixXd& Hb = t.lin.Ht_b;
  // Phi^a is invertible (F^i invertible, see after (12c)); use an LU solve rather than an explicit inverse.
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu_a(Phia);

  if (!relative) {
    // Absolute: b := a, H~_a = 0. (24b) S = R + H~_b P^a H~_b^T.
    Eigen::MatrixXd S = Hb * Pa * Hb.transpose() + t.lin.R;
    S = 0.5 * (S + S.transpose());
    t.w = whiten(S, t.lin.r);
    if (!gate(OwnReading{S, t.lin.r, Hb, t.w.mahalanobis2})) return std::nullopt;  // H~_b = dh/dx_a here
    t.A_b = Phia.transpose() * Hb.transpose() * t.w.W;
    t.A_a = Eigen::MatrixXd::Zero(Phia.cols(), t.lin.r.size());
    // (24c) with b = a and H~_a = 0: Gamma_a = Gamma_b = (Phi^a)^-1 P^a H~_b^T S^-1/2.
    t.Gamma_b = lu_a.solve(Pa * Hb.transpose() * t.w.W);
    t.Gamma_a = t.Gamma_b;
    return t;
  }

  // P_ab^- = Phi^a Pi_ab Phi^bT (9).
  const Eigen::MatrixXd Pab = Phia * (*Pi_ab) * Phib->transpose();
  // (24b) S_ab = R + H~_a P^a H~_a^T + H~_b P^b H~_b^T - H~_a Phi^a Pi_ab Phi^bT H~_b^T - H~_b Phi^b Pi_ba Phi^aT H~_a^T.
  // (The paper prints the third term as H~_b^T P^b H~_b; it is H~_b P^b H~_b^T as in (17).)
  const Eigen::MatrixXd HaPabHbT = Ha * Pab * Hb.transpose();
  Eigen::MatrixXd S = t.lin.R + Ha * Pa * Ha.transpose() + Hb * (*Pb) * Hb.transpose() - HaPabHbT -
                      HaPabHbT.transpose();
  S = 0.5 * (S + S.transpose());
  t.w = whiten(S, t.lin.r);
  if (!gate(OwnReading{S, t.lin.r, Ha, t.w.mahalanobis2})) return std::nullopt;  // H~_a = -dh/dx_a

  t.A_b = Phib->transpose() * Hb.transpose() * t.w.W;  // Phi^bT H~_b^T S^-1/2
  t.A_a = Phia.transpose() * Ha.transpose() * t.w.W;   // Phi^aT H~_a^T S^-1/2
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu_b(*Phib);
  // (24c) Gamma_a = ((Phi^a)^-1 Phi^a Pi_ab Phi^bT H~_b^T - (Phi^a)^-1 P^a H~_a^T) S^-1/2
  //              = Pi_ab A_b - (Phi^a)^-1 P^a H~_a^T S^-1/2.
  t.Gamma_a = (*Pi_ab) * t.A_b - lu_a.solve(Pa * Ha.transpose() * t.w.W);
  // (24c) Gamma_b = ((Phi^b)^-1 P^b H~_b^T - Pi_ba Phi^aT H~_a^T) S^-1/2.
  t.Gamma_b = lu_b.solve((*Pb) * Hb.transpose() * t.w.W) - Pi_ab->transpose() * t.A_a;
  return t;
}

}  // namespace coopnav::estimation::detail
