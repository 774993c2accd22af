#include "coopnav/estimation/covariance_intersection.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "coopnav/models/angles.hpp"
#include "coopnav/models/pose2.hpp"

namespace coopnav::estimation {

double minimize_on_interval(const std::function<double(double)>& f, double lo, double hi, double tol) {
  constexpr double kInvPhi = 0.6180339887498949;  // (sqrt(5) - 1) / 2
  double a = lo, b = hi;
  double c = b - kInvPhi * (b - a);
  double d = a + kInvPhi * (b - a);
  double fc = f(c), fd = f(d);
  while (b - a > tol) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - kInvPhi * (b - a);
      fc = f(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + kInvPhi * (b - a);
      fd = f(d);
    }
  }
  double best = 0.5 * (a + b);
  double f_best = f(best);
  for (double edge : {lo, hi}) {
    const double fe = f(edge);
    if (fe < f_best) {
      f_best = fe;
      best = edge;
    }
  }
  return best;
}

namespace {

double criterion_value(const Eigen::MatrixXd& P, CiCriterion criterion) {
  if (criterion == CiCriterion::Trace) return P.trace();
  // log det, monotone in det and better scaled; +inf if not positive definite.
  Eigen::LLT<Eigen::MatrixXd> llt(P);
  if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  const Eigen::MatrixXd L = llt.matrixL();
  return 2.0 * L.diagonal().array().log().sum();
}

Eigen::MatrixXd spd_inverse(const Eigen::MatrixXd& P) {
  Eigen::LLT<Eigen::MatrixXd> llt(P);
  if (llt.info() != Eigen::Success) throw std::runtime_error("covariance intersection: covariance not positive definite");
  return llt.solve(Eigen::MatrixXd::Identity(P.rows(), P.cols()));
}

}  // namespace

CiFusion covariance_intersection(const Eigen::VectorXd& x1, const Eigen::MatrixXd& P1, const Eigen::VectorXd& x2,
                                 const Eigen::MatrixXd& P2, CiCriterion criterion, std::optional<double> fixed_omega,
                                 const MotionModel* difference) {
  const Eigen::MatrixXd I1 = spd_inverse(P1);
  const Eigen::MatrixXd I2 = spd_inverse(P2);
  auto fused_cov = [&](double omega) -> Eigen::MatrixXd { return spd_inverse(omega * I1 + (1.0 - omega) * I2); };
  CiFusion out;
  out.omega = fixed_omega ? *fixed_omega
                          : minimize_on_interval([&](double w) { return criterion_value(fused_cov(w), criterion); },
                                                 0.0, 1.0);
  out.P = fused_cov(out.omega);
  const Eigen::VectorXd dx = difference ? difference->difference(x2, x1) : Eigen::VectorXd(x2 - x1);
  out.x = x1 + (1.0 - out.omega) * out.P * (I2 * dx);
  return out;
}

CiPairUpdate ci_bounded_update(const Linearization& lin, const Eigen::VectorXd& xa, const Eigen::MatrixXd& Pa,
                               const Eigen::VectorXd& xb, const Eigen::MatrixXd& Pb, CiCriterion criterion,
                               std::optional<double> fixed_omega) {
  const Eigen::MatrixXd HPa = lin.Ht_a * Pa;  // H~_a P^a
  const Eigen::MatrixXd HPb = lin.Ht_b * Pb;  // H~_b P^b
  auto solve = [&](double omega, CiPairUpdate* out) -> double {
    const double wa = 1.0 / omega, wb = 1.0 / (1.0 - omega);
    Eigen::MatrixXd S = lin.R + wa * HPa * lin.Ht_a.transpose() + wb * HPb * lin.Ht_b.transpose();  // (29)
    S = 0.5 * (S + S.transpose());
    const Whitened w = whiten(S, lin.r);
    // Gamma = (P/omega) H~^T W; K S K^T = Gamma Gamma^T, K r = Gamma r_bar (common.hpp).
    const Eigen::MatrixXd Ga = -wa * HPa.transpose() * w.W;  // K_a = -(P^a/omega) H~_a^T S^-1
    const Eigen::MatrixXd Gb = wb * HPb.transpose() * w.W;   // K_b = (P^b/(1-omega)) H~_b^T S^-1
    const Eigen::MatrixXd Pa_new = wa * Pa - Ga * Ga.transpose();  // (28)
    const Eigen::MatrixXd Pb_new = wb * Pb - Gb * Gb.transpose();
    if (out) {
      out->omega = omega;
      out->xa = xa + Ga * w.r_bar;  // (27)
      out->xb = xb + Gb * w.r_bar;
      out->Pa = Pa_new;
      out->Pb = Pb_new;
    }
    return criterion_value(Pa_new, criterion) + criterion_value(Pb_new, criterion);
  };
  constexpr double kEdge = 1e-3;
  const double omega = fixed_omega ? *fixed_omega
                                   : minimize_on_interval([&](double w) { return solve(w, nullptr); }, kEdge,
                                                          1.0 - kEdge);
  if (!(omega > 0.0 && omega < 1.0)) throw std::invalid_argument("ci_bounded_update: omega must be in (0, 1)");
  CiPairUpdate out;
  solve(omega, &out);
  return out;
}

CiPartialUpdate ci_partial_update(const Eigen::VectorXd& x, const Eigen::MatrixXd& P, const Eigen::MatrixXd& H,
                                  const Eigen::VectorXd& r, const Eigen::MatrixXd& Rz, CiCriterion criterion,
                                  std::optional<double> fixed_omega) {
  if (H.cols() != x.size() || H.rows() != r.size() || Rz.rows() != r.size() || Rz.cols() != r.size() ||
      P.rows() != x.size() || P.cols() != x.size()) {
    throw std::invalid_argument("ci_partial_update: inconsistent dimensions");
  }
  const Eigen::MatrixXd HP = H * P;
  auto solve = [&](double omega, CiPartialUpdate* out) -> double {
    const double wp = 1.0 / omega, wz = 1.0 / (1.0 - omega);
    Eigen::MatrixXd S = wp * HP * H.transpose() + wz * Rz;
    S = 0.5 * (S + S.transpose());
    const Whitened w = whiten(S, r);
    const Eigen::MatrixXd Gamma = wp * HP.transpose() * w.W;  // K = Gamma W^T (common.hpp)
    Eigen::MatrixXd P_new = wp * P - Gamma * Gamma.transpose();
    P_new = 0.5 * (P_new + P_new.transpose());
    const double value = criterion_value(P_new, criterion);
    if (out) {
      out->omega = omega;
      out->x = x + Gamma * w.r_bar;
      out->P = std::move(P_new);
    }
    return value;
  };
  CiPartialUpdate out;
  if (fixed_omega) {
    if (!(*fixed_omega > 0.0 && *fixed_omega < 1.0)) throw std::invalid_argument("ci_partial_update: omega must be in (0, 1)");
    solve(*fixed_omega, &out);
    return out;
  }
  constexpr double kEdge = 1e-3;
  const double omega = minimize_on_interval([&](double w) { return solve(w, nullptr); }, kEdge, 1.0 - kEdge);
  const double value = solve(omega, &out);
  if (!(value < criterion_value(P, criterion))) {  // omega = 1: the observation does not improve the estimate
    out.omega = 1.0;
    out.x = x;
    out.P = P;
  }
  return out;
}

Eigen::VectorXd compose_relative_pose(const Eigen::VectorXd& x_a, const Eigen::VectorXd& z, Eigen::MatrixXd* d_d_xa,
                                      Eigen::MatrixXd* d_d_z) {
  using L = models::Pose2Layout;
  if (x_a.size() != L::kDim || z.size() != L::kDim) throw std::invalid_argument("compose_relative_pose: planar poses only");
  const double phi = models::heading_of(x_a);
  const Eigen::Matrix2d Rot = models::rotation2(phi);
  const Eigen::Vector2d dp = z.segment<2>(0);
  Eigen::VectorXd x_b(L::kDim);
  x_b.segment<2>(L::kPosition) = models::position_of(x_a) + Rot * dp;
  x_b(L::kPhi) = models::wrap_angle(phi + z(2));
  if (d_d_xa) {
    Eigen::Matrix2d dR;  // d R(phi) / d phi
    dR << -std::sin(phi), -std::cos(phi), std::cos(phi), -std::sin(phi);
    d_d_xa->setIdentity(L::kDim, L::kDim);
    d_d_xa->block<2, 1>(L::kPosition, L::kPhi) = dR * dp;
  }
  if (d_d_z) {
    d_d_z->setZero(L::kDim, L::kDim);
    d_d_z->block<2, 2>(L::kPosition, 0) = Rot;
    (*d_d_z)(L::kPhi, 2) = 1.0;
  }
  return x_b;
}

}  // namespace coopnav::estimation
