// A simulation scenario: robots, their motion and sensors, landmarks, and the measurement schedule.
// Loaded from YAML (schema in configs/scenarios/README.md). Everything here is in SI units and radians;
// the YAML gives angles in degrees (keys ending in _deg) and they are converted on load.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "coopnav/io/yaml_errors.hpp"
#include "coopnav/models/measurement_model.hpp"
#include "coopnav/models/unicycle.hpp"

namespace coopnav::io {

/// How a robot's true inputs (V, omega) are generated.
struct MotionSpec {
  enum class Type {
    Constant,    ///< constant (speed, turn_rate): a circle (or a line if turn_rate = 0)
    Segments,    ///< piecewise-constant list of (duration, speed, turn_rate), optionally repeated
    RandomWalk,  ///< constant speed, random turn rate, kept inside a box; deterministic from the scenario seed
  };
  struct Segment {
    double duration = 0.0;   ///< s
    double speed = 0.0;      ///< m/s
    double turn_rate = 0.0;  ///< rad/s
  };
  Type type = Type::Constant;
  // Constant and RandomWalk
  double speed = 0.0;      ///< m/s
  double turn_rate = 0.0;  ///< rad/s (Constant only)
  // Segments
  std::vector<Segment> segments;
  bool repeat = false;     ///< after the last segment start again with the first (else hold the last)
  // RandomWalk
  double max_turn_rate = 0.0;  ///< rad/s; new turn rate drawn uniformly in [-max, max] every change_every s
  double change_every = 1.0;   ///< s
  Eigen::Vector2d box_min = Eigen::Vector2d::Zero();  ///< x_min, y_min (m)
  Eigen::Vector2d box_max = Eigen::Vector2d::Zero();  ///< x_max, y_max (m)
};

/// Noise sigmas of one sensor kind of one observer, one per measurement component (models::measurement_components),
/// angles in radians. R = diag(sigmas^2).
using SensorNoise = Eigen::VectorXd;

struct RobotConfig {
  int id = 0;
  Eigen::Vector3d initial_pose = Eigen::Vector3d::Zero();   ///< true x(0): x, y (m), heading (rad)
  Eigen::Vector3d initial_sigma = Eigen::Vector3d::Zero();  ///< sigma of the initial estimate: x, y (m), heading (rad)
  MotionSpec motion;
  models::UnicycleNoise odometry_noise;
  std::map<models::MeasurementKind, SensorNoise> sensor_noise;  ///< kinds this robot can measure with
  std::optional<double> leave_at;  ///< s; the robot is in the team while t < leave_at

  /// True if the robot is in the team at time t.
  bool in_team(double t) const { return !leave_at || t < *leave_at; }
};

struct Landmark {
  int id = 0;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  ///< published position (m)
  double sigma = 0.0;                                   ///< published per-axis sigma (m): covariance sigma^2 I
};

/// One line of the measurement schedule. Times are converted to integer steps on load
/// (t_k = k dt): the entry is active at steps k with first_step <= k < end_step and (k - first_step) % period_steps == 0.
struct ScheduleEntry {
  int observer = 0;
  models::MeasurementKind kind = models::MeasurementKind::RelativePose;
  std::vector<int> targets;  ///< robot ids (relative kinds), landmark ids (KnownLandmark), empty (AbsolutePosition)
  double from = 0.0;         ///< s, inclusive
  double to = 0.0;           ///< s, exclusive (infinity in YAML = to the end)
  double period = 0.0;       ///< s, a multiple of dt
  std::optional<double> alternate_every;  ///< s: measure targets[i] with i = floor((t - from) / alternate_every) mod n

  long first_step = 0, end_step = 0, period_steps = 1;
  std::optional<long> alternate_steps;
  int line = 0;  ///< line in the YAML (for messages)

  /// Targets measured at step k (empty if inactive): all targets, or the current one when alternating.
  std::vector<int> targets_at(long k) const;
  /// Whether the entry fires at step k (window and period).
  bool active_at(long k) const;
};

/// Random measurement graph (for tests with many robots): at each active step, for every ordered pair (a, b) of
/// robots in the team, a in observers, b in targets, a != b, a measures b with probability `probability`, with a kind
/// drawn uniformly from `kinds`. The decisions come from the observer's stream streams::kMeasurementGraph.
struct RandomGraphEntry {
  double probability = 0.0;
  std::vector<models::MeasurementKind> kinds;  ///< relative kinds only
  std::vector<int> observers;                  ///< robot ids; all robots if empty in YAML
  std::vector<int> targets;                    ///< robot ids; all robots if empty in YAML
  double from = 0.0, to = 0.0, period = 0.0;
  long first_step = 0, end_step = 0, period_steps = 1;
  int line = 0;

  bool active_at(long k) const;
};

struct Scenario {
  std::string name;
  std::string source_file;  ///< file it was loaded from ("" if parsed from a string)
  std::uint64_t seed = 0;
  double dt = 0.1;          ///< s
  double duration = 0.0;    ///< s
  long num_steps = 0;       ///< K = round(duration / dt); steps k = 0..K
  /// How the estimators start: "sampled" = x_hat(0) ~ N(x(0), diag(initial_sigma^2)), "truth" = x_hat(0) = x(0).
  std::string initial_estimate = "sampled";
  std::vector<RobotConfig> robots;   ///< ascending id
  std::vector<Landmark> landmarks;   ///< ascending id
  std::vector<ScheduleEntry> schedule;
  std::vector<RandomGraphEntry> random_graphs;
  std::string algorithm;             ///< optional, "" if absent
  nlohmann::json algorithm_options = nlohmann::json::object();  ///< free map passed through (e.g. ci_weight)

  const RobotConfig& robot(int id) const;            ///< throws std::out_of_range
  int robot_index(int id) const;                     ///< -1 if absent
  const Landmark& landmark(int id) const;            ///< throws std::out_of_range
  const Landmark* find_landmark(int id) const;       ///< nullptr if absent
  std::vector<int> robot_ids() const;
  double time_of(long k) const { return static_cast<double>(k) * dt; }
};

/// Loads and validates a scenario file. Throws ConfigError (see yaml_errors.hpp) on any problem: bad YAML,
/// unknown keys, missing keys, wrong types, NaN/negative sigmas, duplicate ids, unknown ids in the schedule, ...
Scenario load_scenario(const std::string& path);
/// Same, from YAML text; `file_name` is used in error messages.
Scenario parse_scenario(const std::string& yaml_text, const std::string& file_name = "<string>");

/// Machine-readable summary of a scenario (for result files).
nlohmann::json to_json(const Scenario& scenario);

}  // namespace coopnav::io
