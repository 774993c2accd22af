// The graph method of Indelman et al. as robot nodes over the in-process Bus (graph_node.hpp): the team of nodes,
// each with its own INS, images and copy of the graph, exchanging the messages of Table 1, against the in-process
// FormationSimulation of the same seed (one object holding both robots and one graph, no messages): every estimate
// and covariance equal; every copy of the graph equal (digest); a partner that does not answer left out, never
// waited on forever; malformed messages refused with the state untouched.
#include <gtest/gtest.h>

#include <cmath>

#include "coopnav/graph/formation.hpp"
#include "coopnav/protocol/algorithm.hpp"
#include "coopnav/protocol/graph_node.hpp"
#include "coopnav/protocol/graph_team.hpp"
#include "coopnav/protocol/team_runner.hpp"
#include "coopnav/transport/inprocess_bus.hpp"

namespace coopnav::protocol {
namespace {

using graph::FormationConfig;

FormationConfig short_formation() {
  FormationConfig c;
  c.duration = 56.0;
  c.schedule.resize(5);  // updates at 12.0, 21.5, 32.5, 43.5, 54.0 s
  return c;
}

struct TeamRun {
  TeamRunResult result;
  std::map<int, std::vector<std::uint64_t>> digests;  // per robot, after every step
  std::map<int, long> updates, left_out;
  std::size_t most_nodes = 0;  // the largest copy of the graph at the end of a step
};

TeamRun run_graph_team(const data::RunInput& input, const std::string& algorithm, const InProcessFaults& faults = {}) {
  TeamRun out;
  out.result = run_team_in_process(input, protocol::algorithm(algorithm), faults, [&](int id, const AgentNode& node) {
    const auto& g = dynamic_cast<const GraphNode&>(node);
    out.digests[id].push_back(g.digest());
    out.updates[id] = g.updates_made();
    out.left_out[id] = g.partners_left_out();
    out.most_nodes = std::max(out.most_nodes, g.graph().size());
  });
  return out;
}

double max_relative(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1e-300, b.cwiseAbs().maxCoeff());
}

// The error state of a node's estimate (x = nav_vector) against the input's truth at that step.
graph::Vector15d node_error(const data::RunInput& in, int robot, const StepEstimate& e) {
  return graph::error_state(data::nav_state(e.x), data::nav_state(in.truth.at(robot).at(static_cast<std::size_t>(e.step))));
}

void expect_equal_to_formation(graph::CrossCovarianceUse use, const std::string& algorithm) {
  FormationConfig cfg = short_formation();
  cfg.cross = use;
  const std::uint64_t seed = 11;
  const data::RunInput input = formation_run_input(cfg, seed);
  const TeamRun team = run_graph_team(input, algorithm);
  graph::FormationSimulation reference(cfg, seed);
  const graph::FormationRun ref = reference.run(5.0);

  // Every sample of the reference (before and after each update, every 5 s) against the node's estimate at that step.
  int compared = 0;
  for (const auto& s : ref.samples) {
    const long step = std::lround(s.time / input.dt);
    for (int r = 0; r < 2; ++r) {
      const int id = r == 0 ? kFormationRobotI : kFormationRobotII;
      if (!s.after_update && r == 1 && std::any_of(ref.samples.begin(), ref.samples.end(), [&](const auto& o) {
            return o.after_update && std::lround(o.time / input.dt) == step;
          }))
        continue;  // the a priori sample of an update step: the node reports the step's end (a posteriori)
      const StepEstimate& e = team.result.robots.at(id).estimates.at(static_cast<std::size_t>(step));
      ASSERT_EQ(e.step, step);
      const graph::Vector15d err = node_error(input, id, e);
      const graph::Vector15d sigma = s.P[static_cast<std::size_t>(r)].diagonal().cwiseSqrt();
      EXPECT_LT((err - s.error[static_cast<std::size_t>(r)]).cwiseQuotient(sigma).cwiseAbs().maxCoeff(), 1e-9)
          << "robot " << id << " at t=" << s.time;
      EXPECT_LT(max_relative(e.P, s.P[static_cast<std::size_t>(r)]), 1e-9) << "robot " << id << " at t=" << s.time;
      ++compared;
    }
  }
  EXPECT_GT(compared, 20);
  EXPECT_EQ(team.updates.at(kFormationRobotII), static_cast<long>(cfg.schedule.size()));
  EXPECT_EQ(team.updates.at(kFormationRobotI), 0);
  // Every copy of the graph the same after every step.
  EXPECT_EQ(team.digests.at(kFormationRobotI), team.digests.at(kFormationRobotII));
  EXPECT_EQ(team.result.rejected_messages, 0);
}

TEST(GraphTeam, NodesOverTheBusEqualTheInProcessFormation) {
  expect_equal_to_formation(graph::CrossCovarianceUse::kGraph, "graph");
}

TEST(GraphTeam, NeglectVariantEqualsTheInProcessFormation) {
  expect_equal_to_formation(graph::CrossCovarianceUse::kNeglect, "graph_neglect");
}

TEST(GraphTeam, ABoundedGraphKeepsTheEstimatesAndStaysSmall) {
  // The paper's 100 s study with every copy evicting what is older than 15 s at every step (the schedule's
  // information sets are at most 4 s old): the same estimates as with the whole graph (the eviction is exact, to
  // rounding), copies equal, and the graph no larger than the last 15 s need.
  FormationConfig cfg;
  const data::RunInput whole = formation_run_input(cfg, 21), bounded = formation_run_input(cfg, 21, 0.1, 15.0);
  const TeamRun a = run_graph_team(whole, "graph"), b = run_graph_team(bounded, "graph");
  EXPECT_EQ(b.updates.at(kFormationRobotII), static_cast<long>(cfg.schedule.size()));
  EXPECT_EQ(b.digests.at(kFormationRobotI), b.digests.at(kFormationRobotII));
  const auto& ea = a.result.robots.at(kFormationRobotII).estimates;
  const auto& eb = b.result.robots.at(kFormationRobotII).estimates;
  ASSERT_EQ(ea.size(), eb.size());
  double worst_x = 0.0, worst_P = 0.0;
  for (std::size_t k = 0; k < ea.size(); ++k) {
    const graph::Vector15d d = node_error(whole, kFormationRobotII, ea[k]) - node_error(bounded, kFormationRobotII, eb[k]);
    worst_x = std::max(worst_x, d.cwiseQuotient(ea[k].P.diagonal().cwiseSqrt()).cwiseAbs().maxCoeff());
    worst_P = std::max(worst_P, max_relative(eb[k].P, ea[k].P));
  }
  EXPECT_LT(worst_x, 1e-9);
  EXPECT_LT(worst_P, 1e-9);
  std::printf("graph nodes: whole %zu, bounded to 15 s %zu\n", a.most_nodes, b.most_nodes);
  EXPECT_LT(b.most_nodes, a.most_nodes);
  // A request older than the horizon is left out: with a 1 s horizon every information set (2.2-4.7 s old) is.
  const TeamRun c = run_graph_team(formation_run_input(cfg, 21, 0.1, 1.0), "graph");
  EXPECT_EQ(c.updates.at(kFormationRobotII), 0);
  EXPECT_EQ(c.left_out.at(kFormationRobotII), static_cast<long>(cfg.schedule.size()));
  EXPECT_EQ(c.digests.at(kFormationRobotI), c.digests.at(kFormationRobotII));
}

TEST(GraphTeam, InertialOnlyNeverUpdates) {
  const data::RunInput input = formation_run_input(short_formation(), 4);
  const TeamRun team = run_graph_team(input, "ins");
  EXPECT_EQ(team.updates.at(kFormationRobotII), 0);
  // P only grows (Phi P Phi^T with Q = 0 and a drifting INS): robot II's position variance at the end exceeds the start's.
  const auto& est = team.result.robots.at(kFormationRobotII).estimates;
  EXPECT_GT(est.back().P(0, 0), est.front().P(0, 0));
}

TEST(GraphTeam, APartnerThatDoesNotAnswerIsLeftOutNotWaitedFor) {
  const FormationConfig cfg = short_formation();
  const data::RunInput input = formation_run_input(cfg, 5);
  const long t3_step = std::lround(cfg.schedule[2].t3 / input.dt);  // robot I's answers to the third update are lost
  InProcessFaults faults;
  long current = 0;
  faults.max_repair_rounds = 4;
  faults.after_delivery = [&](long step, transport::InProcessNetwork&, const std::map<int, AgentNode*>&) { current = step; };
  faults.drop = [&](int from, int, std::string_view topic) {
    return from == kFormationRobotI && topic == "coopnav/InformationSet" && current == t3_step - 1;
  };
  const TeamRun team = run_graph_team(input, "graph", faults);
  EXPECT_EQ(team.left_out.at(kFormationRobotII), 1);
  EXPECT_EQ(team.updates.at(kFormationRobotII), static_cast<long>(cfg.schedule.size()) - 1);
  EXPECT_EQ(team.digests.at(kFormationRobotI), team.digests.at(kFormationRobotII));
  // No correction at that step: robot II's covariance went on growing through it.
  const auto& est = team.result.robots.at(kFormationRobotII).estimates;
  EXPECT_GT(est.at(static_cast<std::size_t>(t3_step)).P(0, 0), est.at(static_cast<std::size_t>(t3_step - 1)).P(0, 0));
  // The other updates did happen: at the next t3 the variance drops.
  const long next = std::lround(cfg.schedule[3].t3 / input.dt);
  EXPECT_LT(est.at(static_cast<std::size_t>(next)).P(0, 0), est.at(static_cast<std::size_t>(next - 1)).P(0, 0));
}

TEST(GraphTeam, MatchByIdKeepsTheMiddleViewsOrder) {
  using P = data::ImagePoint;
  const std::vector<P> v1{{5, {1, 1}}, {7, {2, 2}}, {9, {3, 3}}};
  const std::vector<P> v2{{9, {30, 30}}, {4, {40, 40}}, {5, {50, 50}}, {7, {70, 70}}, {8, {80, 80}}};
  const std::vector<P> v3{{7, {700, 700}}, {4, {400, 400}}, {5, {500, 500}}};
  const graph::ThreeViewFeatures f = match_by_id(v1, v2, v3);
  ASSERT_EQ(f.in_all.size(), 2u);  // 5, 7 in view 2's order
  EXPECT_EQ(f.in_all[0][1].x(), 50);
  EXPECT_EQ(f.in_all[1][2].x(), 700);
  ASSERT_EQ(f.in_23.size(), 1u);  // 4
  EXPECT_EQ(f.in_23[0][1].x(), 400);
  ASSERT_EQ(f.in_12.size(), 1u);  // 9
  EXPECT_EQ(f.in_12[0][0].x(), 3);
}

TEST(GraphTeam, MalformedAndReplayedUpdatesAreRefusedStateUntouched) {
  const FormationConfig cfg = short_formation();
  const data::RunInput input = formation_run_input(cfg, 6);
  const TeamRun clean = run_graph_team(input, "graph");
  // Robot II's updates delivered again as they were (a replay: the validators refuse it by its sequence number),
  // re-sent in robot I's name with a wrong index after the step is over (robot II's node refuses it), and with a
  // NaN in the gain (the validators refuse it).
  transport::InProcessNetwork net;
  auto bus1 = net.join(kFormationRobotI), bus2 = net.join(kFormationRobotII);
  auto rogue = net.join(kFormationRobotI);
  transport::MessageValidator val1(input.description), val2(input.description);
  GraphNode n1(input.team, kFormationRobotI, input.inertial_robots.at(kFormationRobotI), *bus1, val1, graph::CrossCovarianceUse::kGraph);
  GraphNode n2(input.team, kFormationRobotII, input.inertial_robots.at(kFormationRobotII), *bus2, val2, graph::CrossCovarianceUse::kGraph);
  long replays = 0;
  std::uint64_t rogue_seq = 0;  // robot I never sends a GraphUpdate here: its counter starts at 1
  std::vector<msg::GraphUpdate> seen;
  auto spy = net.join(99);
  bool recording = false;  // robot II's own updates only, not the copies sent below
  spy->subscribe<msg::GraphUpdate>([&](const msg::GraphUpdate& m) {
    if (recording) seen.push_back(m);
  });
  for (std::size_t k = 0; k < input.num_steps(); ++k) {
    n1.start_frame(input.frame(kFormationRobotI, k));
    n2.start_frame(input.frame(kFormationRobotII, k));
    recording = true;
    net.run_until_idle();
    recording = false;
    ASSERT_TRUE(n1.step_done() && n2.step_done()) << n1.status() << " / " << n2.status();
    for (auto m : seen) {
      if (m.participants().empty()) continue;
      rogue->publish(m);  // replayed: same sender and sequence number
      m.sender(kFormationRobotI);
      m.update_index(m.update_index() + 7);
      m.seq(++rogue_seq);
      rogue->publish(m);  // robot I's name, out of order, for a step that is over
      m.K_q().data()[0] = std::nan("");
      m.seq(++rogue_seq);
      rogue->publish(m);
      replays += 3;
    }
    seen.clear();
    net.run_until_idle();
    // The estimates of both robots are the clean run's, to the last digit.
    EXPECT_EQ(n1.estimate().x, clean.result.robots.at(kFormationRobotI).estimates.at(k + 1).x);
    EXPECT_EQ(n2.estimate().P, clean.result.robots.at(kFormationRobotII).estimates.at(k + 1).P);
  }
  EXPECT_EQ(replays, 3 * static_cast<long>(cfg.schedule.size()));
  EXPECT_EQ(n1.digest(), clean.digests.at(kFormationRobotI).back());
  EXPECT_EQ(n1.digest(), n2.digest());
  EXPECT_GT(val1.rejected_total(), 0);
  EXPECT_GT(val2.rejected_total(), 0);
  EXPECT_EQ(n2.refused().size(), cfg.schedule.size());
}

TEST(GraphTeam, ScheduleOffTheStepGridIsRefused) {
  FormationConfig cfg = short_formation();
  cfg.schedule[0].t1 = 8.65;
  EXPECT_THROW(formation_run_input(cfg, 1), std::invalid_argument);
}

}  // namespace
}  // namespace coopnav::protocol

namespace coopnav::protocol {
namespace {

TEST(GraphTeam, LossyLinksAreRepairedAndTheCopiesAgree) {
  // Every delivery dropped with probability 0.2 (a fixed pseudo-random sequence), repair rounds as the agent
  // processes run them under best effort: every robot finishes every step, the copies of the graph agree, and every
  // measurement is either made or its partner left out (when its information sets did not come within the patience).
  const FormationConfig cfg = short_formation();
  const data::RunInput input = formation_run_input(cfg, 8);
  InProcessFaults faults;
  faults.max_repair_rounds = 40;
  std::uint64_t state = 12345;
  long dropped = 0;
  faults.drop = [&](int, int, std::string_view) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    const bool drop = (state >> 33) % 5 == 0;
    dropped += drop ? 1 : 0;
    return drop;
  };
  const TeamRun team = run_graph_team(input, "graph", faults);
  EXPECT_GT(dropped, 100);
  EXPECT_EQ(team.digests.at(kFormationRobotI), team.digests.at(kFormationRobotII));
  EXPECT_EQ(team.updates.at(kFormationRobotII) + team.left_out.at(kFormationRobotII), static_cast<long>(cfg.schedule.size()));
  EXPECT_GT(team.result.repairs_requested, 0);
}

}  // namespace
}  // namespace coopnav::protocol

#include "coopnav/io/graph_scenario.hpp"
#include "coopnav/process/team_source.hpp"
#include "coopnav/stats/chi_square.hpp"

namespace coopnav::protocol {
namespace {

// The position NEES of every robot averaged over every step of `runs` runs, and the RMS position error at the end.
struct TeamStats {
  std::map<int, double> nees, final_rms;
};
TeamStats team_stats(const graph::FormationConfig& cfg, const std::string& algorithm, int runs, std::uint64_t seed0) {
  TeamStats s;
  for (int r = 0; r < runs; ++r) {
    const data::RunInput in = formation_run_input(cfg, seed0 + static_cast<std::uint64_t>(r));
    const TeamRun team = run_graph_team(in, algorithm);
    for (const auto& [id, track] : team.result.robots) {
      for (const auto& e : track.estimates) {
        const graph::Vector15d err = node_error(in, id, e);
        s.nees[id] += err.head<3>().dot(e.P.topLeftCorner<3, 3>().ldlt().solve(err.head<3>())) /
                      static_cast<double>(track.estimates.size() * static_cast<std::size_t>(runs));
      }
      const graph::Vector15d last = node_error(in, id, track.estimates.back());
      s.final_rms[id] += last.head<3>().squaredNorm() / runs;
    }
  }
  for (auto& [id, v] : s.final_rms) v = std::sqrt(v);
  return s;
}

TEST(GraphTeam, FourRobotsAreConsistentAndTheNeglectVariantIsNot) {
  // configs/scenarios/graph_team4.yaml (not tuned on: seeds 1-12 here, 1-50 and 101-150 in docs/GRAPH.md). Three
  // followers of robot I updated with each other's and robot I's images: each robot's position NEES (3 dof)
  // averaged over the 561 steps of 12 runs inside the 95 % bounds of a run average, chi2_36 / 12 in [1.93, 4.45]
  // (the steps of one run are correlated, so it is no tighter than that), errors at the end a fraction of the pure
  // INS's; with the cross-covariances neglected, over-confident.
  const io::GraphScenario sc = io::load_graph_scenario(std::string(COOPNAV_SOURCE_DIR) + "/configs/scenarios/graph_team4.yaml");
  const graph::FormationConfig cfg = process::formation_config(sc);
  const TeamStats graph = team_stats(cfg, "graph", 12, 1), neglect = team_stats(cfg, "graph_neglect", 12, 1),
                  ins = team_stats(cfg, "ins", 12, 1);
  for (int id = 2; id <= 4; ++id) {
    std::printf("robot %d: NEES graph %.2f, neglected %.2f; final RMS graph %.1f m, neglected %.1f m, INS %.1f m\n", id,
                graph.nees.at(id), neglect.nees.at(id), graph.final_rms.at(id), neglect.final_rms.at(id), ins.final_rms.at(id));
    EXPECT_GT(graph.nees.at(id), stats::chi2_quantile(0.025, 36) / 12) << "robot " << id;
    EXPECT_LT(graph.nees.at(id), stats::chi2_quantile(0.975, 36) / 12) << "robot " << id;
    EXPECT_GT(neglect.nees.at(id), graph.nees.at(id) + 1.0) << "robot " << id;
    EXPECT_LT(graph.final_rms.at(id), 0.25 * ins.final_rms.at(id)) << "robot " << id;
  }
}

}  // namespace
}  // namespace coopnav::protocol
