// The protocol nodes over the in-process Bus reproduce the centralized filter: IMDCL (Algorithms 2 and 3)
// and the fusion-center mode against CentralizedEkf driven directly (no bus, no protocol), on a random
// measurement graph with several interim masters per step and a robot leaving halfway. CI over the bus
// against CiAgents driven directly in the same order.
#include <gtest/gtest.h>

#include <algorithm>
#include <tuple>

#include "coopnav/estimation/centralized_ekf.hpp"
#include "coopnav/io/scenario.hpp"
#include "coopnav/models/measurement_models.hpp"
#include "coopnav/protocol/team_runner.hpp"
#include "coopnav/transport/inprocess_bus.hpp"

using namespace coopnav;

namespace {

sim::Simulator scenario(const std::string& name) {
  return sim::Simulator(io::load_scenario(std::string(COOPNAV_SOURCE_DIR) + "/configs/scenarios/" + name));
}

/// Relative deviation of a from b, scaled by b's magnitude (at least 1).
double rel(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

struct Reference {
  std::map<int, std::vector<protocol::StepEstimate>> tracks;
};

Reference centralized_direct(const sim::Simulator& sim, std::uint64_t run) {
  Reference ref;
  const auto inits = protocol::initial_robots(sim, run);
  estimation::CentralizedEkf ekf(inits, 0, 0.0, protocol::team_config(sim).gate);
  for (const auto& r : inits) ref.tracks[r.id].push_back({0, 0.0, r.x0, r.P0});
  for (const auto& step : sim.generate({std::nullopt, run})) {
    for (int id : ekf.robots()) {
      if (!sim.in_team(id, step.step)) ekf.remove_robot(id);
    }
    ekf.propagate(step.odometry);
    ekf.update(step.measurements);
    for (int id : ekf.robots()) ref.tracks[id].push_back({step.step, step.t, ekf.x(id), ekf.P(id)});
  }
  return ref;
}

void expect_equal_tracks(const protocol::TeamRunResult& got, const Reference& ref, double tol, const char* what) {
  double worst_x = 0, worst_P = 0;
  std::size_t compared = 0;
  for (const auto& [id, track] : ref.tracks) {
    const auto& mine = got.robots.at(id).estimates;
    ASSERT_EQ(mine.size(), track.size()) << what << " robot " << id;
    for (std::size_t k = 0; k < track.size(); ++k) {
      ASSERT_EQ(mine[k].step, track[k].step);
      worst_x = std::max(worst_x, rel(mine[k].x, track[k].x));
      worst_P = std::max(worst_P, rel(mine[k].P, track[k].P));
      ++compared;
    }
  }
  EXPECT_LE(worst_x, tol) << what;
  EXPECT_LE(worst_P, tol) << what;
  std::printf("[figure] %s over the in-process bus vs centralized EKF: %zu robot-steps, max rel dev x %.2e, P %.2e\n",
              what, compared, worst_x, worst_P);
}

}  // namespace

class ProtocolExactness : public ::testing::TestWithParam<protocol::Algorithm> {};

TEST_P(ProtocolExactness, EqualsCentralizedEveryStep) {
  const auto sim = scenario("random_8robots.yaml");
  const auto team = protocol::team_config(sim);
  const auto ref = centralized_direct(sim, 1);
  const auto got = protocol::run_team_in_process(sim, GetParam(), 1, team);
  EXPECT_EQ(got.rejected_messages, 0u);
  expect_equal_tracks(got, ref, 1e-9, protocol::to_string(GetParam()));
  // Robot 8 leaves halfway: its track stops, the others go on.
  EXPECT_LT(got.robots.at(8).estimates.size(), got.robots.at(1).estimates.size());
}

INSTANTIATE_TEST_SUITE_P(Algorithms, ProtocolExactness,
                         ::testing::Values(protocol::algorithm("imdcl"), protocol::algorithm("imdcl_row"),
                                           protocol::algorithm("centralized")),
                         [](const auto& info) { return std::string(protocol::to_string(info.param)); });

TEST(ProtocolMessages, ImdclCostsPerStepMatchTheProtocol) {
  // Fig. 3 scenario: per step 1 heartbeat per agent; per relative measurement 1 request, 1 landmark-message
  // and 1 update-message; per absolute measurement 1 update-message.
  const auto sim = scenario("kia_fig3.yaml");
  long relative = 0, absolute = 0;
  for (const auto& step : sim.generate({std::nullopt, 0})) {
    for (const auto& z : step.measurements) (models::is_relative(z.kind) ? relative : absolute)++;
  }
  const auto got = protocol::run_team_in_process(sim, protocol::algorithm("imdcl"), 0, protocol::team_config(sim));
  std::size_t sent = 0;
  for (const auto& [id, c] : got.sent) sent += c.messages;
  const std::size_t heartbeats = 3 * static_cast<std::size_t>(sim.num_steps());
  EXPECT_EQ(sent, heartbeats + 3 * relative + absolute);
}

TEST(ProtocolCi, OverTheBusEqualsDirectCiAgents) {
  const auto sim = scenario("kia_fig7.yaml");
  const auto team = protocol::team_config(sim);
  const auto got = protocol::run_team_in_process(sim, protocol::algorithm("ci"), 2, team);
  // Direct: the same CiAgents, driven by calls in canonical order.
  std::map<int, estimation::CiAgent> agents;
  for (const auto& init : protocol::initial_robots(sim, 2)) agents.emplace(init.id, estimation::CiAgent(init, 0, 0.0, team.ci));
  double worst = 0;
  for (const auto& step : sim.generate({std::nullopt, 2})) {
    for (const auto& u : step.odometry) agents.at(u.robot).propagate(u);
    for (const auto& z : step.measurements) {
      auto model = models::make_measurement_model(z.kind, z.landmark_position);
      auto& a = agents.at(z.observer);
      std::optional<estimation::LandmarkMessage> lm;
      if (estimation::CiAgent::needs_landmark(z.kind)) lm = agents.at(z.target).landmark_message(z.observer);
      if (auto m = a.process(z, *model, lm ? &*lm : nullptr)) agents.at(m->target).apply(*m);
    }
    for (auto& [id, a] : agents) {
      const auto& e = got.robots.at(id).estimates.at(static_cast<std::size_t>(step.step));
      worst = std::max({worst, rel(e.x, a.x()), rel(e.P, a.P())});
    }
  }
  EXPECT_LE(worst, 1e-12);
}

TEST(ProtocolCi, RandomGraphCompletesEveryStep) {
  const auto sim = scenario("random_8robots.yaml");
  const auto got = protocol::run_team_in_process(sim, protocol::algorithm("ci"), 0, protocol::team_config(sim));
  EXPECT_EQ(got.rejected_messages, 0u);
  EXPECT_EQ(got.robots.at(1).estimates.size(), static_cast<std::size_t>(sim.num_steps() + 1));
}

// The opt-in slot trace (used by process::SlotLatencyLog for the update-latency benchmark): every slot of
// a step is published once, by the observer of its measurement (masters by ascending id, as the protocol
// orders them), after that node's own earlier slots, and every agent reports slots 0..S-1 applied in order.
TEST(ProtocolSlotTrace, EveryAgentReportsEverySlotOnceAndInOrder) {
  const auto sim = scenario("random_8robots.yaml");
  const auto input = protocol::simulated_run(sim, 0);
  transport::InProcessNetwork network;
  struct Member {
    std::unique_ptr<transport::InProcessBus> bus;
    std::unique_ptr<transport::MessageValidator> validator;
    std::unique_ptr<protocol::AgentNode> node;
  };
  std::map<int, Member> members;
  std::vector<std::tuple<int, long, long>> published;          // (master, step, order)
  std::map<int, std::vector<std::pair<long, long>>> applied;   // agent -> (step, order)
  for (const auto& init : input.robots) {
    Member m;
    m.bus = network.join();
    m.validator = std::make_unique<transport::MessageValidator>(input.description);
    m.node = protocol::make_agent_node(protocol::algorithm("imdcl_row"), input.team, init, 0, 0.0, *m.bus, *m.validator);
    const int id = init.id;
    protocol::AgentNode::SlotTrace trace;
    trace.published = [&published, id](long step, long order) { published.emplace_back(id, step, order); };
    trace.applied = [&applied, id](long step, long order) { applied[id].emplace_back(step, order); };
    m.node->set_slot_trace(trace);
    members.emplace(id, std::move(m));
  }
  std::vector<std::tuple<int, long, long>> expected_published;
  std::vector<std::pair<long, long>> expected_applied;
  const long steps = 30;
  for (long k = 0; k < steps; ++k) {
    const auto& step = input.steps.at(static_cast<std::size_t>(k));
    bool all_in = true;
    for (const auto& [id, m] : members) all_in = all_in && input.in_team(id, step.step);
    if (!all_in) break;  // the steps before anyone leaves are enough here
    std::map<int, std::vector<models::MeasurementSample>> own;
    for (const auto& z : step.measurements) own[z.observer].push_back(z);
    long order = 0;
    for (const auto& [id, zs] : own) {  // ascending master id
      for (std::size_t i = 0; i < zs.size(); ++i) expected_published.emplace_back(id, step.step, order++);
    }
    for (long o = 0; o < order; ++o) expected_applied.emplace_back(step.step, o);
    for (auto& [id, m] : members) {
      for (const auto& u : step.odometry) {
        if (u.robot == id) m.node->start_step(u, own[id]);
      }
    }
    network.run_until_idle();
    for (auto& [id, m] : members) ASSERT_TRUE(m.node->step_done()) << id;
  }
  ASSERT_GT(expected_applied.size(), 30u);
  std::sort(published.begin(), published.end(),
            [](const auto& a, const auto& b) { return std::tie(std::get<1>(a), std::get<2>(a)) < std::tie(std::get<1>(b), std::get<2>(b)); });
  EXPECT_EQ(published, expected_published);
  for (const auto& [id, got] : applied) EXPECT_EQ(got, expected_applied) << "agent " << id;
  EXPECT_EQ(applied.size(), members.size());
}

// The scenario's algorithm_options.gate.recovery reaches the team (and CI's copy of the gate); bad values are
// errors naming the key.
TEST(TeamRunner, GateRecoveryOptionsFromTheScenario) {
  protocol::TeamConfig t;
  protocol::apply_algorithm_options(nlohmann::json::parse(R"({"gate": {"enabled": true, "probability": 0.99,
      "recovery": {"enabled": true, "after_s": 2, "min_rejections": 4, "position_sigma_max": 0.5,
                   "heading_sigma_max_deg": 30}}})"),
                                    t);
  EXPECT_TRUE(t.gate.recovery.enabled);
  EXPECT_DOUBLE_EQ(t.gate.recovery.after_s, 2.0);
  EXPECT_EQ(t.gate.recovery.min_rejections, 4);
  EXPECT_DOUBLE_EQ(t.gate.recovery.position_sigma_max, 0.5);
  EXPECT_NEAR(t.gate.recovery.heading_sigma_max, M_PI / 6, 1e-15);
  EXPECT_TRUE(t.ci.gate.recovery.enabled);
  EXPECT_DOUBLE_EQ(t.ci.gate.recovery.after_s, 2.0);
  const std::pair<const char*, const char*> bad[] = {
      {R"({"after_s": -1})", "algorithm_options.gate.recovery.after_s"},
      {R"({"after_s": 0})", "algorithm_options.gate.recovery.after_s"},
      {R"({"after_s": "soon"})", "algorithm_options.gate.recovery.after_s"},
      {R"({"min_rejections": 1.5})", "algorithm_options.gate.recovery.min_rejections"},
      {R"({"position_sigma_max": -0.1})", "algorithm_options.gate.recovery.position_sigma_max"},
      {R"({"heading_sigma_max_deg": null})", "algorithm_options.gate.recovery.heading_sigma_max_deg"},
      {R"({"enabled": "yes"})", "algorithm_options.gate.recovery.enabled"},
      {R"({"after": 5})", "algorithm_options.gate.recovery.after: unknown key"},
  };
  for (const auto& [recovery, key] : bad) {
    protocol::TeamConfig u;
    try {
      protocol::apply_algorithm_options(
          nlohmann::json::parse(std::string(R"({"gate": {"enabled": true, "recovery": )") + recovery + "}}"), u);
      ADD_FAILURE() << recovery << ": no error";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}
