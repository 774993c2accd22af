// Cost of the on-demand cross-covariance of Indelman et al. (IJRR 2012) section 5 against the number n of past
// multi-robot updates in the graph and the number r of robots: the paper bounds the worst case by O(n^2 log(rn)).
// Schedule: every tick one robot (round robin) is updated by a three-view measurement with two information sets of
// the next robot at 0-10 ticks back (inserted into its thread, section 6.1); 15-state errors, as the paper.
// Benchmarks (Arg n, r):
//   Update: the 6 cross-covariances the next update needs (its 3 information sets pairwise);
//   Bounded: Update with the graph bounded by evict_before (a 30-tick window);
//   Far:    E[X X^T] between a robot's head and another robot's node from n/2 updates ago.
// Counters: pairs (node pairs examined), expanded (pairs expanded), known (known pairs used), nodes (graph size).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <random>

#include "coopnav/graph/cooperative_graph.hpp"

namespace {

using coopnav::graph::CooperativeGraph;
using coopnav::graph::CrossCovarianceStats;
using coopnav::graph::NodeId;
using coopnav::graph::Transition;
using coopnav::graph::UpdateInput;
using Eigen::MatrixXd;
constexpr int kN = 15;

struct Schedule {
  Schedule(int updates, int robots, int evict_window = 0) : g(kN), rng(7) {
    std::normal_distribution<double> normal;
    auto random = [&](int r, int c, double s) {
      MatrixXd M(r, c);
      for (int i = 0; i < r; ++i)
        for (int j = 0; j < c; ++j) M(i, j) = s * normal(rng);
      return M;
    };
    F = MatrixXd::Identity(kN, kN) + random(kN, kN, 0.01);
    const MatrixXd A = random(kN, kN, 0.1);
    Q = A * A.transpose() + 1e-3 * MatrixXd::Identity(kN, kN);
    for (int i = 0; i < robots; ++i) g.add_thread(i, 0.0, 10.0 * MatrixXd::Identity(kN, kN));
    for (int t = 1; t <= updates; ++t) {
      const int q = t % robots, j = (q + 1) % robots;
      std::uniform_int_distribution<int> back(0, std::min(t, 10));
      std::vector<NodeId> sets{set(q, t)};
      for (int k = 0; k < 2; ++k) {
        const NodeId b = set(j, t - back(rng));
        if (std::find(sets.begin(), sets.end(), b) == sets.end()) sets.push_back(b);
      }
      if (t == updates / 2) far = sets.back();
      std::vector<UpdateInput> in;
      std::vector<MatrixXd> P;
      for (NodeId b : sets) {
        in.push_back({b, random(2, kN, 1.0), random(2, 2, 1.0), MatrixXd::Identity(2, 2)});
        P.push_back(g.covariance(b));
      }
      const auto cross = crosses(sets, nullptr);
      g.add_update(0, in, coopnav::graph::partial_update_gain(0, in, P, cross), cross);
      if (evict_window > 0 && t % 10 == 0 && t > evict_window) g.evict_before(t - evict_window);
    }
    next = {set(updates % robots, updates + 1), set((updates + 1) % robots, updates - 3), set((updates + 1) % robots, updates - 7)};
  }
  Transition transition(double dt) const {
    Transition tr{MatrixXd::Identity(kN, kN), MatrixXd::Zero(kN, kN)};
    for (int s = 0; s < static_cast<int>(dt); ++s) {
      tr.Phi = F * tr.Phi;
      tr.Q = F * tr.Q * F.transpose() + Q;
    }
    return tr;
  }
  NodeId set(int robot, double t) {
    const auto loc = g.locate(robot, t);
    if (loc.existing) return *loc.existing;
    std::optional<Transition> to_gamma;
    if (loc.gamma) to_gamma = transition(g.time(*loc.gamma) - t);
    const Transition from = transition(t - g.time(loc.alpha));
    const MatrixXd P = from.Phi * g.covariance(loc.alpha) * from.Phi.transpose() + from.Q;
    return g.add_information_set(robot, t, P, from, to_gamma);
  }
  std::vector<std::vector<MatrixXd>> crosses(const std::vector<NodeId>& sets, CrossCovarianceStats* total) const {
    std::vector<std::vector<MatrixXd>> cross(sets.size(), std::vector<MatrixXd>(sets.size()));
    for (std::size_t a = 0; a < sets.size(); ++a)
      for (std::size_t b = 0; b < sets.size(); ++b) {
        if (a == b) continue;
        CrossCovarianceStats s;
        cross[a][b] = g.cross_covariance(sets[a], sets[b], &s);
        if (total) {
          total->members += s.members;
          total->tree_nodes += s.tree_nodes;
          total->known_pairs += s.known_pairs;
        }
      }
    return cross;
  }
  CooperativeGraph g;
  std::mt19937_64 rng;
  MatrixXd F, Q;
  NodeId far = -1;
  std::vector<NodeId> next;
};

void counters(benchmark::State& state, const Schedule& s, const CrossCovarianceStats& st) {
  state.counters["n"] = static_cast<double>(state.range(0));
  state.counters["r"] = static_cast<double>(state.range(1));
  state.counters["pairs"] = static_cast<double>(st.members);
  state.counters["expanded"] = static_cast<double>(st.tree_nodes);
  state.counters["known"] = static_cast<double>(st.known_pairs);
  state.counters["nodes"] = static_cast<double>(s.g.size());
}

void BM_Graph_UpdateCrossCovariances(benchmark::State& state) {
  const Schedule s(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  CrossCovarianceStats st;
  for (auto _ : state) {
    st = {};
    benchmark::DoNotOptimize(s.crosses(s.next, &st));
  }
  counters(state, s, st);
}

// The same with the graph bounded: every 10 updates everything older than 30 ticks is evicted (exactly, see
// CooperativeGraph::evict_before); the cost no longer grows with n.
void BM_Graph_UpdateCrossCovariancesBounded(benchmark::State& state) {
  const Schedule s(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), 30);
  CrossCovarianceStats st;
  for (auto _ : state) {
    st = {};
    benchmark::DoNotOptimize(s.crosses(s.next, &st));
  }
  counters(state, s, st);
  state.counters["stub_pairs"] = static_cast<double>(s.g.known_pairs());
}

void BM_Graph_FarCrossCovariance(benchmark::State& state) {
  const Schedule s(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  CrossCovarianceStats st;
  for (auto _ : state) benchmark::DoNotOptimize(s.g.cross_covariance(s.g.head(0), s.far, &st));
  counters(state, s, st);
}

void args(benchmark::internal::Benchmark* b) {
  for (long r : {2, 3, 5})
    for (long n : {10, 30, 100, 300, 1000}) b->Args({n, r});
  b->ArgNames({"n", "r"})->MinTime(0.2)->Unit(benchmark::kMicrosecond);
}
BENCHMARK(BM_Graph_UpdateCrossCovariances)->Apply(args);
BENCHMARK(BM_Graph_UpdateCrossCovariancesBounded)->Apply(args);
BENCHMARK(BM_Graph_FarCrossCovariance)->Apply(args);

}  // namespace

BENCHMARK_MAIN();
