// run_disc_team (team.hpp): DISC-VIO in process, the loop of run_cec_team with every robot its own filter.
#include <algorithm>
#include <chrono>
#include <map>
#include <set>
#include <stdexcept>
#include <string>

#include "coopnav/vio/disc_robot.hpp"
#include "coopnav/vio/state_helper.hpp"
#include "coopnav/vio_sim/team.hpp"

namespace coopnav::vio_sim {

namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

std::vector<RunResult> run_disc_team(const VioTeam& team, const DiscTeamOptions& options,
                                     std::vector<DiscRobotStats>* stats_out) {
  using Clock = std::chrono::steady_clock;
  const std::size_t N = team.members.size();
  const auto& o = team.options;
  std::vector<int> ids;
  for (const auto& m : team.members) ids.push_back(m.id);
  std::vector<vio::DiscVioRobot> robots;
  std::vector<std::size_t> next_imu(N, 0);
  std::vector<FrameEvaluator> evaluate;
  std::vector<std::vector<RunRecord>> records(N);
  std::vector<DiscRobotStats> stats(N);
  std::map<int, std::size_t> index;
  for (std::size_t i = 0; i < N; ++i) {
    robots.emplace_back(team.members[i].id, team.members[i].initial, ids, o,
                        vio::DiscOptions{o.msckf, options.ci, options.schedule});
    evaluate.emplace_back(team.sims[i]);
    stats[i].id = team.members[i].id;
    index[team.members[i].id] = i;
  }
  const vio::CommLinks links = comm_links(team);  // the nodes' links too (run_input)

  std::size_t K = 0;
  for (const auto& sim : team.sims) K = std::max(K, sim.frames().size());
  for (std::size_t k = 0; k < K; ++k) {
    // 1. Every robot alone: propagation (12) and cloning (15), with run_cec_team's feeding and skip rules.
    std::vector<std::size_t> active;
    std::vector<char> is_active(N, 0);
    std::vector<double> ms_prop(N, 0.0), ms_update(N, 0.0);
    for (std::size_t i = 0; i < N; ++i) {
      const auto& sim = team.sims[i];
      if (k >= sim.frames().size()) continue;  // this robot's run has ended
      auto& R = robots[i];
      const auto& f = sim.frames()[k];
      const double t_imu = f.t_cam + R.state().cams[f.cam].t_offset;  // (7)
      if (t_imu <= team.members[i].initial.time || t_imu <= R.state().time) continue;
      const auto t0 = Clock::now();
      while (next_imu[i] < sim.imu().size() && sim.imu()[next_imu[i]].t <= t_imu + 0.02) {
        R.propagator().feed(sim.imu()[next_imu[i]++]);
      }
      R.propagate_and_clone(f, t_imu);
      ms_prop[i] = ms_since(t0);
      active.push_back(i);
      is_active[i] = 1;
    }
    if (active.empty()) continue;
    // Zhu et al. Sec. IV-B: robot i hears and asks only its communication neighbours at this image.
    const auto linked = [&](std::size_t a, std::size_t b) { return links.linked(static_cast<long>(k) + 1, ids[a], ids[b]); };
    // 2. Each robot hears its linked neighbours' observations (ids) of this image and their window.
    for (std::size_t i : active) {
      for (std::size_t j : active) {
        if (!linked(i, j)) continue;
        ++stats[i].links;
        const auto& f = team.sims[j].frames()[k];
        std::vector<std::uint64_t> seen_ids;
        for (const auto& ob : f.observations) seen_ids.push_back(ob.id);
        robots[i].hear(robots[j].id(), seen_ids, f.t_cam, robots[j].state().clones.front().t_cam);
      }
    }
    // 3. Triggers, classification and the neighbours' replies, all from the states after step 1 (no update yet).
    std::vector<std::vector<vio::FeatureTrack>> independent(N), common(N);
    std::vector<std::vector<vio::NeighbourReply>> replies(N);
    for (std::size_t i : active) {
      auto& R = robots[i];
      auto ready = R.take_ready(team.sims[i].frames()[k].t_cam, [&](int jid) {
        const std::size_t j = index.at(jid);
        // No link first, as a node must decide it: it never waits for an unlinked neighbour's frame.
        return !linked(i, j)   ? vio::DiscVioRobot::Reach::kOutOfRange
               : !is_active[j] ? vio::DiscVioRobot::Reach::kAbsent
                               : vio::DiscVioRobot::Reach::kYes;
      });
      stats[i].skipped_absent += ready.skipped_absent;
      stats[i].skipped_out_of_range += ready.skipped_out_of_range;
      independent[i] = std::move(ready.independent);
      common[i] = std::move(ready.common);
      for (const auto& [jid, asked] : ready.requests) {  // one reply per neighbour, ascending id
        const std::size_t j = index.at(jid);
        const auto t0 = Clock::now();
        int left_out = 0;
        auto reply = vio::make_neighbour_reply(jid, robots[j].state(), robots[j].seen(), asked, &left_out);
        ms_update[j] += ms_since(t0);  // the sender's work
        stats[i].skipped_no_clone += left_out;
        if (!reply) continue;
        ++stats[j].replies_sent;
        replies[i].push_back(std::move(*reply));
      }
    }
    // 4. Every robot's update (independent features and bottoms of (21) by EKF, then (26)-(29)), marginalization.
    for (std::size_t i : active) {
      auto& R = robots[i];
      auto t0 = Clock::now();
      vio::DiscStats ds;
      try {
        ds = R.update(independent[i], common[i], replies[i]);
      } catch (const std::runtime_error& e) {
        throw std::runtime_error("DISC-VIO: robot " + std::to_string(R.id()) + " at image " + std::to_string(k) + " (t " +
                                 std::to_string(R.state().time) + " s): " + e.what());
      }
      ms_update[i] += ms_since(t0);
      add_disc_stats(stats[i].totals, ds);
      ++stats[i].frames;
      t0 = Clock::now();
      R.finish_image();
      records[i].push_back(evaluate[i].record(static_cast<int>(k), R.state(), vio::disc_frame_result(ds, ms_prop[i], ms_update[i], ms_since(t0))));
    }
  }
  std::vector<RunResult> out;
  for (std::size_t i = 0; i < N; ++i) out.push_back(summarize(std::move(records[i]), robots[i].state()));
  if (stats_out) *stats_out = std::move(stats);
  return out;
}

}  // namespace coopnav::vio_sim
