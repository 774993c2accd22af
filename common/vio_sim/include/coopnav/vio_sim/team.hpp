// A VIO scenario (io/vio_scenario.hpp) made concrete for Monte Carlo run r: one simulator per robot, all sharing
// one map (VioSimulator::team), the estimator options and the perturbed initial state of each robot. Used in
// process (`coopnav mc`) and by each agent process (`coopnav run`: every agent builds the same world and keeps its
// own robot), so the two give the same numbers for the same (scenario, run).
// Seeds: the map comes from the scenario seed; run r's noise (IMU, pixels, initial perturbation) from
// run_seed(scenario seed, r), mixed with the robot id inside every stream (models::Rng).
#pragma once

#include <cstdint>
#include <vector>

#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/vio/vio_estimator.hpp"
#include "coopnav/vio_sim/vio_simulator.hpp"

namespace coopnav::vio_sim {

std::uint64_t run_seed(std::uint64_t scenario_seed, std::uint64_t run);

/// Simulator configuration of every robot of the scenario for run r (ascending id).
std::vector<VioSimConfig> sim_configs(const io::VioScenario& scenario, std::uint64_t run);
vio::VioOptions vio_options(const io::VioScenario& scenario);
std::vector<vio::CameraOptions> camera_options(const io::VioScenario& scenario);
InitialSigmas initial_sigmas(const io::VioScenario& scenario);

struct TeamMember {
  int id = 0;
  vio::State initial;
};

struct VioTeam {
  std::vector<VioSimulator> sims;   ///< ascending id, one map
  std::vector<TeamMember> members;  ///< same order
  vio::VioOptions options;
};

/// Builds run r of the scenario. Throws std::runtime_error (trajectory too short, ...).
VioTeam make_team(const io::VioScenario& scenario, std::uint64_t run);

}  // namespace coopnav::vio_sim
