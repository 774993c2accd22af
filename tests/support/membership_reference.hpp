// The independent reference of the membership tests (in process and over DDS): the centralized EKF driven
// directly over a run's streams (no bus, no protocol), with robot `out` removed at step k_lost (before that
// step's updates) and put back at k_admit with its own estimate of step k_admit - 1 and zero cross-covariance,
// as the team's admission does (RELIABILITY.md). Measurements involving a robot outside the filter are not used,
// as the team does; robots leaving the scenario leave the filter.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <map>

#include "coopnav/estimation/centralized_ekf.hpp"
#include "coopnav/models/measurement_models.hpp"
#include "coopnav/protocol/team_runner.hpp"

namespace coopnav::test {

struct ReferenceRow {
  long step = 0;
  double t = 0;
  Eigen::VectorXd x;
  Eigen::MatrixXd P;
};

/// robot -> step -> estimate. out = 0: the plain filter. own_at(k) gives robot `out`'s own estimate of step k.
inline std::map<int, std::map<long, ReferenceRow>> membership_reference(
    const protocol::RunInput& in, int out = 0, long k_lost = -1, long k_admit = -1,
    const std::function<ReferenceRow(long)>& own_at = {}) {
  estimation::CentralizedEkf ekf(in.robots, 0, 0.0, in.team.gate);
  std::map<int, std::map<long, ReferenceRow>> t;
  for (const auto& r : in.robots) t[r.id][0] = {0, 0.0, r.x0, r.P0};
  for (const auto& st : in.steps) {
    const long k = st.step;
    for (int id : ekf.robots()) {
      if (!in.in_team(id, k)) ekf.remove_robot(id);
    }
    if (out && k == k_lost) ekf.remove_robot(out);
    if (out && k == k_admit) {
      const ReferenceRow e = own_at(k_admit - 1);
      for (const auto& r : in.robots) {
        if (r.id == out) ekf.add_robot({out, r.motion, e.x, e.P}, e.step, e.t);
      }
    }
    for (const auto& u : st.odometry) {
      if (ekf.has_robot(u.robot)) ekf.propagate(u);
    }
    std::vector<models::MeasurementSample> zs;
    for (const auto& z : st.measurements) {
      if (ekf.has_robot(z.observer) && (!models::is_relative(z.kind) || ekf.has_robot(z.target))) zs.push_back(z);
    }
    ekf.update(zs);
    for (int id : ekf.robots()) t[id][k] = {k, st.odometry.front().t, ekf.x(id), ekf.P(id)};
  }
  return t;
}

/// Relative deviation of a from b, scaled by b's magnitude (at least 1).
inline double rel_dev(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

}  // namespace coopnav::test
