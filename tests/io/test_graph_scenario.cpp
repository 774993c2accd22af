// `type: graph` scenarios (io/graph_scenario.hpp): the shipped files parse to what they say, and every malformed
// value is an io::ConfigError naming the file, the key path and the line.
#include <gtest/gtest.h>

#include "coopnav/io/graph_scenario.hpp"

using namespace coopnav;

namespace {

std::string error_of(const std::string& yaml) {
  try {
    io::parse_graph_scenario(yaml, "bad.yaml");
  } catch (const io::ConfigError& e) {
    return e.what();
  }
  return "";
}

const char* kHead = "name: g\ntype: graph\nseed: 3\n";

}  // namespace

TEST(GraphScenario, ShippedFilesParse) {
  const auto four = io::load_graph_scenario(std::string(COOPNAV_SOURCE_DIR) + "/configs/scenarios/graph_team4.yaml");
  ASSERT_EQ(four.sigmas.size(), 4u);
  EXPECT_EQ(four.sigmas[3].behind, 2.0);
  ASSERT_EQ(four.schedule.size(), 9u);
  EXPECT_EQ(four.schedule[5].updated, 4);
  EXPECT_EQ(four.schedule[5].partner, 3);
  EXPECT_EQ(four.schedule[5].t[2], 32.0);
  const auto paper = io::load_graph_scenario(std::string(COOPNAV_SOURCE_DIR) + "/configs/scenarios/graph_formation.yaml");
  EXPECT_EQ(paper.duration, 100.0);
  EXPECT_TRUE(paper.schedule.empty());  // the default schedule
  EXPECT_EQ(paper.sigmas[1].position, 100.0);  // Table 2, robot II
  EXPECT_TRUE(io::is_graph_scenario(std::string(COOPNAV_SOURCE_DIR) + "/configs/scenarios/graph_formation_short.yaml"));
  EXPECT_FALSE(io::is_graph_scenario(std::string(COOPNAV_SOURCE_DIR) + "/configs/scenarios/vio_ci.yaml"));
}

TEST(GraphScenario, MalformedValuesNameTheKeyAndLine) {
  const std::string head = kHead;
  struct Case {
    std::string yaml, expect;
  } cases[] = {
      {head + "duraton: 5\n", "bad.yaml:4: duraton: unknown key"},
      {head + "duration: -1\n", "duration"},
      {head + "robots:\n  - {position: 1}\n", "robots"},
      {head + "robots:\n  - {position: 1}\n  - {position: 2, behind: 3}\n", "robots[1].behind: unknown key"},
      {head + "schedule:\n  - [3, 2, 5]\n", "t1 < t2 < t3"},
      {head + "duration: 10\nschedule:\n  - [1, 2, 11]\n", "<= duration"},
      {head + "schedule:\n  - [1, 2]\n", "[t1, t2, t3]"},
      {head + "schedule:\n  - {updated: 2, partner: 2, t: [1, 2, 3]}\n", "two different robots"},
      {head + "schedule:\n  - {updated: 5, partner: 1, t: [1, 2, 3]}\n", "two different robots"},
      {head + "schedule:\n  - [1, 2, 8]\n  - [3, 4, 6]\n", "t3 order"},
      {head + "camera: {pixel_sigma: nan}\n", "pixel_sigma"},
      {head + "graph: {horizon_s: -3}\n", "horizon_s"},
      {"name: g\ntype: vio\nseed: 1\n", "type"},
  };
  for (const auto& c : cases) {
    const std::string what = error_of(c.yaml);
    EXPECT_NE(what.find(c.expect), std::string::npos) << "yaml:\n" << c.yaml << "error: " << what;
  }
}
