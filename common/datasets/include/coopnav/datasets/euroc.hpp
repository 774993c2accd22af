// Reader of the ASL dataset layout of EuRoC MAV (Burri et al., IJRR 2016) and TUM VI (Schubert et al., IROS 2018):
//
//   mav0/cam<k>/data.csv      #timestamp [ns],filename          one row per image, in data/<filename>
//   mav0/cam<k>/sensor.yaml   T_BS (4x4, row-major `data:`), rate_hz, resolution, camera_model, intrinsics,
//                             distortion_model, distortion_coefficients           (optional: see calibration below)
//   mav0/imu0/data.csv        #timestamp [ns],w_RS_S_x,w_RS_S_y,w_RS_S_z,a_RS_S_x,a_RS_S_y,a_RS_S_z
//   mav0/imu0/sensor.yaml     T_BS, rate_hz, noise densities                      (optional)
//   ground truth              mav0/state_groundtruth_estimate0/data.csv (EuRoC:
//                             #timestamp,p(x y z),q(w x y z),v(x y z),b_w(x y z),b_a(x y z)), else mav0/mocap0/data.csv
//                             (TUM VI: #timestamp,p_RS_R(x y z),q_RS(w x y z)), or a CSV of either format given in
//                             EurocOptions (the first 8 columns are the same in both).
//
// Frames: EuRoC names the body frame B (the IMU frame of the VI-Sensor) and each sensor S; T_B_S maps points of S
// into B (x_B = T_B_S x_S). Ground-truth poses are T_W_B (Hamilton quaternion q_W_B, w first in the file).
//
// The sensor.yaml files start with "%YAML:1.0" (OpenCV FileStorage), which yaml-cpp does not accept: that first line
// is skipped. Camera calibration comes from the camera's sensor.yaml, or, when it is absent or a calibration file is
// given in EurocOptions, from a coopnav file of the same keys (configs/datasets/euroc_cameras.yaml):
//
//   cameras:
//     cam0: { T_BS: {rows: 4, cols: 4, data: [16 numbers]}, rate_hz, resolution, camera_model, intrinsics,
//             distortion_model, distortion_coefficients }
//
// Errors: a DatasetError "<file>:<line>: <what>" for a missing file, a row with the wrong field count, a field that
// is not a finite number, time not strictly increasing, a key missing from a yaml file, an unknown distortion model,
// an image file that is missing (unless EurocOptions::skip_missing_images).
#pragma once

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "coopnav/datasets/dataset_error.hpp"
#include "coopnav/vio/camera_model.hpp"

namespace coopnav::datasets {

/// One camera's calibration (the keys of EuRoC's sensor.yaml).
struct EurocCameraCalib {
  Eigen::Matrix4d T_B_C = Eigen::Matrix4d::Identity();  ///< camera frame into body frame
  double rate_hz = 0.0;
  int width = 0;
  int height = 0;
  vio::DistortionModel model = vio::DistortionModel::kRadTan;
  vio::Intrinsics zeta = vio::Intrinsics::Zero();  ///< [fx fy cx cy d0 d1 d2 d3], as coopnav_vio takes it
  std::string source;                              ///< the file it was read from
};

struct EurocImage {
  std::int64_t t_ns = 0;
  std::string path;  ///< absolute or as joined from the dataset root
  int line = 0;      ///< data.csv line
};

struct EurocCamera {
  std::string name;  ///< "cam0"
  std::vector<EurocImage> images;
  EurocCameraCalib calib;
  std::vector<int> skipped_lines;  ///< data.csv rows whose image file is absent (EurocOptions::skip_missing_images)
};

struct EurocImuSample {
  std::int64_t t_ns = 0;
  Eigen::Vector3d w_S = Eigen::Vector3d::Zero();  ///< rad/s, sensor frame
  Eigen::Vector3d a_S = Eigen::Vector3d::Zero();  ///< m/s^2, specific force, sensor frame
};

struct EurocImu {
  std::vector<EurocImuSample> samples;
  Eigen::Matrix4d T_B_S = Eigen::Matrix4d::Identity();
  double rate_hz = 0.0;  ///< 0 without sensor.yaml
  double gyroscope_noise_density = 0.0, gyroscope_random_walk = 0.0;
  double accelerometer_noise_density = 0.0, accelerometer_random_walk = 0.0;
};

struct EurocGroundTruth {
  std::int64_t t_ns = 0;
  Eigen::Vector3d p_W_B = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_W_B = Eigen::Quaterniond::Identity();  ///< Hamilton, normalized
  bool has_velocity_biases = false;                           ///< EuRoC's 17 columns (TUM VI mocap: 8)
  Eigen::Vector3d v_W_B = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_w = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();
};

struct EurocOptions {
  /// A coopnav calibration file (see the file comment); it takes precedence over the cameras' sensor.yaml.
  std::optional<std::string> camera_calibration;
  /// A ground-truth CSV of the EuRoC or TUM VI format, instead of the one in mav0.
  std::optional<std::string> ground_truth;
  /// A data.csv row whose image file does not exist is skipped (and listed in EurocCamera::skipped_lines) rather
  /// than an error. Clips cut from a sequence can list more rows than they carry images (euroc_micro's cam1).
  bool skip_missing_images = false;
};

struct EurocSequence {
  std::string root;                  ///< the mav0 directory
  std::vector<EurocCamera> cameras;  ///< cam0, cam1, ... in order
  EurocImu imu;
  std::vector<EurocGroundTruth> ground_truth;  ///< empty when there is none
  std::string ground_truth_source;
};

/// Reads `root` (the mav0 directory, or its parent). Throws DatasetError.
EurocSequence read_euroc(const std::string& root, const EurocOptions& options = {});

// The single-file readers (public for tests).
/// cam<k>/data.csv; image paths are `data_dir`/<filename>.
std::vector<EurocImage> read_euroc_images(const std::string& csv, const std::string& data_dir, bool skip_missing,
                                          std::vector<int>* skipped_lines = nullptr);
std::vector<EurocImuSample> read_euroc_imu(const std::string& csv);
/// EuRoC state_groundtruth_estimate0 (17 columns) or TUM VI mocap0 (8 columns).
std::vector<EurocGroundTruth> read_euroc_ground_truth(const std::string& csv);
/// A camera sensor.yaml.
EurocCameraCalib read_euroc_camera_yaml(const std::string& path);
/// The camera `name` ("cam0") of a coopnav calibration file.
EurocCameraCalib read_camera_calibration_file(const std::string& path, const std::string& name);

/// Ground-truth pose at t_ns: linear in position, slerp in orientation, between the two samples around it. Empty if
/// t_ns is outside the samples or the samples around it are more than `max_gap_ns` apart.
std::optional<Eigen::Isometry3d> interpolate_pose(const std::vector<EurocGroundTruth>& gt, std::int64_t t_ns,
                                                  std::int64_t max_gap_ns = 100'000'000);

}  // namespace coopnav::datasets
