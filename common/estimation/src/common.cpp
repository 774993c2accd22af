#include "coopnav/estimation/common.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "coopnav/stats/chi_square.hpp"
#include "coopnav/models/measurement_models.hpp"
#include "coopnav/models/pose2.hpp"

namespace coopnav::estimation {

bool Gate::accept(double mahalanobis2, int dim) {
  if (!options_.enabled) return true;
  if (dim <= 0) return true;
  if (static_cast<int>(thresholds_.size()) <= dim) thresholds_.resize(dim + 1, -1.0);
  if (thresholds_[dim] < 0.0) thresholds_[dim] = stats::chi2_quantile(options_.probability, dim);
  if (mahalanobis2 > thresholds_[dim]) {
    ++rejections_;
    return false;
  }
  return true;
}

bool Gate::accept(const OwnReading& reading, int observer, long step, double t) {
  const bool ok = accept(reading.mahalanobis2, static_cast<int>(reading.r.size()));
  if (!options_.enabled) return ok;
  ObserverGateStats& s = stats_[observer];
  Lockout& l = lockout_[observer];
  if (ok) {
    ++s.accepted;
    l.active = false;  // the stretch ends; a pending recovery noise is still applied (it was decided)
    return true;
  }
  ++s.rejected;
  if (!l.active) {
    l.active = true;
    l.first_t = l.since_t = t;
    l.rejected = l.rejected_since = 0;
  }
  ++l.rejected;
  ++l.rejected_since;
  s.longest_lockout_s = std::max(s.longest_lockout_s, t - l.first_t);
  const GateRecoveryOptions& r = options_.recovery;
  if (r.enabled && t - l.since_t >= r.after_s && l.rejected_since >= r.min_rejections) {
    using L = models::Pose2Layout;
    if (reading.H_own.cols() != L::kDim) {
      throw std::invalid_argument("gate recovery: robot " + std::to_string(observer) + " has a state of size " +
                                  std::to_string(reading.H_own.cols()) +
                                  "; the recovery noise is defined for planar poses (3)");
    }
    Eigen::Matrix3d D = Eigen::Matrix3d::Zero();
    D(L::kX, L::kX) = D(L::kY, L::kY) = r.position_sigma_max * r.position_sigma_max;
    D(L::kPhi, L::kPhi) = r.heading_sigma_max * r.heading_sigma_max;
    const double alpha = recovery_fraction(reading, D);
    l.noise = alpha * D;
    l.since_t = t;  // if still locked out, the next event after another after_s
    l.rejected_since = 0;
    ++s.recovery_events;
    events_.push_back({observer, step, t, t - l.first_t, l.rejected, alpha, std::sqrt(alpha) * r.position_sigma_max,
                       std::sqrt(alpha) * r.heading_sigma_max});
  }
  return false;
}

double Gate::recovery_fraction(const OwnReading& reading, const Eigen::Matrix3d& D) {
  const Eigen::MatrixXd M = reading.H_own * D * reading.H_own.transpose();
  const double target = static_cast<double>(reading.r.size());  // E[chi2_{n_z}] = n_z: a typical reading
  const auto m2 = [&](double alpha) {
    const Eigen::MatrixXd S = reading.S + alpha * M;
    return reading.r.dot(Eigen::LLT<Eigen::MatrixXd>(0.5 * (S + S.transpose())).solve(reading.r));
  };
  if (m2(1.0) > target) return 1.0;  // the cap; the next event adds more if the robot stays locked out
  // m2 decreases monotonically in alpha (S + alpha M grows in the PSD order): bisection, a fixed number of steps
  // so that every estimator does the same arithmetic.
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (m2(mid) > target ? lo : hi) = mid;
  }
  return hi;
}

bool Gate::take_recovery_noise(int robot, int state_dim, Eigen::MatrixXd* Q_extra) {
  const auto it = lockout_.find(robot);
  if (it == lockout_.end() || it->second.noise.size() == 0) return false;
  if (state_dim != it->second.noise.rows()) {
    throw std::invalid_argument("gate recovery: robot " + std::to_string(robot) + " has a state of size " +
                                std::to_string(state_dim) + "; the recovery noise is defined for planar poses (3)");
  }
  *Q_extra = std::move(it->second.noise);
  it->second.noise.resize(0, 0);
  return true;
}

void validate(const GateRecoveryOptions& o, const std::string& prefix) {
  const auto fail = [&](const char* key, const std::string& why) {
    throw std::invalid_argument(prefix + key + ": " + why);
  };
  if (!std::isfinite(o.after_s) || o.after_s <= 0.0) fail("after_s", "expected a finite time > 0 s");
  if (o.min_rejections < 1) fail("min_rejections", "expected an integer >= 1");
  if (!std::isfinite(o.position_sigma_max) || o.position_sigma_max < 0.0) {
    fail("position_sigma_max", "expected a finite sigma >= 0 m");
  }
  if (!std::isfinite(o.heading_sigma_max) || o.heading_sigma_max < 0.0) {
    fail("heading_sigma_max", "expected a finite sigma >= 0");
  }
}

Linearization linearize(const MeasurementSample& m, const MeasurementModel& model, const Eigen::VectorXd& x_a,
                        const Eigen::VectorXd* x_b) {
  if (model.kind() != m.kind) {
    throw std::invalid_argument(std::string("linearize: model kind ") + models::to_string(model.kind()) +
                                " for a measurement of kind " + models::to_string(m.kind));
  }
  if (m.z.size() != model.dim() || m.R.rows() != model.dim() || m.R.cols() != model.dim()) {
    throw std::invalid_argument("linearize: z or R of the wrong size for " + std::string(models::to_string(m.kind)));
  }
  Linearization lin;
  lin.a = m.observer;
  lin.absolute = !models::is_relative(m.kind);
  Eigen::MatrixXd d_h_d_xa, d_h_d_xb;
  Eigen::VectorXd h;
  if (lin.absolute) {
    lin.b = m.observer;  // b := a (see the file comment of common.hpp)
    h = model.predict(x_a, nullptr, &d_h_d_xa, nullptr);
    lin.Ht_a = Eigen::MatrixXd::Zero(model.dim(), x_a.size());  // H~_a := 0
    lin.Ht_b = d_h_d_xa;                                         // H~_b := dh/dx_a
  } else {
    if (!x_b) throw std::invalid_argument("linearize: relative measurement needs x_b");
    if (m.target == m.observer) throw std::invalid_argument("linearize: relative measurement of oneself");
    lin.b = m.target;
    h = model.predict(x_a, x_b, &d_h_d_xa, &d_h_d_xb);
    lin.Ht_a = -d_h_d_xa;  // (6) H~_a = -dh/dx_a
    lin.Ht_b = d_h_d_xb;   // (6) H~_b = +dh/dx_b
  }
  lin.r = model.residual(m.z, h);  // (5a), angles wrapped
  lin.R = m.R;
  if (m.kind == MeasurementKind::KnownLandmark) {
    const auto* landmark = dynamic_cast<const models::KnownLandmarkModel*>(&model);
    if (!landmark) throw std::invalid_argument("linearize: known_landmark needs a KnownLandmarkModel");
    lin.R = landmark->effective_noise(x_a, m.R, m.landmark_covariance);  // R + J_l Sigma_l J_l^T
  }
  return lin;
}

Whitened whiten(const Eigen::MatrixXd& S, const Eigen::VectorXd& r) {
  Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success) throw std::runtime_error("whiten: innovation covariance S is not positive definite");
  const Eigen::MatrixXd L = llt.matrixL();
  Whitened w;
  // W = L^-T: solve L^T W = I (upper triangular).
  w.W = L.transpose().triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(S.rows(), S.cols()));
  // r_bar = W^T r = L^-1 r.
  w.r_bar = L.triangularView<Eigen::Lower>().solve(r);
  w.mahalanobis2 = w.r_bar.squaredNorm();
  return w;
}

PropagationResult propagate_robot(const MotionModel& motion, const Eigen::VectorXd& x, const Eigen::MatrixXd& P,
                                  const OdometrySample& odometry, double dt) {
  PropagationResult out;
  Eigen::MatrixXd G;
  out.x = motion.propagate(x, odometry.u, dt, &out.F, &G);             // (16a)
  out.P = out.F * P * out.F.transpose() + G * odometry.Q * G.transpose();  // (16b)
  return out;
}

double StepClock::advance(const OdometrySample& odometry, int robot) {
  if (odometry.robot != robot) {
    throw std::invalid_argument("odometry of robot " + std::to_string(odometry.robot) + " given to robot " +
                                std::to_string(robot));
  }
  if (odometry.step != step + 1) {
    throw std::invalid_argument("robot " + std::to_string(robot) + " at step " + std::to_string(step) +
                                " got odometry for step " + std::to_string(odometry.step));
  }
  const double dt = odometry.t - t;
  if (dt < 0.0) throw std::invalid_argument("odometry goes back in time for robot " + std::to_string(robot));
  step = odometry.step;
  t = odometry.t;
  return dt;
}

void StepClock::require_step(long measurement_step, int robot) const {
  if (measurement_step != step) {
    throw std::invalid_argument("robot " + std::to_string(robot) + " is at step " + std::to_string(step) +
                                ", measurement/message is for step " + std::to_string(measurement_step));
  }
}

}  // namespace coopnav::estimation
