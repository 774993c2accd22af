// The 4-DoF (position + yaw) alignment and ATE of eval/alignment.hpp, and the RPE over time segments of eval/rpe.hpp,
// against references the code does not use: a helix moved by a known yaw and translation (recovered exactly without
// noise; within the tolerance of its noise with it), a brute-force scan of the yaw that minimizes the same cost, the
// first-pose fallback of a still trajectory, a tilt error that no yaw can remove (ATE = the tilt, closed form), and a
// constant velocity error (RPE over d seconds = |dv| d). Seeded noise.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "coopnav/eval/alignment.hpp"
#include "coopnav/eval/rpe.hpp"

using namespace coopnav::eval;

namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Matrix3d rz(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

/// A helix of radius 3 m climbing 0.2 m per turn, 200 poses over 1.5 turns, body x along the tangent.
std::vector<Pose3> helix() {
  std::vector<Pose3> v(200);
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double a = 3.0 * kPi * static_cast<double>(i) / static_cast<double>(v.size());
    v[i].p_G_I = Eigen::Vector3d(3.0 * std::cos(a), 3.0 * std::sin(a), 0.2 * a / (2 * kPi));
    v[i].q_G_I = Eigen::Quaterniond(rz(a + kPi / 2) * Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()));
  }
  return v;
}

/// The estimate in a frame rotated by -yaw about z and shifted: truth = Rz(yaw) est + t exactly.
std::vector<Pose3> moved(const std::vector<Pose3>& truth, double yaw, const Eigen::Vector3d& t) {
  std::vector<Pose3> est = truth;
  const Eigen::Matrix3d Rt = rz(yaw).transpose();
  for (auto& p : est) {
    p.p_G_I = Rt * (p.p_G_I - t);
    p.q_G_I = Eigen::Quaterniond(Rt * p.q_G_I.toRotationMatrix());
  }
  return est;
}

double cost(const std::vector<Pose3>& truth, const std::vector<Pose3>& est, double yaw) {
  Eigen::Vector3d ct = Eigen::Vector3d::Zero(), ce = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < truth.size(); ++i) ct += truth[i].p_G_I, ce += est[i].p_G_I;
  ct /= static_cast<double>(truth.size()), ce /= static_cast<double>(truth.size());
  const Eigen::Vector3d t = ct - rz(yaw) * ce;
  double c = 0.0;
  for (std::size_t i = 0; i < truth.size(); ++i) c += (truth[i].p_G_I - rz(yaw) * est[i].p_G_I - t).squaredNorm();
  return c;
}

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

}  // namespace

TEST(Alignment, RecoversAKnownYawAndTranslationExactlyWithoutNoise) {
  const auto truth = helix();
  for (double yaw : {0.0, 0.6458, -2.9, kPi - 1e-3}) {
    const Eigen::Vector3d t(1.5, -2.0, 0.3);
    const auto ate = absolute_trajectory_error(truth, moved(truth, yaw, t));
    EXPECT_EQ(ate.alignment.method, "position_yaw");
    EXPECT_NEAR(wrap(ate.alignment.yaw - yaw), 0.0, 1e-12) << yaw;
    EXPECT_LT((ate.alignment.t - t).norm(), 1e-12);
    EXPECT_LT(ate.rmse_position_m, 1e-12);
    EXPECT_LT(ate.rmse_orientation_deg, 1e-6);
    EXPECT_NEAR(ate.alignment.horizontal_spread_m, 3.0, 0.2);
  }
}

TEST(Alignment, WithNoiseTheClosedFormIsTheMinimumOfABruteForceScan) {
  const auto truth = helix();
  const double yaw = 0.9, sigma = 0.01;
  const Eigen::Vector3d t(-4.0, 0.5, 1.0);
  auto est = moved(truth, yaw, t);
  std::mt19937_64 rng(19);
  std::normal_distribution<double> n(0.0, sigma);
  for (auto& p : est) p.p_G_I += Eigen::Vector3d(n(rng), n(rng), n(rng));
  const auto ate = absolute_trajectory_error(truth, est);
  // Within the noise: yaw to sigma / (radius sqrt(N)) ~ 0.04 deg per sigma, translation to ~sigma / sqrt(N).
  EXPECT_NEAR(wrap(ate.alignment.yaw - yaw), 0.0, 0.2 * kPi / 180);
  EXPECT_LT((ate.alignment.t - t).norm(), 0.005);
  // The RMSE is that of the 3D noise less the 4 fitted degrees of freedom: sigma sqrt(3 (N - 4/3) / N).
  EXPECT_NEAR(ate.rmse_position_m, sigma * std::sqrt(3.0), 0.15 * sigma * std::sqrt(3.0));
  // Brute force: a scan of the yaw at 0.01 deg, then a refinement at 1e-6 rad around the best.
  double best = 0.0, best_cost = 1e300;
  for (double a = -kPi; a < kPi; a += 0.01 * kPi / 180) {
    const double c = cost(truth, est, a);
    if (c < best_cost) best = a, best_cost = c;
  }
  for (double a = best - 2e-4; a < best + 2e-4; a += 1e-6) {
    const double c = cost(truth, est, a);
    if (c < best_cost) best = a, best_cost = c;
  }
  EXPECT_NEAR(wrap(ate.alignment.yaw - best), 0.0, 2e-6);
  EXPECT_LE(cost(truth, est, ate.alignment.yaw), best_cost + 1e-12);
}

TEST(Alignment, AStillTrajectoryFallsBackToTheFirstPose) {
  // 1 mm of horizontal wander: the least-squares yaw would be fitted to the wander.
  std::vector<Pose3> truth(50);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    truth[i].p_G_I = Eigen::Vector3d(0.8 + 1e-3 * std::sin(0.3 * i), 2.1, 0.9);
    truth[i].q_G_I = Eigen::Quaterniond(rz(0.4) * Eigen::AngleAxisd(-1.9, Eigen::Vector3d::UnitY()));
  }
  const double yaw = -1.1;
  const Eigen::Vector3d t(0.2, 0.3, -0.4);
  const auto ate = absolute_trajectory_error(truth, moved(truth, yaw, t));
  EXPECT_EQ(ate.alignment.method, "first_pose");
  EXPECT_LT(ate.alignment.horizontal_spread_m, 0.1);
  EXPECT_NEAR(wrap(ate.alignment.yaw - yaw), 0.0, 1e-12);
  EXPECT_LT((ate.alignment.t - t).norm(), 1e-12);
  EXPECT_LT(ate.rmse_position_m, 1e-12);
  // 0 m forces the least-squares fit
  EXPECT_EQ(absolute_trajectory_error(truth, moved(truth, yaw, t), 0.0).alignment.method, "position_yaw");
}

TEST(Alignment, ATiltErrorIsNotAlignedAway) {
  const auto truth = helix();
  auto est = moved(truth, 0.3, Eigen::Vector3d(1, 2, 3));
  const double tilt = 2.0 * kPi / 180;  // every estimate rolled by 2 deg about its own x axis
  for (auto& p : est) p.q_G_I = Eigen::Quaterniond(p.q_G_I.toRotationMatrix() * Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()));
  const auto ate = absolute_trajectory_error(truth, est);
  EXPECT_LT(ate.rmse_position_m, 1e-12);
  EXPECT_NEAR(ate.rmse_orientation_deg, 2.0, 1e-9);
}

TEST(Alignment, BadInputsAreRefused) {
  const auto truth = helix();
  EXPECT_THROW(absolute_trajectory_error(truth, std::vector<Pose3>(truth.begin(), truth.end() - 1)), std::invalid_argument);
  EXPECT_THROW(absolute_trajectory_error({}, {}), std::invalid_argument);
  EXPECT_THROW(align_position_yaw({Eigen::Vector3d::Zero()}, {}), std::invalid_argument);
  EXPECT_THROW(relative_pose_error_time(truth, truth, std::vector<double>(3, 0.0), 1.0), std::invalid_argument);
  EXPECT_THROW(relative_pose_error_time(truth, truth, std::vector<double>(truth.size(), 0.0), 0.0), std::invalid_argument);
}

TEST(RpeTime, AVelocityErrorGivesItsDriftPerSegment) {
  // Still truth at identity orientation, sampled every 0.125 s; the estimate drifts at dv: RPE over d s = |dv| d.
  std::vector<Pose3> truth(41), est(41);
  std::vector<double> t(41);
  const Eigen::Vector3d dv(0.01, -0.02, 0.005);
  for (std::size_t i = 0; i < t.size(); ++i) {
    t[i] = 0.125 * static_cast<double>(i);
    est[i].p_G_I = dv * t[i];
  }
  for (double d : {0.5, 2.0}) {
    const auto e = relative_pose_error_time(truth, est, t, d);
    ASSERT_EQ(e.translation.size(), t.size() - static_cast<std::size_t>(d / 0.125)) << d;
    for (double x : e.translation) EXPECT_NEAR(x, dv.norm() * d, 1e-12);
    for (double x : e.rotation_deg) EXPECT_NEAR(x, 0.0, 1e-12);
  }
  // distance segments: a still truth forms none
  EXPECT_TRUE(relative_pose_error(truth, est, 1.0).translation.empty());
}
