// The inertial model of Indelman et al. (IJRR 2012) section 7.2 (common/graph/inertial.hpp) against independent
// references: the strapdown INS against a closed-form coordinated turn (and its convergence order), the error
// model (56)-(57) against the error growth of two nonlinear INS runs, the transition against a long Taylor
// series of exp(A dt), and Q_d against a numerical integration of the Lyapunov equation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "coopnav/graph/inertial.hpp"

using namespace coopnav::graph;

namespace {

constexpr double kDeg = M_PI / 180.0;

/// A level coordinated turn: speed V along the heading, yaw rate w, at a constant altitude (NED D = -100 m).
struct Turn {
  double V = 40.0, w = 0.05;
  NavState at(double t) const {
    NavState s;
    const double psi = w * t;
    s.p = Eigen::Vector3d(V / w * std::sin(psi), V / w * (1.0 - std::cos(psi)), -100.0);
    s.v = Eigen::Vector3d(V * std::cos(psi), V * std::sin(psi), 0.0);
    s.euler = Eigen::Vector3d(0.0, 0.0, psi);
    return s;
  }
  /// What an ideal IMU reads: body rate [0 0 w], specific force C^T (a - g) with a = V w [-sin psi, cos psi, 0].
  ImuReading imu(double t) const {
    const double psi = w * t;
    const Eigen::Vector3d a(-V * w * std::sin(psi), V * w * std::cos(psi), 0.0);
    ImuReading r;
    r.gyro = Eigen::Vector3d(0.0, 0.0, w);
    r.accel = dcm_body_to_ned(at(t).euler).transpose() * (a - kGravityNed);
    return r;
  }
};

/// The INS from the truth at 0 over [0, T] with readings sampled at the middle of each step.
NavState run_ins(const Turn& turn, NavState x, double T, double dt,
                 const Eigen::Vector3d& gyro_error = Eigen::Vector3d::Zero(),
                 const Eigen::Vector3d& accel_error = Eigen::Vector3d::Zero()) {
  const int n = static_cast<int>(std::lround(T / dt));
  for (int k = 0; k < n; ++k) {
    ImuReading r = turn.imu((k + 0.5) * dt);
    r.gyro += gyro_error;
    r.accel += accel_error;
    x = strapdown_step(x, r, dt);
  }
  return x;
}

}  // namespace

TEST(Inertial, StrapdownFollowsACoordinatedTurnWithSecondOrderConvergence) {
  const Turn turn;
  double err[2];
  for (int i = 0; i < 2; ++i) {
    const double dt = i == 0 ? 0.01 : 0.005;
    const NavState x = run_ins(turn, turn.at(0.0), 20.0, dt);
    err[i] = (x.p - turn.at(20.0).p).norm();
    EXPECT_LT(std::abs(x.euler.z() - turn.at(20.0).euler.z()), 1e-10);
    EXPECT_LT((x.v - turn.at(20.0).v).norm(), 1e-5);
  }
  std::printf("coordinated turn, 20 s: position error %.3g m at dt = 0.01 s, %.3g m at 0.005 s\n", err[0], err[1]);
  EXPECT_LT(err[0], 0.05);
  EXPECT_NEAR(err[0] / err[1], 4.0, 0.4);  // second order
}

TEST(Inertial, TransitionIsTheExponentialOfTheErrorDynamics) {
  const Eigen::Matrix3d C = dcm_body_to_ned(Eigen::Vector3d(0.1, -0.2, 0.7));
  const Matrix15d A = error_dynamics(C, Eigen::Vector3d(0.3, -1.2, -9.7));
  const double dt = 0.7;
  Matrix15d series = Matrix15d::Identity(), term = Matrix15d::Identity();
  for (int k = 1; k < 30; ++k) {
    term = term * A * (dt / k);
    series += term;
  }
  EXPECT_LT((error_transition(A, dt) - series).norm(), 1e-12 * series.norm());
  // The blocks of (56): dV' = [f_NED]x dPsi + C db, dPsi' = -C dd.
  const Eigen::Vector3d f_ned = C * Eigen::Vector3d(0.3, -1.2, -9.7), psi(1e-3, -2e-3, 3e-3);
  EXPECT_LT((A.block<3, 3>(3, 6) * psi - f_ned.cross(psi)).norm(), 1e-15);
  EXPECT_LT((A.block<3, 3>(6, 9) + C).norm(), 1e-15);
}

// Two INS runs of the same turn: the truth with an ideal IMU, the estimate started off by X0 and fed readings with
// a drift and bias it does not know. Their difference after T follows Phi X0 to second order in X0.
TEST(Inertial, ErrorModelPredictsTheErrorOfTheNonlinearIns) {
  const Turn turn;
  const double dt = 0.01, T = 10.0;
  const Eigen::Vector3d drift = Eigen::Vector3d(10, -10, 10) * kDeg / 3600.0;  // Table 2, robot II: 10 deg/hr
  const Eigen::Vector3d bias = Eigen::Vector3d(10, 10, -10) * 9.81e-3;         // 10 mg
  NavState est = turn.at(0.0);
  est.p += Eigen::Vector3d(2.0, -1.0, 1.5);
  est.v += Eigen::Vector3d(0.2, 0.1, -0.3);
  const Eigen::Vector3d psi0 = Eigen::Vector3d(1, -1, 2) * 1e-3;
  // C_true = (I + [psi0]x) C_est: the estimate is the truth rotated by -psi0.
  est.euler = euler_of(Eigen::AngleAxisd(-psi0.norm(), psi0.normalized()).toRotationMatrix() *
                       dcm_body_to_ned(turn.at(0.0).euler));
  NavState truth0 = turn.at(0.0);
  truth0.drift = drift;
  truth0.bias = bias;
  const Vector15d X0 = error_state(est, truth0);
  Matrix15d Phi = Matrix15d::Identity();
  const int n = static_cast<int>(std::lround(T / dt));
  for (int k = 0; k < n; ++k) {
    ImuReading r = turn.imu((k + 0.5) * dt);
    r.gyro += drift;
    r.accel += bias;
    // A at the estimate: its attitude at mid-step and its compensated specific force.
    const NavState mid = strapdown_step(est, r, 0.5 * dt);
    Phi = error_transition(error_dynamics(dcm_body_to_ned(mid.euler), r.accel - est.bias), dt) * Phi;
    est = strapdown_step(est, r, dt);
  }
  NavState truthT = run_ins(turn, turn.at(0.0), T, dt);
  truthT.drift = drift;
  truthT.bias = bias;
  const Vector15d XT = error_state(est, truthT);
  const Vector15d predicted = Phi * X0;
  std::printf("after %.0f s: position error %.3f m (predicted %.3f), velocity %.4f m/s (%.4f), attitude %.3g rad (%.3g)\n",
              T, XT.segment<3>(0).norm(), predicted.segment<3>(0).norm(), XT.segment<3>(3).norm(),
              predicted.segment<3>(3).norm(), XT.segment<3>(6).norm(), predicted.segment<3>(6).norm());
  // The tilt error's effect on velocity (A_s dPsi, 10 s x 9.81 m/s^2 x 2.4e-3 rad = 0.24 m/s, 1.2 m) and the bias'
  // (1.7 m/s) must be predicted far better than their size; what is left is second order (dPsi x db: 3e-3 m/s).
  EXPECT_LT((XT.segment<3>(0) - predicted.segment<3>(0)).norm(), 5e-2);
  EXPECT_LT((XT.segment<3>(3) - predicted.segment<3>(3)).norm(), 1e-2);
  EXPECT_LT((XT.segment<3>(6) - predicted.segment<3>(6)).norm(), 1e-6);
  EXPECT_LT((XT.segment<6>(9) - predicted.segment<6>(9)).norm(), 1e-15);
  EXPECT_GT((XT.segment<3>(3) - X0.segment<3>(3)).norm(), 0.5);  // the errors did grow: the test has teeth
}

TEST(Inertial, ProcessNoiseIsTheIntegralOfTheLyapunovEquation) {
  const Eigen::Matrix3d C = dcm_body_to_ned(Eigen::Vector3d(0.05, 0.1, -1.0));
  const Matrix15d A = error_dynamics(C, Eigen::Vector3d(0.5, 0.2, -9.8));
  const ImuNoiseDensity noise{0.01, 0.05};
  const double dt = 0.5;
  // dQ/dt = A Q + Q A^T + G Qc G^T, Q(0) = 0, by RK4 with 2000 steps.
  Matrix15d Qg = Matrix15d::Zero();
  Qg.block<3, 3>(3, 3) = noise.accel * noise.accel * Eigen::Matrix3d::Identity();
  Qg.block<3, 3>(6, 6) = noise.gyro * noise.gyro * Eigen::Matrix3d::Identity();
  const auto f = [&](const Matrix15d& Q) -> Matrix15d { return A * Q + Q * A.transpose() + Qg; };
  Matrix15d Q = Matrix15d::Zero();
  const int n = 2000;
  const double h = dt / n;
  for (int k = 0; k < n; ++k) {
    const Matrix15d k1 = f(Q), k2 = f(Q + 0.5 * h * k1), k3 = f(Q + 0.5 * h * k2), k4 = f(Q + h * k3);
    Q += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  const Matrix15d Qd = error_process_noise(A, C, noise, dt);
  EXPECT_LT((Qd - Q).norm(), 1e-10 * Q.norm());
  EXPECT_GT(Qd(0, 0), 0.0);  // the noise reaches the position through V
}
