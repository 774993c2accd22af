// 3D visual-inertial simulator (the ov_core Simulator role). From a TUM ground truth:
//   * truth: a cubic B-spline SE(3) trajectory (bspline_se3.hpp) of the IMU frame;
//   * IMU at imu_rate (IMU clock): w_m = I_w + b_g + n_g,  a_m = R_I_G (G_a + G_g) + b_a + n_a      (5)-(6)
//     discrete white noise sigma/sqrt(dt), bias random walks b' = b + sigma_w sqrt(dt) N(0, I);
//   * camera at cam_rate (camera clock t_c; captured at IMU time t_c + C_t_I, eq. (7)), pixels by (8)-(9) with
//     the true calibration + N(0, pixel_sigma^2) noise; each observation carries the map point id;
//   * a static map: for every frame (in time order) with fewer than features_per_frame visible points, new
//     points are created at random pixels and random depths [min_depth, max_depth] (so the map is a fixed set
//     of points around the trajectory, made before any measurement is taken; deterministic from the seed).
//   * teams (VioSimulator::team): several robots in one world see ONE map: robot after robot (in the order given)
//     adds points where its own frames see too few, and only then does every robot take its observations of the
//     final map; ids are map-point indices, so features common to several robots are known exactly. A robot's
//     trajectory can be copied with a yaw rotation about gravity and an offset (the paper's teams, Sec. V).
// Times: seconds relative to the first pose of the trajectory file (spline().time_origin()); IMU clock = that
// clock, camera clock = IMU clock - C_t_I.
// Defaults are Table I of the C-VIO paper (10 Hz camera, 200 Hz IMU, 120 features, noise densities, 1 px).
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

#include "coopnav/models/random.hpp"
#include "coopnav/vio/feature.hpp"
#include "coopnav/vio/propagator.hpp"
#include "coopnav/vio/state.hpp"
#include "coopnav/vio_sim/bspline_se3.hpp"

namespace coopnav::vio_sim {

struct VioSimConfig {
  std::string trajectory_path;
  double start_offset = 0.0;  ///< s after the spline start (then start_distance applies)
  double start_distance = 1.2; ///< m of travelled path before the simulation starts (OpenVINS' sim_distance_threshold)
  double duration = -1.0;     ///< s; <= 0: to the end of the trajectory
  double knot_dt = 0.05;      ///< B-spline knot spacing
  double cam_rate = 10.0;
  double imu_rate = 200.0;
  int features_per_frame = 120;
  double pixel_sigma = 1.0;
  double min_depth = 3.0, max_depth = 10.0;
  vio::ImuNoise noise;  ///< Table I
  vio::CameraCalib camera = default_camera();  ///< true calibration
  Eigen::Vector3d b_g0 = Eigen::Vector3d::Zero();  ///< true initial biases
  Eigen::Vector3d b_a0 = Eigen::Vector3d::Zero();
  std::uint64_t seed = 1;     ///< noise of this run (IMU, pixels)
  std::uint64_t map_seed = 7; ///< the map (fixed across Monte Carlo runs by default)
  int robot_id = 0;           ///< mixed into every random stream (robots of a team get independent noise)
  /// Copy of the trajectory moved in the world: G_p' = R_z(world_yaw) G_p + world_offset, R' = R_z(world_yaw) R.
  double world_yaw = 0.0;
  Eigen::Vector3d world_offset = Eigen::Vector3d::Zero();

  /// EuRoC cam0-like camera (752x480, radial-tangential), extrinsics of EuRoC cam0, zero time offset.
  static vio::CameraCalib default_camera();
};

struct TruthState {
  double t = 0.0;  ///< IMU clock
  vio::ImuState imu;
};

class VioSimulator {
public:
  /// True IMU pose at the capture of a camera frame (IMU time t_cam + C_t_I, eq. (7)).
  struct FramePose {
    vio::JplQuat q_I_G;
    Eigen::Vector3d p_G_I;
  };

  /// One robot with its own map. Throws std::runtime_error if the trajectory file is missing.
  explicit VioSimulator(const VioSimConfig& config);
  /// Robots in one world sharing one map (see the header comment); map_seed of the first config is used.
  static std::vector<VioSimulator> team(const std::vector<VioSimConfig>& configs);

  const std::vector<vio::ImuSample>& imu() const { return imu_; }
  const std::vector<vio::CameraFrame>& frames() const { return frames_; }
  /// Replaces the observations of every frame by another front end's (e.g. feature tracks on rendered images,
  /// rendered_vio/rendered_measurements.hpp) while the truth, the IMU and the frame poses stay: `frames` must have
  /// the same number of frames with the same times and cameras. Throws std::invalid_argument otherwise.
  void replace_frames(std::vector<vio::CameraFrame> frames);
  /// The true pose frames()[k]'s noise-free pixels (8)-(9) are projected from (with config().camera); throws
  /// std::out_of_range. For renderers and scorers, so they need not re-evaluate the spline.
  const FramePose& frame_pose(std::size_t k) const { return poses_.at(k); }
  std::size_t num_map_points() const { return map_.size(); }
  const std::vector<Eigen::Vector3d>& map() const { return map_; }  ///< G_p_f by id
  /// True IMU state at IMU time t (biases interpolated from the simulated random walk).
  TruthState truth(double t) const;
  double t_start() const { return t_start_; }
  double t_end() const { return t_end_; }
  const VioSimConfig& config() const { return config_; }
  const BsplineSE3& spline() const { return spline_; }

private:
  struct Deferred {};
  VioSimulator(const VioSimConfig& config, Deferred);  ///< truth, IMU, frame poses; no map, no observations
  void extend_map(std::vector<Eigen::Vector3d>& map, models::Rng& rng) const;  ///< pass 1
  void observe(const std::vector<Eigen::Vector3d>& map);                       ///< pass 2

  VioSimConfig config_;
  BsplineSE3 spline_;
  double t_start_ = 0.0, t_end_ = 0.0;
  std::vector<vio::ImuSample> imu_;
  std::vector<Eigen::Vector3d> bg_, ba_;  ///< true biases at the IMU samples
  std::vector<vio::CameraFrame> frames_;
  std::vector<double> t_cams_;
  std::vector<FramePose> poses_;
  std::vector<Eigen::Vector3d> map_;
};

/// Prior standard deviations of the initial state and of the initial calibration.
struct InitialSigmas {
  double theta = 1e-3, pos = 1e-2, vel = 1e-2, bg = 1e-3, ba = 1e-2;  ///< rad, m, m/s, rad/s, m/s^2
  double t_offset = 1e-3;   ///< s
  double ext_theta = 2e-3;  ///< rad
  double ext_pos = 5e-3;    ///< m
  double focal = 1.0, center = 1.0, dist = 1e-3;  ///< px, px, -
};

/// Initial filter state at IMU time t: truth (+) a perturbation drawn from the prior (seeded; scale = 0 gives the
/// truth with that prior), calibration perturbed the same way for the blocks that are estimated.
vio::State make_initial_state(const VioSimulator& sim, double t, const std::vector<vio::CameraOptions>& options,
                              const InitialSigmas& sigmas, std::uint64_t seed, double perturbation_scale = 1.0);

/// Orientation error (quat.hpp convention: R_true = Exp(-dtheta) R_est) and position error of an estimate.
Eigen::Vector3d orientation_error(const vio::ImuState& truth, const vio::ImuState& est);

}  // namespace coopnav::vio_sim
