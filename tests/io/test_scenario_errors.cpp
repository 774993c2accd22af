// Table-driven: broken scenario files (written to a temp dir) and the exact text their ConfigError must contain:
// "<file>:<line>: <key path>: <expectation>".
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "coopnav/io/scenario.hpp"
#include "../support/test_dir.hpp"

using namespace coopnav;

namespace {

// A valid base; cases edit single lines (1-based numbers as in the comments).
const char* kBase =
    "name: t\n"                                                           // 1
    "seed: 1\n"                                                           // 2
    "dt: 0.1\n"                                                           // 3
    "duration: 20\n"                                                      // 4
    "robots:\n"                                                           // 5
    "  - id: 1\n"                                                         // 6
    "    initial_pose: {x: 0, y: 0, heading_deg: 0}\n"                    // 7
    "    initial_sigma: {x: 0.1, y: 0.1, heading_deg: 1}\n"               // 8
    "    motion: {type: constant, speed: 0.4, turn_rate_deg: 4}\n"        // 9
    "    odometry_noise:\n"                                               // 10
    "      speed_fraction: 0.1\n"                                         // 11
    "      turn_rate_deg: 1.0\n"                                          // 12
    "    measurement_noise:\n"                                            // 13
    "      relative_pose: {x: 0.05, y: 0.05, heading_deg: 1}\n"           // 14
    "      absolute_position: {x: 0.1, y: 0.1}\n"                         // 15
    "  - id: 2\n"                                                         // 16
    "    initial_pose: {x: 3, y: 0, heading_deg: 90}\n"                   // 17
    "    motion: {type: constant, speed: 0.3, turn_rate_deg: -3}\n"       // 18
    "    odometry_noise:\n"                                               // 19
    "      speed_fraction: 0.1\n"                                         // 20
    "      turn_rate_deg: 1.0\n"                                          // 21
    "    measurement_noise:\n"                                            // 22
    "      range: {range: 0.1}\n"                                         // 23
    "landmarks:\n"                                                        // 24
    "  - {id: 101, x: 5, y: 5, sigma: 0.1}\n"                             // 25
    "schedule:\n"                                                         // 26
    "  - {observer: 1, target: 2, kind: relative_pose, from: 1, to: 10}\n"  // 27
    "  - {observer: 2, target: 1, kind: range, period: 0.5}\n";           // 28

struct Edit {
  int line;          // 1-based line of kBase to replace
  std::string text;  // replacement (may contain several lines, or be empty to delete the line)
};

struct BrokenCase {
  const char* name;
  std::vector<Edit> edits;
  int line;              // expected line in the message (0: message has no line)
  std::string expected;  // expected "<key path>: <expectation>" (after "<file>:<line>: ")
};

std::string apply(const std::vector<Edit>& edits) {
  std::vector<std::string> lines;
  std::istringstream in(kBase);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  for (const Edit& e : edits) lines.at(static_cast<std::size_t>(e.line - 1)) = e.text;
  std::string out;
  for (const auto& l : lines) {
    if (!l.empty()) out += l + "\n";
  }
  return out;
}

const std::vector<BrokenCase>& cases() {
  static const std::vector<BrokenCase> table = {
      {"dt_zero", {{3, "dt: 0"}}, 3, "dt: expected a finite number > 0, got '0'"},
      {"dt_negative", {{3, "dt: -0.1"}}, 3, "dt: expected a finite number > 0, got '-0.1'"},
      {"dt_not_number", {{3, "dt: fast"}}, 3, "dt: expected a number, got 'fast'"},
      {"duration_missing", {{4, ""}}, 1, "duration: missing required key 'duration'"},
      {"seed_negative", {{2, "seed: -1"}}, 2, "seed: expected an integer >= 0, got '-1'"},
      {"seed_not_integer", {{2, "seed: 1.5"}}, 2, "seed: expected an integer, got '1.5'"},
      {"unknown_top_key", {{2, "seed: 1\nsede: 3"}}, 3, "sede: unknown key 'sede' (allowed: name, seed, dt, duration"},
      {"turn_rate_negative", {{21, "      turn_rate_deg: -1"}}, 21,
       "robots[1].odometry_noise.turn_rate_deg: expected a finite number >= 0, got '-1'"},
      {"turn_rate_typo", {{12, "      turn_rate: 1.0"}}, 12,
       "robots[0].odometry_noise.turn_rate: unknown key 'turn_rate' (allowed: speed_fraction, speed_abs, turn_rate_deg)"},
      {"turn_rate_missing", {{21, ""}}, 20, "robots[1].odometry_noise.turn_rate_deg: missing required key 'turn_rate_deg'"},
      {"sigma_nan", {{14, "      relative_pose: {x: .nan, y: 0.05, heading_deg: 1}"}}, 14,
       "robots[0].measurement_noise.relative_pose.x: expected a finite number, got '.nan'"},
      {"sigma_negative", {{15, "      absolute_position: {x: 0.1, y: -0.1}"}}, 15,
       "robots[0].measurement_noise.absolute_position.y: expected a finite number >= 0, got '-0.1'"},
      {"sigma_in_radians_key", {{14, "      relative_pose: {x: 0.05, y: 0.05, heading: 0.01}"}}, 14,
       "robots[0].measurement_noise.relative_pose.heading: unknown key 'heading' (allowed: x, y, heading_deg)"},
      {"unknown_sensor_kind", {{23, "      ranges: {range: 0.1}"}}, 23,
       "robots[1].measurement_noise.ranges: unknown key 'ranges' (allowed: relative_pose, relative_position, range"},
      {"initial_heading_radians", {{17, "    initial_pose: {x: 3, y: 0, heading: 1.57}"}}, 17,
       "robots[1].initial_pose.heading: unknown key 'heading' (allowed: x, y, heading_deg)"},
      {"duplicate_robot_id", {{16, "  - id: 1"}}, 16, "robots[1].id: duplicate robot id 1 (first defined at line 6)"},
      {"robot_id_negative", {{16, "  - id: -2"}}, 16, "robots[1].id: expected an id in 1..999, got '-2'"},
      {"motion_type_unknown", {{9, "    motion: {type: spiral, speed: 0.4, turn_rate_deg: 4}"}}, 9,
       "robots[0].motion.type: expected one of constant, segments, random_walk, got 'spiral'"},
      {"motion_key_of_other_type", {{9, "    motion: {type: constant, speed: 0.4, max_turn_rate_deg: 4}"}}, 9,
       "robots[0].motion.max_turn_rate_deg: unknown key 'max_turn_rate_deg' (allowed: type, speed, turn_rate_deg)"},
      {"random_walk_outside_box",
       {{9, "    motion: {type: random_walk, speed: 0.4, max_turn_rate_deg: 10, box: {x_min: 1, x_max: 5, y_min: -1, y_max: 1}}"}},
       9, "robots[0].motion.box: expected the robot's initial_pose to lie inside the box"},
      {"leave_at_zero", {{23, "      range: {range: 0.1}\n    leave_at: 0"}}, 24,
       "robots[1].leave_at: expected a finite number > 0, got '0'"},
      {"schedule_not_a_list", {{26, "schedule: none"}, {27, ""}, {28, ""}}, 26,
       "schedule: expected a sequence (a YAML list), got 'none'"},
      {"robot_not_a_map", {{16, "  - 2"}, {17, ""}, {18, ""}, {19, ""}, {20, ""}, {21, ""}, {22, ""}, {23, ""}}, 16,
       "robots[1]: expected a map (key: value pairs), got '2'"},
      {"landmark_id_is_robot_id", {{25, "  - {id: 2, x: 5, y: 5, sigma: 0.1}"}}, 25,
       "landmarks[0].id: landmark id 2 is also a robot id; ids must be distinct"},
      {"landmark_sigma_negative", {{25, "  - {id: 101, x: 5, y: 5, sigma: -1}"}}, 25,
       "landmarks[0].sigma: expected a finite number >= 0, got '-1'"},
      {"schedule_unknown_target", {{27, "  - {observer: 1, target: 5, kind: relative_pose, from: 1, to: 10}"}}, 27,
       "schedule[0].target: unknown robot id 5 (robots are 1, 2)"},
      {"schedule_unknown_observer", {{28, "  - {observer: 9, target: 1, kind: range, period: 0.5}"}}, 28,
       "schedule[1].observer: unknown robot id 9 (robots are 1, 2)"},
      {"schedule_unknown_kind", {{27, "  - {observer: 1, target: 2, kind: relativ_pose, from: 1, to: 10}"}}, 27,
       "schedule[0].kind: unknown measurement kind 'relativ_pose' (expected one of: relative_pose,"},
      {"schedule_kind_without_noise", {{28, "  - {observer: 2, target: 1, kind: bearing, period: 0.5}"}}, 28,
       "schedule[1].kind: robot 2 has no measurement_noise.bearing"},
      {"schedule_self_measurement", {{27, "  - {observer: 1, target: 1, kind: relative_pose, from: 1, to: 10}"}}, 27,
       "schedule[0].target: a robot cannot measure itself (observer 1)"},
      {"schedule_period_not_multiple", {{28, "  - {observer: 2, target: 1, kind: range, period: 0.25}"}}, 28,
       "schedule[1].period: expected period to be a positive multiple of dt = 0.1 s, got 0.25"},
      {"schedule_to_before_from", {{27, "  - {observer: 1, target: 2, kind: relative_pose, from: 5, to: 2}"}}, 27,
       "schedule[0].to: expected to > from"},
      {"schedule_alternate_one_target",
       {{27, "  - {observer: 1, target: 2, kind: relative_pose, alternate_every: 5}"}}, 27,
       "schedule[0].alternate_every: alternate_every needs at least two targets"},
      {"schedule_absolute_with_target", {{28, "  - {observer: 1, target: 2, kind: absolute_position}"}}, 28,
       "schedule[1].target: absolute_position takes no target"},
      {"schedule_relative_without_target", {{28, "  - {observer: 2, kind: range}"}}, 28,
       "schedule[1].target: robot target(s) required for kind range"},
      {"schedule_unknown_landmark",
       {{15, "      known_landmark: {range: 0.1, bearing_deg: 1}"}, {28, "  - {observer: 1, kind: known_landmark, target: 102}"}},
       28, "schedule[1].target: unknown landmark id 102 (landmarks are 101)"},
      {"schedule_unknown_key", {{28, "  - {observer: 2, target: 1, kind: range, periode: 0.5}"}}, 28,
       "schedule[1].periode: unknown key 'periode'"},
      {"random_graph_absolute_kind", {{28, "  - random_graph: {probability: 0.1, kinds: [absolute_position]}"}}, 28,
       "schedule[1].random_graph.kinds[0]: expected a relative kind (robot to robot), got absolute_position"},
      {"random_graph_probability", {{28, "  - random_graph: {probability: 1.5, kinds: [range]}"}}, 28,
       "schedule[1].random_graph.probability: expected a probability in [0, 1], got '1.5'"},
      {"random_graph_kind_without_noise", {{28, "  - random_graph: {probability: 0.1, kinds: [range]}"}}, 28,
       "schedule[1].random_graph.kinds[0]: robot 1 has no measurement_noise.range"},
      {"invalid_yaml", {{7, "    initial_pose: {x: 0, y: 0, heading_deg: 0"}}, 8, "invalid YAML: "},
  };
  return table;
}

// gtest prints a failing parameter with this (instead of its bytes).
[[maybe_unused]] void PrintTo(const BrokenCase& c, std::ostream* os) { *os << c.name; }

class ScenarioErrors : public ::testing::TestWithParam<BrokenCase> {};

}  // namespace

TEST(ScenarioErrorsBase, BaseIsValid) {
  // The table is only meaningful if the unedited base parses.
  EXPECT_NO_THROW(io::parse_scenario(kBase, "base.yaml"));
}

TEST_P(ScenarioErrors, MessageNamesFileLineKeyAndExpectation) {
  const BrokenCase& c = GetParam();
  const test::TestDir dir("scenario_errors");
  const std::string path = (dir / (std::string("broken_") + c.name + ".yaml")).string();
  {
    std::ofstream out(path);
    out << apply(c.edits);
  }
  const std::string expected = path + ":" + std::to_string(c.line) + ": " + c.expected;
  try {
    io::load_scenario(path);
    ADD_FAILURE() << c.name << ": expected a ConfigError containing\n  " << expected;
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos)
        << c.name << "\n  message:  " << e.what() << "\n  expected: " << expected;
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), c.line);
  }
  std::filesystem::remove(path);
}

INSTANTIATE_TEST_SUITE_P(Table, ScenarioErrors, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<BrokenCase>& info) { return std::string(info.param.name); });

TEST(ScenarioErrorsBase, MissingFileIsAConfigError) {
  try {
    io::load_scenario("/nonexistent/dir/none.yaml");
    FAIL();
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/none.yaml: cannot open the scenario file"), std::string::npos)
        << e.what();
  }
}

TEST(ScenarioErrorsBase, ConfigErrorIsARuntimeError) {
  EXPECT_THROW(io::parse_scenario("dt: [1", "x.yaml"), std::runtime_error);
}
