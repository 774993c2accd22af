#include "coopnav/models/unicycle.hpp"

#include <cmath>
#include <stdexcept>

#include "coopnav/models/angles.hpp"

namespace coopnav::models {

using L = Pose2Layout;
using U = UnicycleInputLayout;

double UnicycleNoise::speed_sigma(double v) const {
  const double prop = speed_fraction * std::abs(v);
  return std::sqrt(prop * prop + speed_abs * speed_abs);
}

Eigen::VectorXd Unicycle::propagate(const Eigen::VectorXd& x, const Eigen::VectorXd& u, double dt,
                                    Eigen::MatrixXd* d_x1_d_x, Eigen::MatrixXd* d_x1_d_u) const {
  if (x.size() != L::kDim || u.size() != U::kDim) {
    throw std::invalid_argument("Unicycle::propagate: expected x of size 3 and u of size 2");
  }
  const double phi = x(L::kPhi);
  const double v = u(U::kV), omega = u(U::kOmega);
  const double c = std::cos(phi), s = std::sin(phi);

  Eigen::VectorXd x1(L::kDim);
  x1(L::kX) = x(L::kX) + v * dt * c;
  x1(L::kY) = x(L::kY) + v * dt * s;
  x1(L::kPhi) = wrap_angle(phi + omega * dt);

  if (d_x1_d_x) {  // F = df/dx, used in (16b) P^- = F P F^T + G Q G^T
    d_x1_d_x->setIdentity(L::kDim, L::kDim);
    (*d_x1_d_x)(L::kX, L::kPhi) = -v * dt * s;
    (*d_x1_d_x)(L::kY, L::kPhi) = v * dt * c;
  }
  if (d_x1_d_u) {  // G = df/du: the odometry noise enters through the input
    d_x1_d_u->setZero(L::kDim, U::kDim);
    (*d_x1_d_u)(L::kX, U::kV) = dt * c;
    (*d_x1_d_u)(L::kY, U::kV) = dt * s;
    (*d_x1_d_u)(L::kPhi, U::kOmega) = dt;
  }
  return x1;
}

Eigen::MatrixXd Unicycle::input_noise(const Eigen::VectorXd& u_measured) const {
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(U::kDim, U::kDim);
  const double sv = noise_.speed_sigma(u_measured(U::kV));
  q(U::kV, U::kV) = sv * sv;
  q(U::kOmega, U::kOmega) = noise_.turn_rate_sigma * noise_.turn_rate_sigma;
  return q;
}

Eigen::VectorXd Unicycle::difference(const Eigen::VectorXd& a, const Eigen::VectorXd& b) const {
  Eigen::VectorXd d = a - b;
  d(L::kPhi) = angle_diff(a(L::kPhi), b(L::kPhi));
  return d;
}

}  // namespace coopnav::models
