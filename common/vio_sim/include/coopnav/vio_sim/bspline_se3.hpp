// Continuous trajectory: a uniform cumulative cubic B-spline on SO(3) x R^3 (the ov_core BsplineSE3 role;
// Patron-Perez, Lovegrove, Sibley, "A Spline-Based Trajectory Representation for Sensor Fusion and Rolling
// Shutter Cameras", IJCV 2015). Control poses T_j = (R_G_I_j, p_G_I_j) at t_j = t0 + j dt (resampled from the
// ground truth by slerp / linear interpolation). For t in [t_i, t_i+1), u = (t - t_i)/dt:
//   R(t) = R_{i-1} Exp(B1(u) W_1) Exp(B2(u) W_2) Exp(B3(u) W_3),  W_j = Log(R_{i+j-2}^T R_{i+j-1})
//   p(t) = p_{i-1} + B1(u) (p_i - p_{i-1}) + B2(u) (p_{i+1} - p_i) + B3(u) (p_{i+2} - p_{i+1})
//   B1 = (5 + 3u - 3u^2 + u^3)/6,  B2 = (1 + 3u + 3u^2 - 2u^3)/6,  B3 = u^3/6   (cumulative basis)
// Body angular velocity I_w = A3^T A2^T B1' W1 + A3^T B2' W2 + B3' W3 (A_j = Exp(B_j W_j)); velocity and
// acceleration are the analytic derivatives of p(t).
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace coopnav::vio_sim {

struct TumPose {
  double t = 0.0;
  Eigen::Vector3d p_G_I = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_G_I = Eigen::Quaterniond::Identity();  ///< Hamilton, as in the file
};

/// Reads "t tx ty tz qx qy qz qw [...]" lines ('#' comments). Throws std::runtime_error if the file is missing.
std::vector<TumPose> read_tum(const std::string& path);

struct SplineSample {
  Eigen::Matrix3d R_G_I;
  Eigen::Vector3d p_G_I;
  Eigen::Vector3d v_G_I;
  Eigen::Vector3d a_G_I;  ///< second derivative of p
  Eigen::Vector3d w_I;    ///< angular velocity in the body frame
};

class BsplineSE3 {
public:
  /// Control poses resampled from `poses` every knot_dt seconds. Spline time 0 is the first pose's time stamp
  /// (time_origin()): absolute stamps (~1.5e9 s) would leave only ~2e-7 s of double resolution.
  BsplineSE3(const std::vector<TumPose>& poses, double knot_dt);
  SplineSample evaluate(double t) const;  ///< t relative to time_origin()
  double time_origin() const { return origin_; }
  double t_min() const { return t0_ + dt_; }                                            ///< first valid time
  double t_max() const { return t0_ + dt_ * static_cast<double>(R_.size() - 2) - 1e-9; }  ///< last valid time

private:
  double origin_ = 0.0, t0_ = 0.0, dt_ = 0.05;
  std::vector<Eigen::Matrix3d> R_;
  std::vector<Eigen::Vector3d> p_;
};

}  // namespace coopnav::vio_sim
