#include "coopnav/graph/ins_track.hpp"

#include <stdexcept>
#include <string>

namespace coopnav::graph {

Matrix15d InsTrack::propagate(const ImuReading& imu, double dt) {
  // (56)-(57) with the attitude and compensated specific force at the start of the step.
  const Matrix15d Phi = error_transition(error_dynamics(dcm_body_to_ned(est.euler), imu.accel - est.bias), dt);
  est = strapdown_step(est, imu, dt);
  P = Phi * P * Phi.transpose();
  P = 0.5 * (P + P.transpose());
  phi_since_mark_ = Phi * phi_since_mark_;
  return Phi;
}

void InsTrack::mark(long tick) {
  if (!marks_.empty() && marks_.back().tick == tick) return;
  marks_.push_back({tick, est, P, phi_since_mark_});
  phi_since_mark_.setIdentity();
}

bool InsTrack::has(long tick) const {
  for (const Mark& m : marks_)
    if (m.tick == tick) return true;
  return false;
}

const InsTrack::Mark& InsTrack::at(long tick) const {
  for (const Mark& m : marks_)
    if (m.tick == tick) return m;
  throw std::out_of_range("no image at tick " + std::to_string(tick));
}

Matrix15d InsTrack::transition(long a, long b) const {
  Matrix15d Phi = Matrix15d::Identity();
  for (const Mark& m : marks_)
    if (m.tick > a && m.tick <= b) Phi = m.Phi_from_previous * Phi;
  return Phi;
}

}  // namespace coopnav::graph
