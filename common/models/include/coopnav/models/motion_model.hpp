// Motion models for cooperative localization.
// Kia et al. (001_7c1b5768da7c3949.txt), eq. (1): x^i(k+1) = f^i(x^i(k), u^i(k)) + g^i(x^i(k)) eta^i(k).
// In the filters (eq. (16a)/(16b), (21), (29)):
//   x^-(k+1) = f(x^+(k), u_m(k)),   P^- = F P^+ F^T + G Q G^T,
// with F = df/dx and G = df/du at (x^+(k), u_m(k)) and Q the covariance of the input (odometry) noise.
#pragma once

#include <Eigen/Dense>

namespace coopnav::models {

class MotionModel {
public:
  virtual ~MotionModel() = default;

  /// n^i, the size of the robot's state.
  virtual int state_dim() const = 0;
  /// Size of the odometry input u.
  virtual int input_dim() const = 0;

  /// f(x, u) over a step of dt seconds. Optional Jacobians:
  /// d_x1_d_x = F (n x n), d_x1_d_u = G (n x m). Angles in the result are wrapped to (-pi, pi].
  virtual Eigen::VectorXd propagate(const Eigen::VectorXd& x, const Eigen::VectorXd& u, double dt,
                                    Eigen::MatrixXd* d_x1_d_x = nullptr,
                                    Eigen::MatrixXd* d_x1_d_u = nullptr) const = 0;

  /// Q: covariance of the noise on the measured input u_m (m x m).
  virtual Eigen::MatrixXd input_noise(const Eigen::VectorXd& u_measured) const = 0;

  /// Error a - b in the tangent space of the state (angles wrapped).
  virtual Eigen::VectorXd difference(const Eigen::VectorXd& a, const Eigen::VectorXd& b) const = 0;
};

}  // namespace coopnav::models
