// The MSCKF state of one robot, eqs. (1)-(4) of Zhu et al., "Cooperative Visual-Inertial Odometry" (ICRA 2021):
//   x   = [x_I, x_W, x_C]                                                                   (1)
//   x_I = [q_I_G, p_G_I, v_G_I, b_g, b_a]                    (IMU navigation state)         (2)
//   x_W = per camera [C_t_I, q_C_I, C_p_I, zeta]             (time offset, extrinsics, intrinsics) (3)
//   x_C = [q_I_G, p_G_I] of the clones k-1 ... k-c           (sliding window)               (4)
// The State owns the mean and the error-state covariance P. Error state (quat.hpp for the orientations):
//   IMU   [dtheta(3) dp(3) dv(3) dbg(3) dba(3)]  at imu_index() (always first, 15)
//   calib per camera, only the parts switched on in CameraOptions, in this order: dt(1), dtheta_C_I(3),
//         dp_C_I(3), dzeta(8)
//   clones [dtheta(3) dp(3)] oldest first, after all calibration blocks (clone_index(k)).
// Blocks are named once here; code uses the accessors, never raw numbers.
#pragma once

#include <Eigen/Dense>
#include <deque>
#include <vector>

#include "coopnav/vio/camera_model.hpp"
#include "coopnav/vio/quat.hpp"

namespace coopnav::vio {

/// x_I of (2).
struct ImuState {
  JplQuat q_I_G = JplQuat(0, 0, 0, 1);
  Eigen::Vector3d p_G_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_G_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_I_G() const { return jpl_to_rot(q_I_G); }
};

/// One camera's part of x_W (3), plus its fixed image size.
struct CameraCalib {
  double t_offset = 0.0;  ///< C_t_I: t_IMU = t_cam + t_offset, eq. (7)
  JplQuat q_C_I = JplQuat(0, 0, 0, 1);
  Eigen::Vector3d p_C_I = Eigen::Vector3d::Zero();  ///< position of the IMU in the camera frame
  DistortionModel model = DistortionModel::kRadTan;
  Intrinsics zeta = (Intrinsics() << 458.654, 457.296, 367.215, 248.375, -0.28340811, 0.07395907, 0.00019359,
                     1.76187114e-05).finished();
  int width = 752;
  int height = 480;
};

/// Which parts of one camera's calibration are estimated online.
struct CameraOptions {
  bool estimate_time_offset = true;
  bool estimate_extrinsics = true;
  bool estimate_intrinsics = true;
};

/// One clone of (4): the IMU pose at the IMU time of an image, keyed by the image's camera time.
struct Clone {
  double t_cam = 0.0;  ///< camera-clock time stamp of the image (observations refer to it)
  JplQuat q_I_G = JplQuat(0, 0, 0, 1);
  Eigen::Vector3d p_G_I = Eigen::Vector3d::Zero();
  JplQuat q_I_G_fej = JplQuat(0, 0, 0, 1);  ///< first estimate (value at cloning time)
  Eigen::Vector3d p_G_I_fej = Eigen::Vector3d::Zero();
};

class State {
public:
  static constexpr int kImuSize = 15;
  static constexpr int kCloneSize = 6;
  // offsets inside the IMU block
  static constexpr int kTheta = 0, kPos = 3, kVel = 6, kBg = 9, kBa = 12;

  /// cams and options must have the same length. P starts as zeros of size calib_end(); the caller sets the prior.
  State(double t_imu, const ImuState& imu, const std::vector<CameraCalib>& cams,
        const std::vector<CameraOptions>& options);

  double time = 0.0;  ///< IMU-clock time of the IMU state
  ImuState imu;
  ImuState imu_fej;   ///< first estimates of the IMU state (FEJ of the propagation Jacobian)
  std::vector<CameraCalib> cams;
  std::deque<Clone> clones;  ///< oldest first
  Eigen::MatrixXd P;         ///< error-state covariance, size() x size()

  int size() const { return calib_end_ + kCloneSize * static_cast<int>(clones.size()); }
  int imu_index() const { return 0; }
  int num_cams() const { return static_cast<int>(cams.size()); }
  const CameraOptions& cam_options(int c) const { return options_[c]; }
  /// Index of the time offset / extrinsic rotation (then translation at +3) / intrinsics of camera c; -1 if fixed.
  int time_offset_index(int c) const { return dt_idx_[c]; }
  int extrinsics_index(int c) const { return ext_idx_[c]; }
  int intrinsics_index(int c) const { return intr_idx_[c]; }
  int calib_end() const { return calib_end_; }
  int clone_index(int k) const { return calib_end_ + kCloneSize * k; }
  /// Position of the clone with camera time t_cam in `clones`, or -1.
  int find_clone(double t_cam) const;

  /// x <- x (+) dx for every estimated block (orientation by jpl_retract, the rest additive). FEJ values stay.
  void boxplus(const Eigen::VectorXd& dx);

private:
  std::vector<CameraOptions> options_;
  std::vector<int> dt_idx_, ext_idx_, intr_idx_;
  int calib_end_ = kImuSize;
};

}  // namespace coopnav::vio
