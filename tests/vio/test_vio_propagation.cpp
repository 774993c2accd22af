// Propagation (10)-(12) and cloning (15): Phi against central differences of the mean propagation through the
// filter's retraction, the clone's time-offset Jacobian, and the propagated covariance against Monte Carlo
// sampling of the IMU noise (seeded).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "coopnav/eval/metrics.hpp"
#include "coopnav/models/jacobian_check.hpp"
#include "coopnav/models/random.hpp"
#include "coopnav/vio/propagator.hpp"
#include "coopnav/vio/state_helper.hpp"

using namespace coopnav;
using namespace coopnav::vio;
using models::test_jacobian;

namespace {
// A non-trivial IMU stream (not necessarily physical: Phi is the Jacobian of the discrete model for any input).
ImuSample reading(double t) {
  ImuSample s;
  s.t = t;
  s.w_m = Eigen::Vector3d(0.6 * std::sin(1.3 * t), 0.4 * std::cos(2.1 * t), 0.9 + 0.2 * std::sin(0.7 * t));
  s.a_m = Eigen::Vector3d(0.8 * std::sin(3.0 * t), 0.5 + 0.3 * std::cos(t), 9.81 + 0.6 * std::cos(1.7 * t));
  return s;
}
ImuState start_state() {
  ImuState x;
  x.q_I_G = rot_to_jpl(exp_so3(Eigen::Vector3d(0.3, -0.2, 1.0)));
  x.p_G_I = Eigen::Vector3d(1.0, 2.0, 0.5);
  x.v_G_I = Eigen::Vector3d(0.7, -0.3, 0.2);
  x.b_g = Eigen::Vector3d(0.01, -0.02, 0.005);
  x.b_a = Eigen::Vector3d(0.05, 0.02, -0.04);
  return x;
}
Eigen::Matrix<double, 15, 1> imu_diff(const ImuState& a, const ImuState& b) {  // a (-) b in the error state
  Eigen::Matrix<double, 15, 1> d;
  d << jpl_error(a.q_I_G, b.q_I_G), a.p_G_I - b.p_G_I, a.v_G_I - b.v_G_I, a.b_g - b.b_g, a.b_a - b.b_a;
  return d;
}
ImuState imu_plus(const ImuState& x, const Eigen::VectorXd& d) {
  ImuState y = x;
  y.q_I_G = jpl_retract(x.q_I_G, d.segment<3>(0));
  y.p_G_I += d.segment<3>(3);
  y.v_G_I += d.segment<3>(6);
  y.b_g += d.segment<3>(9);
  y.b_a += d.segment<3>(12);
  return y;
}
}  // namespace

TEST(VioPropagation, PhiMatchesFiniteDifferences) {
  for (bool fej : {false, true}) {
    Propagator prop(ImuNoise{}, fej);
    for (int i = 0; i <= 60; ++i) prop.feed(reading(0.005 * i));
    const ImuState x0 = start_state();
    const double t0 = 0.0012, t1 = 0.1037;  // partial first and last intervals
    Matrix15d Phi;
    prop.propagate_mean(x0, x0, t0, t1, &Phi, nullptr);
    const ImuState x1 = prop.propagate_mean(x0, x0, t0, t1, nullptr, nullptr);
    auto f = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
      const ImuState xp = imu_plus(x0, d);
      return imu_diff(prop.propagate_mean(xp, xp, t0, t1, nullptr, nullptr), x1);
    };
    const auto r = test_jacobian(fej ? "Phi (FEJ, fej = estimate)" : "Phi", Phi, f, Eigen::VectorXd::Zero(15),
                                 models::JacobianCheckOptions{}.with_eps(1e-6));
    // The bias-coupling blocks of p and v are first order in w dt (header); all else exact.
    std::printf("%s: max abs err %.2e, rel %.2e\n", r.name.c_str(), r.max_abs_error, r.max_rel_error);
    EXPECT_TRUE(r.ok(1e-6, 2e-5)) << r.report;
  }
}

TEST(VioPropagation, CloneTimeOffsetJacobian) {
  Propagator prop(ImuNoise{}, false);
  for (int i = 0; i <= 60; ++i) prop.feed(reading(0.005 * i));
  std::vector<CameraCalib> cams{CameraCalib{}};
  CameraOptions co;
  State st(0.0, start_state(), cams, {co});
  st.P.setIdentity();
  const double t_cam = 0.1, t_d = 0.0031;
  st.cams[0].t_offset = t_d;
  State s1 = st;
  const Eigen::Vector3d w_hat = prop.propagate(s1, t_cam + t_d);
  const Eigen::MatrixXd J = clone_jacobian(s1, 0, w_hat);
  // Clone pose as a function of the time offset: the IMU pose at t_cam + t_d + delta.
  auto f = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
    const ImuState x = prop.propagate_mean(st.imu, st.imu, 0.0, t_cam + t_d + d(0), nullptr, nullptr);
    Eigen::VectorXd e(6);
    e << jpl_error(x.q_I_G, s1.imu.q_I_G), x.p_G_I - s1.imu.p_G_I;
    return e;
  };
  const auto r = test_jacobian("d_clone_d_time_offset", J.col(s1.time_offset_index(0)), f, Eigen::VectorXd::Zero(1),
                               models::JacobianCheckOptions{}.with_eps(1e-5));
  EXPECT_TRUE(r.ok(1e-6, 1e-4)) << r.report;
  // The augmented covariance (15): the clone block equals J P J^T and is consistent.
  augment_clone(s1, 0, t_cam, w_hat);
  const int ic = s1.clone_index(0);
  EXPECT_LT((s1.P.block(ic, ic, 6, 6) - J * s1.P.topLeftCorner(ic, ic) * J.transpose()).norm(), 1e-12);
  // Marginalization removes exactly that block.
  const Eigen::MatrixXd P_before = s1.P.topLeftCorner(ic, ic);
  marginalize_oldest_clone(s1);
  EXPECT_EQ(s1.size(), ic);
  EXPECT_LT((s1.P - P_before).norm(), 1e-15);
}

// Sampled IMU noise (white + bias random walk at 200 Hz, Table I densities x 20 so that the noise dominates any
// round-off) against the propagated covariance (12) over 1 s.
TEST(VioPropagation, CovarianceMatchesMonteCarlo) {
  ImuNoise noise;
  noise.sigma_g *= 20;
  noise.sigma_wg *= 20;
  noise.sigma_a *= 20;
  noise.sigma_wa *= 20;
  const double rate = 200.0, dt = 1.0 / rate, T = 1.0;
  const int steps = static_cast<int>(T * rate);
  const int runs = 1000;
  const ImuState x0 = start_state();
  Eigen::Matrix<double, 15, 1> sig0;
  sig0 << Eigen::Vector3d::Constant(1e-3), Eigen::Vector3d::Constant(1e-2), Eigen::Vector3d::Constant(1e-2),
      Eigen::Vector3d::Constant(1e-3), Eigen::Vector3d::Constant(1e-2);
  const char* seed_env = std::getenv("COOPNAV_VIO_MC_SEED");  // for exploring other seeds by hand
  models::Rng rng(seed_env ? std::strtoull(seed_env, nullptr, 10) : 2024);
  std::vector<Eigen::Matrix<double, 15, 1>> errors;
  Eigen::MatrixXd P_final;
  for (int k = 0; k < runs; ++k) {
    // truth: initial error from the prior, biases random walk; readings = clean + bias + white noise
    Eigen::VectorXd d0(15);
    for (int i = 0; i < 15; ++i) d0(i) = sig0(i) * rng.normal();
    ImuState truth = imu_plus(x0, d0);
    std::vector<ImuSample> clean(steps + 1), meas(steps + 1);
    std::vector<Eigen::Vector3d> bg(steps + 1), ba(steps + 1);
    for (int i = 0; i <= steps; ++i) {
      clean[i] = reading(i * dt);
      bg[i] = truth.b_g;
      ba[i] = truth.b_a;
      meas[i] = clean[i];
      for (int j = 0; j < 3; ++j) meas[i].w_m(j) += bg[i](j) + noise.sigma_g / std::sqrt(dt) * rng.normal();
      for (int j = 0; j < 3; ++j) meas[i].a_m(j) += ba[i](j) + noise.sigma_a / std::sqrt(dt) * rng.normal();
      for (int j = 0; j < 3; ++j) truth.b_g(j) += noise.sigma_wg * std::sqrt(dt) * rng.normal();
      for (int j = 0; j < 3; ++j) truth.b_a(j) += noise.sigma_wa * std::sqrt(dt) * rng.normal();
    }
    // true motion: the discrete model driven by the clean readings (bias = mean of the interval's biases)
    ImuState xt = imu_plus(x0, d0);
    for (int i = 0; i < steps; ++i) {
      ImuState tmp = xt;
      tmp.b_g = 0.5 * (bg[i] + bg[i + 1]);
      tmp.b_a = 0.5 * (ba[i] + ba[i + 1]);
      const Eigen::Vector3d w = 0.5 * (clean[i].w_m + clean[i + 1].w_m) + tmp.b_g;
      const Eigen::Vector3d a = 0.5 * (clean[i].a_m + clean[i + 1].a_m) + tmp.b_a;
      xt = propagate_imu_step(tmp, tmp, w, a, dt, noise);
    }
    xt.b_g = bg[steps];
    xt.b_a = ba[steps];
    // filter
    Propagator prop(noise, true);
    for (const auto& m : meas) prop.feed(m);
    State st(0.0, x0, {}, {});
    st.P = sig0.array().square().matrix().asDiagonal();
    prop.propagate(st, T);
    errors.push_back(imu_diff(xt, st.imu));
    P_final = st.P;  // identical in every run (same x0 and readings up to noise: Phi depends on them weakly)
  }
  // 1) average NEES inside the two-sided 99 % bounds of runs x 15 dof
  const Eigen::LLT<Eigen::MatrixXd> llt(P_final);
  double nees = 0.0;
  Eigen::Matrix<double, 15, 15> S = Eigen::Matrix<double, 15, 15>::Zero();
  for (const auto& e : errors) {
    nees += e.dot(llt.solve(e));
    S += e * e.transpose();
  }
  nees /= runs;
  S /= runs;
  // Two-sided 99 % bounds (+-2.6 % at 15 x 1000 dof): a 5 % error in Q fails. The filter is ~0.5-1 % conservative
  // here by construction (consecutive readings are averaged, so the interval noises are correlated while Q_d treats
  // them as independent); seeds 1-3 give 14.83-14.92, this seed 14.70.
  const auto b = eval::anees_bounds(15, runs, 0.99);
  std::printf("MC: ANEES %.3f in [%.3f, %.3f]\n", nees, b.lower, b.upper);
  EXPECT_TRUE(b.contains(nees)) << "ANEES " << nees << " not in [" << b.lower << ", " << b.upper << "]";
  // 2) covariance ratio: eigenvalues of L^-1 S L^-T within 1 +- 0.35 (Wishart spread at N = 1000, n = 15: ~0.25)
  const Eigen::MatrixXd L = llt.matrixL();
  const Eigen::MatrixXd W = L.triangularView<Eigen::Lower>().solve(
      L.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd(S)).transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (W + W.transpose()));
  std::printf("MC: eig(P^-1/2 S P^-1/2) in [%.3f, %.3f]\n", es.eigenvalues().minCoeff(), es.eigenvalues().maxCoeff());
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.65) << es.eigenvalues().transpose();
  EXPECT_LT(es.eigenvalues().maxCoeff(), 1.35) << es.eigenvalues().transpose();
  // 3) per-component standard deviations within 12 %
  for (int i = 0; i < 15; ++i) {
    const double ratio = std::sqrt(S(i, i) / P_final(i, i));
    std::printf("%.3f%s", ratio, i == 14 ? "\n" : " ");
    EXPECT_NEAR(ratio, 1.0, 0.12) << "component " << i;
  }
}
