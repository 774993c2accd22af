// The graph method of Indelman et al. as processes (one coopnav-agent per robot over Fast DDS, Table 1's messages):
// every number of every robot's state.csv equal to the in-process team of nodes (the same nodes on the in-process
// Bus) to the last digit, under the reliable and the best-effort profiles; the two robots' copies of the graph equal
// (graph.json digests); and a partner SIGKILLed mid-run is left out of the later measurements, never waited on.
#include "process_test_support.hpp"

#include <nlohmann/json.hpp>

#include "coopnav/io/graph_scenario.hpp"
#include "coopnav/process/team_source.hpp"
#include "coopnav/protocol/graph_node.hpp"
#include "coopnav/protocol/graph_team.hpp"

using namespace coopnav;

namespace {

struct InProcess {
  protocol::TeamRunResult result;
  std::map<int, std::uint64_t> digest;
};

InProcess in_process(const data::RunInput& input, const protocol::InProcessFaults& faults = {}) {
  InProcess r;
  r.result = protocol::run_team_in_process(input, protocol::algorithm("graph"), faults, [&](int id, const protocol::AgentNode& n) {
    r.digest[id] = dynamic_cast<const protocol::GraphNode&>(n).digest();
  });
  return r;
}

data::RunInput short_formation() {
  const io::GraphScenario s = io::load_graph_scenario(test::scenario_path("graph_formation_short.yaml"));
  return protocol::formation_run_input(process::formation_config(s), s.seed, s.step);
}

process::LaunchSpec graph_spec(const std::filesystem::path& out, const std::string& profile, int domain) {
  process::LaunchSpec spec;
  spec.bin_dir = std::string(COOPNAV_BINARY_DIR) + "/bin";
  spec.scenario = test::scenario_path("graph_formation_short.yaml");
  spec.algorithm = "graph";
  spec.robots = {protocol::kFormationRobotI, protocol::kFormationRobotII};
  spec.out_dir = out;
  spec.qos = test::qos(profile);
  spec.domain = domain;
  spec.log_level = "warn";
  spec.timeout = std::chrono::seconds(120);
  return spec;
}

nlohmann::json graph_json(const std::filesystem::path& out, int id) {
  std::ifstream f(out / ("agent_" + std::to_string(id)) / "graph.json");
  return nlohmann::json::parse(f);
}

/// Every state.csv row of robot `id` equal, bit for bit, to the in-process estimate of its step.
void expect_rows_equal(const std::filesystem::path& out, int id, const protocol::TeamRunResult& ref, std::size_t steps) {
  const auto rows = test::read_state(out / ("agent_" + std::to_string(id)) / "state.csv", 15);
  ASSERT_EQ(rows.size(), steps + 1) << "robot " << id << " did not finish its run";
  long differing = 0;
  for (const auto& r : rows) {
    const auto& e = ref.robots.at(id).estimates.at(static_cast<std::size_t>(r.step));
    if (r.x != e.x || r.P != e.P) ++differing;
  }
  EXPECT_EQ(differing, 0) << "robot " << id << ": steps that differ from the in-process run";
}

void expect_equal_to_in_process(const std::string& profile, int domain) {
  const test::TestDir out_dir("mp_graph_" + profile);
  const std::filesystem::path& out = out_dir;
  const data::RunInput input = short_formation();
  const auto result = process::launch_team(graph_spec(out, profile, domain), static_cast<long>(input.num_steps()));
  ASSERT_TRUE(result.ok()) << test::failure_report(result, out);
  const InProcess ref = in_process(input);
  for (int id : {protocol::kFormationRobotI, protocol::kFormationRobotII}) {
    expect_rows_equal(out, id, ref.result, input.num_steps());
    EXPECT_EQ(graph_json(out, id).at("digest").get<std::string>(), std::to_string(ref.digest.at(id))) << "robot " << id;
  }
  const auto g2 = graph_json(out, protocol::kFormationRobotII);
  EXPECT_EQ(g2.at("updates_made").get<long>(), 3);
  EXPECT_EQ(g2.at("partners_left_out").get<long>(), 0);
  EXPECT_TRUE(g2.at("refused").empty()) << g2.dump();
}

}  // namespace

TEST(GraphProcesses, EqualTheInProcessTeamToTheLastDigit) { expect_equal_to_in_process("default", test::private_domain(51)); }

TEST(GraphProcesses, EqualTheInProcessTeamUnderBestEffort) { expect_equal_to_in_process("best_effort", test::private_domain(52)); }

TEST(GraphProcesses, AKilledPartnerIsLeftOutNotWaitedFor) {
  const test::TestDir out_dir("mp_graph_kill");
  const std::filesystem::path& out = out_dir;
  const data::RunInput input = short_formation();
  process::LaunchSpec spec = graph_spec(out, "default", test::private_domain(53));
  spec.pace = 5.0;  // 20 ms per step: robot I dies between robot II's first update (step 120) and its second (215)
  spec.kill_robot = protocol::kFormationRobotI;
  spec.kill_at_step = 150;
  const auto result = process::launch_team(spec, static_cast<long>(input.num_steps()));
  for (const auto& p : result.processes) {
    if (p.name == "agent_2") {
      EXPECT_EQ(p.exit_code, 0) << test::failure_report(result, out);
    }
  }
  // The reference: robot I dies at step 151 in process; robot II's numbers do not depend on when it learns of it
  // (no measurement of it falls between the kill and its second update).
  protocol::InProcessFaults faults;
  faults.death = protocol::InProcessFaults::Death{151, protocol::kFormationRobotI, 0, {}, {}};
  const InProcess ref = in_process(input, faults);
  expect_rows_equal(out, protocol::kFormationRobotII, ref.result, input.num_steps());
  const auto g2 = graph_json(out, protocol::kFormationRobotII);
  EXPECT_EQ(g2.at("updates_made").get<long>(), 1);
  EXPECT_EQ(g2.at("partners_left_out").get<long>(), 2);
}

TEST(GraphProcesses, BestEffortWithLossRepairsOrLeavesOutAndTheCopiesAgree) {
  // 10 % of every sample dropped (--dds-loss) under best effort: lost announcements, information sets and updates
  // are sent again on request; a partner whose information sets do not come within the patience is left out (and
  // every robot knows: the slot's closing update says so). Either way both copies of the graph end equal.
  const test::TestDir out_dir("mp_graph_loss");
  const std::filesystem::path& out = out_dir;
  const data::RunInput input = short_formation();
  process::LaunchSpec spec = graph_spec(out, "best_effort", test::private_domain(54));
  spec.extra_agent_args = {"--dds-loss", "10"};
  const auto result = process::launch_team(spec, static_cast<long>(input.num_steps()));
  ASSERT_TRUE(result.ok()) << test::failure_report(result, out);
  const auto g1 = graph_json(out, protocol::kFormationRobotI), g2 = graph_json(out, protocol::kFormationRobotII);
  EXPECT_EQ(g1.at("digest"), g2.at("digest"));
  EXPECT_EQ(g2.at("updates_made").get<long>() + g2.at("partners_left_out").get<long>(), 3);
  const InProcess ref = in_process(input);
  expect_rows_equal(out, protocol::kFormationRobotI, ref.result, input.num_steps());  // never updated
  if (g2.at("partners_left_out").get<long>() == 0) expect_rows_equal(out, protocol::kFormationRobotII, ref.result, input.num_steps());
  std::ifstream t(out / "agent_2" / "traffic.json");
  const auto traffic = nlohmann::json::parse(t);
  EXPECT_GT(traffic.at("injected_loss").at("dropped").get<long>(), 0);
  EXPECT_GT(traffic.at("repair").at("requested").get<long>(), 0);
}

TEST(GraphProcesses, FourRobotsWithThreeUpdatersPerStepEqualTheInProcessTeam) {
  // configs/scenarios/graph_team4.yaml: three slots in one step, robots updated with the images of a robot updated
  // earlier in the same step. Four processes over DDS, every number equal to the nodes in process.
  const test::TestDir out_dir("mp_graph_team4");
  const std::filesystem::path& out = out_dir;
  const io::GraphScenario s = io::load_graph_scenario(test::scenario_path("graph_team4.yaml"));
  const data::RunInput input = protocol::formation_run_input(process::formation_config(s), s.seed, s.step);
  process::LaunchSpec spec = graph_spec(out, "default", test::private_domain(55));
  spec.scenario = test::scenario_path("graph_team4.yaml");
  spec.robots = {1, 2, 3, 4};
  const auto result = process::launch_team(spec, static_cast<long>(input.num_steps()));
  ASSERT_TRUE(result.ok()) << test::failure_report(result, out);
  const InProcess ref = in_process(input);
  for (int id : spec.robots) {
    expect_rows_equal(out, id, ref.result, input.num_steps());
    const auto g = graph_json(out, id);
    EXPECT_EQ(g.at("digest").get<std::string>(), std::to_string(ref.digest.at(1))) << "robot " << id;
    EXPECT_EQ(g.at("updates_made").get<long>(), id == 1 ? 0 : 3) << "robot " << id;
    EXPECT_EQ(g.at("graph_updates").get<long>(), 9);
  }
}
