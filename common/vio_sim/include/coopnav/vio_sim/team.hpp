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
#include "coopnav/vio/comm_graph.hpp"
#include "coopnav/vio/disc_robot.hpp"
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

struct DiscTeamOptions {
  vio::CiOptions ci;  ///< the CI weights (26); the MSCKF settings come from the team's options
  vio::CiSchedule schedule = vio::CiSchedule::kPerImage;  ///< vio/disc_vio.hpp: the paper's kPerFeature diverges
};

struct VioTeam {
  std::vector<VioSimulator> sims;   ///< ascending id, one map
  std::vector<TeamMember> members;  ///< same order
  vio::VioOptions options;
  vio::CommGraphOptions comm;  ///< DISC-VIO's communication graph (the scenario's disc_vio: graph, range_m)
  DiscTeamOptions disc;        ///< DISC-VIO's CI weights and schedule (the scenario's disc_vio: weights, ...)
};

/// Builds run r of the scenario. Throws std::runtime_error (trajectory too short, ...).
VioTeam make_team(const io::VioScenario& scenario, std::uint64_t run);

/// The team's DISC-VIO links (team.comm) over the run; for the range graph every robot's true IMU position at each
/// of its images (the simulator's truth at the camera time plus the true time offset). The one source of the links
/// for run_disc_team and for the nodes (run_input: data::TeamConfig::comm), so both give the same run; in an agent
/// process it comes from the world that process builds, never from messages.
vio::CommLinks comm_links(const VioTeam& team);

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

/// Who talks to whom at an image: vio/comm_graph.hpp (the team's `comm`).
using vio::CommGraph;


/// What one robot did over a DISC-VIO run.
struct DiscRobotStats {
  int id = 0;
  vio::DiscStats totals;  ///< the sums of its DiscUpdater::update statistics over the run (omega_i_sum too)
  long skipped_absent = 0;        ///< linked neighbours in N_f that had left or had no image at that step
  long skipped_out_of_range = 0;  ///< neighbours in N_f without a link at that step (whether imaging or not)
  long skipped_no_clone = 0;      ///< neighbours in N_f that hold no clone of the feature's observations any more
  long replies_sent = 0;           ///< one per neighbour and image at most
  long links = 0;  ///< Σ over its images of its neighbours at that image
  long frames = 0;
};

/// DISC-VIO (Zhu et al., Sec. IV) over the team in this process, the estimation math only (vio/disc_vio.hpp); no Bus
/// yet. Every robot keeps its own state, propagator and feature tracks. Per image: every robot propagates and clones
/// (the rules of run_cec_team); each robot receives its linked neighbours' observations (id, pixel) of that image
/// and stores them by feature id; each robot's tracks that are lost or reach the window (the independent filter's
/// rules) are common if a neighbour's observation of that id is stored, else independent; for a common one the
/// neighbours that observed it answer with make_neighbour_reply from their state after this image's propagation
/// and cloning and before any of this image's updates (every reply of an image is made before any robot updates,
/// so the result does not depend on the order the robots are processed in); a neighbour that has no link now
/// (team.comm, comm_links: counted out of range first, whether it images or not), has left or has no image, or holds
/// no clone of its observations is skipped. The stored observations of a feature are used once.
/// Then every robot's DiscUpdater::update, then marginalization. A record's ms_update is the robot's update plus
/// the replies it made. Per robot, in the order of team.members; `stats` (optional) gets the same order.
std::vector<RunResult> run_disc_team(const VioTeam& team, const DiscTeamOptions& options = {},
                                     std::vector<DiscRobotStats>* stats = nullptr);

using vio::add_disc_stats;  ///< vio/disc_robot.hpp

}  // namespace coopnav::vio_sim
