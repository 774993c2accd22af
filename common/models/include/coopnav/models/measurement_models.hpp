// Concrete planar measurement models h_ab for every MeasurementKind (Kia et al. eq. (3):
// z_ab = h_ab(x^a, x^b) + nu^a), with the Jacobians d h / d x_a and d h / d x_b the filters turn into
// H~_a = -d h/d x_a and H~_b = +d h/d x_b of eq. (6). States are planar poses [x, y, phi] (pose2.hpp).
//
// Geometry, with p = position, R(phi) body->world, d = p_b - p_a, d_a = R(phi_a)^T d (b seen from a):
//   relative_pose      h = [d_a; wrap(phi_b - phi_a)]                                   (3)
//   relative_position  h = d_a                                                          (2)
//   range              h = |d|                                                          (1)
//   bearing            h = wrap(atan2(d_y, d_x) - phi_a)                                (1)
//   range_bearing      h = [|d|; wrap(atan2(d_y, d_x) - phi_a)]                         (2)
//   absolute_position  h = p_a                                                          (2)
//   known_landmark     range_bearing with p_b replaced by the landmark position l       (2)
// Range and bearing Jacobians are singular at |d| = 0 (coincident robots); callers must not measure there.
#pragma once

#include <memory>
#include <vector>

#include "coopnav/models/measurement_model.hpp"

namespace coopnav::models {

/// One component of a measurement vector: its name (also the YAML noise key) and whether it is an angle.
struct MeasurementComponent {
  const char* name;  ///< "x", "y", "heading", "range", "bearing"
  bool is_angle;     ///< angles are wrapped in residuals; in YAML their sigma is given as <name>_deg
};

/// Components of z for a kind, in order (size = measurement_dim(kind)).
const std::vector<MeasurementComponent>& measurement_components(MeasurementKind kind);
/// Size of z for a kind.
int measurement_dim(MeasurementKind kind);
/// All kinds, in enum (= canonical) order.
const std::vector<MeasurementKind>& all_measurement_kinds();
/// z - h with the angle components of `kind` wrapped to (-pi, pi].
Eigen::VectorXd measurement_residual(MeasurementKind kind, const Eigen::VectorXd& z, const Eigen::VectorXd& h);

/// Shared implementation of dim() and residual() from the component table.
class PlanarMeasurementModel : public MeasurementModel {
public:
  int dim() const override { return measurement_dim(kind()); }
  Eigen::VectorXd residual(const Eigen::VectorXd& z, const Eigen::VectorXd& h) const override {
    return measurement_residual(kind(), z, h);
  }
};

class RelativePoseModel final : public PlanarMeasurementModel {
public:
  MeasurementKind kind() const override { return MeasurementKind::RelativePose; }
  Eigen::VectorXd predict(const Eigen::VectorXd& x_a, const Eigen::VectorXd* x_b, Eigen::MatrixXd* d_h_d_xa = nullptr,
                          Eigen::MatrixXd* d_h_d_xb = nullptr) const override;
};

class RelativePositionModel final : public PlanarMeasurementModel {
public:
  MeasurementKind kind() const override { return MeasurementKind::RelativePosition; }
  Eigen::VectorXd predict(const Eigen::VectorXd& x_a, const Eigen::VectorXd* x_b, Eigen::MatrixXd* d_h_d_xa = nullptr,
                          Eigen::MatrixXd* d_h_d_xb = nullptr) const override;
};

class RangeModel final : public PlanarMeasurementModel {
public:
  MeasurementKind kind() const override { return MeasurementKind::Range; }
  Eigen::VectorXd predict(const Eigen::VectorXd& x_a, const Eigen::VectorXd* x_b, Eigen::MatrixXd* d_h_d_xa = nullptr,
                          Eigen::MatrixXd* d_h_d_xb = nullptr) const override;
};

class BearingModel final : public PlanarMeasurementModel {
public:
  MeasurementKind kind() const override { return MeasurementKind::Bearing; }
  Eigen::VectorXd predict(const Eigen::VectorXd& x_a, const Eigen::VectorXd* x_b, Eigen::MatrixXd* d_h_d_xa = nullptr,
                          Eigen::MatrixXd* d_h_d_xb = nullptr) const override;
};

class RangeBearingModel final : public PlanarMeasurementModel {
public:
  MeasurementKind kind() const override { return MeasurementKind::RangeBearing; }
  Eigen::VectorXd predict(const Eigen::VectorXd& x_a, const Eigen::VectorXd* x_b, Eigen::MatrixXd* d_h_d_xa = nullptr,
                          Eigen::MatrixXd* d_h_d_xb = nullptr) const override;
};

class AbsolutePositionModel final : public PlanarMeasurementModel {
public:
  MeasurementKind kind() const override { return MeasurementKind::AbsolutePosition; }
  /// x_b ignored; d_h_d_xb (if given) is set to a dim x 0 matrix.
  Eigen::VectorXd predict(const Eigen::VectorXd& x_a, const Eigen::VectorXd* x_b, Eigen::MatrixXd* d_h_d_xa = nullptr,
                          Eigen::MatrixXd* d_h_d_xb = nullptr) const override;
};

/// Range and bearing from robot a to a landmark at a known (published) position l.
/// The published position has a covariance Sigma_l; a filter accounts for it by using
/// R_eff = R + J_l Sigma_l J_l^T with J_l = d_h_d_landmark(x_a) (first-order, landmark independent of the robots).
class KnownLandmarkModel final : public PlanarMeasurementModel {
public:
  explicit KnownLandmarkModel(const Eigen::Vector2d& landmark_position) : landmark_(landmark_position) {}
  MeasurementKind kind() const override { return MeasurementKind::KnownLandmark; }
  /// x_b ignored; d_h_d_xb (if given) is set to a dim x 0 matrix.
  Eigen::VectorXd predict(const Eigen::VectorXd& x_a, const Eigen::VectorXd* x_b, Eigen::MatrixXd* d_h_d_xa = nullptr,
                          Eigen::MatrixXd* d_h_d_xb = nullptr) const override;
  /// d h / d l (2 x 2) at x_a.
  Eigen::Matrix2d d_h_d_landmark(const Eigen::VectorXd& x_a) const;
  /// R + J_l Sigma_l J_l^T: the measurement covariance including the landmark's published uncertainty.
  Eigen::MatrixXd effective_noise(const Eigen::VectorXd& x_a, const Eigen::MatrixXd& R,
                                  const Eigen::Matrix2d& landmark_covariance) const;
  const Eigen::Vector2d& landmark() const { return landmark_; }

private:
  Eigen::Vector2d landmark_;
};

/// Makes the model for a kind. `landmark_position` is used only for KnownLandmark.
std::unique_ptr<MeasurementModel> make_measurement_model(MeasurementKind kind,
                                                         const Eigen::Vector2d& landmark_position = Eigen::Vector2d::Zero());

}  // namespace coopnav::models
