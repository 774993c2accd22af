#include "coopnav/models/angles.hpp"

#include <cmath>

namespace coopnav::models {

double wrap_angle(double a) {
  // std::remainder returns a - n*2pi with n the nearest integer: a value in [-pi, pi], computed exactly.
  double r = std::remainder(a, 2.0 * kPi);
  if (r <= -kPi) r += 2.0 * kPi;  // move -pi to +pi so the interval is half-open (-pi, pi]
  return r;
}

}  // namespace coopnav::models
