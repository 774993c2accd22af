// What one run of a team consumes, whoever produced it (the planar simulator, protocol::simulated_run; a dataset
// reader, datasets::mrclam_run_input; the visual-inertial simulator, vio_sim::VioTeam::run_input): the team and its
// options, the initial estimates, the sensor data of every step, when robots leave, and the truth where known.
// Below the protocol layer, so that a data source needs no protocol and the protocol no data source. The runner and
// the agent process read it only through num_steps / step_number / step_time / frame, the same for both paradigms.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "coopnav/data/sensor_frame.hpp"
#include "coopnav/estimation/ci_agent.hpp"
#include "coopnav/estimation/common.hpp"
#include "coopnav/estimation/imdcl_agent.hpp"  // TeamMember
#include "coopnav/graph/three_view_update.hpp"
#include "coopnav/models/sensor_data.hpp"
#include "coopnav/transport/validation.hpp"   // TeamDescription
#include "coopnav/vio/comm_graph.hpp"
#include "coopnav/vio/disc_vio.hpp"  // CiOptions, CiSchedule
#include "coopnav/vio/vio_estimator.hpp"

namespace coopnav::data {

/// What every node of a team knows.
struct TeamConfig {
  std::vector<estimation::TeamMember> members;  ///< ascending id
  estimation::GateOptions gate;
  estimation::CiOptions ci;
  std::uint32_t fusion_center_id = 0;
  /// This process's incarnation, stamped into every sequence number it sends (StampedPublisher); 0 in-process.
  std::uint32_t incarnation = 0;
  /// Visual-inertial, DISC-VIO: who can talk to whom at each step (vio/comm_graph.hpp; for the range graph from
  /// the simulated world's truth, which every process builds itself: never sent). Null: all-to-all.
  std::shared_ptr<const vio::CommLinks> comm;
  /// Visual-inertial, DISC-VIO: the CI weights (26) and schedule every robot uses (the scenario's disc_vio:).
  vio::CiOptions disc_ci;
  vio::CiSchedule disc_schedule = vio::CiSchedule::kPerImage;
  /// Inertial (the graph method): the camera, pixel noise and update options every robot uses.
  graph::ThreeViewUpdateOptions three_view;
  /// Inertial: every robot's P0, the first node of its thread in every copy of the graph.
  std::map<int, Eigen::MatrixXd> thread_covariance;
  /// Inertial: the bounded graph's policy. At the start of every step each copy evicts what is older than this many
  /// IMU ticks (CooperativeGraph::evict_before, exact); an information set asked for from before is left out.
  /// 0: the graph keeps everything.
  long graph_horizon_ticks = 0;
};

/// An inertial robot (the graph method of Indelman et al.): its INS start and the covariance of its error (55).
struct InertialRobot {
  int id = 0;
  graph::NavState initial;
  graph::Matrix15d P0 = graph::Matrix15d::Zero();
};

/// A visual-inertial robot: its filter's initial state and options.
struct VioRobot {
  int id = 0;
  vio::State initial;
  vio::VioOptions options;
};

/// Planar: steps 1..K, each with the odometry u(k-1) of every robot in the team and the measurements at k in canonical
/// order; the truth at steps 0..K where known.
struct RunInput {
  std::vector<estimation::RobotInit> robots;   ///< ascending id
  std::vector<models::StepData> steps;         ///< steps 1..K
  std::map<int, long> leave_step;              ///< robot -> first step it is no longer in the team
  std::map<int, std::vector<Eigen::VectorXd>> truth;  ///< robot -> truth at steps 0..K (may be empty)
  transport::TeamDescription description;      ///< for the validation layer
  TeamConfig team;                             ///< members, gate, CI options
  double dt = 0.0;

  /// Visual-inertial (empty in a planar run): each robot's filter start and its frames, frame k-1 = step k. A robot
  /// with fewer frames than the team leaves after its last (leave_step). `robots` then holds each robot's id and its
  /// IMU state and covariance at the start (x0, P0; no motion model), `steps` is empty.
  std::map<int, VioRobot> vio_robots;
  std::map<int, std::vector<VisualInertialFrame>> frames;

  /// Inertial (empty otherwise): each robot's INS start and its steps 1..K (all robots share the tick grid); `robots`
  /// then holds each robot's id, x0 = nav_vector(initial), P0; `truth` the true nav_vector at steps 0..K.
  std::map<int, InertialRobot> inertial_robots;
  std::map<int, std::vector<InertialStep>> inertial_steps;

  bool in_team(int robot, long step) const {
    auto it = leave_step.find(robot);
    return it == leave_step.end() || step < it->second;
  }
  bool visual_inertial() const { return !vio_robots.empty(); }
  bool inertial() const { return !inertial_robots.empty(); }
  std::size_t num_steps() const {
    if (inertial()) return inertial_steps.empty() ? 0 : inertial_steps.begin()->second.size();
    if (!visual_inertial()) return steps.size();
    std::size_t n = 0;
    for (const auto& [_, f] : frames) n = std::max(n, f.size());
    return n;
  }
  /// The step number of step index k (planar: steps[k].step, 1-based; visual-inertial and inertial: k + 1).
  long step_number(std::size_t k) const {
    return visual_inertial() || inertial() ? static_cast<long>(k) + 1 : steps.at(k).step;
  }
  /// Its time (visual-inertial: the latest camera time of the robots that have frame k; inertial: its tick's).
  double step_time(std::size_t k) const {
    if (inertial()) {
      const InertialStep& s = inertial_steps.begin()->second.at(k);
      return static_cast<double>(s.tick) * s.dt;
    }
    if (!visual_inertial()) return steps.at(k).t;
    double t = 0.0;
    bool any = false;
    for (const auto& [_, f] : frames) {
      if (k < f.size()) t = any ? std::max(t, f[k].image.t_cam) : f[k].image.t_cam;
      any = any || k < f.size();
    }
    return t;
  }
  /// The time of step 0 (planar: 0; visual-inertial: the first step's), for pacing a replay.
  double start_time() const { return visual_inertial() ? (num_steps() > 0 ? step_time(0) : 0.0) : 0.0; }
  /// What robot `robot`'s sensors give at step index k: its odometry and own measurements, or its frame k.
  /// Throws std::runtime_error when it has none.
  SensorFrame frame(int robot, std::size_t k) const {
    const long step = step_number(k);
    if (inertial()) {
      auto it = inertial_steps.find(robot);
      if (it == inertial_steps.end() || k >= it->second.size())
        throw std::runtime_error("no inertial step for robot " + std::to_string(robot) + " at step " + std::to_string(step));
      return it->second[k];
    }
    if (visual_inertial()) {
      auto it = frames.find(robot);
      if (it == frames.end() || k >= it->second.size())
        throw std::runtime_error("no frame for robot " + std::to_string(robot) + " at step " + std::to_string(step));
      return it->second[k];
    }
    const auto& s = steps.at(k);
    const models::OdometrySample* u = nullptr;
    for (const auto& o : s.odometry) {
      if (o.robot == robot) u = &o;
    }
    if (!u) throw std::runtime_error("no odometry for robot " + std::to_string(robot) + " at step " + std::to_string(step));
    PlanarStep p{*u, {}};
    for (const auto& z : s.measurements) {
      if (z.observer == robot) p.measurements.push_back(z);
    }
    return p;
  }
};

}  // namespace coopnav::data
