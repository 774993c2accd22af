#include "coopnav/estimation/naive_cl.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "coopnav/models/measurement_models.hpp"

namespace coopnav::estimation {

NaiveCl::NaiveCl(std::vector<RobotInit> robots, long step0, double t0, GateOptions gate) : gate_(gate) {
  std::sort(robots.begin(), robots.end(), [](const RobotInit& l, const RobotInit& r) { return l.id < r.id; });
  for (RobotInit& r : robots) {
    RobotFilter f(std::move(r), step0, t0, RobotFilter::Transition::None, GateOptions{}, "NaiveCl");
    if (!robots_.empty() && robots_.back().id() == f.id()) throw std::invalid_argument("NaiveCl: duplicate id");
    robots_.push_back(std::move(f));
  }
}

RobotFilter& NaiveCl::robot(int id) {
  return const_cast<RobotFilter&>(static_cast<const NaiveCl*>(this)->robot(id));
}
const RobotFilter& NaiveCl::robot(int id) const {
  for (const RobotFilter& r : robots_) {
    if (r.id() == id) return r;
  }
  throw std::invalid_argument("NaiveCl: no robot " + std::to_string(id));
}

bool NaiveCl::has_robot(int id) const {
  return std::any_of(robots_.begin(), robots_.end(), [&](const RobotFilter& r) { return r.id() == id; });
}
std::vector<int> NaiveCl::robots() const {
  std::vector<int> ids;
  for (const RobotFilter& r : robots_) ids.push_back(r.id());
  return ids;
}
const Eigen::VectorXd& NaiveCl::x(int id) const { return robot(id).x(); }
const Eigen::MatrixXd& NaiveCl::P(int id) const { return robot(id).P(); }

void NaiveCl::propagate(const OdometrySample& odometry) {
  RobotFilter& r = robot(odometry.robot);
  r.propagate(odometry);  // (16a), (16b)
  Eigen::MatrixXd Q_extra;  // gate recovery (common.hpp): the team's gate decides, the robot's P takes it
  if (gate_.take_recovery_noise(r.id(), r.dim(), &Q_extra)) r.add_process_noise(Q_extra);
}

void NaiveCl::propagate(const std::vector<OdometrySample>& odometry) {
  for (const OdometrySample& o : odometry) propagate(o);
}

bool NaiveCl::update(const MeasurementSample& measurement, const MeasurementModel& model) {
  RobotFilter& ra = robot(measurement.observer);
  ra.require_step(measurement.step);
  const bool relative = models::is_relative(measurement.kind);
  RobotFilter& rb = relative ? robot(measurement.target) : ra;
  rb.require_step(measurement.step);
  const Linearization lin = linearize(measurement, model, ra.x(), relative ? &rb.x() : nullptr);

  Eigen::MatrixXd S = lin.R + lin.Ht_b * rb.P() * lin.Ht_b.transpose();  // H~_b P^b H~_b^T (+R)
  if (relative) S.noalias() += lin.Ht_a * ra.P() * lin.Ht_a.transpose();  // + H~_a P^a H~_a^T, P_ab := 0
  S = 0.5 * (S + S.transpose());
  const Whitened w = whiten(S, lin.r);
  const Eigen::MatrixXd& H_own = relative ? lin.Ht_a : lin.Ht_b;  // the observer's own Jacobian (up to sign)
  if (!gate_.accept(OwnReading{S, lin.r, H_own, w.mahalanobis2}, ra.id(), measurement.step, ra.time())) return false;

  // K_i S K_i^T = Gamma_i Gamma_i^T, K_i r = Gamma_i r_bar with Gamma_i = (P^i H~^T) W (common.hpp).
  const Eigen::MatrixXd Gamma_b = rb.P() * lin.Ht_b.transpose() * w.W;  // K_b = P^b H~_b^T S^-1
  if (relative) {
    const Eigen::MatrixXd Gamma_a = -ra.P() * lin.Ht_a.transpose() * w.W;  // K_a = -P^a H~_a^T S^-1
    ra.correct(Gamma_a, w.r_bar);  // (18a), (18b) of a
  }
  rb.correct(Gamma_b, w.r_bar);  // (18a), (18b) of b
  return true;
}

int NaiveCl::update(std::vector<MeasurementSample> measurements) {
  std::sort(measurements.begin(), measurements.end(), models::canonical_less);
  int accepted = 0;
  for (const MeasurementSample& m : measurements) {
    const auto model = models::make_measurement_model(m.kind, m.landmark_position);
    if (update(m, *model)) ++accepted;
  }
  return accepted;
}

void NaiveCl::remove_robot(int id) {
  const auto it = std::find_if(robots_.begin(), robots_.end(), [&](const RobotFilter& r) { return r.id() == id; });
  if (it == robots_.end()) throw std::invalid_argument("NaiveCl: no robot " + std::to_string(id));
  robots_.erase(it);
}

}  // namespace coopnav::estimation
