#include <algorithm>
#include <chrono>

#include "coopnav/vio/cec_centre.hpp"
#include "coopnav/vio/cec_vio.hpp"
#include "coopnav/vio_sim/team.hpp"

namespace coopnav::vio_sim {

namespace {
double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

std::vector<RunResult> run_cec_team(const VioTeam& team) {
  using Clock = std::chrono::steady_clock;
  const std::size_t N = team.members.size();
  const auto& o = team.options;
  std::vector<vio::State> states;
  std::vector<vio::CrossFactors> factors;
  std::vector<std::size_t> factor_bytes(team.members.size(), 0);  // peak per robot
  std::vector<vio::Propagator> props;
  std::vector<FrameEvaluator> evaluate;
  std::vector<std::vector<RunRecord>> records(N);
  std::vector<std::size_t> next_imu(N, 0);
  for (std::size_t i = 0; i < N; ++i) {
    states.push_back(team.members[i].initial);
    factors.emplace_back(states.back().size());
    props.emplace_back(o.noise, o.msckf.use_fej);
    evaluate.emplace_back(team.sims[i]);
  }
  std::vector<vio::CecMember> members;
  for (std::size_t i = 0; i < N; ++i) members.push_back({team.members[i].id, &states[i], &factors[i]});
  vio::CecFeatureCentre centre(o.max_clones);
  std::size_t K = 0;
  for (const auto& sim : team.sims) K = std::max(K, sim.frames().size());
  for (std::size_t k = 0; k < K; ++k) {
    std::map<int, vio::RobotWindow> windows;
    std::vector<std::size_t> active;
    std::vector<double> ms_prop(N, 0.0);
    for (std::size_t i = 0; i < N; ++i) {
      const auto& sim = team.sims[i];
      if (k >= sim.frames().size()) continue;  // this robot's run has ended
      const auto& f = sim.frames()[k];
      const double t_imu = f.t_cam + states[i].cams[f.cam].t_offset;  // (7)
      if (t_imu <= team.members[i].initial.time || t_imu <= states[i].time) continue;
      const auto t0 = Clock::now();
      while (next_imu[i] < sim.imu().size() && sim.imu()[next_imu[i]].t <= t_imu + 0.02) props[i].feed(sim.imu()[next_imu[i]++]);
      const Eigen::Vector3d w_hat = vio::cec_propagate(props[i], states[i], factors[i], t_imu);  // (12), (14)
      vio::cec_augment_clone(states[i], factors[i], f.cam, f.t_cam, w_hat);                     // (15)
      ms_prop[i] = ms_since(t0);
      centre.add(team.members[i].id, f);  // the robot's feature message
      windows[team.members[i].id] = {f.t_cam, static_cast<int>(states[i].clones.size()) > o.max_clones,
                                     states[i].clones.front().t_cam};
      active.push_back(i);
    }
    if (active.empty()) continue;
    auto t0 = Clock::now();
    const vio::MsckfStats stats = vio::joint_msckf_update(members, centre.take_ready(windows), o.msckf);  // (16)-(19)
    const double ms_update = ms_since(t0) / static_cast<double>(active.size());
    for (std::size_t i : active) {
      t0 = Clock::now();
      while (static_cast<int>(states[i].clones.size()) > o.max_clones) vio::cec_marginalize_oldest_clone(states[i], factors[i]);
      centre.drop_older_than(team.members[i].id, states[i].clones.front().t_cam);
      vio::FrameResult fr;
      fr.msckf = stats;
      fr.t_propagation_ms = ms_prop[i];
      fr.t_update_ms = ms_update;
      fr.t_marginalization_ms = ms_since(t0);
      records[i].push_back(evaluate[i].record(static_cast<int>(k), states[i], fr));
      factor_bytes[i] = std::max(factor_bytes[i], factors[i].bytes());
    }
  }
  std::vector<RunResult> out;
  for (std::size_t i = 0; i < N; ++i) {
    out.push_back(summarize(std::move(records[i]), states[i]));
    out.back().factor_bytes_peak = factor_bytes[i];
  }
  return out;
}

}  // namespace coopnav::vio_sim
