#include "coopnav/vio_sim/team.hpp"

#include <map>
#include <memory>

#include "coopnav/models/random.hpp"
#include "coopnav/protocol/msckf_node.hpp"
#include "coopnav/protocol/team_runner.hpp"

namespace coopnav::vio_sim {

std::uint64_t run_seed(std::uint64_t scenario_seed, std::uint64_t run) {
  return models::mix_seed(scenario_seed, run, 0x7669ULL);  // "vi"
}

namespace {

/// The scenario's IMU noise densities: the same for the simulated IMU and the estimator's model.
vio::ImuNoise imu_noise(const io::VioScenario& s) {
  vio::ImuNoise n;
  n.sigma_g = s.gyro_white;
  n.sigma_wg = s.gyro_walk;
  n.sigma_a = s.accel_white;
  n.sigma_wa = s.accel_walk;
  return n;
}

}  // namespace

std::vector<VioSimConfig> sim_configs(const io::VioScenario& s, std::uint64_t run) {
  std::vector<VioSimConfig> out;
  for (const auto& r : s.robots) {
    VioSimConfig c;
    c.trajectory_path = r.trajectory;
    c.start_offset = s.start;
    c.start_distance = s.start_distance;
    c.duration = s.duration > 0.0 ? s.duration : -1.0;
    c.knot_dt = s.knot_dt;
    c.cam_rate = s.cam_rate;
    c.imu_rate = s.imu_rate;
    c.features_per_frame = s.features_per_frame;
    c.pixel_sigma = s.pixel_sigma;
    c.min_depth = s.min_depth;
    c.max_depth = s.max_depth;
    c.noise = imu_noise(s);
    if (s.distortion == "equidistant") {
      // TUM VI cam0 (512x512, equidistant), as in tests/vio.
      c.camera.model = vio::DistortionModel::kEquidistant;
      c.camera.zeta << 190.97, 190.97, 254.93, 256.90, 0.0034823, 0.00071503, -0.0020532, 0.00020293;
      c.camera.width = c.camera.height = 512;
    }
    c.seed = run_seed(s.seed, run);
    c.map_seed = s.seed;
    c.robot_id = r.id;
    c.world_yaw = r.yaw;
    c.world_offset = r.offset;
    out.push_back(c);
  }
  return out;
}

vio::VioOptions vio_options(const io::VioScenario& s) {
  vio::VioOptions o;
  o.noise = imu_noise(s);
  o.max_clones = s.clones;
  o.msckf.use_fej = s.fej;
  o.msckf.pixel_sigma = s.estimator_pixel_sigma;
  o.msckf.chi2_confidence = s.chi2_confidence;
  o.zupt.enabled = s.zupt;
  o.msckf.zero_parallax.enabled = s.zero_parallax_updates;
  return o;
}

std::vector<vio::CameraOptions> camera_options(const io::VioScenario& s) {
  vio::CameraOptions c;
  c.estimate_time_offset = s.calib_time_offset;
  c.estimate_extrinsics = s.calib_extrinsics;
  c.estimate_intrinsics = s.calib_intrinsics;
  return {c};
}

InitialSigmas initial_sigmas(const io::VioScenario& s) {
  InitialSigmas g;
  g.theta = s.sigma_theta;
  g.pos = s.sigma_pos;
  g.vel = s.sigma_vel;
  g.bg = s.sigma_bg;
  g.ba = s.sigma_ba;
  g.t_offset = s.sigma_time_offset;
  g.ext_theta = s.sigma_ext_theta;
  g.ext_pos = s.sigma_ext_pos;
  g.focal = s.sigma_focal;
  g.center = s.sigma_center;
  g.dist = s.sigma_distortion;
  return g;
}

VioTeam make_team(const io::VioScenario& s, std::uint64_t run) {
  VioTeam team;
  const auto configs = sim_configs(s, run);
  team.sims = VioSimulator::team(configs);
  team.options = vio_options(s);
  team.comm = {vio::comm_graph_from_string(s.disc_graph), s.disc_range_m};
  vio::validate(team.comm);
  team.disc.ci.weighting = s.disc_weights == "trace" ? vio::CiWeighting::kTraceOptimal : vio::CiWeighting::kFixed;
  team.disc.ci.neighbour_weight = s.disc_neighbour_weight;
  team.disc.schedule = s.disc_schedule == "feature" ? vio::CiSchedule::kPerFeature : vio::CiSchedule::kPerImage;
  const auto cams = camera_options(s);
  const auto sig = initial_sigmas(s);
  for (std::size_t i = 0; i < team.sims.size(); ++i) {
    const auto& sim = team.sims[i];
    team.members.push_back(TeamMember{
        s.robots[i].id, make_initial_state(sim, sim.t_start(), cams, sig, configs[i].seed, s.perturbation_scale)});
  }
  return team;
}

vio::CommLinks comm_links(const VioTeam& team) {
  std::vector<int> ids;
  std::map<int, std::vector<Eigen::Vector3d>> positions;
  for (std::size_t i = 0; i < team.members.size(); ++i) {
    ids.push_back(team.members[i].id);
    if (team.comm.graph != vio::CommGraph::kRange) continue;
    const auto& sim = team.sims[i];
    auto& p = positions[team.members[i].id];
    for (const auto& f : sim.frames()) p.push_back(sim.truth(f.t_cam + sim.config().camera.t_offset).imu.p_G_I);
  }
  return vio::CommLinks(team.comm, std::move(ids), std::move(positions));
}

data::RunInput run_input(const VioTeam& team, std::optional<int> only_robot) {
  data::RunInput in;
  in.team.comm = std::make_shared<const vio::CommLinks>(comm_links(team));
  in.team.disc_ci = team.disc.ci;
  in.team.disc_schedule = team.disc.schedule;
  std::size_t longest = 0;
  for (const auto& sim : team.sims) longest = std::max(longest, sim.frames().size());
  for (std::size_t i = 0; i < team.members.size(); ++i) {
    const auto& m = team.members[i];
    const auto e0 = protocol::imu_estimate(m.initial, 0);
    in.robots.push_back({m.id, nullptr, e0.x, e0.P});
    in.vio_robots.emplace(m.id, data::VioRobot{m.id, m.initial, team.options});
    in.team.members.push_back({m.id, vio::State::kImuSize});
    in.description.state_dims[static_cast<std::uint32_t>(m.id)] = vio::State::kImuSize;
    const auto frames = team.sims[i].frames().size();
    if (frames < longest) in.leave_step[m.id] = static_cast<long>(frames) + 1;
    if (!only_robot || *only_robot == m.id) in.frames[m.id] = visual_inertial_frames(team.sims[i]);
  }
  if (only_robot && !in.vio_robots.count(*only_robot))
    throw std::invalid_argument("robot " + std::to_string(*only_robot) + " is not in the team");
  return in;
}

std::vector<RunResult> run_team(const VioTeam& team, const std::string& algorithm) {
  const data::RunInput in = run_input(team);
  std::map<int, std::size_t> index;
  std::vector<FrameEvaluator> evaluators;
  std::vector<std::vector<RunRecord>> records(team.members.size());
  std::vector<vio::State> final_states;
  for (std::size_t i = 0; i < team.members.size(); ++i) {
    index[team.members[i].id] = i;
    evaluators.emplace_back(team.sims[i]);
    final_states.push_back(team.members[i].initial);
  }
  protocol::run_team_in_process(in, protocol::algorithm(algorithm), {}, [&](int id, const protocol::AgentNode& node) {
    const std::size_t i = index.at(id);
    const auto& msckf = dynamic_cast<const protocol::VioNode&>(node);
    if (msckf.last_frame())
      records[i].push_back(evaluators[i].record(static_cast<int>(msckf.step() - 1), msckf.state(), *msckf.last_frame()));
    if (msckf.step() == static_cast<long>(team.sims[i].frames().size())) final_states[i] = msckf.state();
  });
  std::vector<RunResult> out;
  for (std::size_t i = 0; i < team.members.size(); ++i) out.push_back(summarize(std::move(records[i]), final_states[i]));
  return out;
}

}  // namespace coopnav::vio_sim
