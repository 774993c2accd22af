// A visual-inertial scenario (`type: vio`): a team of simulated robots flying ground-truth trajectories through one
// static feature map, each with its own MSCKF (Zhu et al., "Cooperative Visual-Inertial Odometry", ICRA 2021,
// Sec. V: one trajectory copied with orientation and position offsets, or several trajectories in one place).
// Loaded from YAML (schema in configs/scenarios/README.md, section "VIO scenarios"). Plain data in SI units and
// radians; the VIO simulator (common/vio_sim/include/coopnav/vio_sim/team.hpp) turns it into simulator and
// estimator options.
// Defaults are Table I of the paper.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "coopnav/io/yaml_errors.hpp"

namespace coopnav::io {

struct VioRobotConfig {
  int id = 1;
  std::string trajectory;  ///< resolved path of the TUM ground truth
  /// Offset of this robot's copy of the trajectory: G_p' = R_z(yaw) G_p + offset, R' = R_z(yaw) R (a rotation
  /// about gravity keeps the IMU readings physical).
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  double yaw = 0.0;  ///< rad
};

struct VioScenario {
  std::string name;
  std::string source_file;
  std::uint64_t seed = 1;     ///< the world (feature map); Monte Carlo run r draws fresh noise on it
  double start = 0.0;         ///< s after the trajectory start (then start_distance)
  double duration = 0.0;      ///< s; 0: to the end of the trajectory
  std::vector<VioRobotConfig> robots;  ///< ascending id

  // simulation (Table I)
  double cam_rate = 10.0, imu_rate = 200.0;
  int features_per_frame = 120;
  double pixel_sigma = 1.0;
  double min_depth = 3.0, max_depth = 10.0;
  double knot_dt = 0.05;
  double start_distance = 1.2;
  std::string distortion = "radtan";  ///< radtan | equidistant
  /// What the estimators get: the simulator's ideal observations (projection + N(0, pixel_sigma^2), map ids) or
  /// the visual front end's tracks on rendered images (rendered_vio/rendered_measurements.hpp; then teams find
  /// common features by ORB matching, not by map ids). The three below apply to rendered measurements only.
  std::string measurements = "ideal";  ///< ideal | rendered
  double image_noise = 2.0;  ///< grey levels, white Gaussian noise of the rendered 8-bit images
  double patch_px = 20.0;    ///< px, diameter of a map point's disk at 6.5 m on the optical axis
  int max_features = 150;    ///< tracked per image (Zhu et al. sec. V-B)
  double gyro_white = 1.6968e-04, gyro_walk = 1.9393e-05, accel_white = 2.0e-3, accel_walk = 3.0e-3;

  // estimator
  int clones = 12;
  bool fej = true;
  bool zupt = false;  ///< not in the paper
  /// Zero-parallax tracks (a standstill) updated at a nominal depth (vio/feature.hpp ZeroParallaxOptions; not in
  /// the paper nor in OpenVINS): on by default, since without it an 8 s hover breaks consistency (docs/VIO.md).
  bool zero_parallax_updates = true;
  double estimator_pixel_sigma = 1.0;
  double chi2_confidence = 0.95;
  bool calib_time_offset = true, calib_extrinsics = true, calib_intrinsics = true;

  // initial state: prior sigmas, and the perturbation drawn from them (scale 0: start at the truth)
  double perturbation_scale = 1.0;
  double sigma_theta = 1e-3, sigma_pos = 1e-2, sigma_vel = 1e-2, sigma_bg = 1e-3, sigma_ba = 1e-2;
  double sigma_time_offset = 1e-3, sigma_ext_theta = 2e-3, sigma_ext_pos = 5e-3;
  double sigma_focal = 1.0, sigma_center = 1.0, sigma_distortion = 1e-3;

  // DISC-VIO (`disc_vio:`): the communication graph, Zhu et al. Sec. IV-B's communication neighbours
  // (vio/comm_graph.hpp; the paper's simulations link every robot)
  std::string disc_graph = "all";  ///< all | ring | range | none
  double disc_range_m = 5.0;       ///< graph range: the radius (m) between true positions at an image
  std::string disc_weights = "fixed";  ///< CI weights (26): fixed (the paper's ω_j) | trace (minimizing tr of (28))
  double disc_neighbour_weight = 0.008;  ///< ω_j of the fixed weights (Sec. V)
  std::string disc_schedule = "image";   ///< one CI update per image | per common feature (the paper's; diverges)

  // metrics
  std::vector<double> rpe_segments = {8.0, 16.0, 24.0, 32.0, 40.0};  ///< m (ov_eval defaults)

  std::vector<int> robot_ids() const;
};

/// True if the file is a YAML map with `type: vio` (false for other scenarios; throws ConfigError if unreadable).
bool is_vio_scenario(const std::string& path);
/// Loads and validates a VIO scenario. Throws ConfigError naming file:line: key on any problem (unknown keys,
/// wrong types, bad values, missing trajectory files, duplicate ids).
VioScenario load_vio_scenario(const std::string& path);
/// Same from YAML text; relative trajectory paths are resolved against `base_dir`.
VioScenario parse_vio_scenario(const std::string& yaml_text, const std::string& file_name,
                               const std::string& base_dir = ".");

nlohmann::json to_json(const VioScenario& scenario);

}  // namespace coopnav::io
