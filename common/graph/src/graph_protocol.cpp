#include "coopnav/graph/graph_protocol.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>
#include <string>

namespace coopnav::graph {

using Eigen::MatrixXd;

namespace {

std::vector<NodeId> insert_sets(CooperativeGraph& g, const std::vector<ParticipantMsg>& participants) {
  std::vector<NodeId> nodes;
  for (std::size_t i = 0; i < participants.size(); ++i) {
    try {
      nodes.push_back(insert_information_set(g, participants[i].set));
    } catch (const std::exception& e) {
      throw std::invalid_argument("participant " + std::to_string(i) + ": " + e.what());
    }
    for (std::size_t j = 0; j + 1 < nodes.size(); ++j)
      if (nodes[j] == nodes.back()) throw std::invalid_argument("participant " + std::to_string(i) + " repeats participant " + std::to_string(j));
  }
  return nodes;
}

std::vector<UpdateInput> inputs_of(const std::vector<ParticipantMsg>& participants, const std::vector<NodeId>& nodes) {
  std::vector<UpdateInput> in;
  for (std::size_t i = 0; i < participants.size(); ++i) in.push_back({nodes[i], participants[i].H, participants[i].D, participants[i].R});
  return in;
}

}  // namespace

InformationSetMsg information_set_message(const CooperativeGraph& graph, int robot, const InsTrack& track, long tick) {
  InformationSetMsg m;
  m.robot = robot;
  m.t = static_cast<double>(tick);
  m.P = track.at(tick).P;
  const ThreadLocation loc = graph.locate(robot, m.t);
  m.t_alpha = graph.time(loc.alpha);
  const long alpha = std::lround(m.t_alpha);
  const MatrixXd Q = MatrixXd::Zero(m.P.rows(), m.P.cols());
  m.from_alpha = Transition{loc.existing ? MatrixXd::Identity(m.P.rows(), m.P.cols()) : MatrixXd(track.transition(alpha, tick)), Q};
  if (loc.gamma) {
    m.t_gamma = graph.time(*loc.gamma);
    m.to_gamma = Transition{track.transition(tick, std::lround(*m.t_gamma)), Q};
  }
  return m;
}

NodeId insert_information_set(CooperativeGraph& g, const InformationSetMsg& s) {
  const ThreadLocation loc = g.locate(s.robot, s.t);
  if (!loc.existing) {
    const std::optional<double> t_gamma = loc.gamma ? std::optional<double>(g.time(*loc.gamma)) : std::nullopt;
    if (g.time(loc.alpha) != s.t_alpha || t_gamma != s.t_gamma) {
      throw std::invalid_argument("it does not fit this copy of the graph: robot " + std::to_string(s.robot) + " at t=" +
                                  std::to_string(s.t) + " goes after t=" + std::to_string(g.time(loc.alpha)) +
                                  " here, after t=" + std::to_string(s.t_alpha) + " in the message");
    }
  }
  return g.add_information_set(s.robot, s.t, s.P, s.from_alpha, s.to_gamma);
}

PreparedUpdate prepare_update(const CooperativeGraph& graph, const std::vector<InformationSetMsg>& sets, bool cross_covariances) {
  PreparedUpdate u{graph, {}, {}, {}};
  for (std::size_t i = 0; i < sets.size(); ++i) {
    try {
      u.nodes.push_back(insert_information_set(u.graph, sets[i]));
    } catch (const std::exception& e) {
      throw std::invalid_argument("information set " + std::to_string(i) + ": " + e.what());
    }
  }
  const std::size_t r = u.nodes.size();
  u.P.resize(r);
  u.cross.assign(r, std::vector<MatrixXd>(r));
  for (std::size_t i = 0; i < r; ++i) {
    u.P[i] = u.graph.covariance(u.nodes[i]);
    for (std::size_t j = 0; j < r; ++j) {
      if (j == i) continue;
      if (!cross_covariances) u.cross[i][j] = MatrixXd::Zero(u.P[i].rows(), sets[j].P.rows());
      else u.cross[i][j] = j < i ? MatrixXd(u.cross[j][i].transpose()) : u.graph.cross_covariance(u.nodes[i], u.nodes[j]);
    }
  }
  return u;
}

GraphUpdateMsg compact(const GraphUpdateMsg& m) {
  GraphUpdateMsg c = m;
  const Eigen::Index n = m.K.rows();
  c.K = MatrixXd::Identity(n, n);
  for (ParticipantMsg& p : c.participants) {
    const MatrixXd KD = m.K * p.D;
    MatrixXd N = KD * p.R * KD.transpose();
    N = 0.5 * (N + N.transpose());
    const Eigen::SelfAdjointEigenSolver<MatrixXd> eig(N);
    p.H = m.K * p.H;
    p.D = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
    p.R = MatrixXd::Identity(n, n);
  }
  return c;
}

GraphUpdateMsg perform_update(CooperativeGraph& graph, const std::vector<ParticipantMsg>& participants) {
  if (participants.size() < 2) throw std::invalid_argument("perform_update: a multi-robot update needs at least two information sets");
  CooperativeGraph g = graph;  // all or nothing
  GraphUpdateMsg m;
  m.index = g.updates();
  m.participants = participants;
  const std::vector<NodeId> nodes = insert_sets(g, participants);
  const std::size_t r = nodes.size();
  std::vector<MatrixXd> P(r);
  m.cross.assign(r, std::vector<MatrixXd>(r));
  for (std::size_t i = 0; i < r; ++i) {
    P[i] = g.covariance(nodes[i]);
    for (std::size_t j = 0; j < r; ++j)
      if (j != i) m.cross[i][j] = j < i ? MatrixXd(m.cross[j][i].transpose()) : g.cross_covariance(nodes[i], nodes[j]);
  }
  const std::vector<UpdateInput> in = inputs_of(participants, nodes);
  m.K = partial_update_gain(0, in, P, m.cross);
  g.add_update(0, in, m.K, m.cross);
  graph = std::move(g);
  return m;
}

NodeId apply_update(CooperativeGraph& graph, const GraphUpdateMsg& m) {
  const std::string who = "graph update " + std::to_string(m.index) + ": ";
  if (m.index != graph.updates()) {
    throw std::invalid_argument(who + (m.index < graph.updates() ? "already applied (this graph has " : "out of order (this graph has ") +
                                std::to_string(graph.updates()) + " updates)");
  }
  if (m.participants.size() < 2) throw std::invalid_argument(who + "fewer than two participants");
  CooperativeGraph g = graph;
  try {
    const std::vector<NodeId> nodes = insert_sets(g, m.participants);
    const NodeId post = g.add_update(0, inputs_of(m.participants, nodes), m.K, m.cross);
    graph = std::move(g);
    return post;
  } catch (const std::exception& e) {
    throw std::invalid_argument(who + e.what());
  }
}

}  // namespace coopnav::graph
