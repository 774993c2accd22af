#include "coopnav/estimation/imdcl_agent.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "interim_master.hpp"

namespace coopnav::estimation {


ImdclAgent::ImdclAgent(RobotInit self, std::vector<TeamMember> team, long step0, double t0, GateOptions gate)
    : filter_(std::move(self), step0, t0, RobotFilter::Transition::Tracked, gate, "ImdclAgent"),  // (20) Phi^i(0) = I
      team_(std::move(team)) {
  const int n = filter_.dim();
  std::sort(team_.begin(), team_.end(), [](const TeamMember& l, const TeamMember& r) { return l.id < r.id; });
  if (!in_team(id()) || dim_of(id()) != n) throw std::invalid_argument("ImdclAgent: team must list this robot");
  for (std::size_t j = 0; j < team_.size(); ++j) {
    for (std::size_t l = j + 1; l < team_.size(); ++l) {
      if (team_[j].id == team_[l].id) throw std::invalid_argument("ImdclAgent: duplicate id in team");
      // (20) Pi^i_jl(0) = 0 (n^j x n^l)
      pi_.emplace(std::make_pair(team_[j].id, team_[l].id), Eigen::MatrixXd::Zero(team_[j].dim, team_[l].dim));
    }
  }
}

bool ImdclAgent::in_team(int id) const {
  return std::any_of(team_.begin(), team_.end(), [&](const TeamMember& m) { return m.id == id; });
}

int ImdclAgent::dim_of(int id) const {
  for (const TeamMember& m : team_) {
    if (m.id == id) return m.dim;
  }
  throw std::invalid_argument("ImdclAgent " + std::to_string(this->id()) + ": robot " + std::to_string(id) +
                              " not in team");
}

std::vector<int> ImdclAgent::team() const {
  std::vector<int> ids;
  for (const TeamMember& m : team_) ids.push_back(m.id);
  return ids;
}

Eigen::MatrixXd ImdclAgent::Pi(int j, int l) const {
  if (j == l) throw std::invalid_argument("ImdclAgent::Pi: j == l");
  if (j < l) {
    const auto it = pi_.find({j, l});
    if (it == pi_.end()) throw std::invalid_argument("ImdclAgent::Pi: pair not in team");
    return it->second;
  }
  return Pi(l, j).transpose();  // Pi_lj := Pi_jl^T
}

Eigen::MatrixXd ImdclAgent::cross_covariance(int j, const Eigen::MatrixXd& Phi_j, int l,
                                             const Eigen::MatrixXd& Phi_l) const {
  return Phi_j * Pi(j, l) * Phi_l.transpose();  // (9)/(13)
}

void ImdclAgent::propagate(const OdometrySample& odometry) {
  filter_.propagate(odometry);  // (21) = (16a), (16b) and Phi^i(k+1) = F^i(k) Phi^i(k)
}

LandmarkMessage ImdclAgent::landmark_message(int master) const {
  return filter_.landmark_message(master);  // (23) (x^b-, Phi^b, P^b-)
}

std::optional<UpdateMessage> ImdclAgent::make_update(const MeasurementSample& measurement,
                                                     const MeasurementModel& model, const LandmarkMessage* landmark) {
  const int a = id();
  if (measurement.observer != a) throw std::invalid_argument("ImdclAgent::make_update: not the observer");
  filter_.require_step(measurement.step);
  const bool relative = models::is_relative(measurement.kind);
  std::optional<detail::MasterTerms> t;
  int b = a;
  const detail::GateFn own_gate = [this](const OwnReading& z) { return filter_.gate_own(z); };
  if (relative) {
    b = measurement.target;
    if (!landmark) throw std::invalid_argument("ImdclAgent::make_update: relative measurement needs a landmark-message");
    if (landmark->robot != b || landmark->step != measurement.step || landmark->master != a) {
      throw std::invalid_argument("ImdclAgent::make_update: landmark-message does not match the measurement");
    }
    const Eigen::MatrixXd Pi_ab = Pi(a, b);  // Pi^a_ab
    t = detail::master_terms(measurement, model, filter_.x(), filter_.P(), filter_.Phi(), &landmark->x, &landmark->P,
                             &landmark->Phi, &Pi_ab, own_gate);
  } else {
    t = detail::master_terms(measurement, model, filter_.x(), filter_.P(), filter_.Phi(), nullptr, nullptr, nullptr,
                             nullptr, own_gate);
  }
  if (!t) return std::nullopt;
  // (25) update-message = (a, b, r_bar^a, Gamma_a, Gamma_b, Phi^bT H~_b^T S^-1/2, Phi^aT H~_a^T S^-1/2)
  UpdateMessage u;
  u.master = a;
  u.landmark_robot = b;
  u.step = filter_.step();
  u.r_bar = std::move(t->w.r_bar);
  u.Gamma_a = std::move(t->Gamma_a);
  u.Gamma_b = std::move(t->Gamma_b);
  u.PhiT_HT_Sinv_b = std::move(t->A_b);
  u.PhiT_HT_Sinv_a = std::move(t->A_a);
  return u;
}

void ImdclAgent::apply(const UpdateMessage& update) {
  filter_.require_step(update.step);
  const int me = id();
  const int a = update.master;
  const int b = update.landmark_robot;
  if (!in_team(a) || !in_team(b)) throw std::invalid_argument("ImdclAgent::apply: update of robots not in team");
  const Eigen::VectorXd& r_bar = update.r_bar;
  const Eigen::MatrixXd& A_b = update.PhiT_HT_Sinv_b;
  const Eigen::MatrixXd& A_a = update.PhiT_HT_Sinv_a;

  // Pi^i_jk by reference where stored (j < k), else materialized transposed into `scratch` (as Pi() does,
  // so that every product below has the operand types and hence the rounding of the plain formula).
  const auto pi_ref = [this](int j, int k, Eigen::MatrixXd& scratch) -> const Eigen::MatrixXd& {
    if (j < k) {
      const auto it = pi_.find({j, k});
      if (it == pi_.end()) throw std::invalid_argument("ImdclAgent::Pi: pair not in team");
      return it->second;
    }
    const auto it = pi_.find({k, j});
    if (it == pi_.end()) throw std::invalid_argument("ImdclAgent::Pi: pair not in team");
    scratch = it->second.transpose();  // Pi_jk := Pi_kj^T
    return scratch;
  };

  // (26) Gamma_j = Pi^i_jb A_b - Pi^i_ja A_a for j not in {a, b}, from the Pi of before this update;
  // Gamma_a, Gamma_b from the message (once when a == b: absolute measurement, A_a = 0).
  // gamma[p] belongs to team_[p] (ascending id), so (27c) below needs no lookup.
  std::vector<Eigen::MatrixXd> gamma(team_.size());
  std::size_t self = 0;
  Eigen::MatrixXd scratch_b, scratch_a;
  for (std::size_t p = 0; p < team_.size(); ++p) {
    const int j = team_[p].id;
    if (j == me) self = p;
    if (j == a) {
      gamma[p] = update.Gamma_a;
    } else if (j == b) {
      gamma[p] = update.Gamma_b;
    } else if (a == b) {
      gamma[p] = pi_ref(j, b, scratch_b) * A_b;
    } else {
      gamma[p] = pi_ref(j, b, scratch_b) * A_b - pi_ref(j, a, scratch_a) * A_a;
    }
  }
  filter_.correct_decoupled(gamma[self], r_bar);  // (27a), (27b)
  // (27c) for every stored pair. pi_ holds exactly the pairs (team_[p].id, team_[q].id), p < q, and a std::map
  // iterates them in ascending (j, l) order, i.e. in the order of this double loop.
  const std::size_t n = team_.size();
  if (pi_.size() != n * (n - 1) / 2) throw std::logic_error("ImdclAgent::apply: Pi storage out of step with the team");
  auto it = pi_.begin();
  for (std::size_t p = 0; p < team_.size(); ++p) {
    for (std::size_t q = p + 1; q < team_.size(); ++q, ++it) {
      detail::subtract_outer(it->second, gamma[p], gamma[q]);  // (27c) Pi_jl -= Gamma_j Gamma_l^T
    }
  }
}

void ImdclAgent::remove_robot(int id) {
  if (id == this->id()) throw std::invalid_argument("ImdclAgent::remove_robot: cannot remove oneself");
  if (!in_team(id)) throw std::invalid_argument("ImdclAgent::remove_robot: not in team");
  for (auto it = pi_.begin(); it != pi_.end();) {
    if (it->first.first == id || it->first.second == id) {
      it = pi_.erase(it);
    } else {
      ++it;
    }
  }
  team_.erase(std::find_if(team_.begin(), team_.end(), [&](const TeamMember& m) { return m.id == id; }));
}

void ImdclAgent::add_robot(const TeamMember& m) {
  if (in_team(m.id)) throw std::invalid_argument("ImdclAgent::add_robot: robot " + std::to_string(m.id) + " is in");
  if (m.dim <= 0) throw std::invalid_argument("ImdclAgent::add_robot: state size must be > 0");
  for (const TeamMember& o : team_) {
    const int a = std::min(o.id, m.id), b = std::max(o.id, m.id);
    pi_.emplace(std::make_pair(a, b), Eigen::MatrixXd::Zero(a == m.id ? m.dim : o.dim, b == m.id ? m.dim : o.dim));
  }
  team_.insert(std::find_if(team_.begin(), team_.end(), [&](const TeamMember& o) { return o.id > m.id; }), m);
}

void ImdclAgent::set_Pi(int j, int l, const Eigen::MatrixXd& pi) {
  if (j == l || !in_team(j) || !in_team(l)) throw std::invalid_argument("ImdclAgent::set_Pi: not a pair of the team");
  const bool swap = j > l;
  const int a = swap ? l : j, b = swap ? j : l;
  if (pi.rows() != (swap ? dim_of(b) : dim_of(a)) || pi.cols() != (swap ? dim_of(a) : dim_of(b)) || !pi.allFinite()) {
    throw std::invalid_argument("ImdclAgent::set_Pi: wrong size or not finite");
  }
  pi_[{a, b}] = swap ? Eigen::MatrixXd(pi.transpose()) : pi;
}

std::size_t ImdclAgent::storage_bytes() const {
  std::size_t bytes = filter_.storage_bytes();  // x, P, Phi
  for (const auto& [pair, pi] : pi_) bytes += doubles_bytes(pi);
  return bytes;
}

}  // namespace coopnav::estimation
