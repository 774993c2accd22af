#include "coopnav/graph/cooperative_graph.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <iterator>
#include <set>
#include <stdexcept>
#include <string>

namespace coopnav::graph {

using Eigen::MatrixXd;

namespace {

void require_square(const MatrixXd& M, int n, const std::string& what) {
  if (M.rows() != n || M.cols() != n) {
    throw std::invalid_argument(what + " must be " + std::to_string(n) + "x" + std::to_string(n) + ", got " +
                                std::to_string(M.rows()) + "x" + std::to_string(M.cols()));
  }
  if (!M.allFinite()) throw std::invalid_argument(what + " has a NaN or infinite entry");
}

std::string node_name(NodeId a) { return "node " + std::to_string(a); }

}  // namespace

const CooperativeGraph::Node& CooperativeGraph::node(NodeId a) const {
  auto it = nodes_.find(a);
  if (it == nodes_.end()) {
    throw std::out_of_range("CooperativeGraph: no " + node_name(a) + (a >= 0 && a < next_id_ ? " (evicted)" : ""));
  }
  return it->second;
}
CooperativeGraph::Node& CooperativeGraph::node(NodeId a) {
  return const_cast<Node&>(static_cast<const CooperativeGraph&>(*this).node(a));
}

NodeId CooperativeGraph::insert(Node v) {
  const NodeId id = next_id_++;
  nodes_.emplace(id, std::move(v));
  return id;
}

NodeId CooperativeGraph::add_thread(int robot, double time, const MatrixXd& P0) {
  if (threads_.count(robot)) throw std::invalid_argument("CooperativeGraph: robot " + std::to_string(robot) + " already has a thread");
  if (!std::isfinite(time)) throw std::invalid_argument("CooperativeGraph: thread start time is not finite");
  require_square(P0, n_, "CooperativeGraph: P0 of robot " + std::to_string(robot));
  Node v;
  v.robot = robot;
  v.time = time;
  v.P = P0;
  const NodeId id = insert(std::move(v));
  threads_[robot].push_back(id);
  return id;
}

NodeId CooperativeGraph::head(int robot) const {
  auto it = threads_.find(robot);
  if (it == threads_.end()) throw std::invalid_argument("CooperativeGraph: unknown robot " + std::to_string(robot));
  return it->second.back();
}

ThreadLocation CooperativeGraph::locate(int robot, double time) const {
  auto it = threads_.find(robot);
  if (it == threads_.end()) throw std::invalid_argument("CooperativeGraph: unknown robot " + std::to_string(robot));
  const auto& thread = it->second;
  if (std::isfinite(time) && time < cut_) {
    throw std::invalid_argument("CooperativeGraph: time " + std::to_string(time) + " of robot " + std::to_string(robot) +
                                " is in the evicted history (before t=" + std::to_string(cut_) + ")");
  }
  if (!std::isfinite(time) || time < node(thread.front()).time) {
    throw std::invalid_argument("CooperativeGraph: time " + std::to_string(time) + " is before the thread of robot " +
                                std::to_string(robot) + " starts");
  }
  // The last node with time <= t (a posterior comes after the prior it updates, so it wins a tie).
  auto after = std::upper_bound(thread.begin(), thread.end(), time,
                                [this](double t, NodeId a) { return t < node(a).time; });
  ThreadLocation loc;
  loc.alpha = *(after - 1);
  if (node(loc.alpha).time == time) loc.existing = loc.alpha;
  if (after != thread.end()) loc.gamma = *after;
  return loc;
}

void CooperativeGraph::raise_depths(NodeId from) {
  std::deque<NodeId> todo{from};
  while (!todo.empty()) {
    const NodeId a = todo.front();
    todo.pop_front();
    int depth = 0;
    for (const Arc& arc : node(a).parents) depth = std::max(depth, node(arc.from).depth + 1);
    if (depth <= node(a).depth && a != from) continue;
    node(a).depth = std::max(depth, node(a).depth);
    for (NodeId ch : node(a).children) todo.push_back(ch);
  }
}

NodeId CooperativeGraph::add_information_set(int robot, double time, const MatrixXd& P, const Transition& from_alpha,
                                             const std::optional<Transition>& to_gamma) {
  const ThreadLocation loc = locate(robot, time);
  if (loc.existing) return *loc.existing;
  const std::string who = "CooperativeGraph: information set of robot " + std::to_string(robot) + " at t=" + std::to_string(time);
  require_square(P, n_, who + ": P");
  require_square(from_alpha.Phi, n_, who + ": Phi alpha->beta");
  require_square(from_alpha.Q, n_, who + ": Q alpha->beta");
  if (loc.gamma.has_value() != to_gamma.has_value()) {
    throw std::invalid_argument(who + ": " + (loc.gamma ? "the thread goes on after t, the transition beta->gamma is missing"
                                                        : "the thread ends before t, there is no gamma to connect to"));
  }
  if (to_gamma) {
    require_square(to_gamma->Phi, n_, who + ": Phi beta->gamma");
    require_square(to_gamma->Q, n_, who + ": Q beta->gamma");
    const Node& g = node(*loc.gamma);
    if (g.parents.size() != 1 || g.parents.front().from != loc.alpha) {
      throw std::logic_error(who + ": the next node of the thread is not a transition from the previous one");
    }
  }
  Node v;
  v.robot = robot;
  v.time = time;
  v.P = P;
  v.parents.push_back({loc.alpha, from_alpha.Phi, from_alpha.Q});
  const NodeId beta = insert(std::move(v));
  Node& alpha = node(loc.alpha);
  if (to_gamma) {
    // (22) alpha -> gamma becomes alpha -> beta -> gamma (section 6.1).
    Node& gamma = node(*loc.gamma);
    gamma.parents.front() = {beta, to_gamma->Phi, to_gamma->Q};
    std::replace(alpha.children.begin(), alpha.children.end(), *loc.gamma, beta);
    node(beta).children.push_back(*loc.gamma);
  } else {
    alpha.children.push_back(beta);
  }
  auto& thread = threads_[robot];
  thread.insert(std::find(thread.begin(), thread.end(), loc.alpha) + 1, beta);
  raise_depths(beta);
  return beta;
}

NodeId CooperativeGraph::add_update(int q_index, const std::vector<UpdateInput>& inputs, const MatrixXd& K,
                                    const std::vector<std::vector<MatrixXd>>& cross) {
  const std::size_t r = inputs.size();
  const std::string who = "CooperativeGraph::add_update: ";
  if (r == 0 || q_index < 0 || static_cast<std::size_t>(q_index) >= r) throw std::invalid_argument(who + "q_index outside the inputs");
  if (K.rows() != n_ || !K.allFinite()) throw std::invalid_argument(who + "K must have " + std::to_string(n_) + " finite rows");
  const Eigen::Index m = K.cols();
  if (cross.size() != r) throw std::invalid_argument(who + "cross must be r x r");
  for (std::size_t i = 0; i < r; ++i) {
    const UpdateInput& in = inputs[i];
    const std::string tag = who + "input " + std::to_string(i) + ": ";
    node(in.prior);
    for (std::size_t j = 0; j < i; ++j)
      if (inputs[j].prior == in.prior) throw std::invalid_argument(tag + "the same node twice");
    if (in.H.rows() != m || in.H.cols() != n_ || !in.H.allFinite()) throw std::invalid_argument(tag + "H must be m x n and finite");
    if (in.D.rows() != m || !in.D.allFinite()) throw std::invalid_argument(tag + "D must have m rows and be finite");
    require_square(in.R, static_cast<int>(in.D.cols()), tag + "R");
    if (cross[i].size() != r) throw std::invalid_argument(tag + "cross row must have r entries");
    for (std::size_t j = 0; j < r; ++j)
      if (j != i) require_square(cross[i][j], n_, tag + "cross[" + std::to_string(i) + "][" + std::to_string(j) + "]");
  }
  const NodeId bq = inputs[static_cast<std::size_t>(q_index)].prior;
  const int q = node(bq).robot;
  if (head(q) != bq) {
    throw std::invalid_argument(who + "the updated robot " + std::to_string(q) +
                                "'s information set is not the latest node of its thread: the graph would not stay acyclic (3.2.2)");
  }
  for (const UpdateInput& in : inputs) {
    if (node(in.prior).time > node(bq).time) {
      throw std::invalid_argument(who + "an input of robot " + std::to_string(node(in.prior).robot) + " at t=" +
                                  std::to_string(node(in.prior).time) + " is later than the updated robot's (t=" +
                                  std::to_string(node(bq).time) + "); update the latest robot instead");
    }
  }
  auto C = [&](std::size_t i, std::size_t j) -> const MatrixXd& { return i == j ? node(inputs[i].prior).P : cross[i][j]; };

  Node alpha;
  alpha.robot = q;
  alpha.time = node(bq).time;
  alpha.posterior = true;
  const MatrixXd I = MatrixXd::Identity(n_, n_);
  for (std::size_t i = 0; i < r; ++i) {
    const UpdateInput& in = inputs[i];
    const MatrixXd KD = K * in.D;
    // (24) weights; (38) noise of the arc.
    alpha.parents.push_back({in.prior, (static_cast<int>(i) == q_index ? I : MatrixXd::Zero(n_, n_)) - K * in.H,
                             KD * in.R * KD.transpose()});
  }
  // (23): E[X_alpha X_alpha^T] = sum_ij W_i C_ij W_j^T + sum_i K D_i R_i (K D_i)^T, E[X_alpha X_beta_j^T] = sum_i W_i C_ij.
  std::vector<MatrixXd> P_alpha_beta(r, MatrixXd::Zero(n_, n_));
  for (std::size_t j = 0; j < r; ++j)
    for (std::size_t i = 0; i < r; ++i) P_alpha_beta[j] += alpha.parents[i].weight * C(i, j);
  alpha.P = MatrixXd::Zero(n_, n_);
  for (std::size_t j = 0; j < r; ++j) alpha.P += P_alpha_beta[j] * alpha.parents[j].weight.transpose() + alpha.parents[j].noise_cov;
  alpha.P = 0.5 * (alpha.P + alpha.P.transpose());
  alpha.depth = 0;
  for (const Arc& arc : alpha.parents) alpha.depth = std::max(alpha.depth, node(arc.from).depth + 1);
  const NodeId a = insert(std::move(alpha));
  for (std::size_t i = 0; i < r; ++i) {
    Node& bi = node(inputs[i].prior);
    bi.children.push_back(a);
    for (std::size_t j = 0; j < r; ++j)
      if (j != i) bi.known[inputs[j].prior] = cross[i][j];
    bi.known[a] = P_alpha_beta[i].transpose();
    node(a).known[inputs[i].prior] = P_alpha_beta[i];
  }
  threads_[q].push_back(a);
  ++updates_;
  return a;
}

std::size_t CooperativeGraph::evict_before(double cut) {
  if (!std::isfinite(cut)) throw std::invalid_argument("CooperativeGraph::evict_before: the cut is not finite");
  if (cut <= cut_) return 0;
  std::set<NodeId> keep;
  for (const auto& [id, v] : nodes_)
    if (v.time >= cut) keep.insert(id);
  for (const auto& [robot, thread] : threads_) keep.insert(thread.back());
  std::set<NodeId> stubs;
  for (NodeId a : keep)
    for (const Arc& arc : node(a).parents)
      if (!keep.count(arc.from)) stubs.insert(arc.from);
  // The kept heads before the cut lose their history too: they become stubs themselves.
  for (NodeId a : keep)
    if (node(a).time < cut && !node(a).parents.empty()) stubs.insert(a);
  // The stubs' joint covariance, from the whole graph, before anything is removed.
  std::map<std::pair<NodeId, NodeId>, MatrixXd> pairs;
  const std::vector<NodeId> s(stubs.begin(), stubs.end());
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j) pairs[{s[i], s[j]}] = cross_covariance(s[i], s[j]);
  std::size_t evicted = 0;
  for (auto it = nodes_.begin(); it != nodes_.end();) {
    if (keep.count(it->first) || stubs.count(it->first)) {
      ++it;
    } else {
      it = nodes_.erase(it);
      ++evicted;
    }
  }
  for (NodeId a : stubs) node(a).parents.clear();
  for (auto& [id, v] : nodes_) {
    v.children.erase(std::remove_if(v.children.begin(), v.children.end(), [this](NodeId c) { return !nodes_.count(c); }),
                     v.children.end());
    for (auto k = v.known.begin(); k != v.known.end();) k = nodes_.count(k->first) ? std::next(k) : v.known.erase(k);
  }
  for (const auto& [ab, M] : pairs) {
    node(ab.first).known[ab.second] = M;
    node(ab.second).known[ab.first] = M.transpose();
  }
  for (auto& [robot, thread] : threads_)
    thread.erase(std::remove_if(thread.begin(), thread.end(), [this](NodeId a) { return !nodes_.count(a); }), thread.end());
  // Depths from the new roots, in id order is not topological (information sets are inserted late): relax instead.
  for (auto& [id, v] : nodes_) v.depth = 0;
  for (auto& [id, v] : nodes_)
    if (v.parents.empty()) raise_depths(id);
  cut_ = cut;
  return evicted;
}

std::size_t CooperativeGraph::known_pairs() const {
  std::size_t n = 0;
  for (const auto& [id, v] : nodes_) n += v.known.size();
  return n / 2;
}

const MatrixXd* CooperativeGraph::known(NodeId a, NodeId b) const {
  if (a == b) return &node(a).P;
  const auto& k = node(a).known;
  auto it = k.find(b);
  return it == k.end() ? nullptr : &it->second;
}

std::size_t CooperativeGraph::digest() const {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&h](const void* p, std::size_t bytes) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < bytes; ++i) h = (h ^ c[i]) * 1099511628211ull;
  };
  auto mix_matrix = [&](const MatrixXd& M) {
    const Eigen::Index rc[2] = {M.rows(), M.cols()};
    mix(rc, sizeof rc);
    mix(M.data(), sizeof(double) * static_cast<std::size_t>(M.size()));
  };
  mix(&cut_, sizeof cut_);
  mix(&updates_, sizeof updates_);
  for (const auto& [id, v] : nodes_) {
    mix(&id, sizeof id);
    mix(&v.robot, sizeof v.robot);
    mix(&v.time, sizeof v.time);
    mix(&v.posterior, sizeof v.posterior);
    for (const Arc& arc : v.parents) {
      mix(&arc.from, sizeof arc.from);
      mix_matrix(arc.weight);
      mix_matrix(arc.noise_cov);
    }
    mix_matrix(v.P);
    for (const auto& [b, M] : v.known) {
      mix(&b, sizeof b);
      mix_matrix(M);
    }
  }
  return static_cast<std::size_t>(h);
}

MatrixXd partial_update_gain(int q_index, const std::vector<UpdateInput>& inputs, const std::vector<MatrixXd>& P,
                             const std::vector<std::vector<MatrixXd>>& cross) {
  const std::size_t r = inputs.size();
  if (r == 0 || q_index < 0 || static_cast<std::size_t>(q_index) >= r || P.size() != r || cross.size() != r) {
    throw std::invalid_argument("partial_update_gain: q_index, P and cross must match the inputs");
  }
  const auto q = static_cast<std::size_t>(q_index);
  auto C = [&](std::size_t i, std::size_t j) -> const MatrixXd& { return i == j ? P[i] : cross[i][j]; };
  const Eigen::Index m = inputs[q].H.rows();
  MatrixXd Pqz = MatrixXd::Zero(P[q].rows(), m);
  MatrixXd Pz = MatrixXd::Zero(m, m);
  for (std::size_t i = 0; i < r; ++i) {
    Pqz += C(q, i) * inputs[i].H.transpose();                                // (77)
    Pz += inputs[i].D * inputs[i].R * inputs[i].D.transpose();               // R of (78)
    for (std::size_t j = 0; j < r; ++j)
      if ((i == q) == (j == q)) Pz += inputs[i].H * C(i, j) * inputs[j].H.transpose();  // (78): no q-other blocks
  }
  Pz = 0.5 * (Pz + Pz.transpose());
  const Eigen::LDLT<MatrixXd> ldlt(Pz);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) throw std::invalid_argument("partial_update_gain: P_z is not positive definite");
  return ldlt.solve(Pqz.transpose()).transpose();  // (76)
}

}  // namespace coopnav::graph
