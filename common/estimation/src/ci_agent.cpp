#include "coopnav/estimation/ci_agent.hpp"

#include <stdexcept>
#include <string>


namespace coopnav::estimation {


CiAgent::CiAgent(RobotInit self, long step0, double t0, CiOptions options)
    : filter_(std::move(self), step0, t0, RobotFilter::Transition::None, options.gate, "CiAgent"), options_(options) {}

bool CiAgent::needs_landmark(MeasurementKind kind) {
  return models::is_relative(kind) && kind != MeasurementKind::RelativePose;
}

void CiAgent::propagate(const OdometrySample& odometry) {
  filter_.propagate(odometry);  // (16a), (16b)
}

LandmarkMessage CiAgent::landmark_message(int master) const {
  return filter_.landmark_message(master);  // (x^b, P^b); [25] keeps no Phi, so it is sent empty
}

std::optional<CiMessage> CiAgent::process(const MeasurementSample& measurement, const MeasurementModel& model,
                                          const LandmarkMessage* landmark) {
  if (measurement.observer != id()) throw std::invalid_argument("CiAgent::process: not the observer");
  filter_.require_step(measurement.step);
  const Eigen::VectorXd& xa = filter_.x();
  const Eigen::MatrixXd& Pa = filter_.P();
  const Gate& gate = filter_.gate();
  CiMessage out;
  out.master = id();
  out.step = filter_.step();

  if (!models::is_relative(measurement.kind)) {
    // Ordinary EKF update of a alone (H~_a = 0, H~_b = dh/dx_a, common.hpp).
    const Linearization lin = linearize(measurement, model, xa, nullptr);
    Eigen::MatrixXd S = lin.Ht_b * Pa * lin.Ht_b.transpose() + lin.R;
    S = 0.5 * (S + S.transpose());
    const Whitened w = whiten(S, lin.r);
    if (!filter_.gate_own(OwnReading{S, lin.r, lin.Ht_b, w.mahalanobis2})) return std::nullopt;
    const Eigen::MatrixXd Gamma = Pa * lin.Ht_b.transpose() * w.W;  // K = Gamma W^T
    filter_.correct(Gamma, w.r_bar);
    return std::nullopt;
  }

  out.target = measurement.target;
  if (measurement.kind == MeasurementKind::RelativePose) {
    // [25]: pose estimate of b from a's estimate and z. a does not know b's estimate, so the optional gate
    // is applied by b in apply() (on the difference of the two pose estimates).
    Eigen::MatrixXd J_a, J_z;
    const Eigen::VectorXd xb = compose_relative_pose(xa, measurement.z, &J_a, &J_z);
    const Eigen::MatrixXd Pb = J_a * Pa * J_a.transpose() + J_z * measurement.R * J_z.transpose();
    out.kind = CiKind::PoseEstimate;
    out.omega = options_.fixed_omega.value_or(0.0);
    out.x = xb;
    out.P = 0.5 * (Pb + Pb.transpose());
    return out;
  }

  if (!landmark || landmark->robot != measurement.target || landmark->step != measurement.step) {
    throw std::invalid_argument("CiAgent::process: this kind needs b's landmark-message");
  }
  const Eigen::VectorXd& xb = landmark->x;
  const Eigen::MatrixXd& Pb = landmark->P;
  const Linearization lin = linearize(measurement, model, xa, &xb);
  if (gate.options().enabled) {
    // Gate on the innovation covariance that ignores the (unknown) correlation.
    Eigen::MatrixXd S = lin.R + lin.Ht_a * Pa * lin.Ht_a.transpose() + lin.Ht_b * Pb * lin.Ht_b.transpose();
    S = 0.5 * (S + S.transpose());
    if (!filter_.gate_own(OwnReading{S, lin.r, lin.Ht_a, whiten(S, lin.r).mahalanobis2})) return std::nullopt;
  }
  out.kind = CiKind::DirectUpdate;
  if (options_.relative_scheme == CiRelativeScheme::JointBound) {
    const CiPairUpdate u = ci_bounded_update(lin, xa, Pa, xb, Pb, options_.criterion, options_.fixed_omega);
    last_omega_ = u.omega;
    filter_.set_estimate(u.xa, 0.5 * (u.Pa + u.Pa.transpose()));
    out.omega = u.omega;
    out.x = u.xb;
    out.P = 0.5 * (u.Pb + u.Pb.transpose());
    return out;
  }
  // PerRobot: both from the priors. r = z - h ~ (dh/dx_a) e_a + (dh/dx_b) e_b + v, dh/dx_a = -H~_a (6).
  const Eigen::MatrixXd Rz_a = lin.R + lin.Ht_b * Pb * lin.Ht_b.transpose();
  const Eigen::MatrixXd Rz_b = lin.R + lin.Ht_a * Pa * lin.Ht_a.transpose();
  const CiPartialUpdate ua = ci_partial_update(xa, Pa, -lin.Ht_a, lin.r, Rz_a, options_.criterion, options_.fixed_omega);
  const CiPartialUpdate ub = ci_partial_update(xb, Pb, lin.Ht_b, lin.r, Rz_b, options_.criterion, options_.fixed_omega);
  last_omega_ = ua.omega;
  filter_.set_estimate(ua.x, ua.P);
  if (ub.omega == 1.0) return std::nullopt;  // b's estimate stays as it is
  out.omega = ub.omega;
  out.x = ub.x;
  out.P = ub.P;
  return out;
}

bool CiAgent::apply(const CiMessage& message) {
  if (message.target != id()) throw std::invalid_argument("CiAgent::apply: not the target");
  filter_.require_step(message.step);
  const Eigen::VectorXd& x = message.x;
  const Eigen::MatrixXd& P = message.P;
  if (message.kind == CiKind::DirectUpdate) {
    filter_.set_estimate(x, P);
    last_omega_ = message.omega;
    return true;
  }
  const Eigen::VectorXd& x_own = filter_.x();
  const Eigen::MatrixXd& P_own = filter_.P();
  Gate& gate = filter_.gate();
  if (gate.options().enabled) {
    // Not one of this robot's own readings: no lockout bookkeeping (the observer's rule is about its readings).
    const Eigen::VectorXd d = filter_.motion().difference(x, x_own);
    if (!gate.accept(whiten(P + P_own, d).mahalanobis2, static_cast<int>(d.size()))) return false;
  }
  // POSE_ESTIMATE: CI of the own estimate (weight omega) and the received one (1 - omega).
  const CiFusion f =
      covariance_intersection(x_own, P_own, x, P, options_.criterion, options_.fixed_omega, &filter_.motion());
  last_omega_ = f.omega;
  filter_.set_estimate(f.x, 0.5 * (f.P + f.P.transpose()));
  return true;
}

}  // namespace coopnav::estimation
