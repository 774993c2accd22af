// Unicycle model (Kia et al. unicycle example; F and G of (16b)) against central differences.
#include <gtest/gtest.h>

#include "coopnav/models/angles.hpp"
#include "coopnav/models/jacobian_check.hpp"
#include "coopnav/models/random.hpp"
#include "coopnav/models/unicycle.hpp"

using namespace coopnav::models;

namespace {
constexpr double kTol = 1e-7;

void check_unicycle_jacobians(const Eigen::VectorXd& x0, const Eigen::VectorXd& u0, double dt) {
  const Unicycle model(UnicycleNoise{0.1, 0.0, deg2rad(1.0)});
  Eigen::MatrixXd F, G;
  model.propagate(x0, u0, dt, &F, &G);
  const auto diff = [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return model.difference(a, b); };
  const auto rf = test_jacobian(
      "F = df/dx", F, [&](const Eigen::VectorXd& x) { return model.propagate(x, u0, dt); }, x0,
      JacobianCheckOptions{}.with_difference(diff));
  EXPECT_TRUE(rf.ok(kTol)) << rf.report;
  const auto rg = test_jacobian(
      "G = df/du", G, [&](const Eigen::VectorXd& u) { return model.propagate(x0, u, dt); }, u0,
      JacobianCheckOptions{}.with_difference(diff));
  EXPECT_TRUE(rg.ok(kTol)) << rg.report;
}
}  // namespace

TEST(Unicycle, PropagateMatchesPaperEquations) {
  const Unicycle model;
  const double dt = 0.1, v = 0.4, w = 0.2, phi = 0.7;
  const Eigen::VectorXd x1 = model.propagate(make_pose(1.0, -2.0, phi), make_unicycle_input(v, w), dt);
  EXPECT_DOUBLE_EQ(x1(0), 1.0 + v * dt * std::cos(phi));
  EXPECT_DOUBLE_EQ(x1(1), -2.0 + v * dt * std::sin(phi));
  EXPECT_DOUBLE_EQ(x1(2), phi + w * dt);
}

TEST(Unicycle, HeadingWrapsToHalfOpenInterval) {
  const Unicycle model;
  const Eigen::VectorXd x1 = model.propagate(make_pose(0, 0, kPi - 0.01), make_unicycle_input(0.0, 1.0), 0.1);
  EXPECT_NEAR(x1(2), -kPi + 0.09, 1e-12);
  const Eigen::VectorXd x2 = model.propagate(make_pose(0, 0, -kPi + 0.01), make_unicycle_input(0.0, -1.0), 0.1);
  EXPECT_NEAR(x2(2), kPi - 0.09, 1e-12);
}

TEST(Unicycle, JacobiansMatchCentralDifferences) {
  Rng rng(20240101);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd x0 = make_pose(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-kPi, kPi));
    const Eigen::VectorXd u0 = make_unicycle_input(rng.uniform(-1, 1), rng.uniform(-1, 1));
    check_unicycle_jacobians(x0, u0, rng.uniform(0.01, 0.5));
  }
}

TEST(Unicycle, JacobiansNearAngleWrap) {
  // The heading output crosses +-pi under the perturbation: only the wrapped difference gives the right derivative.
  for (double phi : {kPi - 1e-7, -kPi + 1e-7, kPi}) {
    check_unicycle_jacobians(make_pose(0.3, 0.2, phi), make_unicycle_input(0.5, 0.0), 0.1);
  }
}

TEST(Unicycle, JacobianCheckerDetectsWrongJacobian) {
  // The checker itself must be able to fail: perturb one entry of F.
  const Unicycle model;
  const Eigen::VectorXd x0 = make_pose(0, 0, 0.3), u0 = make_unicycle_input(0.5, 0.1);
  Eigen::MatrixXd F;
  model.propagate(x0, u0, 0.1, &F);
  F(0, 2) += 1e-3;
  const auto r = test_jacobian("wrong F", F, [&](const Eigen::VectorXd& x) { return model.propagate(x, u0, 0.1); }, x0,
                               JacobianCheckOptions{}.with_difference(
                                   [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return model.difference(a, b); }));
  EXPECT_FALSE(r.ok(kTol));
  EXPECT_NEAR(r.max_abs_error, 1e-3, 1e-8);
}

TEST(Unicycle, InputNoiseIsPaperModel) {
  // sigma_V = 0.1 |V_m| (+ abs part), sigma_omega fixed.
  const Unicycle model(UnicycleNoise{0.1, 0.02, deg2rad(0.5)});
  const Eigen::MatrixXd Q = model.input_noise(make_unicycle_input(-0.4, 0.3));
  EXPECT_DOUBLE_EQ(Q(0, 0), 0.04 * 0.04 + 0.02 * 0.02);
  EXPECT_DOUBLE_EQ(Q(1, 1), deg2rad(0.5) * deg2rad(0.5));
  EXPECT_DOUBLE_EQ(Q(0, 1), 0.0);
  EXPECT_DOUBLE_EQ(Q(1, 0), 0.0);
}

TEST(Unicycle, DifferenceWrapsHeading) {
  const Unicycle model;
  const Eigen::VectorXd d = model.difference(make_pose(1, 2, kPi - 0.1), make_pose(0.5, 1, -kPi + 0.1));
  EXPECT_NEAR(d(0), 0.5, 1e-15);
  EXPECT_NEAR(d(1), 1.0, 1e-15);
  EXPECT_NEAR(d(2), -0.2, 1e-12);
}
