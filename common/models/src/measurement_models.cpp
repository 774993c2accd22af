#include "coopnav/models/measurement_models.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "coopnav/models/angles.hpp"
#include "coopnav/models/pose2.hpp"

namespace coopnav::models {

using L = Pose2Layout;

namespace {

struct KindInfo {
  MeasurementKind kind;
  const char* name;
  bool relative;
  std::vector<MeasurementComponent> components;
};

const std::vector<KindInfo>& kind_table() {
  static const std::vector<KindInfo> table = {
      {MeasurementKind::RelativePose, "relative_pose", true, {{"x", false}, {"y", false}, {"heading", true}}},
      {MeasurementKind::RelativePosition, "relative_position", true, {{"x", false}, {"y", false}}},
      {MeasurementKind::Range, "range", true, {{"range", false}}},
      {MeasurementKind::Bearing, "bearing", true, {{"bearing", true}}},
      {MeasurementKind::RangeBearing, "range_bearing", true, {{"range", false}, {"bearing", true}}},
      {MeasurementKind::AbsolutePosition, "absolute_position", false, {{"x", false}, {"y", false}}},
      {MeasurementKind::KnownLandmark, "known_landmark", false, {{"range", false}, {"bearing", true}}},
  };
  return table;
}

const KindInfo& info(MeasurementKind kind) {
  for (const auto& k : kind_table()) {
    if (k.kind == kind) return k;
  }
  throw std::invalid_argument("unknown MeasurementKind " + std::to_string(static_cast<int>(kind)));
}

const Eigen::VectorXd& require_b(const Eigen::VectorXd* x_b, const char* who) {
  if (!x_b) throw std::invalid_argument(std::string(who) + ": relative measurement needs x_b");
  return *x_b;
}

/// Range and bearing of point p seen from pose x_a, with d/dx_a (2x3) and d/dp (2x2).
Eigen::Vector2d range_bearing_to(const Eigen::VectorXd& x_a, const Eigen::Vector2d& p, Eigen::MatrixXd* d_d_xa,
                                 Eigen::MatrixXd* d_d_p) {
  const Eigen::Vector2d d = p - position_of(x_a);
  const double r2 = d.squaredNorm();
  const double r = std::sqrt(r2);
  Eigen::Vector2d h(r, wrap_angle(std::atan2(d.y(), d.x()) - heading_of(x_a)));
  Eigen::Matrix2d d_h_d_p;  // rows: range, bearing
  d_h_d_p << d.x() / r, d.y() / r, -d.y() / r2, d.x() / r2;
  if (d_d_xa) {
    d_d_xa->setZero(2, L::kDim);
    d_d_xa->block<2, 2>(0, L::kPosition) = -d_h_d_p;  // d depends on -p_a
    (*d_d_xa)(1, L::kPhi) = -1.0;
  }
  if (d_d_p) *d_d_p = d_h_d_p;
  return h;
}

}  // namespace

const char* to_string(MeasurementKind kind) { return info(kind).name; }

MeasurementKind measurement_kind_from_string(const std::string& text) {
  for (const auto& k : kind_table()) {
    if (text == k.name) return k.kind;
  }
  std::string names;
  for (const auto& k : kind_table()) names += std::string(names.empty() ? "" : ", ") + k.name;
  throw std::invalid_argument("unknown measurement kind '" + text + "' (expected one of: " + names + ")");
}

bool is_relative(MeasurementKind kind) { return info(kind).relative; }

const std::vector<MeasurementComponent>& measurement_components(MeasurementKind kind) { return info(kind).components; }

int measurement_dim(MeasurementKind kind) { return static_cast<int>(info(kind).components.size()); }

const std::vector<MeasurementKind>& all_measurement_kinds() {
  static const std::vector<MeasurementKind> kinds = [] {
    std::vector<MeasurementKind> v;
    for (const auto& k : kind_table()) v.push_back(k.kind);
    return v;
  }();
  return kinds;
}

Eigen::VectorXd measurement_residual(MeasurementKind kind, const Eigen::VectorXd& z, const Eigen::VectorXd& h) {
  const auto& comps = measurement_components(kind);
  if (z.size() != static_cast<Eigen::Index>(comps.size()) || h.size() != z.size()) {
    throw std::invalid_argument(std::string("measurement_residual(") + to_string(kind) + "): size mismatch");
  }
  Eigen::VectorXd r = z - h;
  for (size_t i = 0; i < comps.size(); ++i) {
    if (comps[i].is_angle) r(i) = angle_diff(z(i), h(i));
  }
  return r;
}

Eigen::VectorXd RelativePoseModel::predict(const Eigen::VectorXd& x_a, const Eigen::VectorXd* x_b_ptr,
                                           Eigen::MatrixXd* d_h_d_xa, Eigen::MatrixXd* d_h_d_xb) const {
  const Eigen::VectorXd& x_b = require_b(x_b_ptr, "RelativePoseModel");
  const Eigen::Matrix2d rt = rotation2(heading_of(x_a)).transpose();
  const Eigen::Vector2d d_a = rt * (position_of(x_b) - position_of(x_a));
  Eigen::VectorXd h(3);
  h << d_a, angle_diff(heading_of(x_b), heading_of(x_a));
  if (d_h_d_xa) {
    d_h_d_xa->setZero(3, L::kDim);
    d_h_d_xa->block<2, 2>(0, L::kPosition) = -rt;
    // d(R^T d)/d phi_a = [d_a.y; -d_a.x]
    (*d_h_d_xa)(0, L::kPhi) = d_a.y();
    (*d_h_d_xa)(1, L::kPhi) = -d_a.x();
    (*d_h_d_xa)(2, L::kPhi) = -1.0;
  }
  if (d_h_d_xb) {
    d_h_d_xb->setZero(3, L::kDim);
    d_h_d_xb->block<2, 2>(0, L::kPosition) = rt;
    (*d_h_d_xb)(2, L::kPhi) = 1.0;
  }
  return h;
}

Eigen::VectorXd RelativePositionModel::predict(const Eigen::VectorXd& x_a, const Eigen::VectorXd* x_b_ptr,
                                               Eigen::MatrixXd* d_h_d_xa, Eigen::MatrixXd* d_h_d_xb) const {
  const Eigen::VectorXd& x_b = require_b(x_b_ptr, "RelativePositionModel");
  Eigen::MatrixXd ja, jb;
  const Eigen::VectorXd full = RelativePoseModel().predict(x_a, &x_b, d_h_d_xa ? &ja : nullptr,
                                                           d_h_d_xb ? &jb : nullptr);
  if (d_h_d_xa) *d_h_d_xa = ja.topRows(2);
  if (d_h_d_xb) *d_h_d_xb = jb.topRows(2);
  return full.head(2);
}

Eigen::VectorXd RangeModel::predict(const Eigen::VectorXd& x_a, const Eigen::VectorXd* x_b_ptr,
                                    Eigen::MatrixXd* d_h_d_xa, Eigen::MatrixXd* d_h_d_xb) const {
  Eigen::MatrixXd ja, jb;
  const Eigen::VectorXd full = RangeBearingModel().predict(x_a, x_b_ptr, d_h_d_xa ? &ja : nullptr,
                                                           d_h_d_xb ? &jb : nullptr);
  if (d_h_d_xa) *d_h_d_xa = ja.topRows(1);
  if (d_h_d_xb) *d_h_d_xb = jb.topRows(1);
  return full.head(1);
}

Eigen::VectorXd BearingModel::predict(const Eigen::VectorXd& x_a, const Eigen::VectorXd* x_b_ptr,
                                      Eigen::MatrixXd* d_h_d_xa, Eigen::MatrixXd* d_h_d_xb) const {
  Eigen::MatrixXd ja, jb;
  const Eigen::VectorXd full = RangeBearingModel().predict(x_a, x_b_ptr, d_h_d_xa ? &ja : nullptr,
                                                           d_h_d_xb ? &jb : nullptr);
  if (d_h_d_xa) *d_h_d_xa = ja.bottomRows(1);
  if (d_h_d_xb) *d_h_d_xb = jb.bottomRows(1);
  return full.tail(1);
}

Eigen::VectorXd RangeBearingModel::predict(const Eigen::VectorXd& x_a, const Eigen::VectorXd* x_b_ptr,
                                           Eigen::MatrixXd* d_h_d_xa, Eigen::MatrixXd* d_h_d_xb) const {
  const Eigen::VectorXd& x_b = require_b(x_b_ptr, "RangeBearingModel");
  Eigen::MatrixXd d_h_d_pb;
  const Eigen::Vector2d h = range_bearing_to(x_a, position_of(x_b), d_h_d_xa, d_h_d_xb ? &d_h_d_pb : nullptr);
  if (d_h_d_xb) {
    d_h_d_xb->setZero(2, L::kDim);  // b's heading does not enter
    d_h_d_xb->block<2, 2>(0, L::kPosition) = d_h_d_pb;
  }
  return h;
}

Eigen::VectorXd AbsolutePositionModel::predict(const Eigen::VectorXd& x_a, const Eigen::VectorXd* /*x_b*/,
                                               Eigen::MatrixXd* d_h_d_xa, Eigen::MatrixXd* d_h_d_xb) const {
  if (d_h_d_xa) {
    d_h_d_xa->setZero(2, L::kDim);
    d_h_d_xa->block<2, 2>(0, L::kPosition).setIdentity();
  }
  if (d_h_d_xb) d_h_d_xb->resize(2, 0);
  return position_of(x_a);
}

Eigen::VectorXd KnownLandmarkModel::predict(const Eigen::VectorXd& x_a, const Eigen::VectorXd* /*x_b*/,
                                            Eigen::MatrixXd* d_h_d_xa, Eigen::MatrixXd* d_h_d_xb) const {
  if (d_h_d_xb) d_h_d_xb->resize(2, 0);
  return range_bearing_to(x_a, landmark_, d_h_d_xa, nullptr);
}

Eigen::Matrix2d KnownLandmarkModel::d_h_d_landmark(const Eigen::VectorXd& x_a) const {
  Eigen::MatrixXd j;
  range_bearing_to(x_a, landmark_, nullptr, &j);
  return j;
}

Eigen::MatrixXd KnownLandmarkModel::effective_noise(const Eigen::VectorXd& x_a, const Eigen::MatrixXd& R,
                                                    const Eigen::Matrix2d& landmark_covariance) const {
  const Eigen::Matrix2d j = d_h_d_landmark(x_a);
  return R + j * landmark_covariance * j.transpose();
}

std::unique_ptr<MeasurementModel> make_measurement_model(MeasurementKind kind, const Eigen::Vector2d& landmark_position) {
  switch (kind) {
    case MeasurementKind::RelativePose: return std::make_unique<RelativePoseModel>();
    case MeasurementKind::RelativePosition: return std::make_unique<RelativePositionModel>();
    case MeasurementKind::Range: return std::make_unique<RangeModel>();
    case MeasurementKind::Bearing: return std::make_unique<BearingModel>();
    case MeasurementKind::RangeBearing: return std::make_unique<RangeBearingModel>();
    case MeasurementKind::AbsolutePosition: return std::make_unique<AbsolutePositionModel>();
    case MeasurementKind::KnownLandmark: return std::make_unique<KnownLandmarkModel>(landmark_position);
  }
  throw std::invalid_argument("make_measurement_model: unknown kind");
}

}  // namespace coopnav::models
