// A recorded OpenVINS stream (datasets/openvins_stream.hpp) through coopnav's single-robot MSCKF, and the
// ov_eval-style evaluation of pose estimates with covariance against its ground truth (issue 16).
//
// The run reproduces what OpenVINS ran (the stream's README, "ESTIMATOR SETTINGS"): the same IMU samples and
// feature observations, started from initial_state.csv (state and diagonal covariance), the calibration of
// camera.yaml held fixed (no online calibration), camera.yaml's IMU and pixel noise, 12 clones (coopnav counts
// max_clones as OpenVINS counts max_clone_size: the window holds 12 clones after marginalization, the 13th
// triggers the update of the features the oldest one saw), FEJ, chi-square gate at 95 % with multiplier 1, mono,
// no zero-velocity update. coopnav's own choices without an OpenVINS counterpart keep their defaults
// (closed-form instead of RK4 propagation; zero-parallax tracks linearized at a nominal depth; at least 3
// observations per track).
//
// Evaluation (the convention of the stream's README and of ov_eval, no alignment): per frame
//   e_theta = jpl_error(q_true, q_est) = -Log(R_GtoI_true R_GtoI_est^T)  (IMU frame, the filter's dtheta),
//   e_p = p_true - p_est, NEES_ori = e_theta^T P_theta^-1 e_theta, NEES_pos = e_p^T P_pos^-1 e_p (3 dof each);
// RMSE = sqrt(mean over frames of |e|^2) (deg, m); ANEES = mean NEES over frames with the 95 % bounds of the
// average of `runs` 3-dof NEES (eval::anees_bounds(3, runs)); a single stream is one run (M = 1).
#pragma once

#include <Eigen/Dense>
#include <filesystem>
#include <functional>
#include <vector>

#include "coopnav/data/run_input.hpp"
#include "coopnav/datasets/openvins_stream.hpp"
#include "coopnav/eval/metrics.hpp"
#include "coopnav/vio/vio_estimator.hpp"

namespace coopnav::vio_sim {

/// The estimator settings of the stream's README (see the file comment) with its noise from camera.yaml.
vio::VioOptions stream_vio_options(const datasets::OpenVinsStream& stream);
/// The filter's start: initial_state.csv's state and covariance diagonal at its time; the camera.yaml calibration,
/// fixed (no calibration block in the state). With online_calibration (issue 16's second row): coopnav's online
/// calibration of the extrinsics and intrinsics, starting at camera.yaml's true values with coopnav's default prior
/// (InitialSigmas{}: 2 mrad, 5 mm, 1 px focal and centre, 1e-3 distortion), no correlations with the IMU state. The
/// time offset stays fixed at camera.yaml's 0: estimated, it would move the state's time off the frame (and truth)
/// times that the evaluation pairs by.
vio::State stream_initial_state(const datasets::OpenVinsStream& stream, bool online_calibration = false);
/// How far past an image's time the IMU samples it carries reach (as vio_sim::kImuArrival for simulated robots).
constexpr double kStreamImuArrival = 0.1;
/// The stream as the input of one single-robot run (robot `id`, algorithm "msckf"): frame k = groundtruth row k,
/// with the IMU samples up to t_cam + kStreamImuArrival not given to an earlier frame (the last: all that remain).
data::RunInput stream_run_input(const datasets::OpenVinsStream& stream, int id = 1, bool online_calibration = false);

/// A pose estimate with its covariance: what both estimate files hold.
struct PoseWithCovariance {
  double t = 0.0;
  vio::JplQuat q_I_G = vio::JplQuat(0, 0, 0, 1);
  Eigen::Vector3d p_G_I = Eigen::Vector3d::Zero();
  Eigen::Matrix3d P_theta = Eigen::Matrix3d::Identity();  ///< JPL dtheta, IMU frame, rad^2
  Eigen::Matrix3d P_pos = Eigen::Matrix3d::Identity();    ///< m^2
};

/// One frame of coopnav's run of a stream.
struct StreamFrameRecord {
  int frame = 0;  ///< index in stream.frames
  PoseWithCovariance pose;
  Eigen::VectorXd x;  ///< protocol::imu_estimate: [Log(R_G_I) p v bg ba] (15)
  Eigen::MatrixXd P;  ///< its 15x15 covariance
  vio::FrameResult result;
};

struct StreamRunResult {
  std::vector<StreamFrameRecord> records;
  double wall_s = 0.0;  ///< the whole run (IMU, frames, runner), excluding reading the files
  double ms_per_frame() const { return records.empty() ? 0.0 : 1e3 * wall_s / static_cast<double>(records.size()); }
};

/// coopnav's MSCKF on the stream, in process (the "msckf" node under the team runner, as `coopnav mc` runs it);
/// `on_frame` after every processed image.
StreamRunResult run_stream(const datasets::OpenVinsStream& stream,
                           const std::function<void(const StreamFrameRecord&)>& on_frame = {},
                           bool online_calibration = false);

/// OpenVINS's estimates of openvins_estimate.csv as poses with covariance.
std::vector<PoseWithCovariance> openvins_poses(const datasets::OpenVinsStream& stream);
/// Poses of a coopnav state.csv (protocol::imu_estimate layout: x = [Log(R_G_I) p ...], P 15x15). Throws
/// std::runtime_error naming the file and line.
std::vector<PoseWithCovariance> read_state_csv_poses(const std::filesystem::path& path);

struct FrameError {
  double t = 0.0;
  double ori_err_deg = 0.0, pos_err_m = 0.0, nees_ori = 0.0, nees_pos = 0.0;
  /// ori_err split about gravity: yaw = the G-z component of e_theta in G (signed; unobservable in VIO),
  /// tilt = the norm of the rest.
  double yaw_err_deg = 0.0, tilt_err_deg = 0.0;
  Eigen::Vector3d e_theta = Eigen::Vector3d::Zero(), e_p = Eigen::Vector3d::Zero();
  Eigen::Vector3d sigma_theta = Eigen::Vector3d::Zero(), sigma_p = Eigen::Vector3d::Zero();  ///< sqrt(diag P)
};

struct TrajectoryEvaluation {
  std::vector<FrameError> frames;  ///< estimates with a truth row at their time
  double rmse_ori_deg = 0.0, rmse_pos_m = 0.0;
  double rmse_yaw_deg = 0.0, rmse_tilt_deg = 0.0;  ///< rmse_ori_deg^2 = rmse_yaw_deg^2 + rmse_tilt_deg^2
  double anees_ori = 0.0, anees_pos = 0.0;
  eval::ChiSquareBounds bounds;  ///< of one run's ANEES (M = 1)
};

/// Errors of `estimates` against the truth rows at the same times (|dt| <= time_tolerance s). Throws
/// std::invalid_argument if an estimate has no truth row at its time, or a covariance is not positive definite.
TrajectoryEvaluation evaluate_trajectory(const std::vector<PoseWithCovariance>& estimates,
                                         const std::vector<datasets::StreamState>& truth, double time_tolerance = 1e-6);

/// Mean over streams of RMSE and ANEES, with the ANEES bounds of M = streams.size() runs (the trajectory's
/// five seeds: each frame's NEES averaged over M, chi2_3M / M).
struct EvaluationMean {
  int runs = 0;
  double rmse_ori_deg = 0.0, rmse_pos_m = 0.0, anees_ori = 0.0, anees_pos = 0.0;
  double rmse_yaw_deg = 0.0, rmse_tilt_deg = 0.0;
  eval::ChiSquareBounds bounds;
};
EvaluationMean mean_evaluation(const std::vector<TrajectoryEvaluation>& runs);

}  // namespace coopnav::vio_sim
