// Relative pose error against closed forms on hand-built trajectories (eval/rpe.hpp): a scale error, a rigid change
// of the world frame, and a yaw drift, on a straight line travelled at 1 m/s sampled every 0.125 s (exact in binary,
// so a segment of 2 m spans exactly 16 samples).
#include <gtest/gtest.h>

#include <cmath>

#include "coopnav/eval/rpe.hpp"

using namespace coopnav::eval;

namespace {
constexpr double kStep = 0.125;  // m and s between samples
constexpr int kN = 161;          // 20 m

std::vector<Pose3> line() {
  std::vector<Pose3> v(kN);
  for (int i = 0; i < kN; ++i) v[i].p_G_I = Eigen::Vector3d(kStep * i, 0.0, 0.0);
  return v;
}
Eigen::Quaterniond yaw(double a) { return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ())); }
}  // namespace

TEST(Rpe, ScaleErrorGivesScaleTimesLength) {
  const auto truth = line();
  auto est = truth;
  const double s = 0.03;
  for (auto& p : est) p.p_G_I *= 1.0 + s;
  for (double d : {2.0, 5.0}) {
    const auto e = relative_pose_error(truth, est, d);
    const int span = static_cast<int>(d / kStep);
    ASSERT_EQ(e.translation.size(), static_cast<std::size_t>(kN - span)) << d;
    for (std::size_t i = 0; i < e.translation.size(); ++i) {
      EXPECT_NEAR(e.translation[i], s * d, 1e-12);
      EXPECT_NEAR(e.rotation_deg[i], 0.0, 1e-12);
    }
  }
  // a segment longer than the trajectory gives none
  EXPECT_TRUE(relative_pose_error(truth, est, 25.0).translation.empty());
}

TEST(Rpe, InvariantToTheWorldFrameOfTheEstimate) {
  auto truth = line();
  for (int i = 0; i < kN; ++i) truth[i].q_G_I = yaw(0.05 * i) * Eigen::Quaterniond(Eigen::AngleAxisd(0.02 * i, Eigen::Vector3d::UnitX()));
  const Eigen::Quaterniond R0(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  const Eigen::Vector3d t0(4.0, -2.0, 1.0);
  auto est = truth;
  for (auto& p : est) {
    p.p_G_I = R0 * p.p_G_I + t0;
    p.q_G_I = R0 * p.q_G_I;
  }
  const auto e = relative_pose_error(truth, est, 3.0);
  ASSERT_FALSE(e.translation.empty());
  for (std::size_t i = 0; i < e.translation.size(); ++i) {
    EXPECT_LT(e.translation[i], 1e-12);
    EXPECT_LT(e.rotation_deg[i], 1e-9);
  }
}

TEST(Rpe, YawDriftMatchesTheClosedForm) {
  // truth: identity orientation; estimate: same positions, yaw w t (t = i * kStep). For the segment (i, j):
  //   rotation error = w (t_j - t_i),  translation error = |Rz(-w t_i) d x - d x| = 2 d sin(w t_i / 2).
  const auto truth = line();
  auto est = truth;
  const double w = 0.01;  // rad/s
  for (int i = 0; i < kN; ++i) est[i].q_G_I = yaw(w * kStep * i);
  const double d = 2.0;
  const auto e = relative_pose_error(truth, est, d);
  ASSERT_EQ(e.translation.size(), static_cast<std::size_t>(kN - 16));
  for (std::size_t i = 0; i < e.translation.size(); ++i) {
    const double ti = kStep * static_cast<double>(i);
    EXPECT_NEAR(e.rotation_deg[i], w * d * 180.0 / M_PI, 1e-9);
    EXPECT_NEAR(e.translation[i], 2.0 * d * std::sin(0.5 * w * ti), 1e-12);
  }
  const Stats st = statistics(e.rotation_deg);
  EXPECT_NEAR(st.median, w * d * 180.0 / M_PI, 1e-9);
}

TEST(Rpe, StatisticsAndBadInput) {
  const Stats s = statistics({3.0, 1.0, 2.0, 10.0});
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.mean, 4.0);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt((9.0 + 1.0 + 4.0 + 100.0) / 4.0));
  EXPECT_DOUBLE_EQ(s.max, 10.0);
  EXPECT_THROW(relative_pose_error(line(), std::vector<Pose3>(3), 1.0), std::invalid_argument);
  EXPECT_THROW(relative_pose_error(line(), line(), 0.0), std::invalid_argument);
}
