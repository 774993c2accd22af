#include "coopnav/protocol/graph_convert.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "coopnav/protocol/convert.hpp"

namespace coopnav::protocol {

using Eigen::MatrixXd;

msg::GraphUpdate to_msg(const graph::GraphUpdateMsg& m, std::uint32_t sender) {
  msg::GraphUpdate w;
  w.sender(sender);
  w.update_index(m.index);
  if (!m.participants.empty()) w.stamp(m.participants.front().set.t);
  for (const graph::ParticipantMsg& p : m.participants) {
    msg::UpdateParticipant u;
    u.robot(static_cast<std::uint32_t>(p.set.robot));
    u.t(p.set.t);
    u.H(to_msg(p.H));
    u.D(to_msg(p.D));
    // R = c I (pixel noise, or a compact update's I) goes as the 1 x 1 matrix [c].
    const bool isotropic = p.R.rows() > 0 && p.R.rows() == p.R.cols() &&
                           (p.R - p.R(0, 0) * MatrixXd::Identity(p.R.rows(), p.R.cols())).cwiseAbs().maxCoeff() == 0.0;
    u.R(to_msg(isotropic ? MatrixXd::Constant(1, 1, p.R(0, 0)) : p.R));
    u.P(to_msg(p.set.P));
    u.t_alpha(p.set.t_alpha);
    u.Phi_alpha_beta(to_msg(p.set.from_alpha.Phi));
    u.Q_alpha_beta(to_msg(p.set.from_alpha.Q));
    u.has_gamma(p.set.to_gamma.has_value());
    if (p.set.to_gamma) {
      u.t_gamma(p.set.t_gamma.value_or(std::nan("")));
      u.Phi_beta_gamma(to_msg(p.set.to_gamma->Phi));
      u.Q_beta_gamma(to_msg(p.set.to_gamma->Q));
    }
    w.participants().push_back(std::move(u));
  }
  w.K_q(to_msg(m.K));
  for (std::size_t i = 0; i < m.cross.size(); ++i)
    for (std::size_t j = 0; j < m.cross[i].size(); ++j) {
      if (i == j) continue;
      msg::CrossCovariance c;
      c.i(static_cast<std::uint32_t>(i));
      c.j(static_cast<std::uint32_t>(j));
      c.P_ij(to_msg(m.cross[i][j]));
      w.cross_covariances().push_back(std::move(c));
    }
  return w;
}

graph::GraphUpdateMsg from_msg(const msg::GraphUpdate& w) {
  graph::GraphUpdateMsg m;
  m.index = w.update_index();
  const std::size_t r = w.participants().size();
  auto matrix = [](const msg::Matrix& x, const std::string& what) {
    try {
      return to_eigen(x);
    } catch (const std::exception& e) {
      throw std::invalid_argument("GraphUpdate: " + what + ": " + e.what());
    }
  };
  for (std::size_t i = 0; i < r; ++i) {
    const msg::UpdateParticipant& u = w.participants()[i];
    const std::string tag = "participant " + std::to_string(i);
    graph::ParticipantMsg p;
    p.set.robot = static_cast<int>(u.robot());
    p.set.t = u.t();
    p.set.P = matrix(u.P(), tag + " P");
    p.set.t_alpha = u.t_alpha();
    p.set.from_alpha = {matrix(u.Phi_alpha_beta(), tag + " Phi_alpha_beta"), matrix(u.Q_alpha_beta(), tag + " Q_alpha_beta")};
    if (u.has_gamma()) {
      p.set.t_gamma = u.t_gamma();
      p.set.to_gamma = graph::Transition{matrix(u.Phi_beta_gamma(), tag + " Phi_beta_gamma"), matrix(u.Q_beta_gamma(), tag + " Q_beta_gamma")};
    }
    p.H = matrix(u.H(), tag + " H");
    p.D = matrix(u.D(), tag + " D");
    p.R = matrix(u.R(), tag + " R");
    if (p.R.rows() == 1 && p.R.cols() == 1 && p.D.cols() != 1) p.R = p.R(0, 0) * MatrixXd::Identity(p.D.cols(), p.D.cols());
    m.participants.push_back(std::move(p));
  }
  m.K = matrix(w.K_q(), "K_q");
  m.cross.assign(r, std::vector<MatrixXd>(r));
  std::vector<std::vector<char>> seen(r, std::vector<char>(r, 0));
  for (const msg::CrossCovariance& c : w.cross_covariances()) {
    if (c.i() >= r || c.j() >= r || c.i() == c.j()) {
      throw std::invalid_argument("GraphUpdate: cross-covariance (" + std::to_string(c.i()) + ", " + std::to_string(c.j()) +
                                  ") is not a pair of two of the " + std::to_string(r) + " participants");
    }
    if (seen[c.i()][c.j()]) throw std::invalid_argument("GraphUpdate: cross-covariance (" + std::to_string(c.i()) + ", " + std::to_string(c.j()) + ") given twice");
    seen[c.i()][c.j()] = 1;
    m.cross[c.i()][c.j()] = matrix(c.P_ij(), "cross-covariance (" + std::to_string(c.i()) + ", " + std::to_string(c.j()) + ")");
  }
  for (std::size_t i = 0; i < r; ++i)
    for (std::size_t j = 0; j < r; ++j)
      if (i != j && !seen[i][j]) throw std::invalid_argument("GraphUpdate: cross-covariance (" + std::to_string(i) + ", " + std::to_string(j) + ") is missing");
  return m;
}

msg::InformationSet to_msg(const InformationSetReply& r) {
  msg::InformationSet w;
  w.requester(static_cast<std::uint32_t>(r.requester));
  w.request_id(static_cast<std::uint64_t>(r.slot_step));
  const Eigen::VectorXd zeta = data::nav_vector(r.nav);
  w.zeta(std::vector<double>(zeta.data(), zeta.data() + zeta.size()));
  for (const data::ImagePoint& p : r.image) {
    w.y().push_back(static_cast<double>(p.id));
    w.y().push_back(p.uv.x());
    w.y().push_back(p.uv.y());
  }
  w.P(to_msg(r.set.P));
  w.R(to_msg(MatrixXd::Constant(1, 1, r.pixel_variance)));
  w.t_alpha(r.set.t_alpha);
  w.Phi_alpha_beta(to_msg(r.set.from_alpha.Phi));
  w.Q_alpha_beta(to_msg(r.set.from_alpha.Q));
  w.t_gamma(r.set.t_gamma.value_or(-1.0));
  if (r.set.to_gamma) {
    w.Phi_beta_gamma(to_msg(r.set.to_gamma->Phi));
    w.Q_beta_gamma(to_msg(r.set.to_gamma->Q));
  }
  return w;
}

InformationSetReply from_msg(const msg::InformationSet& w) {
  const auto matrix = [](const msg::Matrix& x, const std::string& what) {
    try {
      return to_eigen(x);
    } catch (const std::exception& e) {
      throw std::invalid_argument("InformationSet: " + what + ": " + e.what());
    }
  };
  InformationSetReply r;
  r.requester = static_cast<int>(w.requester());
  r.slot_step = static_cast<long>(w.request_id());
  if (w.zeta().size() != 15) throw std::invalid_argument("InformationSet: zeta has " + std::to_string(w.zeta().size()) + " numbers, expected 15");
  r.nav = data::nav_state(Eigen::Map<const Eigen::VectorXd>(w.zeta().data(), 15));
  if (w.y().size() % 3 != 0) throw std::invalid_argument("InformationSet: y is not (id, u, v) triples");
  for (std::size_t k = 0; k < w.y().size(); k += 3) {
    const double id = w.y()[k];
    if (!(std::isfinite(id) && id == std::floor(id) && std::abs(id) < 9e15))
      throw std::invalid_argument("InformationSet: y holds a feature id that is not an integer");
    r.image.push_back({static_cast<long>(id), Eigen::Vector2d(w.y()[k + 1], w.y()[k + 2])});
  }
  r.set.robot = static_cast<int>(w.sender());
  r.set.t = w.stamp();
  r.set.P = matrix(w.P(), "P");
  const MatrixXd R = matrix(w.R(), "R");
  if (R.rows() != 1 || R.cols() != 1 || !(R(0, 0) > 0.0)) throw std::invalid_argument("InformationSet: R is not 1 x 1 and positive");
  r.pixel_variance = R(0, 0);
  r.set.t_alpha = w.t_alpha();
  r.set.from_alpha = {matrix(w.Phi_alpha_beta(), "Phi_alpha_beta"), matrix(w.Q_alpha_beta(), "Q_alpha_beta")};
  if (w.Phi_beta_gamma().rows() > 0) {
    r.set.t_gamma = w.t_gamma();
    r.set.to_gamma = graph::Transition{matrix(w.Phi_beta_gamma(), "Phi_beta_gamma"), matrix(w.Q_beta_gamma(), "Q_beta_gamma")};
  }
  const auto n = r.set.P.rows();
  if (r.set.P.cols() != n || n != 15) throw std::invalid_argument("InformationSet: P is not 15 x 15");
  for (const MatrixXd* M : {&r.set.from_alpha.Phi, &r.set.from_alpha.Q})
    if (M->rows() != n || M->cols() != n) throw std::invalid_argument("InformationSet: a transition matrix is not 15 x 15");
  if (r.set.to_gamma)
    for (const MatrixXd* M : {&r.set.to_gamma->Phi, &r.set.to_gamma->Q})
      if (M->rows() != n || M->cols() != n) throw std::invalid_argument("InformationSet: a transition matrix is not 15 x 15");
  return r;
}

}  // namespace coopnav::protocol
