#include "coopnav/protocol/graph_team.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace coopnav::protocol {

data::RunInput formation_run_input(const graph::FormationConfig& cfg, std::uint64_t seed, double step_s, double horizon_s) {
  graph::FormationSimulation sim(cfg, seed);
  const double dt = 1.0 / cfg.imu_rate;
  const long per_step = std::lround(step_s * cfg.imu_rate);
  const long ticks = std::lround(cfg.duration * cfg.imu_rate);
  if (per_step < 1 || std::abs(static_cast<double>(per_step) - step_s * cfg.imu_rate) > 1e-9 || ticks % per_step != 0)
    throw std::invalid_argument("formation: the step (" + std::to_string(step_s) + " s) must be a whole number of IMU ticks "
                                "dividing the duration");
  const long K = ticks / per_step;
  const int robots = cfg.robots();

  data::RunInput in;
  in.dt = step_s;
  in.team.three_view = graph::three_view_options(cfg);
  if (!(horizon_s >= 0.0) || !std::isfinite(horizon_s)) throw std::invalid_argument("formation: the graph's horizon must be >= 0 s");
  in.team.graph_horizon_ticks = std::lround(horizon_s * cfg.imu_rate);
  for (int r = 0; r < robots; ++r) {
    const int id = r + 1;
    const graph::Matrix15d P0 = cfg.sigmas_of(r).covariance();
    data::InertialRobot robot{id, sim.initial_estimate(r), P0};
    in.inertial_robots[id] = robot;
    in.robots.push_back({id, nullptr, data::nav_vector(robot.initial), P0});
    in.team.members.push_back({id, graph::ErrorIndex::kDim});
    in.team.thread_covariance[id] = P0;
    in.description.state_dims[static_cast<std::uint32_t>(id)] = graph::ErrorIndex::kDim;
    auto& steps = in.inertial_steps[id];
    const graph::ImuReading imu = sim.imu_reading(r);
    for (long k = 1; k <= K; ++k) {
      data::InertialStep s;
      s.tick = k * per_step;
      s.dt = dt;
      s.imu.assign(static_cast<std::size_t>(per_step), imu);
      steps.push_back(std::move(s));
    }
    for (long k = 0; k <= K; ++k) in.truth[id].push_back(data::nav_vector(sim.truth(r, static_cast<double>(k * per_step) * dt)));
  }

  const auto tick_of = [&](double t, const char* what, std::size_t e) {
    const long tick = std::lround(t * cfg.imu_rate);
    if (tick % per_step != 0 || std::abs(static_cast<double>(tick) - t * cfg.imu_rate) > 1e-6)
      throw std::invalid_argument("formation: event " + std::to_string(e) + ": " + what + " = " + std::to_string(t) +
                                  " s is not on the step grid of " + std::to_string(step_s) + " s");
    return tick;
  };
  const auto image_at = [&](int robot, long tick) -> std::vector<data::ImagePoint>& {
    auto& s = in.inertial_steps.at(robot).at(static_cast<std::size_t>(tick / per_step - 1));
    if (!s.image) s.image.emplace();
    return *s.image;
  };
  for (std::size_t e = 0; e < cfg.schedule.size(); ++e) {
    const graph::ThreeViewEvent& ev = cfg.schedule[e];
    const long s1 = tick_of(ev.t1, "t1", e), s2 = tick_of(ev.t2, "t2", e), s3 = tick_of(ev.t3, "t3", e);
    if (!(0 < s1 && s1 < s2 && s2 < s3 && s3 <= ticks))
      throw std::invalid_argument("formation: event " + std::to_string(e) + " needs 0 < t1 < t2 < t3 <= duration");
    if (ev.updated == ev.partner || ev.updated < 0 || ev.partner < 0 || ev.updated >= robots || ev.partner >= robots)
      throw std::invalid_argument("formation: event " + std::to_string(e) + " needs two different robots of the " +
                                  std::to_string(robots));
    const int q = ev.updated + 1, j = ev.partner + 1;  // robot ids
    const std::array<graph::NavState, 3> views{sim.truth(ev.partner, ev.t1), sim.truth(ev.partner, ev.t2),
                                               sim.truth(ev.updated, ev.t3)};
    graph::FormationSimulation::MatchedIds id;
    const graph::ThreeViewFeatures f = sim.match(views, cfg.pixel_sigma, graph::FormationSimulation::image_stream(e), &id);
    // Each view holds the features of the kinds it is in, in the match's order (view 2: every kind). An image used
    // by two measurements holds both's points (a point twice: the node takes its first pixel).
    auto& v1 = image_at(j, s1);
    auto& v2 = image_at(j, s2);
    auto& v3 = image_at(q, s3);
    for (std::size_t k = 0; k < f.in_all.size(); ++k) {
      v1.push_back({id.in_all[k], f.in_all[k][0]});
      v2.push_back({id.in_all[k], f.in_all[k][1]});
      v3.push_back({id.in_all[k], f.in_all[k][2]});
    }
    for (std::size_t k = 0; k < f.in_23.size(); ++k) {
      v2.push_back({id.in_23[k], f.in_23[k][0]});
      v3.push_back({id.in_23[k], f.in_23[k][1]});
    }
    for (std::size_t k = 0; k < f.in_12.size(); ++k) {
      v1.push_back({id.in_12[k], f.in_12[k][0]});
      v2.push_back({id.in_12[k], f.in_12[k][1]});
    }
    in.inertial_steps.at(q).at(static_cast<std::size_t>(s3 / per_step - 1)).requests.push_back({j, s1, s2});
  }
  return in;
}

}  // namespace coopnav::protocol
