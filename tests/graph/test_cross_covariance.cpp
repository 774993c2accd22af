// Algorithms 1-3 of Indelman et al. (IJRR 2012) against the brute-force ledger (error_ledger.hpp): every node of the
// graph is also a ledger node, a linear function of the independent sources (each robot's initial error, its
// process noise of every tick, every measurement noise), so E[X_c X_d^T] is known exactly for any pair of nodes.
// Random schedules of two-robot and three-view updates among 2-5 robots at irregular ticks, with information sets
// at past ticks inserted into the threads (section 6.1); every cross-covariance an update needs, and the posterior
// covariance (23), must equal the ledger's to 1e-9 relative.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <map>

#include "coopnav/graph/cooperative_graph.hpp"
#include "coopnav/graph/error_ledger.hpp"
#include "coopnav/models/random.hpp"

using coopnav::graph::CooperativeGraph;
using coopnav::graph::CrossCovarianceStats;
using coopnav::graph::ErrorLedger;
using coopnav::graph::NodeId;
using coopnav::graph::Transition;
using coopnav::graph::UpdateInput;
using Eigen::MatrixXd;

namespace {

MatrixXd random_matrix(coopnav::models::Rng& rng, int r, int c, double scale = 1.0) {
  MatrixXd M(r, c);
  for (int i = 0; i < r; ++i)
    for (int j = 0; j < c; ++j) M(i, j) = scale * rng.normal();
  return M;
}
MatrixXd random_spd(coopnav::models::Rng& rng, int n, double scale = 1.0) {
  const MatrixXd A = random_matrix(rng, n, n);
  return scale * (A * A.transpose() / n + 0.1 * MatrixXd::Identity(n, n));
}

// Robots whose errors evolve tick by tick as X(t+1) = F_i(t) X(t) + w_i(t); the ledger holds each robot's error at
// every tick (restarted from the posterior after an update), the graph only the nodes the schedule creates.
class Scenario {
public:
  Scenario(int robots, int n, std::uint64_t seed) : rng_(seed), n_(n), graph_(n), traj_(static_cast<std::size_t>(robots)) {
    for (int i = 0; i < robots; ++i) {
      const MatrixXd P0 = random_spd(rng_, n, 1.0);
      const auto L = ledger_.add_root(P0);
      traj_[static_cast<std::size_t>(i)][0] = L;
      ledger_of_[graph_.add_thread(i, 0.0, P0)] = L;
    }
  }
  int robots() const { return static_cast<int>(traj_.size()); }
  int now() const { return now_; }
  CooperativeGraph& graph() { return graph_; }
  coopnav::models::Rng& rng() { return rng_; }

  void tick() {
    for (int i = 0; i < robots(); ++i) {
      const MatrixXd F = MatrixXd::Identity(n_, n_) + random_matrix(rng_, n_, n_, 0.05);
      const MatrixXd Q = random_spd(rng_, n_, 0.01);
      F_[{i, now_}] = F;
      Q_[{i, now_}] = Q;
      auto& tr = traj_[static_cast<std::size_t>(i)];
      tr[now_ + 1] = ledger_.add_transition(tr.at(now_), F, Q);
    }
    ++now_;
  }

  /// Phi and Q of robot i from tick a to tick b (the composition of the per-tick transitions).
  Transition transition(int i, int a, int b) const {
    Transition t{MatrixXd::Identity(n_, n_), MatrixXd::Zero(n_, n_)};
    for (int s = a; s < b; ++s) {
      const MatrixXd& F = F_.at({i, s});
      t.Phi = F * t.Phi;
      t.Q = F * t.Q * F.transpose() + Q_.at({i, s});
    }
    return t;
  }

  /// The information set of robot i at tick t: its graph node (inserted where it goes) with the ledger's P.
  NodeId information_set(int i, int t) {
    const auto loc = graph_.locate(i, t);
    if (loc.existing) return *loc.existing;
    const auto L = traj_[static_cast<std::size_t>(i)].at(t);
    const int ta = static_cast<int>(graph_.time(loc.alpha));
    std::optional<Transition> to_gamma;
    if (loc.gamma) to_gamma = transition(i, t, static_cast<int>(graph_.time(*loc.gamma)));
    const NodeId b = graph_.add_information_set(i, t, ledger_.covariance(L, L), transition(i, ta, t), to_gamma);
    ledger_of_[b] = L;
    return b;
  }

  ErrorLedger::Node ledger_of(NodeId a) const { return ledger_of_.at(a); }
  MatrixXd reference(NodeId a, NodeId b) const { return ledger_.covariance(ledger_of(a), ledger_of(b)); }

  /// Robot q updated now with the information sets `sets` (robot, tick) of the others; q's own at now is input 0.
  /// Returns the worst relative error of the cross-covariances and of the posterior.
  double update(int q, const std::vector<std::pair<int, int>>& sets, CrossCovarianceStats* worst_stats) {
    std::vector<NodeId> nodes{information_set(q, now_)};
    for (const auto& [i, t] : sets) nodes.push_back(information_set(i, t));
    std::sort(nodes.begin() + 1, nodes.end());
    nodes.erase(std::unique(nodes.begin() + 1, nodes.end()), nodes.end());
    nodes.erase(std::remove(nodes.begin() + 1, nodes.end(), nodes[0]), nodes.end());
    const std::size_t r = nodes.size();
    const int m = 2;
    std::vector<UpdateInput> in(r);
    std::vector<MatrixXd> P(r);
    std::vector<std::vector<MatrixXd>> cross(r, std::vector<MatrixXd>(r));
    double worst = 0.0;
    for (std::size_t i = 0; i < r; ++i) {
      const int p = 1 + static_cast<int>(i % 2);
      in[i] = {nodes[i], random_matrix(rng_, m, n_), random_matrix(rng_, m, p), random_spd(rng_, p, 0.1)};
      P[i] = graph_.covariance(nodes[i]);
      worst = std::max(worst, (P[i] - reference(nodes[i], nodes[i])).norm() / P[i].norm());
    }
    for (std::size_t i = 0; i < r; ++i) {
      for (std::size_t j = 0; j < r; ++j) {
        if (i == j) continue;
        CrossCovarianceStats stats;
        cross[i][j] = graph_.cross_covariance(nodes[i], nodes[j], &stats);
        if (worst_stats && stats.tree_nodes > worst_stats->tree_nodes) *worst_stats = stats;
        if (paper_errors_) {
          try {
            const MatrixXd E = graph_.cross_covariance(nodes[i], nodes[j], nullptr, coopnav::graph::CrossCovarianceMethod::kLevelSynchronous);
            paper_errors_->push_back((E - reference(nodes[i], nodes[j])).norm() / std::sqrt(P[i].norm() * P[j].norm()));
          } catch (const std::runtime_error&) {
            paper_errors_->push_back(-1.0);  // the trees outgrew the search's bound
          }
        }
        const MatrixXd ref = reference(nodes[i], nodes[j]);
        const double scale = std::sqrt(P[i].norm() * P[j].norm());
        const double err = (cross[i][j] - ref).norm() / scale;
        worst = std::max(worst, err);
        if (err > 1e-9 && !reported_) {
          reported_ = true;
          ADD_FAILURE() << "E[X X^T] of node " << nodes[i] << " (robot " << graph_.robot(nodes[i]) << ", t="
                        << graph_.time(nodes[i]) << ") and node " << nodes[j] << " (robot " << graph_.robot(nodes[j])
                        << ", t=" << graph_.time(nodes[j]) << ") off by " << err << "\ngraph\n"
                        << cross[i][j] << "\nledger\n"
                        << ref;
        }
      }
    }
    const MatrixXd K = coopnav::graph::partial_update_gain(0, in, P, cross);
    const NodeId post = graph_.add_update(0, in, K, cross);
    last_inputs_ = in;
    last_K_ = K;
    // The ledger's posterior (23): the same weights and noise gains, the true joint statistics of the sources.
    std::vector<std::pair<ErrorLedger::Node, MatrixXd>> parents;
    std::vector<std::pair<MatrixXd, MatrixXd>> noises;
    for (std::size_t i = 0; i < r; ++i) {
      parents.emplace_back(ledger_of(nodes[i]), MatrixXd(i == 0 ? MatrixXd(MatrixXd::Identity(n_, n_)) : MatrixXd(MatrixXd::Zero(n_, n_))) - K * in[i].H);
      noises.emplace_back(-K * in[i].D, in[i].R);
    }
    const auto L = ledger_.add_update(parents, noises);
    ledger_of_[post] = L;
    auto& tr = traj_[static_cast<std::size_t>(q)];
    tr.erase(tr.upper_bound(now_), tr.end());
    tr[now_] = L;
    worst = std::max(worst, (graph_.covariance(post) - ledger_.covariance(L, L)).norm() / graph_.covariance(post).norm());
    ++updates_;
    return worst;
  }
  int updates() const { return updates_; }
  /// Also run the level-synchronous search (Algorithms 1-3 as printed) and collect its relative errors.
  void compare_level_synchronous(std::vector<double>* errors) { paper_errors_ = errors; }
  const std::vector<UpdateInput>& last_inputs() const { return last_inputs_; }
  const MatrixXd& last_K() const { return last_K_; }
  /// The H of the last update's input whose prior is `a`.
  MatrixXd last_H(NodeId a) const {
    for (const auto& in : last_inputs_)
      if (in.prior == a) return in.H;
    throw std::logic_error("not an input of the last update");
  }

private:
  coopnav::models::Rng rng_;
  int n_;
  CooperativeGraph graph_;
  ErrorLedger ledger_;
  std::vector<std::map<int, ErrorLedger::Node>> traj_;
  std::map<NodeId, ErrorLedger::Node> ledger_of_;
  std::map<std::pair<int, int>, MatrixXd> F_, Q_;
  int now_ = 0;
  int updates_ = 0;
  bool reported_ = false;
  std::vector<UpdateInput> last_inputs_;
  std::vector<double>* paper_errors_ = nullptr;
  MatrixXd last_K_;
};

int uniform_int(coopnav::models::Rng& rng, int lo, int hi) {
  return lo + static_cast<int>(rng.index(static_cast<std::uint64_t>(hi - lo + 1)));
}

}  // namespace

// A thread alone: E[X_a X_b^T] between two nodes of one robot joined by transitions is P_a Phi^T.
TEST(CrossCovariance, OneThreadIsTheTransition) {
  Scenario s(2, 4, 3);
  for (int t = 0; t < 5; ++t) s.tick();
  const NodeId a = s.information_set(0, 2), b = s.information_set(0, 5), c = s.information_set(1, 4);
  const MatrixXd E = s.graph().cross_covariance(b, a);
  const MatrixXd ref = s.transition(0, 2, 5).Phi * s.graph().covariance(a);
  EXPECT_LT((E - ref).norm(), 1e-12 * ref.norm());
  EXPECT_EQ(s.graph().cross_covariance(a, c).norm(), 0.0);  // two robots that never met
}

// Random schedules: at irregular ticks a robot q is updated with a two-robot measurement (one other robot at a
// tick up to 25 back) or a three-view one (one other robot at two past ticks, or two others).
TEST(CrossCovariance, EqualsTheAugmentedCovarianceOnRandomSchedules) {
  double worst = 0.0;
  int total_updates = 0;
  CrossCovarianceStats biggest;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    const int robots = 2 + static_cast<int>(seed % 4);
    Scenario s(robots, 4, 100 + seed);
    auto& rng = s.rng();
    while (s.updates() < 60) {
      const int gap = 1 + uniform_int(rng, 0, 3);
      for (int g = 0; g < gap; ++g) s.tick();
      const int q = uniform_int(rng, 0, robots - 1);
      int j = uniform_int(rng, 0, robots - 2);
      if (j >= q) ++j;
      const int back = std::min(s.now(), 25);
      std::vector<std::pair<int, int>> sets{{j, s.now() - uniform_int(rng, 0, back)}};
      const double kind = rng.uniform();
      if (kind < 0.4) {
        sets.emplace_back(j, s.now() - uniform_int(rng, 0, back));  // three-view: j's two images
      } else if (kind < 0.6 && robots > 2) {
        int k = uniform_int(rng, 0, robots - 1);
        if (k != q && k != j) sets.emplace_back(k, s.now() - uniform_int(rng, 0, back));
      } else if (kind < 0.75) {
        sets.emplace_back(q, s.now() - uniform_int(rng, 1, std::max(1, back)));  // q's own past image
      }
      worst = std::max(worst, s.update(q, sets, &biggest));
    }
    total_updates += s.updates();
  }
  std::printf("%d updates: worst relative error %.3g; largest search %zu tree nodes, %zu members, %d levels\n",
              total_updates, worst, biggest.tree_nodes, biggest.members, biggest.levels);
  EXPECT_LT(worst, 1e-9);
}

// Section 7.1, Figure 6: robot II is updated at t2 with b1 (robot I) and b2 (robot III), correlated by an earlier
// update of III with I; robot III goes on to a1 (t3), a2 (t4); robot I is updated at t5 with the three-view
// measurement of a1, a2 and its own a3; c1 (I) and c3 (III) at t6. E[X_c3 X_c1^T] is (52):
//   Phi_{b2->c3} P_{b2 b1} Phi_{b1->c1}^T + Phi_{a2->c3} Q_{a1->a2} A2^T Phi_{a3->c1}^T
//     + Phi_{a1->c3} Q_{b2->a1} (A1 + A2 Phi_{a1->a2})^T Phi_{a3->c1}^T,   A_i = -K_{a3} H_{a_i},
// plus the term of the known pair (b2, b2) that (52) leaves out: b2 reaches c1 through a1 and a2 as well,
//   Phi_{b2->c3} P_{b2} Phi_{b2->a1}^T (A1 + A2 Phi_{a1->a2})^T Phi_{a3->c1}^T.
// Both searches must give it, and so must the ledger (which does not know the formula).
TEST(CrossCovariance, ExampleOfSection71) {
  Scenario s(3, 4, 71);
  const int I = 0, II = 1, III = 2;
  s.tick();
  s.update(III, {{I, 1}}, nullptr);
  s.tick();
  s.update(II, {{I, 2}, {III, 2}}, nullptr);  // b3+ from b1, b2, b3
  const NodeId b1 = *s.graph().locate(I, 2).existing, b2 = *s.graph().locate(III, 2).existing;
  s.tick();
  s.tick();
  s.tick();
  s.update(I, {{III, 3}, {III, 4}}, nullptr);  // three-view: a1, a2 of III and a3 of I
  const NodeId a1 = *s.graph().locate(III, 3).existing, a2 = *s.graph().locate(III, 4).existing;
  const NodeId a3 = s.last_inputs().front().prior;
  s.tick();
  const NodeId c1 = s.information_set(I, 6), c3 = s.information_set(III, 6);

  const MatrixXd K = s.last_K();
  const MatrixXd A1 = -K * s.last_H(a1), A2 = -K * s.last_H(a2), Ha3 = s.last_H(a3);
  const MatrixXd Id = MatrixXd::Identity(4, 4);
  const MatrixXd Phi_b2c3 = s.transition(III, 2, 6).Phi, Phi_a1c3 = s.transition(III, 3, 6).Phi,
                 Phi_a2c3 = s.transition(III, 4, 6).Phi, Phi_b2a1 = s.transition(III, 2, 3).Phi,
                 Phi_a1a2 = s.transition(III, 3, 4).Phi, Phi_a3c1 = s.transition(I, 5, 6).Phi;
  const MatrixXd Q_b2a1 = s.transition(III, 2, 3).Q, Q_a1a2 = s.transition(III, 3, 4).Q;
  const MatrixXd Phi_b1c1 = Phi_a3c1 * (Id - K * Ha3) * s.transition(I, 2, 5).Phi;
  const MatrixXd P_b2b1 = s.reference(b2, b1), P_b2 = s.reference(b2, b2);
  ASSERT_GT(P_b2b1.norm(), 1e-3 * P_b2.norm());  // the earlier update made b1, b2 correlated
  const MatrixXd eq52 = Phi_b2c3 * P_b2b1 * Phi_b1c1.transpose() + Phi_a2c3 * Q_a1a2 * A2.transpose() * Phi_a3c1.transpose() +
                        Phi_a1c3 * Q_b2a1 * (A1 + A2 * Phi_a1a2).transpose() * Phi_a3c1.transpose();
  const MatrixXd omitted = Phi_b2c3 * P_b2 * Phi_b2a1.transpose() * (A1 + A2 * Phi_a1a2).transpose() * Phi_a3c1.transpose();
  const MatrixXd ref = eq52 + omitted;
  const MatrixXd ledger = s.reference(c3, c1);
  EXPECT_LT((ref - ledger).norm(), 1e-12 * ledger.norm()) << "the reading of (52) is not the augmented covariance";
  EXPECT_GT((eq52 - ledger).norm(), 1e-6 * ledger.norm()) << "the (b2, b2) term was expected to matter";
  for (auto method : {coopnav::graph::CrossCovarianceMethod::kLaterFirst, coopnav::graph::CrossCovarianceMethod::kLevelSynchronous}) {
    CrossCovarianceStats stats;
    const MatrixXd E = s.graph().cross_covariance(c3, c1, &stats, method);
    EXPECT_LT((E - ref).norm(), 1e-12 * ref.norm()) << "method " << static_cast<int>(method);
    std::printf("method %d: %zu known pairs, %zu noise-term nodes, %d levels\n", static_cast<int>(method), stats.known_pairs,
                stats.noise_nodes, stats.levels);
  }
}

// Algorithms 1-3 as printed (kLevelSynchronous) on the same kind of schedules, shorter: how often it is exact. Its
// failures are the double count described in docs/GRAPH.md; the test asserts only that the exact search
// stays exact alongside and that the printed algorithm is exact on most pairs (it is on the paper's scenarios).
TEST(CrossCovariance, LevelSynchronousOnRandomSchedules) {
  std::vector<double> errors;
  double worst = 0.0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const int robots = 2 + static_cast<int>(seed % 3);
    Scenario s(robots, 4, 500 + seed);
    s.compare_level_synchronous(&errors);
    auto& rng = s.rng();
    while (s.updates() < 12) {
      for (int g = 0, gap = 1 + uniform_int(rng, 0, 3); g < gap; ++g) s.tick();
      const int q = uniform_int(rng, 0, robots - 1);
      int j = uniform_int(rng, 0, robots - 2);
      if (j >= q) ++j;
      const int back = std::min(s.now(), 10);
      std::vector<std::pair<int, int>> sets{{j, s.now() - uniform_int(rng, 0, back)}};
      if (rng.uniform() < 0.5) sets.emplace_back(j, s.now() - uniform_int(rng, 0, back));
      worst = std::max(worst, s.update(q, sets, nullptr));
    }
  }
  std::size_t exact = 0, wrong = 0, too_big = 0;
  double worst_paper = 0.0;
  for (double e : errors) {
    if (e < 0) ++too_big;
    else if (e <= 1e-9) ++exact;
    else {
      ++wrong;
      worst_paper = std::max(worst_paper, e);
    }
  }
  std::printf("level-synchronous: %zu cross-covariances, %zu exact, %zu off (worst %.3g), %zu beyond the tree bound\n",
              errors.size(), exact, wrong, worst_paper, too_big);
  EXPECT_LT(worst, 1e-9);
  EXPECT_GT(exact, errors.size() / 2);
}

// Bad input: a clear error naming what is wrong, and the graph untouched (its digest unchanged).
TEST(CooperativeGraph, RejectsBadInputAndStaysUntouched) {
  Scenario s(2, 3, 9);
  s.tick();
  s.tick();
  s.update(0, {{1, 1}}, nullptr);
  CooperativeGraph& g = s.graph();
  const std::size_t digest = g.digest(), size = g.size();
  const MatrixXd I3 = MatrixXd::Identity(3, 3);
  auto expect_error = [&](auto&& f, const std::string& needle) {
    try {
      f();
      ADD_FAILURE() << "no error; expected one mentioning '" << needle << "'";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
    EXPECT_EQ(g.digest(), digest);
    EXPECT_EQ(g.size(), size);
  };
  expect_error([&] { g.locate(7, 1.0); }, "unknown robot 7");
  expect_error([&] { g.add_thread(0, 0.0, I3); }, "already has a thread");
  expect_error([&] { g.add_information_set(1, 5.0, MatrixXd::Identity(2, 2), {I3, I3}, std::nullopt); }, "must be 3x3");
  MatrixXd nan = I3;
  nan(1, 1) = std::nan("");
  expect_error([&] { g.add_information_set(1, 5.0, nan, {I3, I3}, std::nullopt); }, "NaN");
  // Robot 1 at t=0.5 goes between its nodes at 0 and 1: the transition to the next node is required.
  expect_error([&] { g.add_information_set(1, 0.5, I3, {I3, I3}, std::nullopt); }, "transition beta->gamma is missing");
  expect_error([&] { g.locate(0, -1.0); }, "before the thread");
  // An update of robot 1 from a node that is not the head of its thread would make a cycle (3.2.2).
  const NodeId old = *g.locate(1, 0.0).existing;
  const NodeId head0 = g.head(0);
  const MatrixXd H = MatrixXd::Ones(1, 3), D = MatrixXd::Ones(1, 1), R = MatrixXd::Identity(1, 1);
  std::vector<UpdateInput> in{{old, H, D, R}, {head0, H, D, R}};
  std::vector<std::vector<MatrixXd>> cross{{MatrixXd(), MatrixXd::Zero(3, 3)}, {MatrixXd::Zero(3, 3), MatrixXd()}};
  expect_error([&] { g.add_update(0, in, MatrixXd::Zero(3, 1), cross); }, "acyclic");
  in[0].prior = g.head(1);
  expect_error([&] { g.add_update(0, in, MatrixXd::Zero(3, 2), cross); }, "H must be m x n");
  expect_error([&] { g.add_update(2, in, MatrixXd::Zero(3, 1), cross); }, "q_index");
  in[1].prior = 999;
  expect_error([&] { g.add_update(0, in, MatrixXd::Zero(3, 1), cross); }, "no node 999");
  expect_error([&] { g.cross_covariance(0, 999); }, "no node 999");
}

// The bounded graph: evicting everything older than 30 ticks every 10 updates keeps every later cross-covariance
// and posterior exact (the stubs carry their joint covariance), keeps the graph small, and refuses information sets
// in the evicted past.
TEST(CooperativeGraph, EvictionKeepsTheCrossCovariancesExact) {
  double worst = 0.0;
  std::size_t largest = 0, without_eviction = 0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const int robots = 2 + static_cast<int>(seed);
    Scenario s(robots, 4, 900 + seed);
    auto& rng = s.rng();
    while (s.updates() < 150) {
      for (int g = 0, gap = 1 + uniform_int(rng, 0, 3); g < gap; ++g) s.tick();
      const int q = uniform_int(rng, 0, robots - 1);
      int j = uniform_int(rng, 0, robots - 2);
      if (j >= q) ++j;
      const int back = std::min(s.now(), 25);
      std::vector<std::pair<int, int>> sets{{j, s.now() - uniform_int(rng, 0, back)}};
      if (rng.uniform() < 0.5) sets.emplace_back(j, s.now() - uniform_int(rng, 0, back));
      if (rng.uniform() < 0.3) sets.emplace_back(q, s.now() - uniform_int(rng, 1, std::max(1, back)));
      worst = std::max(worst, s.update(q, sets, nullptr));
      if (s.updates() % 10 == 0 && s.now() > 30) s.graph().evict_before(s.now() - 30);
      largest = std::max(largest, s.graph().size());
    }
    without_eviction = std::max(without_eviction, static_cast<std::size_t>(s.updates()) * 2);
    EXPECT_THROW(s.graph().locate(0, s.graph().cut() - 1.0), std::invalid_argument);
  }
  std::printf("with eviction: worst relative error %.3g, at most %zu nodes (>= %zu without)\n", worst, largest, without_eviction);
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(largest, without_eviction / 2);
}

// The schedule of section 7.2 (Figure 7's shape, our formation's times in tenths of a second): robot II updated at
// t3 with robot I's images at t1 < t2 < t3, robot I never updated. There Corollary 3 holds, and Algorithms 1-3 as
// printed are exact too.
TEST(CrossCovariance, LevelSynchronousIsExactOnTheFormationSchedule) {
  const int I = 0, II = 1;
  const std::vector<std::array<int, 3>> schedule{{86, 96, 120},  {172, 187, 215}, {295, 303, 325},
                                                 {393, 405, 435}, {508, 515, 540}, {586, 602, 625},
                                                 {715, 726, 755}, {825, 834, 860}, {906, 919, 950}};
  Scenario s(2, 6, 72);
  std::vector<double> errors;
  s.compare_level_synchronous(&errors);
  double worst = 0.0;
  for (const auto& [t1, t2, t3] : schedule) {
    while (s.now() < t3) s.tick();
    worst = std::max(worst, s.update(II, {{I, t1}, {I, t2}}, nullptr));
  }
  ASSERT_EQ(errors.size(), schedule.size() * 6);
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(*std::max_element(errors.begin(), errors.end()), 1e-9);
  EXPECT_GE(*std::min_element(errors.begin(), errors.end()), 0.0);  // no search outgrew its bound
}
