// Observability (FEJ) and long-horizon propagation of the MSCKF, issue 8 (MH_05 hover).
//
// VIO has a 4-dim unobservable subspace: a global translation of every position (IMU, clones, features) and a
// rotation of the whole world about gravity (Hesch, Kottas, Bowman, Roumeliotis, "Consistency analysis and
// improvement of vision-aided inertial navigation", T-RO 2014, eq. (40); Li & Mourikis, IJRR 2013). In the error
// state of quat.hpp (R = Exp(-dtheta) R_hat, dtheta in the IMU frame) a rotation by eps about e_z = G_g/|G_g| gives
//   dtheta = eps R_I_G e_z,  dp = -eps [p]x e_z,  dv = -eps [v]x e_z,  dp_f = -eps [p_f]x e_z,
// and a translation t gives dp = t, dp_f = t (biases and calibration: 0). A consistent (FEJ) filter keeps
//   H_k Phi(k,0) N_0 = 0,
// i.e. (a) the FEJ transition maps the nullspace at the first estimates of one step into the nullspace at the first
// estimates of the next, also across an update that moves the estimate, and (b) every nullspace-projected MSCKF
// Jacobian (19) annihilates the nullspace built at the clones' first estimates. Then (c) an update never adds
// information along N: N^T P^-1 N is unchanged by it. The tests check (a)-(c) on a simulated MH_05 run through its
// 7 s hover (dead reckoning, then large corrections when the features return), and that (a), (b) fail with FEJ off,
// so that they can fail.
//
// Long horizon: the existing Monte Carlo test of the covariance (test_vio_propagation) is 1 s of a synthetic stream
// against the filter's own discrete model. Here the truth is the simulator (B-spline, sampled IMU, bias random
// walks) and the horizon is the 8 s of the MH_05 hover, IMU only: position / velocity / orientation ANEES over
// 50 runs must be inside the 95 % chi-square bounds.
#include <gtest/gtest.h>

#include "vio_test_data.hpp"

#include <cmath>
#include <cstdio>
#include <map>

#include "coopnav/eval/metrics.hpp"
#include "coopnav/vio/state_helper.hpp"
#include "coopnav/vio/updater_msckf.hpp"
#include "coopnav/vio_sim/run.hpp"

using namespace coopnav;
using namespace coopnav::vio;
using namespace coopnav::vio_sim;
using vio_test::traj;

namespace {

const Eigen::Vector3d kEz(0.0, 0.0, 1.0);

/// The 4 unobservable directions of the IMU block (15 x 4) at x: columns 0-2 translation, 3 yaw about gravity.
Eigen::Matrix<double, 15, 4> imu_nullspace(const ImuState& x) {
  Eigen::Matrix<double, 15, 4> N = Eigen::Matrix<double, 15, 4>::Zero();
  N.block<3, 3>(State::kPos, 0).setIdentity();
  N.block<3, 1>(State::kTheta, 3) = x.R_I_G() * kEz;
  N.block<3, 1>(State::kPos, 3) = -skew(x.p_G_I) * kEz;
  N.block<3, 1>(State::kVel, 3) = -skew(x.v_G_I) * kEz;
  return N;
}

/// Nullspace of the whole state (size() x 4): the IMU block at its first estimates (imu_fej, the linearization
/// point of the next propagation), calibration 0, every clone at its first estimates.
Eigen::MatrixXd state_nullspace(const State& s) {
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(s.size(), 4);
  N.topRows(State::kImuSize) = imu_nullspace(s.imu_fej);
  for (int k = 0; k < static_cast<int>(s.clones.size()); ++k) {
    const int i = s.clone_index(k);
    N.block<3, 1>(i, 3) = jpl_to_rot(s.clones[k].q_I_G_fej) * kEz;
    N.block<3, 3>(i + 3, 0).setIdentity();
    N.block<3, 1>(i + 3, 3) = -skew(s.clones[k].p_G_I_fej) * kEz;
  }
  return N;
}

ImuSample reading(double t) {  // a non-trivial IMU stream
  ImuSample s;
  s.t = t;
  s.w_m = Eigen::Vector3d(0.6 * std::sin(1.3 * t), 0.4 * std::cos(2.1 * t), 0.9 + 0.2 * std::sin(0.7 * t));
  s.a_m = Eigen::Vector3d(0.8 * std::sin(3.0 * t), 0.5 + 0.3 * std::cos(t), 9.81 + 0.6 * std::cos(1.7 * t));
  return s;
}

}  // namespace

// (a) Phi(t2, t1) Phi(t1, t0) N(x0) = N(first estimate at t2), with an update between the two propagations that
// moves the estimate by 0.3 m, 0.2 m/s and 3 deg (as after the MH_05 hover). Without FEJ the product leaves N.
TEST(VioObservability, PropagationKeepsNullspaceWithFejOnly) {
  ImuState x0;
  x0.q_I_G = rot_to_jpl(exp_so3(Eigen::Vector3d(0.3, -0.2, 1.0)));
  x0.p_G_I = Eigen::Vector3d(1.0, 2.0, 0.5);
  x0.v_G_I = Eigen::Vector3d(0.7, -0.3, 0.2);
  x0.b_g = Eigen::Vector3d(0.01, -0.02, 0.005);
  x0.b_a = Eigen::Vector3d(0.05, 0.02, -0.04);
  for (bool fej : {true, false}) {
    Propagator prop(ImuNoise{}, fej);
    for (int i = 0; i <= 400; ++i) prop.feed(reading(0.005 * i));
    Matrix15d Phi1, Phi2;
    ImuState fej1, fej2;
    const ImuState x1 = prop.propagate_mean(x0, x0, 0.0, 0.8, &Phi1, nullptr, &fej1);
    ImuState x1u = x1;  // the update: the estimate moves, the first estimate stays
    x1u.q_I_G = jpl_retract(x1.q_I_G, Eigen::Vector3d(0.03, -0.04, 0.05));
    x1u.p_G_I += Eigen::Vector3d(0.3, -0.2, 0.1);
    x1u.v_G_I += Eigen::Vector3d(-0.2, 0.1, 0.05);
    prop.propagate_mean(x1u, fej1, 0.8, 1.9, &Phi2, nullptr, &fej2);
    const Eigen::Matrix<double, 15, 4> N0 = imu_nullspace(x0), N2 = imu_nullspace(fej2);
    const double err = (Phi2 * Phi1 * N0 - N2).norm() / N2.norm();
    std::printf("FEJ %s: |Phi N0 - N2| / |N2| = %.2e\n", fej ? "on " : "off", err);
    if (fej) EXPECT_LT(err, 1e-10);
    else EXPECT_GT(err, 1e-2);  // the test can fail: without FEJ the yaw direction is lost
  }
}

// (b), (c) on a simulated MH_05 run through its hover (6-13 s after the start) and the return of the features.
TEST(VioObservability, MsckfJacobiansAnnihilateNullspaceThroughTheHover) {
  const std::string path = traj("MH_05_difficult");
  REQUIRE_DATA(path);
  VioSimConfig cfg;
  cfg.trajectory_path = path;
  cfg.duration = 24.0;
  cfg.seed = 11;
  const VioSimulator sim(cfg);
  CameraOptions co;  // full online calibration, as the report
  const State init = make_initial_state(sim, sim.t_start(), {co}, InitialSigmas{}, cfg.seed);
  VioOptions opt;
  opt.zupt.enabled = false;                 // dead reckoning through the hover, as the paper:
  opt.msckf.zero_parallax.enabled = false;  // no updates from the standstill's tracks either
  VioEstimator est(opt, init);
  std::map<std::uint64_t, FeatureTrack> shadow;  // every observation, by id (own copy of the tracks)
  std::size_t next_imu = 0;
  double worst_fej = 0.0, worst_nofej = 0.0, worst_info = 0.0, max_move = 0.0;
  int checked = 0, info_checked = 0;
  for (std::size_t fi = 0; fi < sim.frames().size(); ++fi) {
    const auto& f = sim.frames()[fi];
    const double t_need = f.t_cam + est.state().cams[0].t_offset;
    while (next_imu < sim.imu().size() && sim.imu()[next_imu].t <= t_need + 0.02) est.feed_imu(sim.imu()[next_imu++]);
    est.feed_frame(f);
    for (const auto& o : f.observations) {
      auto& tr = shadow[o.id];
      tr.id = o.id;
      tr.obs.push_back(TrackObservation{f.t_cam, f.cam, o.uv});
    }
    if (fi % 3 != 0) continue;
    const State& s = est.state();
    for (const auto& c : s.clones) max_move = std::max(max_move, (c.p_G_I - c.p_G_I_fej).norm());
    const Eigen::MatrixXd N = state_nullspace(s);
    std::vector<FeatureTrack> window;
    for (const auto& [id, tr] : shadow) {
      FeatureTrack w;
      w.id = id;
      for (const auto& o : tr.obs)
        if (s.find_clone(o.t_cam) >= 0) w.obs.push_back(o);
      if (w.obs.size() < 3) continue;
      auto p_f = triangulate(s, w);
      if (!p_f) p_f = zero_parallax_point(s, w, ZeroParallaxOptions{});  // the hover's tracks: checked as well
      if (!p_f) continue;
      for (bool fej : {true, false}) {
        Eigen::VectorXd r;
        Eigen::MatrixXd H_x, H_f;
        if (!feature_linear_system(s, w, *p_f, fej, r, H_x, H_f)) continue;
        nullspace_project_givens(H_f, H_x, r);
        const double e = (H_x * N).norm() / (H_x.norm() * N.norm());
        (fej ? worst_fej : worst_nofej) = std::max(fej ? worst_fej : worst_nofej, e);
        checked += fej ? 1 : 0;
      }
      window.push_back(std::move(w));
    }
    // (c) an extra MSCKF update with the window's tracks leaves the information along N unchanged.
    if (fi % 6 == 0 && !window.empty()) {
      State a = s;
      const Eigen::Matrix4d I0 = N.transpose() * a.P.ldlt().solve(N);
      MsckfOptions with_zp = opt.msckf;
      with_zp.zero_parallax.enabled = true;
      const MsckfStats st = MsckfUpdater(with_zp).update(a, window);
      if (st.features_used > 0) {
        const Eigen::Matrix4d I1 = N.transpose() * a.P.ldlt().solve(N);
        worst_info = std::max(worst_info, (I1 - I0).norm() / I0.norm());
        ++info_checked;
      }
    }
  }
  std::printf("%d feature Jacobians: max |H N|/(|H||N|) FEJ %.2e, no FEJ %.2e; clones moved up to %.2f m from their "
              "first estimates; %d updates: max relative change of N^T P^-1 N %.2e\n",
              checked, worst_fej, worst_nofej, max_move, info_checked, worst_info);
  ASSERT_GT(checked, 1000);
  ASSERT_GT(info_checked, 10);
  EXPECT_GT(max_move, 0.1);        // the run does exercise FEJ points far from the estimates
  EXPECT_LT(worst_fej, 1e-9);      // (b)
  EXPECT_GT(worst_nofej, 1e-4);    // the check can fail: current-estimate Jacobians break (b)
  EXPECT_LT(worst_info, 1e-5);     // (c)
}

// Long-horizon dead reckoning: IMU only through the 8 s of the MH_05 hover, truth from the simulator.
TEST(VioObservability, DeadReckoningThroughTheHoverIsConsistent) {
  const std::string path = traj("MH_05_difficult");
  REQUIRE_DATA(path);
  const int runs = 50;
  const double t_a = 12.0, T = 8.0;  // hover: 12.0-19.3 s of the spline clock
  double nees_th = 0.0, nees_p = 0.0, nees_v = 0.0;
  for (int k = 0; k < runs; ++k) {
    VioSimConfig cfg;
    cfg.trajectory_path = path;
    cfg.duration = t_a + T + 1.0 - 5.8;  // the simulation starts ~5.9 s into the file (1.2 m of travel)
    cfg.seed = 300 + k;
    const VioSimulator sim(cfg);
    ASSERT_LT(sim.t_start(), t_a);
    ASSERT_GT(sim.t_end(), t_a + T);
    CameraOptions fixed;
    fixed.estimate_time_offset = fixed.estimate_extrinsics = fixed.estimate_intrinsics = false;
    InitialSigmas s;  // small prior: the final covariance is dominated by the IMU noise, not the prior
    s.theta = 1e-5;
    s.pos = 1e-4;
    s.vel = 1e-4;
    s.bg = 1e-6;
    s.ba = 1e-5;
    State st = make_initial_state(sim, t_a, {fixed}, s, cfg.seed);
    Propagator prop(ImuNoise{}, true);
    for (const auto& m : sim.imu()) prop.feed(m);
    for (int i = 1; i <= static_cast<int>(T * 10); ++i) prop.propagate(st, t_a + 0.1 * i);  // per image, as the filter
    const TruthState tr = sim.truth(st.time);
    const Eigen::Vector3d e_th = orientation_error(tr.imu, st.imu), e_p = tr.imu.p_G_I - st.imu.p_G_I,
                          e_v = tr.imu.v_G_I - st.imu.v_G_I;
    nees_th += e_th.dot(st.P.block<3, 3>(State::kTheta, State::kTheta).ldlt().solve(e_th)) / runs;
    nees_p += e_p.dot(st.P.block<3, 3>(State::kPos, State::kPos).ldlt().solve(e_p)) / runs;
    nees_v += e_v.dot(st.P.block<3, 3>(State::kVel, State::kVel).ldlt().solve(e_v)) / runs;
  }
  const auto b = eval::anees_bounds(3, runs);
  std::printf("IMU only, %g s of hover, %d runs: ANEES orientation %.2f velocity %.2f position %.2f, bounds [%.2f, "
              "%.2f]\n", T, runs, nees_th, nees_v, nees_p, b.lower, b.upper);
  EXPECT_TRUE(b.contains(nees_th)) << nees_th;
  EXPECT_TRUE(b.contains(nees_v)) << nees_v;
  EXPECT_TRUE(b.contains(nees_p)) << nees_p;
}
