// Largest relative difference between two in-process runs of the same input (IMDCL against the centralized filter):
// per robot and step, |dx| / max(1, |x|) with the heading wrapped, and |dP| / |P|.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include "coopnav/models/angles.hpp"
#include "coopnav/protocol/team_runner.hpp"

namespace coopnav::datasets::testing {

/// Fails the test (and returns +inf) if the two runs differ in robots, steps or their order.
inline double largest_relative_difference(const protocol::TeamRunResult& reference, const protocol::TeamRunResult& run) {
  double worst = 0.0;
  for (const auto& [id, track] : reference.robots) {
    const auto it = run.robots.find(id);
    if (it == run.robots.end() || it->second.estimates.size() != track.estimates.size()) {
      ADD_FAILURE() << "robot " << id << ": missing or of another length";
      return std::numeric_limits<double>::infinity();
    }
    const auto& other = it->second.estimates;
    for (std::size_t k = 0; k < other.size(); ++k) {
      const auto &e = track.estimates[k], &f = other[k];
      if (e.step != f.step) {
        ADD_FAILURE() << "robot " << id << ": step " << f.step << " where the reference has " << e.step;
        return std::numeric_limits<double>::infinity();
      }
      Eigen::VectorXd dx = f.x - e.x;
      dx(2) = models::angle_diff(f.x(2), e.x(2));
      worst = std::max({worst, dx.norm() / std::max(1.0, e.x.norm()), (f.P - e.P).norm() / e.P.norm()});
    }
  }
  return worst;
}

}  // namespace coopnav::datasets::testing
