// Shared set-up of the coopnav benchmarks (bench/): synthetic teams of N unicycles, odometry and
// relative-pose measurements made on the current estimates, and scenario YAML with N robots.
//
// The per-agent estimator benchmarks need only the agents whose cost is measured: the interim master a
// (robot 1), the landmark robot b (robot 2) and one bystander c (robot 3) of a team of N members. Every
// agent still holds the full team's Pi's (Alg. 2: all pairs, Alg. 3: its own N-1), so the cost of each call
// is the cost in a real team of N; the values differ from a real run, which does not matter for dense
// arithmetic (no branch depends on a value).
#pragma once

#include <Eigen/Dense>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "coopnav/estimation/common.hpp"
#include "coopnav/estimation/imdcl_agent.hpp"
#include "coopnav/models/measurement_models.hpp"
#include "coopnav/models/sensor_data.hpp"
#include "coopnav/models/unicycle.hpp"

namespace coopnav::bench {

/// The team sizes of the issue (Kia et al. Table I is in N).
inline const std::vector<long>& team_sizes() {
  static const std::vector<long> sizes{3, 5, 10, 20, 50, 100, 200};
  return sizes;
}

inline std::shared_ptr<const models::Unicycle> unicycle() {
  static const auto m = std::make_shared<const models::Unicycle>(models::UnicycleNoise{0.1, 0.005, 0.0175});
  return m;
}

/// Robot `id` of a synthetic team: on a circle, heading tangential, P0 = diag(0.05^2, 0.05^2, (1 deg)^2).
inline estimation::RobotInit robot_init(int id, int n) {
  estimation::RobotInit r;
  r.id = id;
  r.motion = unicycle();
  const double a = 2.0 * M_PI * id / n;
  r.x0 = Eigen::Vector3d(10.0 * std::cos(a), 10.0 * std::sin(a), a + M_PI / 2);
  r.P0 = Eigen::Vector3d(0.0025, 0.0025, 3e-4).asDiagonal();
  return r;
}

inline std::vector<estimation::RobotInit> team_inits(int n) {
  std::vector<estimation::RobotInit> robots;
  for (int id = 1; id <= n; ++id) robots.push_back(robot_init(id, n));
  return robots;
}

inline std::vector<estimation::TeamMember> team_members(int n) {
  std::vector<estimation::TeamMember> team;
  for (int id = 1; id <= n; ++id) team.push_back({id, 3});
  return team;
}

/// Odometry of robot `robot` propagating to `step` (dt = 0.1 s).
inline models::OdometrySample odometry(int robot, long step) {
  models::OdometrySample o;
  o.robot = robot;
  o.step = step;
  o.t = 0.1 * static_cast<double>(step);
  o.u = Eigen::Vector2d(0.3, 0.05);
  o.Q = unicycle()->input_noise(o.u);
  return o;
}

/// A relative-pose measurement a -> b at `step`, equal to the prediction on (xa, xb) plus a small offset.
inline models::MeasurementSample relative_pose(int a, int b, long step, const Eigen::VectorXd& xa,
                                               const Eigen::VectorXd& xb) {
  models::MeasurementSample m;
  m.step = step;
  m.t = 0.1 * static_cast<double>(step);
  m.observer = a;
  m.target = b;
  m.kind = models::MeasurementKind::RelativePose;
  const models::RelativePoseModel model;
  m.z = model.predict(xa, &xb) + Eigen::Vector3d(0.01, -0.01, 0.002);
  m.R = Eigen::Vector3d(0.0025, 0.0025, 3e-4).asDiagonal();
  return m;
}

/// A scenario with `n` robots on random walks, robot 1 measuring robot 2 (relative pose) and robot n/2
/// measuring n/2+1 (range) every step, robot 1 with absolute position every second: N_z = 2 relative
/// measurements per step whatever N, so the time per step shows the cost in N alone.
inline std::string scenario_yaml(int n, double duration, double dt = 0.1) {
  std::ostringstream y;
  y << "name: bench_" << n << "robots\nseed: 7\ndt: " << dt << "\nduration: " << duration
    << "\ninitial_estimate: sampled\nrobots:\n";
  for (int id = 1; id <= n; ++id) {
    const double a = 360.0 * id / n;
    const double r = 10.0 + 0.01 * id;
    y << "  - id: " << id << "\n"
      << "    initial_pose: {x: " << r * std::cos(a * M_PI / 180) << ", y: " << r * std::sin(a * M_PI / 180)
      << ", heading_deg: " << a + 90 << "}\n"
      << "    initial_sigma: {x: 0.05, y: 0.05, heading_deg: 1.0}\n"
      << "    motion: {type: random_walk, speed: 0.3, max_turn_rate_deg: 20, change_every: 2.0,\n"
      << "             box: {x_min: -30, x_max: 30, y_min: -30, y_max: 30}}\n"
      << "    odometry_noise: {speed_fraction: 0.1, speed_abs: 0.005, turn_rate_deg: 1.0}\n"
      << "    measurement_noise:\n"
      << "      relative_pose: {x: 0.05, y: 0.05, heading_deg: 1.0}\n"
      << "      range: {range: 0.05}\n"
      << "      absolute_position: {x: 0.2, y: 0.2}\n";
  }
  const int m = n / 2 >= 2 ? n / 2 : 2;
  const int mt = m + 1 <= n ? m + 1 : 1;
  y << "schedule:\n"
    << "  - {observer: 1, kind: relative_pose, target: 2}\n"
    << "  - {observer: " << m << ", kind: range, target: " << (mt == m ? 1 : mt) << "}\n"
    << "  - {observer: 1, kind: absolute_position, period: 1.0}\n";
  return y.str();
}

}  // namespace coopnav::bench
