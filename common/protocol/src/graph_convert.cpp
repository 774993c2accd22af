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
    u.R(to_msg(p.R));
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

}  // namespace coopnav::protocol
