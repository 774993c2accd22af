// Simulated robots through the MSCKF and the ov_eval-style bookkeeping of a run: the robots' IMU and images go
// as visual-inertial frames (data::RunInput) through the team runner to one "msckf" node each
// (protocol/msckf_node.hpp), as in the agent processes; after every image a FrameEvaluator records the
// orientation / position errors (deg, m), their NEES (3 dof each, quat.hpp error convention) and the time per
// frame by phase.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <vector>

#include "coopnav/data/run_input.hpp"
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
  int features_rejected_chi2 = 0;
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
  std::size_t factor_bytes_peak = 0;  ///< CEC-VIO: the most bytes of cross-covariance factors the robot held (O(N))
};

/// The record of one processed image of a simulated robot: the filter state after it against the simulator's truth.
class FrameEvaluator {
public:
  explicit FrameEvaluator(const VioSimulator& sim) : sim_(&sim) {}
  /// `frame`: the image's index in sim.frames().
  RunRecord record(int frame, const vio::State& state, const vio::FrameResult& result) const;

private:
  const VioSimulator* sim_;
};

/// The run's figures from its records (RMSE, mean NEES, mean time per frame by phase) and the final state.
RunResult summarize(std::vector<RunRecord> records, const vio::State& final_state);

/// How far past an image's camera time the IMU samples it carries reach (data::VisualInertialFrame): the samples
/// that have arrived with the image. Larger than what the filter integrates before it (time offset +
/// MsckfNode::kImuLead) for time offsets up to 80 ms.
constexpr double kImuArrival = 0.1;

/// Robot `id`'s frames: the simulator's images, each with the IMU samples since the previous one's arrival (the
/// last image: all that remain).
std::vector<data::VisualInertialFrame> visual_inertial_frames(const VioSimulator& sim);

/// Called after every image with its record and the filter state (e.g. to write result files while running).
using FrameCallback = std::function<void(const RunRecord&, const vio::State&)>;

/// One robot from `initial` (at IMU time initial.time, which must be >= sim.t_start()) through the team runner.
RunResult run_vio(const VioSimulator& sim, const vio::VioOptions& options, const vio::State& initial,
                  const FrameCallback& on_frame = {});

}  // namespace coopnav::vio_sim
