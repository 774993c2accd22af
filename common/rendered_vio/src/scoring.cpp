#include "coopnav/rendered_vio/scoring.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <unordered_map>

#include "coopnav/vio/camera_model.hpp"

namespace coopnav::rendered_vio {

namespace {

const render::PointTruth* find_truth(const std::vector<render::PointTruth>& truth, std::size_t id) {
  const auto it = std::lower_bound(truth.begin(), truth.end(), id,
                                   [](const render::PointTruth& p, std::size_t i) { return p.id < i; });
  return it != truth.end() && it->id == id ? &*it : nullptr;
}

/// The nearest non-occluded truth point to `pixel` (nullptr if none within max_px).
const render::PointTruth* nearest(const std::vector<render::PointTruth>& truth, const Eigen::Vector2d& pixel,
                                  double max_px) {
  const render::PointTruth* best = nullptr;
  double best_d = max_px;
  for (const auto& p : truth) {
    if (p.visibility == render::Visibility::kOccluded) continue;
    const double d = (p.pixel - pixel).norm();
    if (d <= best_d) best_d = d, best = &p;
  }
  return best;
}

struct Obs {
  std::size_t k = 0;
  Eigen::Vector2d pixel;
};

/// Observations of every track id, in frame order.
std::map<std::uint64_t, std::vector<Obs>> tracks_of(const std::vector<FrameLog>& frames) {
  std::map<std::uint64_t, std::vector<Obs>> out;
  for (std::size_t k = 0; k < frames.size(); ++k)
    for (const auto& f : frames[k].features) out[f.id].push_back({k, f.pixel});
  return out;
}

/// The map point a track is associated with (nearest to its first observation) if all its observations lie on it.
std::optional<std::size_t> on_one_point(const std::vector<FrameLog>& frames, const std::vector<Obs>& obs, double tol,
                                        std::vector<double>* errors = nullptr) {
  const render::PointTruth* first = nearest(frames[obs.front().k].truth, obs.front().pixel,
                                            std::numeric_limits<double>::infinity());
  if (!first) return std::nullopt;
  const std::size_t id = first->id;
  std::vector<double> e;
  for (const auto& o : obs) {
    const render::PointTruth* p = find_truth(frames[o.k].truth, id);
    if (!p || p->visibility == render::Visibility::kOccluded) return std::nullopt;
    const double d = (p->pixel - o.pixel).norm();
    if (d > tol) return std::nullopt;
    e.push_back(d);
  }
  if (errors) errors->insert(errors->end(), e.begin(), e.end());
  return id;
}

struct Ray {
  Eigen::Vector3d origin;  ///< camera centre in the world
  Eigen::Vector3d dir;     ///< unit, world
};

Ray ray_of(const vio_sim::VioSimulator& sim, std::size_t k, const Eigen::Vector2d& pixel) {
  const auto& c = sim.config().camera;
  const render::CameraPose pose = render::frame_camera_pose(sim, k);
  const Eigen::Vector2d uv = vio::undistort(c.model, c.zeta, pixel);
  return {pose.p_G_C, (pose.R_C_G.transpose() * Eigen::Vector3d(uv.x(), uv.y(), 1.0)).normalized()};
}

/// Largest reprojection error (px) of the least-squares intersection of the rays into their cameras; infinity if
/// the point is not in front of every camera or the rays are (nearly) parallel.
double static_point_error(const std::vector<const vio_sim::VioSimulator*>& sims, const std::vector<std::size_t>& ks,
                          const std::vector<Eigen::Vector2d>& pixels) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (std::size_t j = 0; j < ks.size(); ++j) {
    const Ray r = ray_of(*sims[j], ks[j], pixels[j]);
    const Eigen::Matrix3d Q = Eigen::Matrix3d::Identity() - r.dir * r.dir.transpose();
    A += Q;
    b += Q * r.origin;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);  // A is symmetric, eigenvalues ascending
  if (!(eig.eigenvalues()(0) > 1e-9 * eig.eigenvalues()(2))) return std::numeric_limits<double>::infinity();
  const Eigen::Vector3d p = eig.eigenvectors() * (eig.eigenvectors().transpose() * b).cwiseQuotient(eig.eigenvalues());
  double worst = 0.0;
  for (std::size_t j = 0; j < ks.size(); ++j) {
    const auto& c = sims[j]->config().camera;
    const render::CameraPose pose = render::frame_camera_pose(*sims[j], ks[j]);
    const Eigen::Vector3d C_p = pose.R_C_G * (p - pose.p_G_C);
    if (C_p.z() <= 0.05) return std::numeric_limits<double>::infinity();
    const Eigen::Vector2d z = vio::distort(c.model, c.zeta, C_p.head<2>() / C_p.z());
    worst = std::max(worst, (z - pixels[j]).norm());
  }
  return worst;
}

bool eligible(const render::PointTruth& p, const vio::CameraCalib& c, const ScoreOptions& o) {
  return p.visibility == render::Visibility::kVisible && p.radius_px >= o.min_radius_px && p.pixel.x() >= o.border_px &&
         p.pixel.y() >= o.border_px && p.pixel.x() < c.width - o.border_px && p.pixel.y() < c.height - o.border_px;
}

std::size_t robot_index(std::uint64_t track_id) { return static_cast<std::size_t>(track_id >> 40); }  // as rendered_measurements.cpp

}  // namespace

TrackScore score_tracks(const vio_sim::VioSimulator& sim, const std::vector<FrameLog>& frames, const ScoreOptions& o) {
  TrackScore s;
  s.frames = static_cast<long>(frames.size());
  std::set<std::pair<std::size_t, std::size_t>> tracked;  // (frame, map id) observed through an associated track
  for (const auto& [id, obs] : tracks_of(frames)) {
    ++s.tracks;
    s.observations += static_cast<long>(obs.size());
    const auto point = on_one_point(frames, obs, o.tolerance_px, &s.errors_px);
    if (nearest(frames[obs.front().k].truth, obs.front().pixel, o.tolerance_px)) {
      ++s.started_on_point;
      if (point) ++s.stayed_on_point;
    }
    if (point) {
      ++s.correct;
      for (const auto& ob : obs) tracked.insert({ob.k, *point});
    } else if (const render::PointTruth* first = nearest(frames[obs.front().k].truth, obs.front().pixel, o.tolerance_px)) {
      // observations of a track that later left its point still count for recall while on it
      for (const auto& ob : obs) {
        const render::PointTruth* p = find_truth(frames[ob.k].truth, first->id);
        if (!p || (p->pixel - ob.pixel).norm() > o.tolerance_px) break;
        tracked.insert({ob.k, first->id});
      }
    }
    if (obs.size() >= 3) {
      ++s.long_tracks;
      if (point) ++s.long_correct;
      std::vector<const vio_sim::VioSimulator*> sims(obs.size(), &sim);
      std::vector<std::size_t> ks;
      std::vector<Eigen::Vector2d> pixels;
      for (const auto& ob : obs) ks.push_back(ob.k), pixels.push_back(ob.pixel);
      if (static_point_error(sims, ks, pixels) <= o.tolerance_px) ++s.long_static;
    }
  }
  const auto& c = sim.config().camera;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    for (const auto& p : frames[k].truth) {
      if (!eligible(p, c, o)) continue;
      ++s.eligible;
      if (tracked.count({k, p.id})) ++s.eligible_tracked;
    }
  }
  return s;
}

void add(TrackScore& t, const TrackScore& s) {
  t.tracks += s.tracks;
  t.correct += s.correct;
  t.started_on_point += s.started_on_point;
  t.stayed_on_point += s.stayed_on_point;
  t.long_tracks += s.long_tracks;
  t.long_correct += s.long_correct;
  t.long_static += s.long_static;
  t.observations += s.observations;
  t.eligible += s.eligible;
  t.eligible_tracked += s.eligible_tracked;
  t.frames += s.frames;
  t.errors_px.insert(t.errors_px.end(), s.errors_px.begin(), s.errors_px.end());
}

MatchScore score_matches(const vio_sim::VioTeam& team, const RenderedLog& log, const ScoreOptions& o) {
  MatchScore s;
  const auto pixel_of = [&](std::size_t robot, std::size_t k, std::uint64_t id) -> std::optional<Eigen::Vector2d> {
    for (const auto& f : log.frames.at(robot).at(k).features)
      if (f.id == id) return f.pixel;
    return std::nullopt;
  };
  for (const auto& r : log.rounds) {
    ++s.rounds;
    for (const auto& m : r.matches) {
      ++s.matches;
      const auto pa = pixel_of(r.a, r.k, m.id_a), pb = pixel_of(r.b, r.k, m.id_b);
      if (!pa || !pb) continue;  // cannot happen: matches are of the frame's features
      const auto* ta = nearest(log.frames[r.a][r.k].truth, *pa, o.tolerance_px);
      const auto* tb = nearest(log.frames[r.b][r.k].truth, *pb, o.tolerance_px);
      if (ta && tb) {
        ++s.labelled;
        if (ta->id == tb->id) ++s.correct;
      }
      if (static_point_error({&team.sims[r.a], &team.sims[r.b]}, {r.k, r.k}, {*pa, *pb}) <= o.tolerance_px) ++s.geometric;
    }
  }
  return s;
}

void add(MatchScore& t, const MatchScore& s) {
  t.matches += s.matches;
  t.labelled += s.labelled;
  t.correct += s.correct;
  t.geometric += s.geometric;
  t.rounds += s.rounds;
}

SharedScore score_shared_ids(const vio_sim::VioTeam&, const RenderedLog& log, const ScoreOptions& o) {
  // map point of every track (robot-local id) that lies on one
  std::unordered_map<std::uint64_t, std::optional<std::size_t>> point;
  for (const auto& frames : log.frames)
    for (const auto& [id, obs] : tracks_of(frames)) point[id] = on_one_point(frames, obs, o.tolerance_px);
  std::map<std::uint64_t, std::vector<std::uint64_t>> members;  // team id -> its tracks
  for (const auto& [track, team] : log.team_id) members[team].push_back(track);
  SharedScore s;
  for (const auto& [team, tracks] : members) {
    std::set<std::size_t> robots;
    for (auto t : tracks) robots.insert(robot_index(t));
    if (robots.size() < 2) continue;
    ++s.shared;
    std::set<std::size_t> points;
    bool all = true;
    for (auto t : tracks) {
      const auto it = point.find(t);
      if (it == point.end() || !it->second) {
        all = false;
        break;
      }
      points.insert(*it->second);
    }
    if (all && points.size() == 1) ++s.correct;
  }
  return s;
}

}  // namespace coopnav::rendered_vio
