// The graph of Indelman, Gurfil, Rivlin, Rotstein (IJRR 2012), section 3.3, and the on-demand cross-covariance of
// section 4 (Algorithms 1-3). Every robot keeps one copy; all copies are kept identical by the update broadcast of
// Table 1, so this class holds no robot-specific state.
//
// Nodes: a priori nodes (an information set of robot i at t_i, X_i^-(t_i)) and a posteriori nodes (the updated
// robot after a multi-robot update, X_q^+(t)). Arcs carry a weight and the covariance of the noise they add:
//   transition (22): X_b = Phi X_a + omega,                             weight Phi,           noise Q
//   update (23)-(24): X_alpha = sum_i w(beta_i, alpha) X_beta_i - K sum_i D_i v_i,
//                     w = I - K H_q for the updated robot, -K H_i else; noise of arc i: K D_i R_i (K D_i)^T (38)
// A thread (Definition 1) is the time-ordered chain of one robot's nodes. A pair is known (Definition 4) when its
// cross-covariance was stored: a node with itself, and any two nodes of one update (its priors and posterior).
#pragma once

#include <Eigen/Dense>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <utility>
#include <vector>

namespace coopnav::graph {

using NodeId = int;

/// Phi and Q of a transition relation (22) between two adjacent nodes of a thread.
struct Transition {
  Eigen::MatrixXd Phi;
  Eigen::MatrixXd Q;
};

/// One information set of a multi-robot update, as it enters (23): its a priori node and H_i, D_i, R_i.
struct UpdateInput {
  NodeId prior = -1;
  Eigen::MatrixXd H;  ///< (10) d h / d zeta_i
  Eigen::MatrixXd D;  ///< (10) d h / d y_i
  Eigen::MatrixXd R;  ///< E[v_i v_i^T]
};

/// Where an information set of a robot at time t goes in its thread (section 6.1): after alpha (the latest node
/// with time <= t) and before gamma (the next node, if any). `existing` is set when the thread already has a node
/// at exactly t (then that node is the information set and nothing is inserted).
struct ThreadLocation {
  NodeId alpha = -1;
  std::optional<NodeId> gamma;
  std::optional<NodeId> existing;
};

/// What one cross-covariance cost (section 5): levels of the two trees processed, members of the M_k examined,
/// tree nodes created (visited), known pairs found, tree nodes visited by Algorithm 3. For kLaterFirst: members
/// = node pairs evaluated, tree_nodes = pairs expanded, levels = the longest chain of expansions.
struct CrossCovarianceStats {
  int levels = 0;
  std::size_t members = 0;
  std::size_t tree_nodes = 0;
  std::size_t known_pairs = 0;
  std::size_t noise_nodes = 0;
  bool truncated = false;  ///< the search reached evicted history (the result neglects it)
};

/// How E[X_c X_d^T] is searched for in the two trees.
///  - kLaterFirst (the default, exact on every graph this class builds): the trees are expanded one node at a
///    time, always the later one (by time, then by depth, the longest path from a root); arcs never go back in
///    time, so that node is never an ancestor of the other side's and the noise of its arcs is independent of it:
///    no noise term (34)-(43) ever arises. Pairs are memoized; known pairs (Definition 4) end the expansion as in
///    Algorithm 2.
///  - kLevelSynchronous: Algorithms 1-3 as printed, both trees level by level with the noise terms of Algorithm 3.
///    Exact on the paper's scenarios (Corollary 3 holds, the example of section 7.1), not on every schedule: with
///    information sets inserted into the past it can count a known pair found through one member twice (see
///    docs/GRAPH.md and test_cross_covariance.cpp).
enum class CrossCovarianceMethod { kLaterFirst, kLevelSynchronous };

class CooperativeGraph {
public:
  explicit CooperativeGraph(int state_dim) : n_(state_dim) {}

  /// The first node of robot's thread: its initial error, E[X X^T] = P0.
  NodeId add_thread(int robot, double time, const Eigen::MatrixXd& P0);
  ThreadLocation locate(int robot, double time) const;
  /// An a priori node of robot at time with covariance P (section 6.1): inserted after alpha = locate().alpha by
  /// `from_alpha` and, when the thread goes on past time, before gamma by `to_gamma` (which replaces the arc
  /// alpha -> gamma). Returns the existing node when the thread has one at exactly that time.
  NodeId add_information_set(int robot, double time, const Eigen::MatrixXd& P, const Transition& from_alpha,
                             const std::optional<Transition>& to_gamma);
  /// The update relation (23)-(24) of robot q: inputs[q_index] is q's own current information set (the latest node
  /// of its thread, time > time of q's last update so the graph stays acyclic, 3.2.2), no earlier than any other
  /// input (arcs never go back in time). cross[i][j] = E[X_i X_j^T]
  /// among the inputs' priors (as computed by cross_covariance and broadcast in step 3 of Table 1); they are stored
  /// as known pairs, with the posterior's E[X_alpha X_alpha^T] and E[X_alpha X_beta_j^T] that (23) implies.
  NodeId add_update(int q_index, const std::vector<UpdateInput>& inputs, const Eigen::MatrixXd& K,
                    const std::vector<std::vector<Eigen::MatrixXd>>& cross);

  /// Bounds the graph (section 5, "upon reaching full capacity"): every node before `cut` is evicted except the
  /// heads of the threads and the evicted parents of what is kept, which stay as roots ("stubs") with their
  /// covariance and, stored as known pairs, their cross-covariances with each other, computed before the eviction.
  /// Arcs never go back in time (an update's inputs are no later than the updated robot's), so the noise of every
  /// kept arc is independent of the stubs and every later cross-covariance is still exact. The price: information
  /// sets before `cut` can no longer be added (locate() refuses them). Returns the number of nodes evicted.
  std::size_t evict_before(double cut);
  double cut() const { return cut_; }
  /// The stubs' stored pairs (their count is what the eviction costs in memory).
  std::size_t known_pairs() const;

  /// E[X_c X_d^T] on demand from the trees T_c and T_d (section 4).
  Eigen::MatrixXd cross_covariance(NodeId c, NodeId d, CrossCovarianceStats* stats = nullptr,
                                   CrossCovarianceMethod method = CrossCovarianceMethod::kLaterFirst) const;

  const Eigen::MatrixXd& covariance(NodeId a) const { return node(a).P; }
  int robot(NodeId a) const { return node(a).robot; }
  double time(NodeId a) const { return node(a).time; }
  bool is_posterior(NodeId a) const { return node(a).posterior; }
  std::size_t size() const { return nodes_.size(); }
  /// Update relations added so far.
  std::uint64_t updates() const { return updates_; }
  int state_dim() const { return n_; }
  std::vector<NodeId> parents_of(NodeId a) const {
    std::vector<NodeId> p;
    for (const Arc& arc : node(a).parents) p.push_back(arc.from);
    return p;
  }
  /// The latest node of robot's thread.
  NodeId head(int robot) const;
  /// A digest of the whole graph (topology, times, every matrix bit for bit), equal on two robots exactly when
  /// their graphs are (section 6.1: "all the robots remain with the same graph").
  std::size_t digest() const;

private:
  struct Arc {
    NodeId from = -1;
    Eigen::MatrixXd weight;     ///< w(from, to), (22) or (24)
    Eigen::MatrixXd noise_cov;  ///< E[eta eta^T] of the arc, (38)
  };
  struct Node {
    int robot = -1;
    double time = 0.0;
    bool posterior = false;
    int depth = 0;  ///< longest path from a root: a node is never an ancestor of one with depth <= its own
    std::vector<Arc> parents;
    std::vector<NodeId> children;
    Eigen::MatrixXd P;                          ///< E[X X^T]
    std::map<NodeId, Eigen::MatrixXd> known;  ///< E[X X_b^T] for the known pairs (this, b), b != this
  };
  const Node& node(NodeId a) const;
  Node& node(NodeId a);
  void raise_depths(NodeId from);
  /// E[X_a X_b^T] if (a, b) is known (Definition 4).
  const Eigen::MatrixXd* known(NodeId a, NodeId b) const;

  int n_;
  NodeId insert(Node v);

  std::map<NodeId, Node> nodes_;  ///< by id; ids are never reused (evicted ones stay unknown)
  NodeId next_id_ = 0;
  std::uint64_t updates_ = 0;
  double cut_ = -std::numeric_limits<double>::infinity();  ///< history before it was evicted
  std::map<int, std::vector<NodeId>> threads_;  ///< robot -> its nodes in time order (a posterior after its prior)

  friend class CrossCovarianceSearch;
  friend class LaterFirstSearch;
};

/// The gain of Appendix A for updating only robot q (r_u = 1) with z = sum_i H_i X_i + sum_i D_i v_i:
/// K = P_{X_q z} P_z^{-1} (76), P_{X_q z} = sum_j P_qj H_j^T (77),
/// P_z = H_q P_qq H_q^T + H2 P2 H2^T + sum_i D_i R_i D_i^T (78), P2 the joint covariance of the other inputs (their
/// cross terms included) and no q-other cross terms, as the paper. cross[i][j] = E[X_i X_j^T] for i != j;
/// cross[i][i] is ignored (the priors' own covariances are passed in P).
Eigen::MatrixXd partial_update_gain(int q_index, const std::vector<UpdateInput>& inputs,
                                    const std::vector<Eigen::MatrixXd>& P,
                                    const std::vector<std::vector<Eigen::MatrixXd>>& cross);

}  // namespace coopnav::graph
