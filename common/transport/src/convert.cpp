#include "coopnav/transport/convert.hpp"

#include <stdexcept>
#include <string>

namespace coopnav::transport {

bool well_formed(const msg::Matrix& m) {
  return static_cast<unsigned long long>(m.rows()) * m.cols() == m.data().size();
}

Eigen::MatrixXd to_eigen(const msg::Matrix& m) {
  if (!well_formed(m)) {
    throw std::invalid_argument("Matrix of " + std::to_string(m.rows()) + "x" +
                                std::to_string(m.cols()) + " carries " +
                                std::to_string(m.data().size()) + " values");
  }
  return Eigen::Map<const Eigen::MatrixXd>(m.data().data(), m.rows(), m.cols());
}

msg::Matrix to_msg(const Eigen::MatrixXd& m) {
  msg::Matrix out;
  out.rows(static_cast<uint32_t>(m.rows()));
  out.cols(static_cast<uint32_t>(m.cols()));
  out.data().assign(m.data(), m.data() + m.size());
  return out;
}

Eigen::VectorXd to_eigen(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

std::vector<double> to_std(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

msg::MeasurementKind to_msg(models::MeasurementKind kind) {
  using K = models::MeasurementKind;
  switch (kind) {
    case K::RelativePose: return msg::RELATIVE_POSE;
    case K::RelativePosition: return msg::RELATIVE_POSITION;
    case K::Range: return msg::RANGE;
    case K::Bearing: return msg::BEARING;
    case K::RangeBearing: return msg::RANGE_BEARING;
    case K::AbsolutePosition: return msg::ABSOLUTE_POSITION;
    case K::KnownLandmark: return msg::KNOWN_LANDMARK;
  }
  throw std::invalid_argument("unknown measurement kind");
}

models::MeasurementKind from_msg(msg::MeasurementKind kind) {
  using K = models::MeasurementKind;
  switch (kind) {
    case msg::RELATIVE_POSE: return K::RelativePose;
    case msg::RELATIVE_POSITION: return K::RelativePosition;
    case msg::RANGE: return K::Range;
    case msg::BEARING: return K::Bearing;
    case msg::RANGE_BEARING: return K::RangeBearing;
    case msg::ABSOLUTE_POSITION: return K::AbsolutePosition;
    case msg::KNOWN_LANDMARK: return K::KnownLandmark;
  }
  throw std::invalid_argument("unknown measurement kind " + std::to_string(int(kind)));
}

msg::Odometry to_msg(const models::OdometrySample& o, double dt) {
  msg::Odometry m;
  m.sender(static_cast<uint32_t>(o.robot));
  m.step(o.step);
  m.stamp(o.t);
  m.dt(dt);
  m.u(to_std(o.u));
  m.Q(to_msg(o.Q));
  return m;
}

models::OdometrySample from_msg(const msg::Odometry& m) {
  models::OdometrySample o;
  o.robot = static_cast<int>(m.sender());
  o.step = static_cast<long>(m.step());
  o.t = m.stamp();
  o.u = to_eigen(m.u());
  o.Q = to_eigen(m.Q());
  return o;
}

msg::Measurement to_msg(const models::MeasurementSample& s) {
  msg::Measurement m;
  m.sender(static_cast<uint32_t>(s.observer));
  m.step(s.step);
  m.stamp(s.t);
  m.kind(to_msg(s.kind));
  m.target(s.target < 0 ? 0u : static_cast<uint32_t>(s.target));
  m.z(to_std(s.z));
  m.R(to_msg(s.R));
  if (s.kind == models::MeasurementKind::KnownLandmark) {
    m.landmark_position(to_std(s.landmark_position));
    m.landmark_covariance(to_msg(Eigen::MatrixXd(s.landmark_covariance)));
  }
  return m;
}

models::MeasurementSample from_msg(const msg::Measurement& m) {
  models::MeasurementSample s;
  s.step = static_cast<long>(m.step());
  s.t = m.stamp();
  s.observer = static_cast<int>(m.sender());
  s.kind = from_msg(m.kind());
  s.target = models::is_relative(s.kind) || s.kind == models::MeasurementKind::KnownLandmark
                 ? static_cast<int>(m.target())
                 : -1;
  s.z = to_eigen(m.z());
  s.R = to_eigen(m.R());
  if (s.kind == models::MeasurementKind::KnownLandmark) {
    s.landmark_position = to_eigen(m.landmark_position());
    s.landmark_covariance = to_eigen(m.landmark_covariance());
  }
  return s;
}

}  // namespace coopnav::transport
