#include "coopnav/render/sim_render.hpp"

#include <algorithm>
#include <stdexcept>

namespace coopnav::render {

CameraPose frame_camera_pose(const vio_sim::VioSimulator& sim, std::size_t k) {
  const auto& p = sim.frame_pose(k);
  return camera_pose(p.q_I_G, p.p_G_I, sim.config().camera);
}

std::vector<Eigen::Vector3d> first_view_normals(const std::vector<const vio_sim::VioSimulator*>& robots) {
  if (robots.empty() || !robots.front() || robots.front()->frames().empty())
    throw std::invalid_argument("first_view_normals: needs a robot with frames");
  const std::size_t n = robots.front()->num_map_points();
  const Eigen::Vector3d p0 = frame_camera_pose(*robots.front(), 0).p_G_C;
  std::vector<Eigen::Vector3d> normals(n, Eigen::Vector3d::Zero());
  for (const auto* r : robots) {
    if (!r || r->num_map_points() != n) throw std::invalid_argument("first_view_normals: robots must share one map");
    for (std::size_t k = 0; k < r->frames().size(); ++k) {
      const Eigen::Vector3d p_G_C = frame_camera_pose(*r, k).p_G_C;
      for (const auto& o : r->frames()[k].observations)
        if (normals[o.id].isZero()) normals[o.id] = (p_G_C - r->map()[o.id]).normalized();
    }
  }
  for (std::size_t id = 0; id < n; ++id)
    if (normals[id].isZero()) normals[id] = (p0 - robots.front()->map()[id]).normalized();
  return normals;
}

SimRenderer::SimRenderer(const vio_sim::VioSimulator& sim, const RenderOptions& options)
    : SimRenderer(sim, options, first_view_normals({&sim})) {}

SimRenderer::SimRenderer(const vio_sim::VioSimulator& sim, const RenderOptions& options,
                         std::vector<Eigen::Vector3d> G_n_f)
    : sim_(sim), renderer_(sim.config().camera, options), normals_(std::move(G_n_f)) {}

RenderedFrame SimRenderer::render(std::size_t k) const {
  if (k >= sim_.frames().size())
    throw std::out_of_range("SimRenderer::render: frame " + std::to_string(k) + " of " +
                            std::to_string(sim_.frames().size()));
  const std::uint64_t stream = (static_cast<std::uint64_t>(sim_.config().robot_id) << 32) | k;
  RenderedImage img = renderer_.render(sim_.map(), normals_, frame_camera_pose(sim_, k), stream);
  RenderedFrame f;
  f.index = k;
  f.t_cam = sim_.frames()[k].t_cam;
  f.image = img.image;
  f.points = std::move(img.points);
  f.observed.assign(f.points.size(), false);
  for (const auto& o : sim_.frames()[k].observations) {
    const auto it = std::lower_bound(f.points.begin(), f.points.end(), o.id,
                                     [](const PointTruth& p, std::size_t id) { return p.id < id; });
    if (it != f.points.end() && it->id == o.id) f.observed[static_cast<std::size_t>(it - f.points.begin())] = true;
  }
  return f;
}

RenderedFrame render_frame(const vio_sim::VioSimulator& sim, std::size_t k, const RenderOptions& options) {
  return SimRenderer(sim, options).render(k);
}

const PointTruth* find_point(const RenderedFrame& frame, std::size_t id) {
  const auto it = std::lower_bound(frame.points.begin(), frame.points.end(), id,
                                   [](const PointTruth& p, std::size_t i) { return p.id < i; });
  return it != frame.points.end() && it->id == id ? &*it : nullptr;
}

}  // namespace coopnav::render
