// run_disc_team (team.hpp): DISC-VIO in process, the loop of run_cec_team with every robot its own filter.
#include <algorithm>
#include <chrono>
#include <map>
#include <set>
#include <stdexcept>
#include <string>

#include "coopnav/vio/disc_vio.hpp"
#include "coopnav/vio/state_helper.hpp"
#include "coopnav/vio_sim/team.hpp"

namespace coopnav::vio_sim {

namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

/// One robot as it runs DISC-VIO: only its own state and what it has heard.
struct DiscRobot {
  int id = 0;
  vio::State state;
  vio::Propagator propagator;
  vio::FeatureDatabase tracks;                      ///< its tracks, consumed by its updates (as VioEstimator's)
  std::map<std::uint64_t, vio::FeatureTrack> seen;  ///< its observations in its window, kept for its replies
  /// Neighbours' observations it has received: feature id -> neighbour id -> camera times of the observations.
  std::map<std::uint64_t, std::map<int, std::vector<double>>> heard;
  std::map<int, double> neighbour_oldest;  ///< each neighbour's oldest clone time, from its latest message
  std::size_t next_imu = 0;
};

/// Drops the observations older than t_cam (no clone left for them).
void drop_older(std::map<std::uint64_t, vio::FeatureTrack>& seen, double t_cam) {
  for (auto it = seen.begin(); it != seen.end();) {
    auto& obs = it->second.obs;
    obs.erase(std::remove_if(obs.begin(), obs.end(), [&](const vio::TrackObservation& o) { return o.t_cam < t_cam - 1e-7; }),
              obs.end());
    it = obs.empty() ? seen.erase(it) : std::next(it);
  }
}

void drop_heard(DiscRobot& r) {
  for (auto f = r.heard.begin(); f != r.heard.end();) {
    for (auto n = f->second.begin(); n != f->second.end();) {
      const auto oldest = r.neighbour_oldest.find(n->first);
      if (oldest != r.neighbour_oldest.end()) {
        auto& t = n->second;
        t.erase(std::remove_if(t.begin(), t.end(), [&](double s) { return s < oldest->second - 1e-7; }), t.end());
      }
      n = n->second.empty() ? f->second.erase(n) : std::next(n);
    }
    f = f->second.empty() ? r.heard.erase(f) : std::next(f);
  }
}

}  // namespace

void add_disc_stats(vio::DiscStats& a, const vio::DiscStats& b) {
  a.independent.features_in += b.independent.features_in;
  a.independent.features_used += b.independent.features_used;
  a.independent.rejected_triangulation += b.independent.rejected_triangulation;
  a.independent.zero_parallax += b.independent.zero_parallax;
  a.independent.rejected_chi2 += b.independent.rejected_chi2;
  a.independent.rows += b.independent.rows;
  a.common_in += b.common_in;
  a.common_used += b.common_used;
  a.common_rejected_triangulation += b.common_rejected_triangulation;
  a.common_rejected_chi2 += b.common_rejected_chi2;
  a.common_no_rows += b.common_no_rows;
  a.common_failed += b.common_failed;
  a.bottom_used += b.bottom_used;
  a.bottom_rejected_chi2 += b.bottom_rejected_chi2;
  a.ekf_rows += b.ekf_rows;
  a.ci_rows += b.ci_rows;
  a.ci_updates += b.ci_updates;
  a.neighbour_terms += b.neighbour_terms;
  a.omega_i_sum += b.omega_i_sum;
  a.reply_bytes += b.reply_bytes;
  a.replies += b.replies;
  a.ms_independent += b.ms_independent;
  a.ms_common += b.ms_common;
  a.ms_ekf += b.ms_ekf;
  a.ms_ci += b.ms_ci;
}

std::vector<RunResult> run_disc_team(const VioTeam& team, const DiscTeamOptions& options,
                                     std::vector<DiscRobotStats>* stats_out) {
  using Clock = std::chrono::steady_clock;
  const std::size_t N = team.members.size();
  const auto& o = team.options;
  std::vector<int> ids;
  for (const auto& m : team.members) ids.push_back(m.id);
  std::vector<DiscRobot> robots;
  std::vector<vio::DiscUpdater> updaters;
  std::vector<FrameEvaluator> evaluate;
  std::vector<std::vector<RunRecord>> records(N);
  std::vector<DiscRobotStats> stats(N);
  for (std::size_t i = 0; i < N; ++i) {
    robots.push_back(DiscRobot{team.members[i].id, team.members[i].initial, vio::Propagator(o.noise, o.msckf.use_fej), {}, {}, {}, {}, 0});
    updaters.emplace_back(team.members[i].id, ids, vio::DiscOptions{o.msckf, options.ci, options.schedule});
    evaluate.emplace_back(team.sims[i]);
    stats[i].id = team.members[i].id;
  }
  // Ring neighbours by id.
  std::vector<std::size_t> by_id(N);
  for (std::size_t i = 0; i < N; ++i) by_id[i] = i;
  std::sort(by_id.begin(), by_id.end(), [&](std::size_t a, std::size_t b) { return ids[a] < ids[b]; });
  std::vector<std::size_t> rank(N);
  for (std::size_t r = 0; r < N; ++r) rank[by_id[r]] = r;

  std::size_t K = 0;
  for (const auto& sim : team.sims) K = std::max(K, sim.frames().size());
  for (std::size_t k = 0; k < K; ++k) {
    // 1. Every robot alone: propagation (12) and cloning (15), with run_cec_team's feeding and skip rules.
    std::vector<std::size_t> active;
    std::vector<char> is_active(N, 0);
    std::vector<double> ms_prop(N, 0.0), ms_update(N, 0.0);
    std::vector<Eigen::Vector3d> p_true(N, Eigen::Vector3d::Zero());
    for (std::size_t i = 0; i < N; ++i) {
      const auto& sim = team.sims[i];
      if (k >= sim.frames().size()) continue;  // this robot's run has ended
      auto& R = robots[i];
      const auto& f = sim.frames()[k];
      const double t_imu = f.t_cam + R.state.cams[f.cam].t_offset;  // (7)
      if (t_imu <= team.members[i].initial.time || t_imu <= R.state.time) continue;
      const auto t0 = Clock::now();
      while (R.next_imu < sim.imu().size() && sim.imu()[R.next_imu].t <= t_imu + 0.02) R.propagator.feed(sim.imu()[R.next_imu++]);
      const Eigen::Vector3d w_hat = R.propagator.propagate(R.state, t_imu);  // (12)
      vio::augment_clone(R.state, f.cam, f.t_cam, w_hat);                  // (15)
      R.tracks.add(f);
      for (const auto& ob : f.observations) {
        auto& tr = R.seen[ob.id];
        tr.id = ob.id;
        tr.obs.push_back({f.t_cam, f.cam, ob.uv});
      }
      ms_prop[i] = ms_since(t0);
      p_true[i] = sim.truth(f.t_cam + sim.config().camera.t_offset).imu.p_G_I;
      active.push_back(i);
      is_active[i] = 1;
    }
    if (active.empty()) continue;
    const auto linked = [&](std::size_t a, std::size_t b) {
      if (a == b) return false;
      switch (options.graph) {
        case CommGraph::kAllToAll: return true;
        case CommGraph::kNone: return false;
        case CommGraph::kRing: {
          const std::size_t d = (rank[a] + N - rank[b]) % N;
          return d == 1 || d == N - 1;
        }
        case CommGraph::kRange: return (p_true[a] - p_true[b]).norm() <= options.range_m;
      }
      return false;
    };
    // 2. Each robot hears its linked neighbours' observations (id, pixel) of this image and their window.
    for (std::size_t i : active) {
      for (std::size_t j : active) {
        if (!linked(i, j)) continue;
        ++stats[i].links;
        const auto& f = team.sims[j].frames()[k];
        for (const auto& ob : f.observations) robots[i].heard[ob.id][robots[j].id].push_back(f.t_cam);
        robots[i].neighbour_oldest[robots[j].id] = robots[j].state.clones.front().t_cam;
      }
    }
    // 3. Triggers, classification and the neighbours' replies, all from the states after step 1 (no update yet).
    std::vector<std::vector<vio::FeatureTrack>> independent(N), common(N);
    std::vector<std::vector<vio::NeighbourReply>> replies(N);
    for (std::size_t i : active) {
      auto& R = robots[i];
      const double t_cam = team.sims[i].frames()[k].t_cam;
      std::vector<vio::FeatureTrack> ready = R.tracks.take_lost(t_cam);
      if (static_cast<int>(R.state.clones.size()) > o.max_clones) {
        for (auto& tr : R.tracks.take_observed_at(R.state.clones.front().t_cam)) ready.push_back(std::move(tr));
      }
      std::map<std::size_t, std::vector<vio::FeatureRequest>> requests;  // neighbour -> what robot i asks it
      for (auto& tr : ready) {
        const auto h = R.heard.find(tr.id);
        if (h == R.heard.end()) {
          independent[i].push_back(std::move(tr));
          continue;
        }
        for (const auto& [jid, stamps] : h->second) {  // N_f without i
          const auto j = static_cast<std::size_t>(std::find(ids.begin(), ids.end(), jid) - ids.begin());
          if (!is_active[j]) {
            ++stats[i].skipped_absent;
          } else if (!linked(i, j)) {
            ++stats[i].skipped_out_of_range;
          } else {
            requests[j].push_back({tr.id, stamps});
          }
        }
        R.heard.erase(h);  // the neighbours' observations of it so far are used now, never again by robot i
        common[i].push_back(std::move(tr));
      }
      for (const auto& [j, asked] : requests) {  // one reply per neighbour
        const auto t0 = Clock::now();
        int left_out = 0;
        auto reply = vio::make_neighbour_reply(robots[j].id, robots[j].state, robots[j].seen, asked, &left_out);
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
        ds = updaters[i].update(R.state, independent[i], common[i], replies[i]);
      } catch (const std::runtime_error& e) {
        throw std::runtime_error("DISC-VIO: robot " + std::to_string(R.id) + " at image " + std::to_string(k) + " (t " +
                                 std::to_string(R.state.time) + " s): " + e.what());
      }
      ms_update[i] += ms_since(t0);
      add_disc_stats(stats[i].totals, ds);
      ++stats[i].frames;
      t0 = Clock::now();
      while (static_cast<int>(R.state.clones.size()) > o.max_clones) vio::marginalize_oldest_clone(R.state);
      const double oldest = R.state.clones.front().t_cam;
      R.tracks.drop_older_than(oldest);
      drop_older(R.seen, oldest);
      drop_heard(R);
      vio::FrameResult fr;
      fr.msckf = ds.independent;
      fr.msckf.features_in += ds.common_in;
      fr.msckf.features_used += ds.common_used;
      fr.msckf.rejected_chi2 += ds.common_rejected_chi2;
      fr.msckf.rejected_triangulation += ds.common_rejected_triangulation;
      fr.msckf.rows = ds.ekf_rows + ds.ci_rows;
      fr.t_propagation_ms = ms_prop[i];
      fr.t_update_ms = ms_update[i];
      fr.t_marginalization_ms = ms_since(t0);
      records[i].push_back(evaluate[i].record(static_cast<int>(k), R.state, fr));
    }
  }
  std::vector<RunResult> out;
  for (std::size_t i = 0; i < N; ++i) out.push_back(summarize(std::move(records[i]), robots[i].state));
  if (stats_out) *stats_out = std::move(stats);
  return out;
}

}  // namespace coopnav::vio_sim
