// The sensor data every estimator consumes, whether it comes from the simulator, a dataset reader or the bus.
//
// Step convention (Kia et al. eq. (1), (16)): robot i's state x^i(k) is at time t_k = k dt. The odometry
// u^i(k) is applied from step k to k+1, and arrives as OdometrySample{step = k+1}. At step k an estimator first
// propagates with every OdometrySample of that step (16a)-(16b), then processes the MeasurementSamples of step k,
// taken on the true states x(k), one after the other in canonical order (sequential updates, Algorithm 1).
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "coopnav/models/measurement_model.hpp"

namespace coopnav::models {

/// Odometry u^i(k) measured by robot `robot`, applied from step k to step k+1.
struct OdometrySample {
  int robot = -1;
  long step = 0;          ///< k + 1: the step this input propagates *to*
  double t = 0.0;         ///< time of `step` (= step * dt)
  Eigen::VectorXd u;      ///< measured input u_m (unicycle: [V_m, omega_m])
  Eigen::MatrixXd Q;      ///< covariance of the input noise, evaluated at u_m (MotionModel::input_noise)
};

/// One exteroceptive measurement z_ab taken at step `step` by robot `observer`.
struct MeasurementSample {
  long step = 0;
  double t = 0.0;
  int observer = -1;                      ///< robot a
  int target = -1;                        ///< robot b (relative kinds), landmark id (KnownLandmark), or -1 (absolute)
  MeasurementKind kind = MeasurementKind::RelativePose;
  Eigen::VectorXd z;                      ///< measurement, angles in (-pi, pi]
  Eigen::MatrixXd R;                      ///< covariance of nu^a (sensor noise only)
  /// KnownLandmark only: published landmark position and its covariance (add J_l Sigma_l J_l^T to R,
  /// see KnownLandmarkModel::effective_noise). Zero for other kinds.
  Eigen::Vector2d landmark_position = Eigen::Vector2d::Zero();
  Eigen::Matrix2d landmark_covariance = Eigen::Matrix2d::Zero();
};

/// Canonical processing order of the measurements within one step: ascending (observer, kind, target), with kind
/// ordered as the MeasurementKind enum. Every estimator (centralized, IMDCL, CI, ...) and the distributed protocol
/// apply sequential updates in this order, so all of them process identical sequences and can be compared number
/// for number. The simulator never emits two samples with equal (step, observer, kind, target), so the order is total
/// within a step. Samples of different steps are ordered by step first.
bool canonical_less(const MeasurementSample& a, const MeasurementSample& b);

/// Everything sensed at one step: the odometry that propagates to `step` and the measurements taken at `step`.
struct StepData {
  long step = 0;
  double t = 0.0;
  std::vector<OdometrySample> odometry;         ///< ascending robot id
  std::vector<MeasurementSample> measurements;  ///< canonical order
};

}  // namespace coopnav::models
