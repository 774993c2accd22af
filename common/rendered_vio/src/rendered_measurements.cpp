#include "coopnav/rendered_vio/rendered_measurements.hpp"

#include <algorithm>
#include <chrono>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace coopnav::rendered_vio {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

constexpr int kRobotShift = 40;  ///< track ids of robot i: i << 40, (i << 40) + 1, ...
std::size_t robot_of(std::uint64_t track_id) { return static_cast<std::size_t>(track_id >> kRobotShift); }

/// Union-find over track ids; a set's root is its smallest id, and a set knows which robots' tracks it holds.
class TeamIds {
public:
  std::uint64_t find(std::uint64_t id) {
    auto it = parent_.find(id);
    if (it == parent_.end()) return id;
    std::uint64_t root = it->second;
    while (true) {
      auto jt = parent_.find(root);
      if (jt == parent_.end() || jt->second == root) break;
      root = jt->second;
    }
    for (std::uint64_t x = id; x != root;) {  // path compression
      std::uint64_t& p = parent_[x];
      const std::uint64_t next = p;
      p = root;
      x = next;
    }
    return root;
  }

  /// Joins the sets of a and b unless the result would hold two tracks of one robot. True if a and b are (now) in
  /// one set.
  bool join(std::uint64_t a, std::uint64_t b) {
    const std::uint64_t ra = find(a), rb = find(b);
    if (ra == rb) return true;
    const std::uint64_t ma = mask(ra), mb = mask(rb);
    if (ma & mb) return false;
    const std::uint64_t root = std::min(ra, rb), child = std::max(ra, rb);
    parent_[child] = root;
    parent_.emplace(root, root);
    masks_[root] = ma | mb;
    masks_.erase(child);
    return true;
  }

  /// Every joined track id and its set's id.
  std::map<std::uint64_t, std::uint64_t> joined() {
    std::map<std::uint64_t, std::uint64_t> out;
    std::vector<std::uint64_t> ids;
    for (const auto& [id, p] : parent_) ids.push_back(id);
    for (std::uint64_t id : ids) out[id] = find(id);
    return out;
  }

private:
  std::uint64_t mask(std::uint64_t root) const {
    auto it = masks_.find(root);
    return it != masks_.end() ? it->second : (std::uint64_t{1} << robot_of(root));
  }
  std::unordered_map<std::uint64_t, std::uint64_t> parent_;
  std::unordered_map<std::uint64_t, std::uint64_t> masks_;
};

}  // namespace

RenderedOptions rendered_options(const io::VioScenario& s) {
  RenderedOptions o;
  o.render.noise_sigma = s.image_noise;
  o.render.patch_px = s.patch_px;
  o.render.texture_seed = s.seed;
  o.tracker.max_features = s.max_features;
  // The simulated trajectories move fast for KLT at 10 Hz: on 3 s of udel_gore a third of the tracks are lost per
  // image with 3 pyramid levels above the image, half as many with 4 (tests/rendered_vio, docs/IMAGES.md).
  o.tracker.klt_levels = 4;
  return o;
}

RenderedLog render_measurements(vio_sim::VioTeam& team, const RenderedOptions& o) {
  const std::size_t N = team.sims.size();
  if (N > 64) throw std::invalid_argument("render_measurements: at most 64 robots (" + std::to_string(N) + " given)");
  std::vector<const vio_sim::VioSimulator*> sims;
  for (const auto& s : team.sims) sims.push_back(&s);
  const std::vector<Eigen::Vector3d> normals = render::first_view_normals(sims);  // one world for the team
  std::vector<std::unique_ptr<render::SimRenderer>> renderers;
  std::vector<frontend::FeatureTracker> trackers;
  std::vector<frontend::Camera> cameras;
  std::size_t K = 0;
  for (std::size_t i = 0; i < N; ++i) {
    render::RenderOptions ro = o.render;
    if (!o.fixed_noise_seed) ro.noise_seed = team.sims[i].config().seed;
    renderers.push_back(std::make_unique<render::SimRenderer>(team.sims[i], ro, normals));
    frontend::TrackerOptions to = o.tracker;
    to.first_id = static_cast<std::uint64_t>(i) << kRobotShift;
    cameras.push_back(frontend::camera_of(team.sims[i].config().camera));
    trackers.emplace_back(cameras.back(), to);
    K = std::max(K, team.sims[i].frames().size());
  }
  const frontend::CrossMatcher matcher(o.matcher);
  RenderedLog log;
  if (o.keep_log) log.frames.resize(N);
  std::vector<std::vector<vio::CameraFrame>> frames(N);
  TeamIds ids;
  for (std::size_t k = 0; k < K; ++k) {
    std::vector<std::optional<frontend::FrameTracks>> tracks(N);
    std::vector<cv::Mat> images(N);
    for (std::size_t i = 0; i < N; ++i) {
      const auto& sim = team.sims[i];
      if (k >= sim.frames().size()) continue;
      auto t0 = Clock::now();
      render::RenderedFrame rf = renderers[i]->render(k);
      log.render_ms += ms_since(t0);
      t0 = Clock::now();
      frontend::FrameTracks ft = trackers[i].track(rf.image);
      log.track_ms += ms_since(t0);
      frames[i].push_back(frontend::FeatureTracker::to_camera_frame(ft, sim.frames()[k].t_cam, sim.frames()[k].cam));
      log.observations += static_cast<long>(ft.features.size());
      log.tracks += ft.extracted + ft.ended_window;  // a windowed track goes on under a new id
      log.lost_klt += ft.lost_klt;
      log.rejected_ransac += ft.rejected_ransac;
      log.ended_window += ft.ended_window;
      if (o.keep_log) log.frames[i].push_back({ft.features, std::move(rf.points)});
      images[i] = rf.image;
      tracks[i] = std::move(ft);
    }
    if (!o.cross_match) continue;
    for (std::size_t a = 0; a < N; ++a) {
      for (std::size_t b = a + 1; b < N; ++b) {
        if (!tracks[a] || !tracks[b]) continue;
        const auto t0 = Clock::now();
        frontend::CrossMatches cm = matcher.match_images(images[a], cameras[a], tracks[a]->features, images[b],
                                                         cameras[b], tracks[b]->features);
        log.match_ms += ms_since(t0);
        MatchRound round{k, a, b, cm.candidates, std::move(cm.matches), 0};
        for (const auto& m : round.matches) {
          if (ids.join(m.id_a, m.id_b)) {
            ++round.joined;
          } else {
            ++log.refused_joins;
          }
        }
        log.rounds.push_back(std::move(round));
      }
    }
  }
  log.team_id = ids.joined();
  for (std::size_t i = 0; i < N; ++i) {
    for (auto& f : frames[i]) {
      for (auto& ob : f.observations) {
        const auto it = log.team_id.find(ob.id);
        if (it != log.team_id.end()) ob.id = it->second;
      }
    }
    team.sims[i].replace_frames(std::move(frames[i]));
  }
  return log;
}

vio_sim::VioTeam make_scenario_team(const io::VioScenario& scenario, std::uint64_t run, RenderedLog* log) {
  vio_sim::VioTeam team = vio_sim::make_team(scenario, run);
  if (scenario.measurements == "rendered") {
    RenderedLog l = render_measurements(team, rendered_options(scenario));
    if (log) *log = std::move(l);
  }
  return team;
}

}  // namespace coopnav::rendered_vio
