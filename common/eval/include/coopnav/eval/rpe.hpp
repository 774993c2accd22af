// Relative pose error of a 3D trajectory (the ov_eval / KITTI odometry metric; Zhang & Scaramuzza, "A Tutorial on
// Quantitative Trajectory Evaluation for Visual(-Inertial) Odometry", IROS 2018, Sec. IV-B).
// For a segment length d: every pose i is the start of one segment ending at the first pose j whose distance
// travelled along the ground truth from i is >= d (segments that would run past the end are not formed). With
// T = (R_G_I, p_G_I) and dT = T_i^-1 T_j, the segment error is E = dT_true^-1 dT_est:
//   translation error |t(E)| (m), rotation error angle(R(E)) (deg).
// It does not depend on the world frame or on a constant offset of the estimate, so no alignment is needed.
// relative_pose_error_time forms the segments by elapsed time instead (segment i -> the first j with
// t_j - t_i >= delta): the drift per unit time, which is what a trajectory that hardly moves can show (a hovering or
// standing platform forms no segment of any length in metres).
#pragma once

#include <Eigen/Dense>
#include <vector>

namespace coopnav::eval {

struct Pose3 {
  Eigen::Vector3d p_G_I = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_G_I = Eigen::Quaterniond::Identity();  ///< Hamilton, body to world (TUM files)
};

struct RpeErrors {
  double length = 0.0;               ///< m
  std::vector<double> translation;   ///< m, one per segment
  std::vector<double> rotation_deg;  ///< deg, one per segment
};

/// truth and estimate are synchronized (same size, same instants). Throws std::invalid_argument otherwise.
RpeErrors relative_pose_error(const std::vector<Pose3>& truth, const std::vector<Pose3>& estimate, double length);

/// Segments of `delta_s` seconds (t: the poses' times, non-decreasing; same size as truth and estimate). Throws
/// std::invalid_argument otherwise. RpeErrors::length holds delta_s.
RpeErrors relative_pose_error_time(const std::vector<Pose3>& truth, const std::vector<Pose3>& estimate,
                                   const std::vector<double>& t, double delta_s);

struct Stats {
  std::size_t count = 0;
  double mean = 0.0, median = 0.0, rmse = 0.0, min = 0.0, max = 0.0;
};
Stats statistics(std::vector<double> values);

}  // namespace coopnav::eval
