// A scenario of the graph method (`type: graph`): the section 7.2 formation of Indelman et al. (IJRR 2012), two
// aerial robots on one straight north-heading path, robot I `lead` seconds ahead, each with a strapdown INS and a
// downward camera, robot II updated with three-view measurements of robot I's images at the times of a schedule.
// Loaded from YAML (schema in configs/scenarios/README.md, section "Graph scenarios"). Plain data in SI units except
// where a key says otherwise; protocol/graph_team.hpp turns it into the formation's configuration and a team run.
// Defaults are the paper's (Table 2, our Figure 7 schedule: graph/formation.hpp).
#pragma once

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "coopnav/io/yaml_errors.hpp"

namespace coopnav::io {

struct GraphRobotSigmas {
  double position = 10.0, velocity = 0.1, attitude_deg = 0.1, drift_deg_hr = 1.0, bias_mg = 1.0;
  double behind = 2.0;  ///< robots 3, 4, ...: s behind the robot before it on the path
};

/// Robot `updated` (id) at t3 with robot `partner`'s images at t1 < t2.
struct GraphEvent {
  std::array<double, 3> t{};
  int updated = 2, partner = 1;
};

struct GraphScenario {
  std::string name;
  std::string source_file;
  std::uint64_t seed = 1;  ///< Monte Carlo run r uses seed + r
  double duration = 100.0, speed = 50.0, altitude = 500.0, lead = 2.0, imu_rate = 100.0;
  double step = 0.1;  ///< s per team step (image times must be on this grid)
  double pixel_sigma = 1.0;
  /// Robot I, robot II (Table 2), then any followers (ids 3, 4, ...).
  std::vector<GraphRobotSigmas> sigmas{GraphRobotSigmas{}, GraphRobotSigmas{100.0, 0.3, 0.1, 10.0, 10.0}};
  /// The measurements; empty: the default schedule of robot II with robot I (graph/formation.hpp).
  std::vector<GraphEvent> schedule;
  int max_in_all = 30, max_in_23 = 10, max_in_12 = 10;
  double landmark_density = 4e-4, relief = 10.0;
  bool bias_compensation = true;
  int iterations = 1;
  double horizon_s = 0.0;  ///< the nodes' bounded graph: evict what is older (0: keep everything)
};

/// True if the YAML file has `type: graph`.
bool is_graph_scenario(const std::string& path);
/// Throws ConfigError naming the file, key and line of what is wrong.
GraphScenario load_graph_scenario(const std::string& path);
GraphScenario parse_graph_scenario(const std::string& yaml_text, const std::string& file_name);
nlohmann::json to_json(const GraphScenario& s);

}  // namespace coopnav::io
