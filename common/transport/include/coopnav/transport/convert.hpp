// The one place where IDL sequences and Eigen matrices meet (DESIGN.md: "one vocabulary").
// Every other file converts through these functions.
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "Common.h"
#include "Localization.h"
#include "coopnav/models/sensor_data.hpp"

namespace coopnav::transport {

/// Column-major copy. Throws std::invalid_argument if rows * cols != data.size().
Eigen::MatrixXd to_eigen(const msg::Matrix& m);
/// Column-major copy of any Eigen matrix expression.
msg::Matrix to_msg(const Eigen::MatrixXd& m);

Eigen::VectorXd to_eigen(const std::vector<double>& v);
std::vector<double> to_std(const Eigen::VectorXd& v);

/// True when the matrix is well formed: rows * cols == data.size() (no throw).
bool well_formed(const msg::Matrix& m);

msg::MeasurementKind to_msg(models::MeasurementKind kind);
models::MeasurementKind from_msg(msg::MeasurementKind kind);

/// Sensor data <-> messages (header fields sender / step / stamp filled from the sample; seq left 0
/// for the publisher). A measurement's target -1 (absolute kinds) travels as 0.
msg::Odometry to_msg(const models::OdometrySample& o, double dt);
models::OdometrySample from_msg(const msg::Odometry& o);
msg::Measurement to_msg(const models::MeasurementSample& m);
models::MeasurementSample from_msg(const msg::Measurement& m);

}  // namespace coopnav::transport
