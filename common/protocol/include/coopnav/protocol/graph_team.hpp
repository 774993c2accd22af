// The section 7.2 formation of Indelman et al. (graph/formation.hpp) as a team run for the graph nodes
// (graph_node.hpp): robot I is robot 1, robot II robot 2, the followers 3, 4, ... (robot index + 1). Each robot gets
// its own IMU readings, its images (the ground points each event's match chose in that view, with their pixel
// noise: the same numbers as the in-process FormationSimulation of the same seed) and, for the updated robot of each
// event, the three-view measurement it asks for at t3. Steps are `step_s` long (whole IMU ticks); every image time
// must be on that grid.
#pragma once

#include <cstdint>

#include "coopnav/data/run_input.hpp"
#include "coopnav/graph/formation.hpp"

namespace coopnav::protocol {

constexpr int kFormationRobotI = 1, kFormationRobotII = 2;

/// std::invalid_argument when the schedule does not fit (times off the step grid, not t1 < t2 < t3 <= duration).
/// `horizon_s` > 0: the nodes keep a bounded graph (TeamConfig::graph_horizon_ticks).
data::RunInput formation_run_input(const graph::FormationConfig& config, std::uint64_t seed, double step_s = 0.1,
                                   double horizon_s = 0.0);

}  // namespace coopnav::protocol
