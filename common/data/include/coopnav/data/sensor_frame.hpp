// What a robot's sensors give its node at one step, whatever the paradigm: a planar step (the odometry u(k-1) and
// the measurements taken at k, Kia et al.) or a visual-inertial frame (the IMU samples that arrived with one image
// and the image's feature observations, Zhu et al.). Nodes, the team runner and the agent process pass it through
// untouched; each algorithm's node takes the kind it runs on (AgentNode::start_frame).
#pragma once

#include <variant>
#include <vector>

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

using SensorFrame = std::variant<PlanarStep, VisualInertialFrame>;

inline const char* frame_kind(const SensorFrame& f) {
  return std::holds_alternative<PlanarStep>(f) ? "planar step" : "visual-inertial frame";
}

}  // namespace coopnav::data
