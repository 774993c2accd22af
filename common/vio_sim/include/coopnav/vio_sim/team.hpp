// A VIO scenario (io/vio_scenario.hpp) made concrete for Monte Carlo run r: one simulator per robot, all sharing
// one map (VioSimulator::team), the estimator options and the perturbed initial state of each robot, and from them
// the run's input (data::RunInput: every robot's visual-inertial frames) for the one team runner. Used in process
// (`coopnav mc`, run_team below) and by each agent process (`coopnav run`: every agent builds the same world and
// keeps its own robot's frames), so the two give the same numbers for the same (scenario, run).
// Seeds: the map comes from the scenario seed; run r's noise (IMU, pixels, initial perturbation) from
// run_seed(scenario seed, r), mixed with the robot id inside every stream (models::Rng).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "coopnav/data/run_input.hpp"

#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/vio/vio_estimator.hpp"
#include "coopnav/vio_sim/run.hpp"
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

/// The team's run input: every robot's start and frames (only `only_robot`'s frames when given: an agent process).
/// Frame k-1 is step k; a robot with fewer frames than the longest leaves after its last.
data::RunInput run_input(const VioTeam& team, std::optional<int> only_robot = std::nullopt);

/// Runs `algorithm` (a visual-inertial one, default the independent "msckf") over the team through the in-process
/// team runner and evaluates every robot's frames against its simulator. Results in the order of team.members.
std::vector<RunResult> run_team(const VioTeam& team, const std::string& algorithm = "msckf");

/// CEC-VIO (Zhu et al., Sec. III) over the team in this process, the estimation math only (vio/cec_vio.hpp,
/// vio/cec_centre.hpp): every robot propagates and clones its own state and factors, a centre collects every
/// robot's features of each image, selects them by the paper's rules and updates the joint state; no Bus and no
/// messages yet. Per robot, in the order of team.members; a record's ms_update is the centre's update time divided
/// by the robots imaging in that step, features_used the team's count.
std::vector<RunResult> run_cec_team(const VioTeam& team);

}  // namespace coopnav::vio_sim
