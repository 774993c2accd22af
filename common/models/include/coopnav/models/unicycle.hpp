// Unicycle motion model, Kia et al. (001_7c1b5768da7c3949.txt), "Cooperative localization via EKF" example:
//   x(k+1)   = x(k) + V(k) cos(phi(k)) dt
//   y(k+1)   = y(k) + V(k) sin(phi(k)) dt
//   phi(k+1) = phi(k) + omega(k) dt                     (wrapped to (-pi, pi])
// with odometry V_m = V + eta_V, omega_m = omega + eta_omega. This is f^i of eq. (1); the filters use it in
// (16a)/(16b): x^- = f(x^+, u_m), P^- = F P^+ F^T + G Q G^T with F = df/dx, G = df/du.
#pragma once

#include "coopnav/models/motion_model.hpp"
#include "coopnav/models/pose2.hpp"

namespace coopnav::models {

/// Odometry noise of one robot. sigma_V = sqrt((speed_fraction*|V|)^2 + speed_abs^2), sigma_omega = turn_rate_sigma.
/// The paper's study: speed_fraction = 0.1, speed_abs = 0, turn_rate_sigma = 1 or 0.5 deg/s (given here in rad/s).
struct UnicycleNoise {
  double speed_fraction = 0.0;   ///< sigma_V proportional part (dimensionless)
  double speed_abs = 0.0;        ///< sigma_V constant part (m/s); keeps Q > 0 when the robot stands still
  double turn_rate_sigma = 0.0;  ///< sigma_omega (rad/s)

  /// sigma_V for a speed V (true speed in the simulator, measured speed in the filter).
  double speed_sigma(double v) const;
};

class Unicycle final : public MotionModel {
public:
  explicit Unicycle(UnicycleNoise noise = {}) : noise_(noise) {}

  int state_dim() const override { return Pose2Layout::kDim; }
  int input_dim() const override { return UnicycleInputLayout::kDim; }

  /// f(x, u) (see the file comment); d_x1_d_x = F, d_x1_d_u = G, both at (x, u).
  Eigen::VectorXd propagate(const Eigen::VectorXd& x, const Eigen::VectorXd& u, double dt,
                            Eigen::MatrixXd* d_x1_d_x = nullptr,
                            Eigen::MatrixXd* d_x1_d_u = nullptr) const override;

  /// Q = diag(sigma_V(|V_m|)^2, sigma_omega^2), evaluated at the measured input (the filter knows only u_m).
  Eigen::MatrixXd input_noise(const Eigen::VectorXd& u_measured) const override;

  /// a - b with the heading component wrapped.
  Eigen::VectorXd difference(const Eigen::VectorXd& a, const Eigen::VectorXd& b) const override;

  const UnicycleNoise& noise() const { return noise_; }

private:
  UnicycleNoise noise_;
};

}  // namespace coopnav::models
