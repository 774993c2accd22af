// Named blocks of the planar robot state x^i = [x, y, phi]^T (Kia et al., "Cooperative localization via EKF",
// unicycle example) and of the unicycle odometry input u = [V, omega]^T. Use these accessors instead of raw indices.
#pragma once

#include <Eigen/Dense>
#include <cmath>

namespace coopnav::models {

/// Layout of the planar pose state.
struct Pose2Layout {
  static constexpr int kX = 0;      ///< x position in the world frame (m)
  static constexpr int kY = 1;      ///< y position in the world frame (m)
  static constexpr int kPhi = 2;    ///< heading phi (rad), wrapped to (-pi, pi]
  static constexpr int kDim = 3;
  static constexpr int kPosition = 0;  ///< start of the 2-vector position block
  static constexpr int kPositionDim = 2;
};

/// Layout of the unicycle odometry input.
struct UnicycleInputLayout {
  static constexpr int kV = 0;      ///< linear speed V (m/s)
  static constexpr int kOmega = 1;  ///< turn rate omega (rad/s)
  static constexpr int kDim = 2;
};

inline Eigen::Vector2d position_of(const Eigen::VectorXd& x) {
  return x.segment<Pose2Layout::kPositionDim>(Pose2Layout::kPosition);
}
inline double heading_of(const Eigen::VectorXd& x) { return x(Pose2Layout::kPhi); }
inline Eigen::VectorXd make_pose(double x, double y, double phi) {
  Eigen::VectorXd p(Pose2Layout::kDim);
  p << x, y, phi;
  return p;
}
inline Eigen::VectorXd make_unicycle_input(double v, double omega) {
  Eigen::VectorXd u(UnicycleInputLayout::kDim);
  u << v, omega;
  return u;
}

/// Rotation R(phi) from the body frame to the world frame.
inline Eigen::Matrix2d rotation2(double phi) {
  Eigen::Matrix2d r;
  const double c = std::cos(phi), s = std::sin(phi);
  r << c, -s, s, c;
  return r;
}

}  // namespace coopnav::models
