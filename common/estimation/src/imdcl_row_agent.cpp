#include "coopnav/estimation/imdcl_row_agent.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "interim_master.hpp"

namespace coopnav::estimation {


ImdclRowAgent::ImdclRowAgent(RobotInit self, std::vector<TeamMember> team, long step0, double t0, GateOptions gate)
    : filter_(std::move(self), step0, t0, RobotFilter::Transition::Tracked, gate, "ImdclRowAgent"),
      team_(std::move(team)) {  // filter_: (28) Phi^i(0) = I
  const int n = filter_.dim();
  std::sort(team_.begin(), team_.end(), [](const TeamMember& l, const TeamMember& r) { return l.id < r.id; });
  bool self_listed = false;
  for (const TeamMember& m : team_) {
    if (m.id == id()) {
      self_listed = (m.dim == n);
      continue;
    }
    if (!pi_.emplace(m.id, Eigen::MatrixXd::Zero(n, m.dim)).second) {  // (28) Pi^i_ij(0) = 0
      throw std::invalid_argument("ImdclRowAgent: duplicate id in team");
    }
  }
  if (!self_listed) throw std::invalid_argument("ImdclRowAgent: team must list this robot");
}

const Eigen::MatrixXd& ImdclRowAgent::Pi(int j) const {
  const auto it = pi_.find(j);
  if (it == pi_.end()) throw std::invalid_argument("ImdclRowAgent::Pi: robot " + std::to_string(j) + " not held");
  return it->second;
}

std::vector<int> ImdclRowAgent::team() const {
  std::vector<int> ids;
  for (const TeamMember& m : team_) ids.push_back(m.id);
  return ids;
}

void ImdclRowAgent::propagate(const OdometrySample& odometry) {
  filter_.propagate(odometry);  // (29) = (16a), (16b) and Phi^i(k+1) = F^i(k) Phi^i(k)
}

LandmarkMessage ImdclRowAgent::landmark_message(int master) const {
  LandmarkMessage m = filter_.landmark_message(master);  // (30) (x^b-, Phi^b, P^b-, ...
  for (const auto& [j, pi] : pi_) {
    if (j == master) continue;
    m.pi_ids.push_back(j);
    m.Pi.push_back(pi);  // ... Pi^b_bj(k) for j not in {a, b})
  }
  return m;
}

std::optional<RowUpdateMessage> ImdclRowAgent::make_update(const MeasurementSample& measurement,
                                                           const MeasurementModel& model,
                                                           const LandmarkMessage* landmark) {
  const int a = id();
  if (measurement.observer != a) throw std::invalid_argument("ImdclRowAgent::make_update: not the observer");
  filter_.require_step(measurement.step);
  const bool relative = models::is_relative(measurement.kind);
  int b = a;
  std::optional<detail::MasterTerms> t;
  std::map<int, const Eigen::MatrixXd*> pi_b;  // Pi^b_bj from the landmark-message
  const detail::GateFn own_gate = [this](const OwnReading& z) { return filter_.gate_own(z); };
  if (relative) {
    b = measurement.target;
    if (!landmark) throw std::invalid_argument("ImdclRowAgent::make_update: relative measurement needs a landmark-message");
    if (landmark->robot != b || landmark->step != measurement.step || landmark->master != a ||
        landmark->pi_ids.size() != landmark->Pi.size()) {
      throw std::invalid_argument("ImdclRowAgent::make_update: landmark-message does not match the measurement");
    }
    for (std::size_t k = 0; k < landmark->pi_ids.size(); ++k) pi_b.emplace(landmark->pi_ids[k], &landmark->Pi[k]);
    t = detail::master_terms(measurement, model, filter_.x(), filter_.P(), filter_.Phi(), &landmark->x, &landmark->P,
                             &landmark->Phi, &Pi(b), own_gate);  // (31a)-(31c)
  } else {
    t = detail::master_terms(measurement, model, filter_.x(), filter_.P(), filter_.Phi(), nullptr, nullptr, nullptr,
                             nullptr, own_gate);
  }
  if (!t) return std::nullopt;

  RowUpdateMessage u;  // (32) (a, b, r_bar, Gamma_1, ..., Gamma_N)
  u.master = a;
  u.landmark_robot = b;
  u.step = filter_.step();
  u.r_bar = t->w.r_bar;
  for (const TeamMember& m : team_) {
    const int j = m.id;
    Eigen::MatrixXd gamma;
    if (j == a) {
      gamma = t->Gamma_a;
    } else if (j == b) {
      gamma = t->Gamma_b;
    } else if (!relative) {
      // (31d) with b = a, H~_a = 0: Gamma_j = (Pi^a_aj)^T Phi^aT H~_b^T S^-1/2.
      gamma = Pi(j).transpose() * t->A_b;
    } else {
      const auto it = pi_b.find(j);
      if (it == pi_b.end()) throw std::invalid_argument("ImdclRowAgent::make_update: landmark-message lacks Pi_bj");
      // (31d) Gamma_j = (Pi^b_bj)^T Phi^bT H~_b^T S^-1/2 - (Pi^a_aj)^T Phi^aT H~_a^T S^-1/2.
      gamma = it->second->transpose() * t->A_b - Pi(j).transpose() * t->A_a;
    }
    u.gamma_ids.push_back(j);
    u.Gamma.push_back(std::move(gamma));
  }
  return u;
}

void ImdclRowAgent::apply(const RowUpdateMessage& update) {
  filter_.require_step(update.step);
  if (update.gamma_ids.size() != update.Gamma.size()) throw std::invalid_argument("RowUpdateMessage: malformed");
  // Message positions ordered by id (stable: the first of duplicate ids wins, as a map's emplace would do);
  // then (33c) walks pi_ (ascending id) and this list together instead of looking every robot up.
  const auto& ids = update.gamma_ids;
  std::vector<std::size_t> order(ids.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  if (!std::is_sorted(ids.begin(), ids.end())) {
    std::stable_sort(order.begin(), order.end(), [&](std::size_t l, std::size_t r) { return ids[l] < ids[r]; });
  }
  const auto find = [&](std::size_t& pos, int j) -> const Eigen::MatrixXd* {  // first position >= pos with id j
    while (pos < order.size() && ids[order[pos]] < j) ++pos;
    return pos < order.size() && ids[order[pos]] == j ? &update.Gamma[order[pos]] : nullptr;
  };
  std::size_t pos = 0;
  const Eigen::MatrixXd* self = find(pos, id());
  if (!self) throw std::invalid_argument("RowUpdateMessage: no Gamma for this robot");
  const Eigen::VectorXd& r_bar = update.r_bar;
  const Eigen::MatrixXd& Gi = *self;
  filter_.correct_decoupled(Gi, r_bar);  // (33a), (33b)
  pos = 0;
  for (auto& [j, pi] : pi_) {
    const Eigen::MatrixXd* g = find(pos, j);
    if (!g) throw std::invalid_argument("RowUpdateMessage: no Gamma for robot " + std::to_string(j));
    detail::subtract_outer(pi, Gi, *g);  // (33c) Pi_ij -= Gamma_i Gamma_j^T
  }
}

void ImdclRowAgent::remove_robot(int id) {
  if (id == this->id()) throw std::invalid_argument("ImdclRowAgent::remove_robot: cannot remove oneself");
  if (pi_.erase(id) == 0) throw std::invalid_argument("ImdclRowAgent::remove_robot: not in team");
  team_.erase(std::find_if(team_.begin(), team_.end(), [&](const TeamMember& m) { return m.id == id; }));
}

void ImdclRowAgent::add_robot(const TeamMember& m) {
  if (m.id == id() || pi_.count(m.id)) throw std::invalid_argument("ImdclRowAgent::add_robot: robot is in");
  if (m.dim <= 0) throw std::invalid_argument("ImdclRowAgent::add_robot: state size must be > 0");
  pi_.emplace(m.id, Eigen::MatrixXd::Zero(filter_.dim(), m.dim));
  team_.insert(std::find_if(team_.begin(), team_.end(), [&](const TeamMember& o) { return o.id > m.id; }), m);
}

std::size_t ImdclRowAgent::storage_bytes() const {
  std::size_t bytes = filter_.storage_bytes();  // x, P, Phi
  for (const auto& [j, pi] : pi_) bytes += doubles_bytes(pi);
  return bytes;
}

}  // namespace coopnav::estimation
