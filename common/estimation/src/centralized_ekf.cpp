#include "coopnav/estimation/centralized_ekf.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "coopnav/models/measurement_models.hpp"

namespace coopnav::estimation {

CentralizedEkf::CentralizedEkf(std::vector<RobotInit> robots, long step0, double t0, GateOptions gate) : gate_(gate) {
  std::sort(robots.begin(), robots.end(), [](const RobotInit& l, const RobotInit& r) { return l.id < r.id; });
  int n = 0;
  for (const RobotInit& r : robots) {
    if (!r.motion) throw std::invalid_argument("CentralizedEkf: robot without motion model");
    if (!blocks_.empty() && blocks_.back().id == r.id) throw std::invalid_argument("CentralizedEkf: duplicate id");
    const int d = r.motion->state_dim();
    if (r.x0.size() != d || r.P0.rows() != d || r.P0.cols() != d) {
      throw std::invalid_argument("CentralizedEkf: x0/P0 of robot " + std::to_string(r.id) + " of the wrong size");
    }
    RobotBlock b{r.id, n, d, r.motion, StepClock{step0, t0}};
    blocks_.push_back(b);
    n += d;
  }
  x_.resize(n);
  P_ = Eigen::MatrixXd::Zero(n, n);  // P_ij^+(0) = 0
  for (const RobotBlock& b : blocks_) {
    const RobotInit& r = *std::find_if(robots.begin(), robots.end(), [&](const RobotInit& q) { return q.id == b.id; });
    x_.segment(b.offset, b.dim) = r.x0;
    P_.block(b.offset, b.offset, b.dim, b.dim) = r.P0;
  }
}

const CentralizedEkf::RobotBlock& CentralizedEkf::block(int id) const {
  for (const RobotBlock& b : blocks_) {
    if (b.id == id) return b;
  }
  throw std::invalid_argument("CentralizedEkf: no robot " + std::to_string(id));
}
CentralizedEkf::RobotBlock& CentralizedEkf::block(int id) {
  return const_cast<RobotBlock&>(static_cast<const CentralizedEkf*>(this)->block(id));
}

bool CentralizedEkf::has_robot(int id) const {
  return std::any_of(blocks_.begin(), blocks_.end(), [&](const RobotBlock& b) { return b.id == id; });
}

std::vector<int> CentralizedEkf::robots() const {
  std::vector<int> ids;
  for (const RobotBlock& b : blocks_) ids.push_back(b.id);
  return ids;
}

long CentralizedEkf::step(int id) const { return block(id).clock.step; }

Eigen::VectorXd CentralizedEkf::x(int id) const {
  const RobotBlock& b = block(id);
  return x_.segment(b.offset, b.dim);
}

Eigen::MatrixXd CentralizedEkf::P(int id) const {
  const RobotBlock& b = block(id);
  return P_.block(b.offset, b.offset, b.dim, b.dim);
}

Eigen::MatrixXd CentralizedEkf::cross_covariance(int i, int j) const {
  const RobotBlock& bi = block(i);
  const RobotBlock& bj = block(j);
  return P_.block(bi.offset, bj.offset, bi.dim, bj.dim);
}

void CentralizedEkf::propagate(const OdometrySample& odometry) {
  RobotBlock& b = block(odometry.robot);
  const double dt = b.clock.advance(odometry, b.id);
  const Eigen::VectorXd xi = x_.segment(b.offset, b.dim);
  Eigen::MatrixXd F, G;
  x_.segment(b.offset, b.dim) = b.motion->propagate(xi, odometry.u, dt, &F, &G);  // (16a)
  // (16b) and (16c) at once: left-multiplying the robot's rows by F^i and right-multiplying its
  // columns by F^iT gives F^i P^i F^iT on the diagonal block and F^i P_ij (resp. P_ji F^iT) off it;
  // doing this for every robot of the step yields F P F^T with F = Diag(F^1, ..., F^N) as in (4b).
  P_.middleRows(b.offset, b.dim) = F * P_.middleRows(b.offset, b.dim);
  P_.middleCols(b.offset, b.dim) = P_.middleCols(b.offset, b.dim) * F.transpose();
  P_.block(b.offset, b.offset, b.dim, b.dim) += G * odometry.Q * G.transpose();  // (16b) G Q G^T
  // Gate recovery (common.hpp): extra process noise on P^i only, as the agents of Algorithms 2/3 add it.
  Eigen::MatrixXd Q_extra;
  if (gate_.take_recovery_noise(b.id, b.dim, &Q_extra)) P_.block(b.offset, b.offset, b.dim, b.dim) += Q_extra;
}

void CentralizedEkf::propagate(const std::vector<OdometrySample>& odometry) {
  for (const OdometrySample& o : odometry) propagate(o);
}

bool CentralizedEkf::update(const MeasurementSample& measurement, const MeasurementModel& model) {
  const RobotBlock& ba = block(measurement.observer);
  ba.clock.require_step(measurement.step, ba.id);
  const bool relative = models::is_relative(measurement.kind);
  const RobotBlock& bb = relative ? block(measurement.target) : ba;  // b := a for absolute kinds
  bb.clock.require_step(measurement.step, bb.id);

  const Eigen::VectorXd xa = x_.segment(ba.offset, ba.dim);
  const Eigen::VectorXd xb = x_.segment(bb.offset, bb.dim);
  const Linearization lin = linearize(measurement, model, xa, relative ? &xb : nullptr);
  const Eigen::MatrixXd& Ha = lin.Ht_a;  // H~_a (zero for absolute)
  const Eigen::MatrixXd& Hb = lin.Ht_b;  // H~_b

  // P_{i b}^- H~_b^T - P_{i a}^- H~_a^T for every robot i, stacked (the bracket of (19)).
  Eigen::MatrixXd PHt = P_.middleCols(bb.offset, bb.dim) * Hb.transpose();
  if (relative) PHt.noalias() -= P_.middleCols(ba.offset, ba.dim) * Ha.transpose();

  // (17) S_ab = R + H~_a P^a H~_a^T + H~_b P^b H~_b^T - H~_b P_ba H~_a^T - H~_a P_ab H~_b^T,
  // which is exactly H~_b (rows b of PHt) - H~_a (rows a of PHt) + R.
  Eigen::MatrixXd S = Hb * PHt.middleRows(bb.offset, bb.dim) + lin.R;
  if (relative) S.noalias() -= Ha * PHt.middleRows(ba.offset, ba.dim);
  S = 0.5 * (S + S.transpose());

  const Whitened w = whiten(S, lin.r);
  const Eigen::MatrixXd& H_own = relative ? lin.Ht_a : lin.Ht_b;  // the observer's own Jacobian (up to sign)
  if (!gate_.accept(OwnReading{S, lin.r, H_own, w.mahalanobis2}, ba.id, measurement.step, ba.clock.t)) {
    ++rejected_by_observer_[measurement.observer];
    return false;
  }

  // (19) K_i = PHt_i S^-1 = (PHt_i W) W^T. With Gamma := PHt W:
  // (18a) x^i+ = x^i- + K_i r = x^i- + Gamma_i r_bar;
  // (18b)/(18c) P_ij^+ = P_ij^- - K_i S K_j^T = P_ij^- - Gamma_i Gamma_j^T.
  const Eigen::MatrixXd Gamma = PHt * w.W;
  x_.noalias() += Gamma * w.r_bar;
  P_.noalias() -= Gamma * Gamma.transpose();
  return true;
}

int CentralizedEkf::update(std::vector<MeasurementSample> measurements) {
  std::sort(measurements.begin(), measurements.end(), models::canonical_less);
  int accepted = 0;
  for (const MeasurementSample& m : measurements) {
    const auto model = models::make_measurement_model(m.kind, m.landmark_position);
    if (update(m, *model)) ++accepted;
  }
  return accepted;
}

void CentralizedEkf::recompute_offsets() {
  int n = 0;
  for (RobotBlock& b : blocks_) {
    b.offset = n;
    n += b.dim;
  }
}

void CentralizedEkf::remove_robot(int id) {
  const RobotBlock& gone = block(id);
  const int n = static_cast<int>(x_.size());
  const int o = gone.offset, d = gone.dim, rest = n - o - d;
  // Marginalizing a Gaussian = deleting the robot's rows and columns.
  Eigen::VectorXd x(n - d);
  x << x_.head(o), x_.tail(rest);
  Eigen::MatrixXd P(n - d, n - d);
  P.topLeftCorner(o, o) = P_.topLeftCorner(o, o);
  P.topRightCorner(o, rest) = P_.topRightCorner(o, rest);
  P.bottomLeftCorner(rest, o) = P_.bottomLeftCorner(rest, o);
  P.bottomRightCorner(rest, rest) = P_.bottomRightCorner(rest, rest);
  x_ = std::move(x);
  P_ = std::move(P);
  blocks_.erase(std::find_if(blocks_.begin(), blocks_.end(), [&](const RobotBlock& b) { return b.id == id; }));
  recompute_offsets();
}

void CentralizedEkf::add_robot(const RobotInit& r, long step, double t) {
  if (has_robot(r.id)) throw std::invalid_argument("CentralizedEkf::add_robot: robot " + std::to_string(r.id) + " is in");
  if (!r.motion) throw std::invalid_argument("CentralizedEkf::add_robot: no motion model");
  const int d = r.motion->state_dim();
  if (r.x0.size() != d || r.P0.rows() != d || r.P0.cols() != d) {
    throw std::invalid_argument("CentralizedEkf::add_robot: x/P do not match the motion model");
  }
  RobotBlock b{r.id, 0, d, r.motion, StepClock{step, t}};
  auto pos = std::find_if(blocks_.begin(), blocks_.end(), [&](const RobotBlock& o) { return o.id > r.id; });
  const int o = pos == blocks_.end() ? static_cast<int>(x_.size()) : pos->offset;
  const int n = static_cast<int>(x_.size()), rest = n - o;
  Eigen::VectorXd x(n + d);
  x << x_.head(o), r.x0, x_.tail(rest);
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(n + d, n + d);  // P_ij = 0 with every other robot
  P.topLeftCorner(o, o) = P_.topLeftCorner(o, o);
  P.topRightCorner(o, rest) = P_.topRightCorner(o, rest);
  P.bottomLeftCorner(rest, o) = P_.bottomLeftCorner(rest, o);
  P.bottomRightCorner(rest, rest) = P_.bottomRightCorner(rest, rest);
  P.block(o, o, d, d) = r.P0;
  x_ = std::move(x);
  P_ = std::move(P);
  blocks_.insert(pos, b);
  recompute_offsets();
}

}  // namespace coopnav::estimation
