// Absolute trajectory error (ATE) after a 4-DoF alignment, the convention of the field for VIO, whose global
// position and yaw are unobservable (ov_eval's "posyaw" alignment; Zhang & Scaramuzza, "A Tutorial on Quantitative
// Trajectory Evaluation for Visual(-Inertial) Odometry", IROS 2018, Sec. III-B and Table I: VIO -> 4-DoF).
//
// Alignment: the yaw psi and translation t that minimize sum_i |p_true_i - (Rz(psi) p_est_i + t)|^2, in closed
// form (ibid. Sec. III-B; the rotation restricted to the gravity axis z): with c the centroids and the centered
// points g_i = p_true_i - c_true, e_i = p_est_i - c_est,
//   psi = atan2( sum_i (g_y e_x - g_x e_y), sum_i (g_x e_x + g_y e_y) ),   t = c_true - Rz(psi) c_est.
// This needs horizontal motion: the yaw of a trajectory that barely moves is fitted to noise. When the true
// positions spread less than `min_horizontal_spread_m` about their centroid (RMS of the horizontal distance), the
// alignment falls back to the first pose (ov_eval's single-pose posyaw alignment): psi = yaw(R_true_0 R_est_0^T),
// t = p_true_0 - Rz(psi) p_est_0.
//
// ATE after alignment, per pose: position error |p_true - (Rz p_est + t)| (m), orientation error
// angle(R_true^T Rz R_est) (deg); RMSE over the poses. Poses are Hamilton q_G_I, body to world (TUM files).
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "coopnav/eval/rpe.hpp"

namespace coopnav::eval {

struct YawAlignment {
  double yaw = 0.0;                             ///< rad, about the world z (gravity) axis
  Eigen::Vector3d t = Eigen::Vector3d::Zero();  ///< m
  /// "position_yaw" (least squares over all positions) or "first_pose" (the fallback, see the file comment).
  std::string method;
  double horizontal_spread_m = 0.0;  ///< RMS horizontal distance of the true positions from their centroid
  Eigen::Matrix3d R() const { return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }
  /// The estimate's pose in the truth's frame.
  Pose3 apply(const Pose3& est) const;
};

/// Least-squares yaw + translation of the positions (closed form above). Throws std::invalid_argument if the sizes
/// differ or there are no poses.
YawAlignment align_position_yaw(const std::vector<Eigen::Vector3d>& p_true, const std::vector<Eigen::Vector3d>& p_est);
/// Yaw + translation that map the first estimated pose onto the first true one.
YawAlignment align_first_pose(const Pose3& truth, const Pose3& est);

struct AteResult {
  YawAlignment alignment;
  std::vector<double> position_m;       ///< per pose, after alignment
  std::vector<double> orientation_deg;  ///< per pose, after alignment
  double rmse_position_m = 0.0;
  double rmse_orientation_deg = 0.0;
};

/// ATE of synchronized trajectories (same size, same instants) after the 4-DoF alignment; the fallback to the first
/// pose below `min_horizontal_spread_m` of horizontal spread of the truth (0: never). Throws std::invalid_argument.
AteResult absolute_trajectory_error(const std::vector<Pose3>& truth, const std::vector<Pose3>& estimate,
                                    double min_horizontal_spread_m = 0.1);

/// The yaw of a rotation (ZYX Euler angles' first): atan2(R(1,0), R(0,0)).
double yaw_of(const Eigen::Matrix3d& R);

}  // namespace coopnav::eval
