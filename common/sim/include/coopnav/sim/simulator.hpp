// Planar multi-robot simulator for the Kia et al. study (001_7c1b5768da7c3949.txt, "Cooperative localization via
// EKF": unicycles with odometry V_m = V + eta_V, omega_m = omega + eta_omega, relative and absolute measurements).
//
// Two domains, seeded separately (models/random.hpp):
//  * the world ("truth"): true inputs u^i(k), true poses x^i(k) = f(x^i(k-1), u^i(k-1)) (the same Unicycle the
//    filters use), random-walk turns, the random measurement graph. Fixed by Scenario::seed; computed once in the
//    Simulator constructor.
//  * the noise: odometry noise, measurement noise, sampled initial estimates and true landmark positions.
//    One stream per (seed, robot or landmark id, (run << 8) | kind), so a Monte Carlo run r gets fresh noise on the
//    same world, and robot i's draws never depend on what any other robot senses.
// So SensorStream(sim, {robot = i}) yields exactly the odometry and measurements of robot i that the full stream
// contains, bit for bit: an agent process can run the simulator and keep its own sensors only.
//
// Step convention: see models/sensor_data.hpp. Steps k = 1..K each carry u(k-1) and the measurements at t_k = k dt.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "coopnav/io/scenario.hpp"
#include "coopnav/models/random.hpp"
#include "coopnav/models/sensor_data.hpp"
#include "coopnav/models/unicycle.hpp"

namespace coopnav::sim {

/// A measurement the schedule asks for at a step, before noise.
struct PlannedMeasurement {
  models::MeasurementKind kind;
  int target;  ///< robot id, landmark id, or -1
};

struct InitialCondition {
  Eigen::VectorXd x_hat;  ///< initial estimate x_hat^i(0)
  Eigen::MatrixXd P;      ///< its covariance diag(initial_sigma^2)
};

struct StreamOptions {
  std::optional<int> robot;  ///< only this robot's sensors (odometry and the measurements it takes); all if empty
  std::uint64_t run = 0;     ///< Monte Carlo run: selects the noise streams (run 0 = nominal)
};

class Simulator {
public:
  /// Validates nothing beyond what load_scenario did; computes the world (truth, inputs, measurement plan).
  explicit Simulator(io::Scenario scenario);

  const io::Scenario& scenario() const { return scenario_; }
  long num_steps() const { return scenario_.num_steps; }
  double time(long k) const { return scenario_.time_of(k); }
  const std::vector<int>& robot_ids() const { return robot_ids_; }

  /// True pose x^i(k), k = 0..K.
  const Eigen::VectorXd& truth(int robot, long k) const;
  const std::vector<Eigen::VectorXd>& truth_trajectory(int robot) const;
  /// True input u^i(k), k = 0..K-1 (applied from k to k+1).
  const Eigen::VectorXd& true_input(int robot, long k) const;
  /// Whether the robot is in the team at step k (t_k < leave_at). Out of the team it neither measures, is measured,
  /// nor reports odometry (its process has left).
  bool in_team(int robot, long k) const;
  /// The measurements robot `observer` takes at step k, in canonical (kind, target) order.
  const std::vector<PlannedMeasurement>& planned(int observer, long k) const;

  const models::Unicycle& motion_model(int robot) const;
  /// x_hat(0) and P(0) for a run (x_hat = truth when scenario.initial_estimate == "truth").
  InitialCondition initial_condition(int robot, std::uint64_t run = 0) const;
  /// True landmark position in a run: published position + N(0, sigma^2 I) (equal to it when sigma = 0).
  Eigen::Vector2d true_landmark_position(int landmark_id, std::uint64_t run = 0) const;

  /// All steps 1..K at once.
  std::vector<models::StepData> generate(const StreamOptions& options = {}) const;

private:
  friend class SensorStream;
  int index(int robot) const;  // throws std::out_of_range

  io::Scenario scenario_;
  std::vector<int> robot_ids_;
  std::vector<models::Unicycle> models_;
  std::vector<std::vector<Eigen::VectorXd>> truth_;   // [robot index][k]
  std::vector<std::vector<Eigen::VectorXd>> inputs_;  // [robot index][k]
  std::vector<std::vector<std::vector<PlannedMeasurement>>> plan_;  // [robot index][k]
};

/// Step-by-step sensor data (for processes that run in time). Holds its own noise streams.
class SensorStream {
public:
  explicit SensorStream(const Simulator& sim, StreamOptions options = {});
  bool done() const { return next_step_ > sim_->num_steps(); }
  long next_step() const { return next_step_; }
  /// Data of step next_step() (odometry u(k-1) and the measurements at k); then advances. Throws when done().
  models::StepData next();

private:
  const Simulator* sim_;
  StreamOptions options_;
  long next_step_ = 1;
  std::vector<int> robots_;  // indices of the robots whose sensors are produced
  std::vector<models::Rng> odometry_rng_, measurement_rng_;  // parallel to robots_
  std::vector<Eigen::Vector2d> landmark_truth_;               // parallel to scenario.landmarks
};

}  // namespace coopnav::sim
