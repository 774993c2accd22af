// The three-view measurement of Indelman et al. (IJRR 2012) Appendix C (common/graph/three_view.hpp) against
// independent references: exact geometry gives z = 0, H_1..H_3 and D against central differences through the
// error conventions of inertial.hpp, the linearization against the residual of a perturbed estimate, and the noise
// term D R D^T against Monte Carlo pixel noise (a chi-square bound).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "coopnav/graph/three_view.hpp"
#include "coopnav/models/jacobian_check.hpp"
#include "coopnav/models/random.hpp"
#include "coopnav/stats/chi_square.hpp"

using namespace coopnav::graph;
using coopnav::models::test_jacobian;
using coopnav::models::JacobianCheckOptions;

namespace {

/// A downward-looking camera: camera z = body z (down), camera x = body y (right), camera y = -body x.
PinholeCamera down_camera() {
  PinholeCamera c;
  c.C_body_cam << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  return c;
}

/// Robot I at t1 and t2, robot II at t3 (the paper's schedule: the same northward track, II behind), with some
/// attitude so that no term of (87) vanishes; 200 ground points (NED D = 0) under them.
struct Scene {
  PinholeCamera cam = down_camera();
  std::array<NavState, 3> views;
  std::vector<Eigen::Vector3d> points;
  Scene() {
    views[0].p = {0.0, 0.0, -300.0};
    views[0].euler = {0.02, -0.03, 0.01};
    views[1].p = {40.0, 3.0, -302.0};
    views[1].euler = {-0.01, 0.02, 0.03};
    views[2].p = {85.0, -2.0, -298.0};
    views[2].euler = {0.03, 0.01, -0.02};
    coopnav::models::Rng rng(7);
    for (int i = 0; i < 200; ++i) points.emplace_back(-150.0 + 400.0 * rng.uniform(), -200.0 + 400.0 * rng.uniform(), 0.0);
  }
  /// Features by the views they are in (at most `per_set` of each kind), with pixel noise sigma.
  ThreeViewFeatures features(double sigma, coopnav::models::Rng* rng, int per_set = 30) const {
    ThreeViewFeatures f;
    const auto noisy = [&](Eigen::Vector2d uv) {
      if (rng) uv += sigma * Eigen::Vector2d(rng->normal(), rng->normal());
      return uv;
    };
    for (const auto& P : points) {
      const auto a = cam.project(views[0], P), b = cam.project(views[1], P), c = cam.project(views[2], P);
      if (a && b && c && static_cast<int>(f.in_all.size()) < per_set) f.in_all.push_back({noisy(*a), noisy(*b), noisy(*c)});
      else if (!a && b && c && static_cast<int>(f.in_23.size()) < per_set) f.in_23.push_back({noisy(*b), noisy(*c)});
      else if (a && b && !c && static_cast<int>(f.in_12.size()) < per_set) f.in_12.push_back({noisy(*a), noisy(*b)});
    }
    return f;
  }
};

/// The estimate moved by an error-state increment dX: dP adds to P, dPsi rotates the estimate by -dPsi
/// (C_true = (I + [dPsi]x) C_est), the rest does not enter the measurement.
NavState moved(const NavState& x, const Eigen::VectorXd& dX) {
  NavState y = x;
  y.p += dX.segment<3>(ErrorIndex::kP);
  const Eigen::Vector3d psi = dX.segment<3>(ErrorIndex::kPsi);
  const Eigen::Matrix3d R = psi.norm() > 0 ? Eigen::AngleAxisd(-psi.norm(), psi.normalized()).toRotationMatrix()
                                           : Eigen::Matrix3d::Identity();
  y.euler = euler_of(R * dcm_body_to_ned(x.euler));
  y.v += dX.segment<3>(ErrorIndex::kV);
  return y;
}

}  // namespace

TEST(ThreeView, ExactNavigationAndImageryGiveAZeroResidual) {
  const Scene s;
  const auto f = s.features(0.0, nullptr);
  ASSERT_GE(f.in_all.size(), 20u);
  ASSERT_GE(f.in_12.size(), 5u);
  ASSERT_GE(f.in_23.size(), 5u);
  const auto lin = linearize_three_view(s.views, s.cam, f);
  ASSERT_EQ(lin.z.size(), f.rows());
  // Scale of a row: |q|^3 |T| ~ 40-90 (q^c has z = 1).
  EXPECT_LT(lin.z.cwiseAbs().maxCoeff(), 1e-10) << lin.z.transpose();
  // The same features with the views' order of (87) broken (view 2 moved by 5 m) violate it.
  auto wrong = s.views;
  wrong[1].p.x() += 5.0;
  EXPECT_GT(linearize_three_view(wrong, s.cam, f).z.cwiseAbs().maxCoeff(), 1e-3);
}

TEST(ThreeView, JacobiansMatchCentralDifferences) {
  const Scene s;
  coopnav::models::Rng rng(3);
  const auto f = s.features(1.0, &rng);  // at noisy pixels, away from z = 0
  const auto lin = linearize_three_view(s.views, s.cam, f);
  for (int i = 0; i < 3; ++i) {
    const auto z_of = [&](const Eigen::VectorXd& dX) {
      auto v = s.views;
      v[i] = moved(s.views[i], dX);
      return Eigen::VectorXd(linearize_three_view(v, s.cam, f).z);
    };
    const auto r = test_jacobian("H_" + std::to_string(i + 1), lin.H[i], z_of, Eigen::VectorXd::Zero(15),
                                 JacobianCheckOptions{}.with_eps(1e-6));
    EXPECT_TRUE(r.ok(1e-6, 1e-7)) << r.report;
  }
  // D: the pixels in the order of noise_size().
  Eigen::VectorXd px(f.noise_size());
  int c = 0;
  for (const auto& a : f.in_all)
    for (const auto& uv : a) px.segment<2>(c) = uv, c += 2;
  for (const auto& a : f.in_23)
    for (const auto& uv : a) px.segment<2>(c) = uv, c += 2;
  for (const auto& a : f.in_12)
    for (const auto& uv : a) px.segment<2>(c) = uv, c += 2;
  const auto z_of_px = [&](const Eigen::VectorXd& p) {
    ThreeViewFeatures g = f;
    int k = 0;
    for (auto& a : g.in_all)
      for (auto& uv : a) uv = p.segment<2>(k), k += 2;
    for (auto& a : g.in_23)
      for (auto& uv : a) uv = p.segment<2>(k), k += 2;
    for (auto& a : g.in_12)
      for (auto& uv : a) uv = p.segment<2>(k), k += 2;
    return Eigen::VectorXd(linearize_three_view(s.views, s.cam, g).z);
  };
  const auto r = test_jacobian("D", lin.D, z_of_px, px, JacobianCheckOptions{}.with_eps(1e-4));
  EXPECT_TRUE(r.ok(1e-7, 1e-7)) << r.report;
}

// (89) as a prediction: navigation errors of Table 2's size (metres, milliradians) move z by H X to first order.
TEST(ThreeView, LinearizationPredictsTheResidualOfAPerturbedEstimate) {
  const Scene s;
  const auto f = s.features(0.0, nullptr);
  Eigen::VectorXd X[3];
  auto est = s.views;
  coopnav::models::Rng rng(11);
  Eigen::VectorXd predicted = Eigen::VectorXd::Zero(f.rows());
  for (int i = 0; i < 3; ++i) {
    X[i] = Eigen::VectorXd::Zero(15);
    X[i].segment<3>(ErrorIndex::kP) = 2.0 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
    X[i].segment<3>(ErrorIndex::kPsi) = 1e-3 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
    est[i] = moved(s.views[i], X[i]);
  }
  const auto lin_true = linearize_three_view(s.views, s.cam, f);
  for (int i = 0; i < 3; ++i) predicted += lin_true.H[i] * X[i];
  const Eigen::VectorXd z = linearize_three_view(est, s.cam, f).z;
  std::printf("perturbed estimate: |z| = %.4g, |z - sum H_i X_i| = %.3g\n", z.norm(), (z - predicted).norm());
  EXPECT_GT(z.norm(), 0.1);
  EXPECT_LT((z - predicted).norm(), 2e-2 * z.norm());
}

// With exact navigation, z = D v to first order: over 400 draws of 1 px noise, sum z^T (D R D^T)^-1 z is chi-square
// with 400 N degrees of freedom.
TEST(ThreeView, PixelNoiseTermMatchesMonteCarlo) {
  const Scene s;
  const double sigma = 1.0;
  const auto f0 = s.features(0.0, nullptr, 8);
  const auto lin = linearize_three_view(s.views, s.cam, f0);
  const Eigen::MatrixXd S = sigma * sigma * lin.D * lin.D.transpose();
  const Eigen::LLT<Eigen::MatrixXd> llt(S);
  ASSERT_EQ(llt.info(), Eigen::Success);
  coopnav::models::Rng rng(5);
  const int draws = 400;
  double sum = 0.0;
  for (int k = 0; k < draws; ++k) {
    const auto f = s.features(sigma, &rng, 8);
    ASSERT_EQ(f.rows(), f0.rows());
    const Eigen::VectorXd z = linearize_three_view(s.views, s.cam, f).z;
    sum += z.dot(llt.solve(z));
  }
  const int dof = draws * f0.rows();
  const double lo = coopnav::stats::chi2_quantile(0.005, dof), hi = coopnav::stats::chi2_quantile(0.995, dof);
  std::printf("pixel noise: sum of NIS %.1f for %d dof, 99 %% bounds [%.1f, %.1f]\n", sum, dof, lo, hi);
  EXPECT_GT(sum, lo);
  EXPECT_LT(sum, hi);
}
