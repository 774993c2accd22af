// Angle helpers shared by every model, filter and test.
// Convention: headings and bearings live in (-pi, pi]; any difference of angles is wrapped back
// into that interval before it is used (innovations z - h, state errors x - x_hat).
#pragma once

namespace coopnav::models {

inline constexpr double kPi = 3.14159265358979323846;

/// Wraps an angle to (-pi, pi]. Exact (std::remainder), so wrap(wrap(a)) == wrap(a) bit for bit.
double wrap_angle(double a);
/// Wrapped difference a - b in (-pi, pi].
inline double angle_diff(double a, double b) { return wrap_angle(a - b); }

inline constexpr double deg2rad(double deg) { return deg * kPi / 180.0; }
inline constexpr double rad2deg(double rad) { return rad * 180.0 / kPi; }

}  // namespace coopnav::models
