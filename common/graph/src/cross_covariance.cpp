// The cross-covariance on demand of Indelman et al. (IJRR 2012), section 4, two ways (CrossCovarianceMethod):
// LaterFirstSearch (exact, the default; at the end of the file) and CrossCovarianceSearch, Algorithms 1-3 as
// printed: E[X_c X_d^T] from the inverse trees T_c and T_d, built lazily one occurrence (a path to the leaf) at a
// time and shared by the three algorithms. The printed algorithm can count a known pair twice when information
// sets were inserted into the past (docs/GRAPH.md gives the smallest case found).
//
// Two details the paper leaves implicit, made explicit here:
//  - a root of G (the start of a thread) that is reached before the other tree's top is carried to the next level
//    as itself (weight I, no noise), so that its pairs with deeper nodes of the other tree are still examined
//    (otherwise E[X_root X_d^T] = P_root Phi^T of one thread would be lost); a member whose two nodes are both roots
//    and not known is uncorrelated ("the top level in both trees has been reached") and is dropped;
//  - (32) removes the members (c', d_k) with c' in pi_c(c_j); for a known pair found j < k-1 levels below, the
//    members it covers are those with c' in the sub-tree (T_c)^{c_j} at level k, which is what is removed.
#include "coopnav/graph/cooperative_graph.hpp"

#include <algorithm>
#include <deque>
#include <map>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace coopnav::graph {

using Eigen::MatrixXd;

class CrossCovarianceSearch {
public:
  CrossCovarianceSearch(const CooperativeGraph& g, CrossCovarianceStats* stats) : g_(g), stats_(stats) {}

  MatrixXd run(NodeId c, NodeId d);

private:
  /// One occurrence of a graph node in a tree: a path from the node to the tree's leaf.
  struct Occurrence {
    NodeId node = -1;
    int child = -1;   ///< occurrence one level down (towards the leaf), -1 at the leaf
    int level = 1;    ///< 1 at the leaf
    int arc = -1;     ///< index in g.node(child).parents of the arc node -> child; -1 at the leaf or when carried
    MatrixXd W;       ///< (30)-(31): weight of the path from this occurrence to the leaf
    bool expanded = false;
    std::vector<int> parents;
  };
  struct Tree {
    std::vector<Occurrence> occ;
  };

  int add_leaf(Tree& t, NodeId a);
  const std::vector<int>& parents(Tree& t, int o);
  bool is_root(NodeId a) const { return g_.node(a).parents.empty(); }
  /// w(o, child(o)) and the covariance of the arc's noise (34), (38).
  const MatrixXd& arc_weight(const Tree& t, int o) const;
  const MatrixXd* arc_noise(const Tree& t, int o) const;
  /// The occurrences on the path from o down to the leaf, indexed by level (path[level]).
  std::vector<int> path(const Tree& t, int o) const;
  bool passes_through(const Tree& t, int o, int via) const;
  /// Algorithm 3: Q_{c*d*} for the known pair (cs in T_c, ds in T_d).
  MatrixXd noise_terms(int cs, int ds);
  /// Step 3-11 of Algorithm 3 for one side: the noise on the path `low` => leaf of tree A that is correlated with
  /// the sub-tree (T_B)^{high}; returns sum over found occurrences beta of W_A(beta) S W_B(beta)^T (or transposed).
  MatrixXd noise_side(Tree& A, int low, Tree& B, int high, bool a_is_c);
  void count_tree_node();

  const CooperativeGraph& g_;
  CrossCovarianceStats* stats_;
  Tree tc_, td_;
  MatrixXd I_;
  std::size_t tree_nodes_ = 0;

  static constexpr std::size_t kMaxTreeNodes = 4'000'000;
  static constexpr std::size_t kMaxMembers = 4'000'000;
};

void CrossCovarianceSearch::count_tree_node() {
  if (++tree_nodes_ > kMaxTreeNodes) {
    throw std::runtime_error("CooperativeGraph::cross_covariance: the trees exceed " + std::to_string(kMaxTreeNodes) +
                             " nodes; bound the graph (evict old nodes) before asking");
  }
}

int CrossCovarianceSearch::add_leaf(Tree& t, NodeId a) {
  Occurrence o;
  o.node = a;
  o.W = I_;
  t.occ.push_back(std::move(o));
  count_tree_node();
  return static_cast<int>(t.occ.size()) - 1;
}

const std::vector<int>& CrossCovarianceSearch::parents(Tree& t, int o) {
  if (!t.occ[static_cast<std::size_t>(o)].expanded) {
    const NodeId a = t.occ[static_cast<std::size_t>(o)].node;
    const auto& arcs = g_.node(a).parents;
    std::vector<int> ps;
    auto add = [&](NodeId from, int arc, const MatrixXd& w) {
      Occurrence p;
      p.node = from;
      p.child = o;
      p.level = t.occ[static_cast<std::size_t>(o)].level + 1;
      p.arc = arc;
      p.W = t.occ[static_cast<std::size_t>(o)].W * w;  // (30): W(c_k) = W(c_{k-1}) w(c_k, c_{k-1})
      t.occ.push_back(std::move(p));
      count_tree_node();
      ps.push_back(static_cast<int>(t.occ.size()) - 1);
    };
    if (arcs.empty()) {
      add(a, -1, I_);  // a root carried to the next level as itself
    } else {
      for (std::size_t i = 0; i < arcs.size(); ++i) add(arcs[i].from, static_cast<int>(i), arcs[i].weight);
    }
    t.occ[static_cast<std::size_t>(o)].parents = std::move(ps);
    t.occ[static_cast<std::size_t>(o)].expanded = true;
  }
  return t.occ[static_cast<std::size_t>(o)].parents;
}

const MatrixXd& CrossCovarianceSearch::arc_weight(const Tree& t, int o) const {
  const Occurrence& x = t.occ[static_cast<std::size_t>(o)];
  if (x.arc < 0) return I_;
  return g_.node(t.occ[static_cast<std::size_t>(x.child)].node).parents[static_cast<std::size_t>(x.arc)].weight;
}

const MatrixXd* CrossCovarianceSearch::arc_noise(const Tree& t, int o) const {
  const Occurrence& x = t.occ[static_cast<std::size_t>(o)];
  if (x.arc < 0) return nullptr;
  return &g_.node(t.occ[static_cast<std::size_t>(x.child)].node).parents[static_cast<std::size_t>(x.arc)].noise_cov;
}

std::vector<int> CrossCovarianceSearch::path(const Tree& t, int o) const {
  std::vector<int> p(static_cast<std::size_t>(t.occ[static_cast<std::size_t>(o)].level) + 1, -1);
  for (int x = o; x >= 0; x = t.occ[static_cast<std::size_t>(x)].child) p[static_cast<std::size_t>(t.occ[static_cast<std::size_t>(x)].level)] = x;
  return p;
}

bool CrossCovarianceSearch::passes_through(const Tree& t, int o, int via) const {
  const int level = t.occ[static_cast<std::size_t>(via)].level;
  int x = o;
  while (x >= 0 && t.occ[static_cast<std::size_t>(x)].level > level) x = t.occ[static_cast<std::size_t>(x)].child;
  return x == via;
}

MatrixXd CrossCovarianceSearch::noise_side(Tree& A, int low, Tree& B, int high, bool a_is_c) {
  const int n = g_.state_dim();
  MatrixXd Q = MatrixXd::Zero(n, n);
  const std::vector<int> pa = path(A, low);
  const int j = A.occ[static_cast<std::size_t>(low)].level;
  if (j <= 1) return Q;
  // The nodes of the path low => leaf below `low`, each at its lowest level (a carried root repeats its node).
  std::unordered_map<NodeId, int> on_path;
  for (int i = j - 1; i >= 1; --i) on_path[A.occ[static_cast<std::size_t>(pa[static_cast<std::size_t>(i)])].node] = i;
  const int depth_low = g_.node(A.occ[static_cast<std::size_t>(low)].node).depth;
  std::deque<int> todo{high};
  while (!todo.empty()) {
    const int o = todo.front();
    todo.pop_front();
    if (stats_) ++stats_->noise_nodes;
    const NodeId v = B.occ[static_cast<std::size_t>(o)].node;
    auto hit = on_path.find(v);
    if (hit != on_path.end()) {
      // Step 7: E[eta eta^T] of the path low -> ... -> beta, each arc's noise carried to beta: (37)-(39), (41)-(42).
      const int i = hit->second;
      MatrixXd S = MatrixXd::Zero(n, n);
      MatrixXd V = MatrixXd::Identity(n, n);  // weight of the path pa[m] => pa[i]
      for (int m = i; m < j; ++m) {
        const int x = pa[static_cast<std::size_t>(m + 1)];  // the arc pa[m+1] -> pa[m]
        if (const MatrixXd* N = arc_noise(A, x)) S += V * *N * V.transpose();
        V = V * arc_weight(A, x);
      }
      const MatrixXd& WA = A.occ[static_cast<std::size_t>(pa[static_cast<std::size_t>(i)])].W;
      const MatrixXd& WB = B.occ[static_cast<std::size_t>(o)].W;
      // Step 8 (and its mirror in step 12): W_c(beta) E[eta eta^T] W_d(beta)^T.
      Q += a_is_c ? MatrixXd(WA * S * WB.transpose()) : MatrixXd(WB * S * WA.transpose());
      continue;  // Step 9: U <- U \ (T)^beta
    }
    // Every node on the path is a strict descendant of `low`; nothing at its depth or above can be or reach one.
    if (g_.node(v).depth <= depth_low) continue;
    for (int p : parents(B, o)) todo.push_back(p);
  }
  return Q;
}

MatrixXd CrossCovarianceSearch::noise_terms(int cs, int ds) {
  return noise_side(tc_, cs, td_, ds, true) + noise_side(td_, ds, tc_, cs, false);
}

MatrixXd CrossCovarianceSearch::run(NodeId c, NodeId d) {
  const int n = g_.state_dim();
  I_ = MatrixXd::Identity(n, n);
  MatrixXd E = MatrixXd::Zero(n, n);
  std::vector<std::pair<int, int>> M{{add_leaf(tc_, c), add_leaf(td_, d)}};  // M_1 = {(c, d)}
  int k = 1;
  while (!M.empty()) {
    if (stats_) stats_->levels = k;
    std::vector<char> alive(M.size(), 1);
    for (std::size_t r = 0; r < M.size(); ++r) {
      if (!alive[r]) continue;
      if (stats_) ++stats_->members;
      const auto [ck, dk] = M[r];
      // Algorithm 2: the first known pair (c_k, d_l) or (c_l, d_k), l = 1..k.
      const std::vector<int> pc = path(tc_, ck);
      const std::vector<int> pd = path(td_, dk);
      int cs = -1, ds = -1;
      const MatrixXd* K = nullptr;
      for (int l = 1; l <= k && !K; ++l) {
        const int dl = pd[static_cast<std::size_t>(l)];
        const int cl = pc[static_cast<std::size_t>(l)];
        if ((K = g_.known(tc_.occ[static_cast<std::size_t>(ck)].node, td_.occ[static_cast<std::size_t>(dl)].node))) {
          cs = ck;
          ds = dl;
        } else if ((K = g_.known(tc_.occ[static_cast<std::size_t>(cl)].node, td_.occ[static_cast<std::size_t>(dk)].node))) {
          cs = cl;
          ds = dk;
        }
      }
      if (!K) continue;
      if (stats_) ++stats_->known_pairs;
      // Algorithm 2 step 15 with Algorithm 3; Algorithm 1 step 7.
      E += tc_.occ[static_cast<std::size_t>(cs)].W * *K * td_.occ[static_cast<std::size_t>(ds)].W.transpose() + noise_terms(cs, ds);
      // (32): the members this known pair accounts for.
      for (std::size_t s = r; s < M.size(); ++s) {
        if (!alive[s]) continue;
        const auto [c2, d2] = M[s];
        if (ds == dk ? (d2 == dk && passes_through(tc_, c2, cs)) : (c2 == ck && passes_through(td_, d2, ds))) alive[s] = 0;
      }
    }
    // (33): M_{k+1} from the parents of what is left.
    std::vector<std::pair<int, int>> next;
    for (std::size_t r = 0; r < M.size(); ++r) {
      if (!alive[r]) continue;
      const auto [a, b] = M[r];
      if (is_root(tc_.occ[static_cast<std::size_t>(a)].node) && is_root(td_.occ[static_cast<std::size_t>(b)].node)) continue;
      const std::vector<int> pa = parents(tc_, a);
      const std::vector<int>& pb = parents(td_, b);
      for (int x : pa)
        for (int y : pb) next.emplace_back(x, y);
      if (next.size() > kMaxMembers) {
        throw std::runtime_error("CooperativeGraph::cross_covariance: more than " + std::to_string(kMaxMembers) +
                                 " members at level " + std::to_string(k + 1) + "; bound the graph before asking");
      }
    }
    M = std::move(next);
    ++k;
  }
  if (stats_) stats_->tree_nodes = tree_nodes_;
  return E;
}

// E[X_a X_b^T] with a the later node: X_a = sum_i w(p_i, a) X_{p_i} + eta_a, and eta_a (the process noise of a
// transition (22), the measurement noise of an update (23)) only reaches a's descendants, none of which is b, so
// E[X_a X_b^T] = sum_i w(p_i, a) E[X_{p_i} X_b^T]. Two distinct roots are
// independent initial errors. Known pairs and memoized pairs end the expansion.
class LaterFirstSearch {
public:
  LaterFirstSearch(const CooperativeGraph& g, CrossCovarianceStats* stats) : g_(g), stats_(stats) {}

  MatrixXd run(NodeId c, NodeId d) {
    struct Frame {
      NodeId a, b;
      bool expanded;
      int chain;
    };
    std::vector<Frame> stack{{c, d, false, 1}};
    while (!stack.empty()) {
      Frame& f = stack.back();
      if (have(f.a, f.b)) {
        stack.pop_back();
        continue;
      }
      const NodeId a = f.a, b = f.b;
      const bool expand_a = expands_a(a, b);
      const auto& arcs = g_.node(expand_a ? a : b).parents;
      if (arcs.empty()) {  // two distinct roots
        memo(a, b, MatrixXd::Zero(g_.n_, g_.n_));
        stack.pop_back();
        continue;
      }
      if (!f.expanded) {
        f.expanded = true;
        const int chain = f.chain + 1;
        if (stats_) {
          ++stats_->tree_nodes;
          stats_->levels = std::max(stats_->levels, chain);
        }
        for (const auto& arc : arcs) {
          const NodeId pa = expand_a ? arc.from : a, pb = expand_a ? b : arc.from;
          if (!have(pa, pb)) stack.push_back({pa, pb, false, chain});
        }
        continue;
      }
      MatrixXd E = MatrixXd::Zero(g_.n_, g_.n_);
      for (const auto& arc : arcs) E += expand_a ? MatrixXd(arc.weight * value(arc.from, b)) : MatrixXd(value(a, arc.from) * arc.weight.transpose());
      memo(a, b, std::move(E));
      stack.pop_back();
    }
    return value(c, d);
  }

private:
  // The later node (time, then depth) is never an ancestor of the other: arcs never go back in time, and of two
  // nodes at one time a descendant is deeper. Walking both threads back in time together meets the known pairs of
  // the updates between them (their inputs are close in time) instead of walking one thread to its root.
  bool expands_a(NodeId a, NodeId b) const {
    const auto& A = g_.node(a);
    const auto& B = g_.node(b);
    if (A.time != B.time) return A.time > B.time;
    if (A.depth != B.depth) return A.depth > B.depth;
    return !A.parents.empty();
  }
  static std::pair<NodeId, NodeId> key(NodeId a, NodeId b) { return {std::min(a, b), std::max(a, b)}; }
  bool have(NodeId a, NodeId b) {
    if (stats_) ++stats_->members;
    if (g_.known(a, b)) {
      if (stats_) ++stats_->known_pairs;
      return true;
    }
    return memo_.count(key(a, b)) > 0;
  }
  MatrixXd value(NodeId a, NodeId b) const {
    if (const MatrixXd* K = g_.known(a, b)) return *K;
    const MatrixXd& M = memo_.at(key(a, b));
    return a <= b ? M : MatrixXd(M.transpose());
  }
  void memo(NodeId a, NodeId b, MatrixXd E) { memo_[key(a, b)] = a <= b ? std::move(E) : MatrixXd(E.transpose()); }

  const CooperativeGraph& g_;
  CrossCovarianceStats* stats_;
  std::map<std::pair<NodeId, NodeId>, MatrixXd> memo_;  ///< E[X_a X_b^T] for a <= b
};

MatrixXd CooperativeGraph::cross_covariance(NodeId c, NodeId d, CrossCovarianceStats* stats, CrossCovarianceMethod method) const {
  node(c);
  node(d);
  if (stats) *stats = CrossCovarianceStats{};
  if (method == CrossCovarianceMethod::kLaterFirst) return LaterFirstSearch(*this, stats).run(c, d);
  CrossCovarianceSearch search(*this, stats);
  return search.run(c, d);
}

}  // namespace coopnav::graph
