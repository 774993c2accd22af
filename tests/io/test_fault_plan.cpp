// Fault plans: every example in configs/faults/ loads; broken plans fail with "<file>:<line>: <key path>: <what>".
#include <gtest/gtest.h>

#include <filesystem>

#include "coopnav/io/fault_plan.hpp"
#include "coopnav/io/yaml_errors.hpp"

using namespace coopnav;

TEST(FaultPlan, ExamplesLoadAndSayWhatTheyDo) {
  const std::filesystem::path dir = std::string(COOPNAV_SOURCE_DIR) + "/configs/faults";
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    const auto plan = io::load_fault_plan(entry.path().string());
    EXPECT_FALSE(plan.events.empty()) << entry.path();
    EXPECT_FALSE(plan.description.empty()) << entry.path();
    EXPECT_EQ(plan.name, entry.path().stem().string()) << "name and file name differ";
    ++n;
  }
  EXPECT_GE(n, 5);
}

TEST(FaultPlan, ParsesEveryAction) {
  const auto plan = io::parse_fault_plan(
      "name: p\n"
      "events:\n"
      "  - {at: 1.5, action: loss, percent: 30, agents: all}\n"
      "  - {at: 2, action: loss, percent: 12.5, agents: [1], to: [2, 3], duration: 4}\n"
      "  - {at: 3, action: partition, agents: [2], duration: 10}\n"
      "  - {at: 0, action: bandwidth, rate_kbit: 64, agents: [1, 3]}\n"
      "  - {at_step: 150, action: kill, agent: 3}\n"
      "  - {at_step: 10, action: kill, target: center}\n"
      "  - {at_step: 300, action: restart, agent: 3}\n");
  ASSERT_EQ(plan.events.size(), 7u);
  EXPECT_EQ(plan.events[0].action, io::FaultAction::Loss);
  EXPECT_TRUE(plan.events[0].agents.empty());  // all
  EXPECT_DOUBLE_EQ(*plan.events[0].at_s, 1.5);
  EXPECT_FALSE(plan.events[0].duration_s);
  EXPECT_DOUBLE_EQ(plan.events[1].percent, 12.5);
  EXPECT_EQ(plan.events[1].to, (std::vector<int>{2, 3}));
  EXPECT_DOUBLE_EQ(*plan.events[1].duration_s, 4.0);
  EXPECT_EQ(plan.events[2].action, io::FaultAction::Partition);
  EXPECT_EQ(plan.events[2].agents, std::vector<int>{2});
  EXPECT_DOUBLE_EQ(plan.events[3].rate_kbit, 64.0);
  EXPECT_EQ(*plan.events[4].at_step, 150);
  EXPECT_EQ(plan.events[4].agent, 3);
  EXPECT_TRUE(plan.events[5].center);
  EXPECT_EQ(plan.events[6].action, io::FaultAction::Restart);
  EXPECT_EQ(plan.events[6].line, 9);
  EXPECT_TRUE(plan.needs_network());
  EXPECT_EQ(plan.robots_named(), (std::vector<int>{1, 2, 3}));
  EXPECT_FALSE(io::parse_fault_plan("events: [{at_step: 5, action: kill, agent: 1}]").needs_network());
}

namespace {
struct BadCase {
  const char* yaml;
  const char* expected;  // a substring of the error
};
}  // namespace

TEST(FaultPlan, BadPlansNameFileLineKeyAndWhat) {
  const BadCase cases[] = {
      {"events:\n  - {at: 1, action: explode}\n", "p.yaml:2: events[0].action: unknown action 'explode'"},
      {"events:\n  - {action: loss, percent: 10}\n", "p.yaml:2: events[0].at: missing 'at'"},
      {"events:\n  - {at: 1, at_step: 3, action: loss, percent: 10}\n", "events[0].at_step: give either 'at'"},
      {"events:\n  - {at: 1, action: loss, percent: 130}\n", "p.yaml:2: events[0].percent: expected a percentage in (0, 100]"},
      {"events:\n  - {at: 1, action: loss}\n", "events[0].percent: missing required key 'percent'"},
      {"events:\n  - {at: -1, action: loss, percent: 5}\n", "events[0].at: expected a finite number >= 0"},
      {"events:\n  - {at: 1, action: loss, percent: 5, agents: [1, 1]}\n", "robot id 1 listed twice"},
      {"events:\n  - {at: 1, action: loss, percent: 5, agents: some}\n", "events[0].agents: expected a list of robot ids"},
      {"events:\n  - {at: 1, action: partition, duration: 3}\n", "events[0].agents: missing required key 'agents'"},
      {"events:\n  - {at: 1, action: partition, agents: [2], duration: 0}\n", "events[0].duration: expected a finite number > 0"},
      {"events:\n  - {at: 1, action: bandwidth, rate_kbit: x}\n", "events[0].rate_kbit: expected a number, got 'x'"},
      {"events:\n  - {at: 1, action: kill}\n", "events[0].agent: missing 'agent: ID'"},
      {"events:\n  - {at: 1, action: kill, target: moon}\n", "events[0].target: expected 'center', got 'moon'"},
      {"events:\n  - {at: 1, action: kill, agent: 0}\n", "events[0].agent: expected an id in 1..999"},
      {"events:\n  - {at: 1, action: restart, agent: 2}\n", "p.yaml:2: events[0].agent: restart of agent 2 without a kill"},
      {"events:\n  - {at: 1, action: kill, agent: 2, percent: 3}\n", "events[0].percent: unknown key 'percent'"},
      {"events: []\n", "p.yaml:1: events: expected at least one event"},
      {"name: x\n", "events: missing required key 'events'"},
      {"evnts: []\n", "p.yaml:1: evnts: unknown key 'evnts'"},
      {"events: [\n", "p.yaml:2: invalid YAML"},
  };
  for (const auto& c : cases) {
    try {
      (void)io::parse_fault_plan(c.yaml, "p.yaml");
      ADD_FAILURE() << "no error for:\n" << c.yaml;
    } catch (const io::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos)
          << "got: " << e.what() << "\nexpected to contain: " << c.expected;
    }
  }
}

TEST(FaultPlan, CheckedAgainstTheScenario) {
  const auto plan = io::parse_fault_plan("events:\n  - {at: 1, action: partition, agents: [2, 7]}\n", "p.yaml");
  EXPECT_NO_THROW(io::check_fault_plan(plan, {1, 2, 7}, false));
  try {
    io::check_fault_plan(plan, {1, 2, 3}, false);
    ADD_FAILURE();
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("p.yaml:2: events[0].agents: robot 7 is not in the scenario (robots are 1, 2, 3)"),
              std::string::npos) << e.what();
  }
  const auto center = io::parse_fault_plan("events: [{at_step: 5, action: kill, target: center}]", "c.yaml");
  EXPECT_THROW(io::check_fault_plan(center, {1, 2}, false), io::ConfigError);
  EXPECT_NO_THROW(io::check_fault_plan(center, {1, 2}, true));
}

TEST(FaultPlan, MissingFileIsAnError) {
  EXPECT_THROW((void)io::load_fault_plan("/nonexistent/plan.yaml"), io::ConfigError);
}
