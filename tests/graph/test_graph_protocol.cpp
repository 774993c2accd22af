// The protocol of section 6.1 / Table 1 in process: every robot keeps its own copy of the graph; the updated robot
// performs the update on its copy and broadcasts it, the others apply the broadcast. All copies must stay bit-for-bit
// identical (digest) through a random schedule with eviction, and a bad, replayed or out-of-order broadcast must be
// refused with the copy untouched.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "coopnav/graph/graph_protocol.hpp"
#include "coopnav/models/random.hpp"

using namespace coopnav::graph;
using Eigen::MatrixXd;

namespace {

MatrixXd random_matrix(coopnav::models::Rng& rng, int r, int c, double scale = 1.0) {
  MatrixXd M(r, c);
  for (int i = 0; i < r; ++i)
    for (int j = 0; j < c; ++j) M(i, j) = scale * rng.normal();
  return M;
}
MatrixXd random_spd(coopnav::models::Rng& rng, int n, double scale) {
  const MatrixXd A = random_matrix(rng, n, n);
  return scale * (A * A.transpose() / n + 0.1 * MatrixXd::Identity(n, n));
}

// N robots, each with its own per-tick transition (its navigation repository) and its own copy of the graph.
class Team {
public:
  Team(int robots, int n, std::uint64_t seed) : rng_(seed), n_(n) {
    std::vector<MatrixXd> P0;
    for (int i = 0; i < robots; ++i) P0.push_back(random_spd(rng_, n, 1.0));
    for (int k = 0; k < robots; ++k) {
      copies_.emplace_back(n);
      for (int i = 0; i < robots; ++i) copies_.back().add_thread(i, 0.0, P0[static_cast<std::size_t>(i)]);
    }
  }
  int robots() const { return static_cast<int>(copies_.size()); }
  int now() const { return now_; }
  coopnav::models::Rng& rng() { return rng_; }
  CooperativeGraph& copy(int k) { return copies_[static_cast<std::size_t>(k)]; }

  void tick() {
    for (int i = 0; i < robots(); ++i) {
      F_[{i, now_}] = MatrixXd::Identity(n_, n_) + random_matrix(rng_, n_, n_, 0.05);
      Q_[{i, now_}] = random_spd(rng_, n_, 0.01);
    }
    ++now_;
  }
  Transition transition(int i, int a, int b) const {
    Transition t{MatrixXd::Identity(n_, n_), MatrixXd::Zero(n_, n_)};
    for (int s = a; s < b; ++s) {
      t.Phi = F_.at({i, s}) * t.Phi;
      t.Q = F_.at({i, s}) * t.Q * F_.at({i, s}).transpose() + Q_.at({i, s});
    }
    return t;
  }
  /// Step 2: robot i's reply for time t, from its own repository, placed in `g` (its copy with the measurement's
  /// earlier information sets already in: a robot that sends two knows where the first goes).
  InformationSetMsg information_set(const CooperativeGraph& g, int i, int t) {
    const ThreadLocation loc = g.locate(i, t);
    InformationSetMsg m;
    m.robot = i;
    m.t = t;
    const int ta = static_cast<int>(g.time(loc.alpha));
    m.t_alpha = ta;
    if (loc.gamma) m.t_gamma = g.time(*loc.gamma);
    m.from_alpha = transition(i, ta, t);
    m.P = m.from_alpha.Phi * g.covariance(loc.alpha) * m.from_alpha.Phi.transpose() + m.from_alpha.Q;
    if (loc.gamma) m.to_gamma = transition(i, t, static_cast<int>(g.time(*loc.gamma)));
    return m;
  }
  ParticipantMsg participant(CooperativeGraph& scratch, int i, int t, int m) {
    const int p = 1 + static_cast<int>(rng_.index(2));
    ParticipantMsg msg{information_set(scratch, i, t), random_matrix(rng_, m, n_), random_matrix(rng_, m, p), random_spd(rng_, p, 0.1)};
    scratch.add_information_set(i, t, msg.set.P, msg.set.from_alpha, msg.set.to_gamma);
    return msg;
  }
  /// Step 3 on q's copy, the broadcast applied by every other robot.
  GraphUpdateMsg update(int q, const std::vector<std::pair<int, int>>& sets) {
    CooperativeGraph scratch = copy(q);
    std::vector<ParticipantMsg> parts{participant(scratch, q, now_, 2)};
    for (const auto& [i, t] : sets) {
      bool repeated = false;
      for (const auto& p : parts) repeated |= p.set.robot == i && p.set.t == t;
      if (!repeated) parts.push_back(participant(scratch, i, t, 2));
    }
    const GraphUpdateMsg m = perform_update(copy(q), parts);
    for (int k = 0; k < robots(); ++k)
      if (k != q) apply_update(copy(k), m);
    return m;
  }

private:
  coopnav::models::Rng rng_;
  int n_;
  std::vector<CooperativeGraph> copies_;
  std::map<std::pair<int, int>, MatrixXd> F_, Q_;
  int now_ = 0;
};

int uniform_int(coopnav::models::Rng& rng, int lo, int hi) { return lo + static_cast<int>(rng.index(static_cast<std::uint64_t>(hi - lo + 1))); }

}  // namespace

TEST(GraphProtocol, EveryCopyStaysIdentical) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    Team team(2 + static_cast<int>(seed), 4, 40 + seed);
    auto& rng = team.rng();
    for (int u = 1; u <= 80; ++u) {
      for (int g = 0, gap = 1 + uniform_int(rng, 0, 2); g < gap; ++g) team.tick();
      const int q = uniform_int(rng, 0, team.robots() - 1);
      int j = uniform_int(rng, 0, team.robots() - 2);
      if (j >= q) ++j;
      const int back = std::min(team.now(), 20);
      std::vector<std::pair<int, int>> sets{{j, team.now() - uniform_int(rng, 0, back)}};
      if (rng.uniform() < 0.5) sets.emplace_back(j, team.now() - uniform_int(rng, 0, back));
      const GraphUpdateMsg m = team.update(q, sets);
      ASSERT_EQ(m.index, static_cast<std::uint64_t>(u - 1));
      if (u % 20 == 0)
        for (int k = 0; k < team.robots(); ++k) team.copy(k).evict_before(team.now() - 25);
      for (int k = 1; k < team.robots(); ++k) {
        ASSERT_EQ(team.copy(k).digest(), team.copy(0).digest()) << "seed " << seed << ", update " << u << ": copy " << k << " diverged";
      }
      ASSERT_EQ(team.copy(0).updates(), static_cast<std::uint64_t>(u));
    }
  }
}

TEST(GraphProtocol, RefusesBadBroadcastsAndStaysUntouched) {
  Team team(3, 3, 8);
  for (int t = 0; t < 4; ++t) team.tick();
  const GraphUpdateMsg first = team.update(0, {{1, 2}});
  team.tick();
  const GraphUpdateMsg good = [&] {
    // Robot 2's copy performs an update that robots 0 and 1 have not seen yet: keep a stale copy to test on.
    CooperativeGraph scratch = team.copy(2), placed = team.copy(2);
    std::vector<ParticipantMsg> parts{team.participant(placed, 2, team.now(), 2), team.participant(placed, 1, 1, 2)};
    return perform_update(scratch, parts);
  }();
  CooperativeGraph& g = team.copy(1);
  const std::size_t digest = g.digest();
  auto refused = [&](GraphUpdateMsg m, const std::string& needle) {
    try {
      apply_update(g, m);
      ADD_FAILURE() << "accepted; expected an error mentioning '" << needle << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
    EXPECT_EQ(g.digest(), digest);
  };
  refused(first, "already applied");
  GraphUpdateMsg m = good;
  m.index += 1;
  refused(m, "out of order");
  m = good;
  m.K(0, 0) = std::nan("");
  refused(m, "K must have 3 finite rows");
  m = good;
  m.cross[0][1] = MatrixXd::Zero(2, 2);
  refused(m, "cross[0][1]");
  m = good;
  m.participants[1].set.robot = 7;
  refused(m, "unknown robot 7");
  m = good;
  m.participants[1].H = MatrixXd::Zero(5, 3);
  refused(m, "H must be m x n");
  m = good;
  m.participants[1].set.to_gamma.reset();  // robot 1's thread goes on after t = 1 (its node at t = 2)
  refused(m, "transition beta->gamma is missing");
  m = good;
  m.participants.resize(1);
  refused(m, "fewer than two");
  m = good;
  m.participants[1].set.t_alpha = 0.5;  // placed after another node than in this copy: the copies diverged
  refused(m, "does not fit this copy");
  // The good one is accepted, once.
  EXPECT_NO_THROW(apply_update(g, good));
  EXPECT_NE(g.digest(), digest);
  EXPECT_THROW(apply_update(g, good), std::invalid_argument);
}
