// Two runs of one simulated team compared bit for bit (the nodes on the Bus against the math called directly).
#pragma once

#include <gtest/gtest.h>

#include <vector>

#include "coopnav/vio_sim/team.hpp"

namespace coopnav::vio_test {

/// Every robot's every image equal to the last bit (frame, position, orientation, position NEES, features used) and
/// the final covariance equal. Adds the images compared and the features used to *compared and *used. Fatal at the
/// first difference (callers: ASSERT_NO_FATAL_FAILURE).
inline void expect_bit_equal_runs(const vio_sim::VioTeam& team, const std::vector<vio_sim::RunResult>& on_bus,
                                  const std::vector<vio_sim::RunResult>& direct, int* compared, int* used) {
  ASSERT_EQ(on_bus.size(), direct.size());
  for (std::size_t i = 0; i < direct.size(); ++i) {
    const int id = team.members[i].id;
    ASSERT_EQ(on_bus[i].records.size(), direct[i].records.size()) << "robot " << id;
    for (std::size_t k = 0; k < direct[i].records.size(); ++k) {
      const auto &a = on_bus[i].records[k], &b = direct[i].records[k];
      ASSERT_EQ(a.frame, b.frame);
      ASSERT_EQ(a.p_est, b.p_est) << "robot " << id << " frame " << a.frame;
      ASSERT_EQ(a.q_est.coeffs(), b.q_est.coeffs()) << "robot " << id << " frame " << a.frame;
      ASSERT_EQ(a.nees_pos, b.nees_pos) << "robot " << id << " frame " << a.frame;
      ASSERT_EQ(a.features_used, b.features_used) << "robot " << id << " frame " << a.frame;
      *used += a.features_used;
      ++*compared;
    }
    EXPECT_EQ(on_bus[i].final_state.P, direct[i].final_state.P) << "robot " << id;
  }
}

}  // namespace coopnav::vio_test
