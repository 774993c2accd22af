// One simulated robot through the MSCKF (the ov_eval-style bookkeeping of a run): feeds the simulator's IMU and
// images to a VioEstimator in time order and records, after every image, the orientation / position errors
// (deg, m), their NEES (3 dof each, quat.hpp error convention) and the time per frame by phase.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <vector>

#include "coopnav/vio/vio_estimator.hpp"
#include "coopnav/vio_sim/vio_simulator.hpp"

namespace coopnav::vio_sim {

/// Calibration error (truth - estimate; extrinsic rotation by the quat.hpp convention) and its filter sigma, in
/// this order: dt (s), theta_C_I (3, rad), p_C_I (3, m), fx fy cx cy (px), 4 distortion coefficients.
/// Blocks that are not estimated have error 0 (they sit at the truth) and sigma 0.
constexpr int kCalibParams = 15;
using CalibVector = Eigen::Matrix<double, kCalibParams, 1>;

struct RunRecord {
  int frame = 0;          ///< index in sim.frames()
  double t = 0.0;         ///< IMU time of the estimate
  double ori_err_deg = 0.0;
  double pos_err_m = 0.0;
  double nees_ori = 0.0;
  double nees_pos = 0.0;
  double pos_sigma_m = 0.0;  ///< sqrt(trace P_pp)
  int features_used = 0;
  int features_rejected = 0;  ///< chi2 + triangulation
  bool zupt = false;
  double ms_propagation = 0.0, ms_update = 0.0, ms_marginalization = 0.0;  ///< this frame
  // poses (IMU in the world, Hamilton quaternions as in TUM files) for RPE and result files
  Eigen::Vector3d p_est = Eigen::Vector3d::Zero(), p_true = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_est = Eigen::Quaterniond::Identity(), q_true = Eigen::Quaterniond::Identity();
  CalibVector calib_err = CalibVector::Zero(), calib_sigma = CalibVector::Zero();
};

/// Calibration error and sigma of camera 0 of `s` against the true calibration.
void calibration_error(const vio::State& s, const vio::CameraCalib& truth, CalibVector& err, CalibVector& sigma);

struct RunResult {
  std::vector<RunRecord> records;
  double rmse_ori_deg = 0.0;
  double rmse_pos_m = 0.0;
  double mean_nees_ori = 0.0;
  double mean_nees_pos = 0.0;
  double ms_propagation = 0.0;  ///< mean per frame
  double ms_update = 0.0;
  double ms_marginalization = 0.0;
  int features_used = 0;
  int features_rejected_chi2 = 0;
  int zupt_frames = 0;  ///< images handled by a zero-velocity update
  vio::State final_state;
};

/// Called after every image with its record and the filter state (e.g. to write result files while running).
using FrameCallback = std::function<void(const RunRecord&, const vio::State&)>;

/// Runs the estimator from `initial` (at IMU time initial.time, which must be >= sim.t_start()).
RunResult run_vio(const VioSimulator& sim, const vio::VioOptions& options, const vio::State& initial,
                  const FrameCallback& on_frame = {});

}  // namespace coopnav::vio_sim
