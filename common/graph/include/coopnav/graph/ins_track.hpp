// One robot's strapdown INS (inertial.hpp) with the covariance of its 15-state error (55) and the images it took:
// at each image its navigation solution and covariance, and the transition (22) from the previous image (the product
// of the per-IMU-step Phi = exp(A dt) of (56)-(57)). Q = 0: the IMU errors of Table 2 are constant (dd' = db' = 0)
// and there is no white noise, so P <- Phi P Phi^T is exact for the linear model. Times are IMU ticks (steps since
// the start), so that every robot and every copy of the graph agree on them exactly.
#pragma once

#include <vector>

#include "coopnav/graph/inertial.hpp"

namespace coopnav::graph {

class InsTrack {
public:
  /// An image: the solution and covariance when it was taken, the transition from the previous one (or the start).
  struct Mark {
    long tick = 0;
    NavState nav;
    Matrix15d P;
    Matrix15d Phi_from_previous;
  };

  NavState est;
  Matrix15d P = Matrix15d::Zero();

  InsTrack() = default;
  InsTrack(const NavState& start, const Matrix15d& P0) : est(start), P(P0) {}

  /// One IMU step; returns its Phi.
  Matrix15d propagate(const ImuReading& imu, double dt);
  /// An image at `tick` (the current solution); a second mark at the same tick is ignored.
  void mark(long tick);
  bool has(long tick) const;
  /// The image at `tick`; std::out_of_range when there is none.
  const Mark& at(long tick) const;
  /// Phi from the image at tick a to the image at tick b >= a: the marks in (a, b] composed.
  Matrix15d transition(long a, long b) const;

private:
  std::vector<Mark> marks_;
  Matrix15d phi_since_mark_ = Matrix15d::Identity();
};

}  // namespace coopnav::graph
