// What a robot's sensors give its node at one step, whatever the paradigm: a planar step (the odometry u(k-1) and
// the measurements taken at k, Kia et al.), a visual-inertial frame (the IMU samples that arrived with one image
// and the image's feature observations, Zhu et al.) or an inertial step (the IMU readings of a strapdown INS, an
// image of identified ground points, and the three-view measurements the robot asks for, Indelman et al.). Nodes, the team runner and the agent process pass it through
// untouched; each algorithm's node takes the kind it runs on (AgentNode::start_frame).
#pragma once

#include <optional>
#include <variant>
#include <vector>

#include "coopnav/graph/inertial.hpp"
#include "coopnav/models/sensor_data.hpp"
#include "coopnav/vio/feature.hpp"
#include "coopnav/vio/propagator.hpp"

namespace coopnav::data {

struct PlanarStep {
  models::OdometrySample odometry;                   ///< u(k-1), robot = this robot
  std::vector<models::MeasurementSample> measurements;  ///< taken at k by this robot, any order
};

/// Frame k-1 of a robot's camera is its step k. `imu` holds the samples that arrived since the previous frame
/// (the receiver buffers them: how far it integrates depends on its own time-offset estimate).
struct VisualInertialFrame {
  std::vector<vio::ImuSample> imu;  ///< ascending time
  vio::CameraFrame image;
};

/// A feature in an image, identified (the simulation's ground-point id; a front end's track id).
struct ImagePoint {
  long id = 0;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
};

/// A three-view measurement robot q asks for at its image now (Indelman et al., Appendix C): `robot`'s images at
/// IMU ticks t1 < t2 (section 6.1's criterion, here from the scenario's schedule).
struct ViewRequest {
  int robot = 0;
  long t1 = 0, t2 = 0;
};

/// Step k of an inertial robot: the IMU readings of the ticks (tick - imu.size(), tick], each over dt, then an image
/// at `tick` if it takes one, and the measurements it asks for with that image.
struct InertialStep {
  long tick = 0;
  double dt = 0.0;
  std::vector<graph::ImuReading> imu;
  std::optional<std::vector<ImagePoint>> image;
  std::vector<ViewRequest> requests;
};

/// The 15 numbers of a navigation solution (p, v, Euler angles, drift, bias), as a StepEstimate's x.
inline Eigen::VectorXd nav_vector(const graph::NavState& n) {
  Eigen::VectorXd x(15);
  x << n.p, n.v, n.euler, n.drift, n.bias;
  return x;
}
inline graph::NavState nav_state(const Eigen::VectorXd& x) {
  graph::NavState n;
  n.p = x.segment<3>(0);
  n.v = x.segment<3>(3);
  n.euler = x.segment<3>(6);
  n.drift = x.segment<3>(9);
  n.bias = x.segment<3>(12);
  return n;
}

using SensorFrame = std::variant<PlanarStep, VisualInertialFrame, InertialStep>;

inline const char* frame_kind(const SensorFrame& f) {
  if (std::holds_alternative<PlanarStep>(f)) return "planar step";
  return std::holds_alternative<VisualInertialFrame>(f) ? "visual-inertial frame" : "inertial step";
}

}  // namespace coopnav::data
