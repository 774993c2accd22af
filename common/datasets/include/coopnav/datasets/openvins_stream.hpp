// Reader of a recorded OpenVINS stream (../shared/data/openvins_streams/<stream>/, its README.txt): everything
// OpenVINS's MSCKF was fed in one run of its simulator, the truth, the state it started from and its own estimate.
// One directory holds
//
//   imu.csv               t,wx,wy,wz,ax,ay,az          every IMU sample (frame I; rad/s, specific force m/s^2)
//   features.csv          t,cam,id,u,v,un,vn           one row per observation: raw distorted pixel (u,v) and
//                                                      normalized undistorted (un,vn); id = landmark = track id
//   camera.yaml           true intrinsics (radtan), extrinsics q_ItoC (JPL) / R_ItoC / p_IinC, time offset,
//                         pixel noise, IMU noise densities and rates, gravity magnitude
//   groundtruth.csv       t,q(xyzw),p,v,bg,ba          truth at every camera time fed (= the frames)
//   initial_state.csv     t,q,p,v,bg,ba, then the 15 prior variances [theta p v bg ba]
//   openvins_estimate.csv t,q,p, position and orientation covariance (upper triangles), v,bg,ba,updated
//                         (optional: a stream from another source need not have it)
//   timing.txt            frames N imu N feed_time_total_s S per_frame_ms MS   (optional)
//
// Conventions are those of coopnav_vio (vio/quat.hpp), so nothing is converted: the quaternion columns are the JPL
// q_GtoI = coopnav's q_I_G, the orientation error of the covariances is the JPL dtheta in the IMU frame, q_ItoC
// (JPL) is coopnav's q_C_I and p_IinC its p_C_I, gravity is [0 0 -g] in G (coopnav's a_m = a + R_I_G [0 0 g]).
//
// CSV files: a header line naming the columns (any order; extra columns are ignored), then one comma-separated row
// per line; blank lines and CRLF ends are tolerated. Anything else is a DatasetError "<file>:<line>: <what>" naming
// the column: a missing file or column, a wrong field count, a field that is not a (finite) number, time going
// backwards (IMU, truth and estimate strictly increasing; features non-decreasing), a quaternion that is not unit,
// a camera index that camera.yaml does not have, an observation at a time that is not a frame of groundtruth.csv,
// a track id twice in one frame, a non-positive prior variance.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "coopnav/datasets/dataset_error.hpp"
#include "coopnav/vio/feature.hpp"
#include "coopnav/vio/propagator.hpp"
#include "coopnav/vio/state.hpp"

namespace coopnav::datasets {

/// camera.yaml: the calibration OpenVINS held fixed and the noise it assumed.
struct StreamCalibration {
  std::vector<vio::CameraCalib> cams;  ///< cam0, cam1, ... (the recorded streams: cam0 only)
  double pixel_sigma = 1.0;            ///< px
  vio::ImuNoise imu_noise;             ///< continuous densities and gravity magnitude
  double imu_rate_hz = 0.0;
  double camera_rate_hz = 0.0;
  int max_features_per_frame = 0;      ///< 0 if not given
};

struct StreamObservation {
  std::uint64_t id = 0;                               ///< landmark id = track id
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();       ///< raw distorted pixel (with noise)
  Eigen::Vector2d uv_norm = Eigen::Vector2d::Zero();  ///< normalized undistorted (OpenCV undistortPoints)
};

/// One camera frame: a time of groundtruth.csv and the observations of features.csv at it (possibly none).
struct StreamFrame {
  double t_cam = 0.0;
  int cam = 0;
  std::vector<StreamObservation> observations;  ///< file order
  int line = 0;                                 ///< features.csv line of its first row (0: no rows)
};

/// A row of groundtruth.csv or initial_state.csv: the full IMU state.
struct StreamState {
  double t = 0.0;
  vio::ImuState imu;  ///< q_I_G (JPL), p_G_I, v_G_I, b_g, b_a
};

/// A row of openvins_estimate.csv.
struct StreamEstimate {
  double t = 0.0;
  vio::ImuState imu;
  Eigen::Matrix3d P_pos = Eigen::Matrix3d::Zero();    ///< m^2, global frame
  Eigen::Matrix3d P_theta = Eigen::Matrix3d::Zero();  ///< rad^2, JPL dtheta in the IMU frame
  bool updated = false;
};

struct StreamTiming {
  long frames = 0;
  long imu_samples = 0;
  double total_s = 0.0;
  double per_frame_ms = 0.0;
};

struct OpenVinsStream {
  std::string directory;
  std::string name;  ///< the directory's name
  StreamCalibration calibration;
  std::vector<vio::ImuSample> imu;      ///< strictly increasing time
  std::vector<StreamFrame> frames;      ///< one per groundtruth row, same order
  std::vector<StreamState> truth;       ///< at the frames' times
  StreamState initial;                  ///< the filter's start (initial_state.csv)
  Eigen::Matrix<double, 15, 1> initial_variance = Eigen::Matrix<double, 15, 1>::Zero();  ///< [theta p v bg ba]
  std::vector<StreamEstimate> openvins;  ///< empty without openvins_estimate.csv
  std::optional<StreamTiming> timing;    ///< timing.txt

  std::size_t observation_count() const;
  /// Frame k as coopnav's filter takes it: the raw distorted pixels u,v (coopnav's own radtan model undistorts
  /// them, as OpenVINS's update distorts its prediction to compare with them).
  vio::CameraFrame camera_frame(std::size_t k) const;
};

/// True if `directory` has the files of this layout (imu.csv, features.csv and camera.yaml): how `coopnav run
/// --dataset` tells it from an MRCLAM directory.
bool is_openvins_stream(const std::string& directory);

/// Reads a whole stream directory (see the file comment), checks that the files agree with one another. Throws
/// DatasetError.
OpenVinsStream read_openvins_stream(const std::string& directory);

// The single-file readers (public for tests). Each throws DatasetError naming `path`, the line and the column.
std::vector<vio::ImuSample> read_stream_imu(const std::string& path);
StreamCalibration read_stream_calibration(const std::string& path);
/// Frames of features.csv (grouped by time, non-decreasing); `num_cams`: cameras of camera.yaml.
std::vector<StreamFrame> read_stream_features(const std::string& path, int num_cams);
std::vector<StreamState> read_stream_truth(const std::string& path);
/// The one row of initial_state.csv; `variance` receives the 15 prior variances.
StreamState read_stream_initial(const std::string& path, Eigen::Matrix<double, 15, 1>& variance);
std::vector<StreamEstimate> read_stream_estimate(const std::string& path);
StreamTiming read_stream_timing(const std::string& path);

}  // namespace coopnav::datasets
