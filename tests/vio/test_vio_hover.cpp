// Where the position inconsistency of MH_05 comes from (docs/VIO.md, "MH_05: a 7 s hover ..."). Seeded Monte
// Carlo over the first 24 s of the simulation (hover 12.0-19.3 s of the spline clock, features return at ~20 s),
// calibration fixed at the truth, FEJ on, no ZUPT (as the paper):
//   1. the dead-reckoning phase is NOT overconfident: at the end of the hover the filter's position and velocity
//      ANEES are inside the 95 % bounds (the propagation, its Q_d and the FEJ are right; see also
//      test_vio_observability.cpp);
//   2. with the SAME features, the same gate and the same information, but the measurement (19) linearized exactly
//      at the truth (r = n + H(x_true) (x_true (-) x_hat), H and the nullspace of H_f at the true clones and the
//      true point), the filter stays consistent after the hover, and its position sigma falls from ~0.5 m to
//      ~0.1 m with the error following it. So that fall is legitimate (the drift of the hover is a function of
//      the velocity, tilt and accelerometer bias, which the returning features make observable). What breaks the
//      real filter is the linearization of (19) around the dead-reckoned window: its velocity error (~0.1 m/s per
//      axis) shifts the clones of the 1.2 s window by as much as the baseline the platform has when it starts
//      moving again, so the triangulated depths and with them H are far off.
// The real filter's post-hover ANEES is printed, not tested (it is the known inconsistency of that variant).
//   3. the fix: with the updates of zero-parallax tracks (ZeroParallaxOptions, feature.hpp; on by default) the
//      filter does not dead-reckon through the hover and stays consistent (Table I, full online calibration).
// COOPNAV_VIO_HOVER_CSV=file writes the per-frame ANEES / RMSE / sigma of both filters (docs/vio/plot_hover.py);
// COOPNAV_VIO_HOVER_RUNS=n changes the number of runs (default 10).
#include <gtest/gtest.h>

#include "vio_test_data.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>

#include "coopnav/eval/metrics.hpp"
#include "coopnav/vio/camera_model.hpp"
#include "coopnav/vio/state_helper.hpp"
#include "coopnav/vio/updater_msckf.hpp"
#include "coopnav/vio_sim/run.hpp"

using namespace coopnav;
using namespace coopnav::vio;
using namespace coopnav::vio_sim;
using vio_test::traj;

namespace {

// MsckfUpdater::update with (19) linearized at the truth: the features the real filter would use (it triangulates
// them from its estimates, same rejections), then r = n + H_x(truth) dx_true, nullspace of H_f(truth), same gate.
void update_exact(State& state, const std::vector<FeatureTrack>& tracks, const MsckfOptions& o,
                  const VioSimulator& sim) {
  const int n = state.size();
  const double s2 = o.pixel_sigma * o.pixel_sigma;
  State truth = state;  // clones at the truth (time offset 0 in the simulator)
  Eigen::VectorXd dx = Eigen::VectorXd::Zero(n);
  for (int k = 0; k < static_cast<int>(truth.clones.size()); ++k) {
    const TruthState t = sim.truth(truth.clones[k].t_cam);
    auto& c = truth.clones[k];
    c.q_I_G = c.q_I_G_fej = t.imu.q_I_G;
    c.p_G_I = c.p_G_I_fej = t.imu.p_G_I;
    const int i = state.clone_index(k);
    dx.segment<3>(i) = jpl_error(c.q_I_G, state.clones[k].q_I_G);
    dx.segment<3>(i + 3) = c.p_G_I - state.clones[k].p_G_I;
  }
  std::vector<Eigen::MatrixXd> Hs;
  std::vector<Eigen::VectorXd> rs;
  int rows = 0;
  for (const auto& tr : tracks) {
    int m = 0;
    for (const auto& ob : tr.obs) m += state.find_clone(ob.t_cam) >= 0 ? 1 : 0;
    if (m < o.min_observations) continue;
    const auto p_f = triangulate(state, tr, o.triangulation);
    Eigen::VectorXd r, r_true;
    Eigen::MatrixXd H_x, H_f;
    if (!p_f || !feature_linear_system(state, tr, *p_f, o.use_fej, r, H_x, H_f)) continue;
    if (!feature_linear_system(truth, tr, sim.map()[tr.id], false, r_true, H_x, H_f)) continue;
    r = r_true + H_x * dx;  // r_true = z - h(truth): the pixel noise
    nullspace_project_givens(H_f, H_x, r);
    Eigen::MatrixXd S = H_x * state.P * H_x.transpose();
    S.diagonal().array() += s2;
    if (!(r.dot(S.llt().solve(r)) < o.chi2_multiplier * chi2_threshold(static_cast<int>(r.size()), o.chi2_confidence)))
      continue;
    rows += static_cast<int>(r.size());
    Hs.push_back(H_x);
    rs.push_back(r);
  }
  if (rows == 0) return;
  Eigen::MatrixXd H(rows, n);
  Eigen::VectorXd r(rows);
  int row = 0;
  for (std::size_t i = 0; i < Hs.size(); ++i) {
    H.middleRows(row, Hs[i].rows()) = Hs[i];
    r.segment(row, rs[i].size()) = rs[i];
    row += static_cast<int>(rs[i].size());
  }
  compress_measurements(H, r);
  ekf_update(state, H, r, s2);
}

struct Acc {  // per-frame sums over runs
  double t = 0, nees_p = 0, nees_v = 0, se_p = 0, var_p = 0;
};

void record(std::vector<Acc>& acc, std::size_t i, const State& s, const VioSimulator& sim) {
  if (acc.size() <= i) acc.resize(i + 1);
  const TruthState tr = sim.truth(s.time);
  const Eigen::Vector3d e_p = tr.imu.p_G_I - s.imu.p_G_I, e_v = tr.imu.v_G_I - s.imu.v_G_I;
  acc[i].t = s.time;
  acc[i].nees_p += e_p.dot(s.P.block<3, 3>(State::kPos, State::kPos).ldlt().solve(e_p));
  acc[i].nees_v += e_v.dot(s.P.block<3, 3>(State::kVel, State::kVel).ldlt().solve(e_v));
  acc[i].se_p += e_p.squaredNorm();
  acc[i].var_p += s.P.block<3, 3>(State::kPos, State::kPos).trace();
}

double mean_over(const std::vector<Acc>& acc, double t0, double t1, int runs, double Acc::*field) {
  double s = 0;
  int n = 0;
  for (const auto& a : acc)
    if (a.t >= t0 && a.t <= t1) s += a.*field / runs, ++n;
  return n ? s / n : 0.0;
}

}  // namespace

TEST(VioHover, DeadReckoningConsistentAndExactLinearizationConsistentAfterwards) {
  const std::string path = traj("MH_05_difficult");
  REQUIRE_DATA(path);
  const char* runs_env = std::getenv("COOPNAV_VIO_HOVER_RUNS");
  const int runs = runs_env ? std::atoi(runs_env) : 10;
  ASSERT_GT(runs, 1);
  std::vector<Acc> real, exact;
  VioOptions opt;
  opt.zupt.enabled = false;
  opt.msckf.zero_parallax.enabled = false;  // the filter as it was (and as OpenVINS): the hover's tracks are dropped
  CameraOptions fixed;
  fixed.estimate_time_offset = fixed.estimate_extrinsics = fixed.estimate_intrinsics = false;
  for (int k = 0; k < runs; ++k) {
    VioSimConfig cfg;
    cfg.trajectory_path = path;
    cfg.duration = 24.0;
    cfg.seed = 100 + k;
    const VioSimulator sim(cfg);
    const State init = make_initial_state(sim, sim.t_start(), {fixed}, InitialSigmas{}, cfg.seed);
    // the real filter
    std::size_t i = 0;
    run_vio(sim, opt, init, [&](const RunRecord&, const State& s) { record(real, i++, s, sim); });
    // the same loop as VioEstimator::feed_frame (no ZUPT) with update_exact
    State st = init;
    Propagator prop(opt.noise, opt.msckf.use_fej);
    for (const auto& m : sim.imu()) prop.feed(m);
    FeatureDatabase db;
    i = 0;
    for (const auto& f : sim.frames()) {
      const double t_imu = f.t_cam + st.cams[0].t_offset;
      if (t_imu <= st.time) continue;
      augment_clone(st, f.cam, f.t_cam, prop.propagate(st, t_imu));
      db.add(f);
      std::vector<FeatureTrack> up = db.take_lost(f.t_cam);
      if (static_cast<int>(st.clones.size()) > opt.max_clones)
        for (auto& tr : db.take_observed_at(st.clones.front().t_cam)) up.push_back(std::move(tr));
      update_exact(st, up, opt.msckf, sim);
      while (static_cast<int>(st.clones.size()) > opt.max_clones) marginalize_oldest_clone(st);
      db.drop_older_than(st.clones.front().t_cam);
      record(exact, i++, st, sim);
    }
  }
  if (const char* csv = std::getenv("COOPNAV_VIO_HOVER_CSV")) {
    std::ofstream out(csv);
    out << "t,anees_pos,anees_vel,rmse_pos,sigma_pos,exact_anees_pos,exact_anees_vel,exact_rmse_pos,exact_sigma_pos\n";
    for (std::size_t j = 0; j < std::min(real.size(), exact.size()); ++j) {
      const Acc &a = real[j], &b = exact[j];
      out << a.t << ',' << a.nees_p / runs << ',' << a.nees_v / runs << ',' << std::sqrt(a.se_p / runs) << ','
          << std::sqrt(a.var_p / runs) << ',' << b.nees_p / runs << ',' << b.nees_v / runs << ','
          << std::sqrt(b.se_p / runs) << ',' << std::sqrt(b.var_p / runs) << '\n';
    }
  }
  const auto b = eval::anees_bounds(3, runs);
  // 1. end of the hover (dead reckoning since ~12 s)
  const double dr_p = mean_over(real, 19.0, 19.6, runs, &Acc::nees_p),
               dr_v = mean_over(real, 19.0, 19.6, runs, &Acc::nees_v);
  const double dr_rmse = std::sqrt(mean_over(real, 19.0, 19.6, runs, &Acc::se_p));
  const double dr_sigma = std::sqrt(mean_over(real, 19.0, 19.6, runs, &Acc::var_p));
  // 2. after the features return
  const double ex_p = mean_over(exact, 21.0, 29.0, runs, &Acc::nees_p),
               ex_v = mean_over(exact, 21.0, 29.0, runs, &Acc::nees_v),
               re_p = mean_over(real, 21.0, 29.0, runs, &Acc::nees_p),
               re_v = mean_over(real, 21.0, 29.0, runs, &Acc::nees_v);
  const double ex_rmse = std::sqrt(mean_over(exact, 21.0, 29.0, runs, &Acc::se_p)),
               ex_sigma = std::sqrt(mean_over(exact, 21.0, 29.0, runs, &Acc::var_p)),
               re_rmse = std::sqrt(mean_over(real, 21.0, 29.0, runs, &Acc::se_p)),
               re_sigma = std::sqrt(mean_over(real, 21.0, 29.0, runs, &Acc::var_p));
  std::printf("%d runs, 95 %% bounds [%.2f, %.2f]\n", runs, b.lower, b.upper);
  std::printf("end of hover (19.0-19.6 s): ANEES pos %.2f vel %.2f, RMSE %.3f m, sigma %.3f m\n", dr_p, dr_v, dr_rmse,
              dr_sigma);
  std::printf("after (21-29 s), (19) at the truth: ANEES pos %.2f vel %.2f, RMSE %.3f m, sigma %.3f m\n", ex_p, ex_v,
              ex_rmse, ex_sigma);
  std::printf("after (21-29 s), the real filter:   ANEES pos %.2f vel %.2f, RMSE %.3f m, sigma %.3f m\n", re_p, re_v,
              re_rmse, re_sigma);
  EXPECT_TRUE(b.contains(dr_p)) << dr_p;
  EXPECT_TRUE(b.contains(dr_v)) << dr_v;
  EXPECT_GT(dr_sigma, 0.3);  // it did dead-reckon (position sigma ~0.5 m)
  EXPECT_TRUE(b.contains(ex_p)) << ex_p;
  EXPECT_TRUE(b.contains(ex_v)) << ex_v;
  EXPECT_LT(ex_sigma, 0.5 * dr_sigma);  // the legitimate fall of sigma once the features return
}

TEST(VioHover, ZeroParallaxPointOnlyForStandstillTracks) {
  std::vector<CameraCalib> cams{CameraCalib{}};
  CameraOptions co;
  ImuState x;
  x.q_I_G = rot_to_jpl(exp_so3(Eigen::Vector3d(0.1, -0.2, 0.3)));
  State s(0.0, x, cams, {co});
  const Eigen::Vector3d p_f(1.0, -0.5, 6.0);
  const auto& cal = s.cams[0];
  auto track_with_baseline = [&](double baseline) {
    s.clones.clear();
    FeatureTrack tr;
    for (int k = 0; k < 6; ++k) {
      Clone c;
      c.t_cam = 0.1 * k;
      c.q_I_G = c.q_I_G_fej = rot_to_jpl(exp_so3(Eigen::Vector3d(0.02 * k, 0.01 * k, -0.03 * k)) * x.R_I_G());
      c.p_G_I = c.p_G_I_fej = Eigen::Vector3d(baseline * k / 5.0, 0.0, 0.0);
      s.clones.push_back(c);
      double depth = 0;
      tr.obs.push_back(TrackObservation{c.t_cam, 0,
                                        project(c.q_I_G, c.p_G_I, cal.q_C_I, cal.p_C_I, cal.model, cal.zeta, p_f,
                                                nullptr, &depth)});
    }
    s.P = Eigen::MatrixXd::Identity(s.size(), s.size());
    return tr;
  };
  ZeroParallaxOptions o;
  // standstill, rotating: a point at o.depth along the first ray, i.e. it projects onto every observation
  const FeatureTrack still = track_with_baseline(0.0);
  const auto p0 = zero_parallax_point(s, still, o);
  ASSERT_TRUE(p0.has_value());
  for (std::size_t k = 0; k < still.obs.size(); ++k) {
    const Clone& c = s.clones[k];
    double depth = 0;
    const Eigen::Vector2d z = project(c.q_I_G, c.p_G_I, cal.q_C_I, cal.p_C_I, cal.model, cal.zeta, *p0, nullptr, &depth);
    EXPECT_LT((z - still.obs[k].uv).norm(), 1e-6);
    if (k == 0) {
      EXPECT_NEAR(depth, o.depth, 1e-9);
    }
  }
  // 30 cm of baseline at 6 m: ~3 deg of parallax, not a standstill
  EXPECT_FALSE(zero_parallax_point(s, track_with_baseline(0.3), o).has_value());
  o.enabled = false;
  EXPECT_FALSE(zero_parallax_point(s, still, o).has_value());
}

// The zero-parallax test is against the pixel noise (issue 16): a standstill track of 13 views with 1 px of noise
// near the image corner, where undistortion stretches the noise, passes it about as often as its 95 % confidence
// says, although its bearings spread by more than 0.3 deg (the fixed angle of before, which dropped most of the
// MH_05 hover's tracks); 20 cm of baseline at 6 m (~1.9 deg, ~15 px) fails it. (A few cm, ~0.5 deg, often
// passes: such a track is also below the triangulation's condition gate, and the nullspace projection (18) takes
// the nominal depth's error out to first order.)
TEST(VioHover, ZeroParallaxTestIsAgainstThePixelNoise) {
  std::vector<CameraCalib> cams{CameraCalib{}};
  ImuState x;
  x.q_I_G = rot_to_jpl(exp_so3(Eigen::Vector3d(0.1, -0.2, 0.3)));
  State s(0.0, x, cams, {CameraOptions{}});
  const auto& cal = s.cams[0];
  // a point at 6 m seen by the first camera at normalized (0.6, 0.4): the image corner region
  const Eigen::Matrix3d R_C_G0 = jpl_to_rot(cal.q_C_I) * x.R_I_G();
  const Eigen::Vector3d p_G_C0 = -R_C_G0.transpose() * cal.p_C_I;
  const Eigen::Vector3d p_f = p_G_C0 + R_C_G0.transpose() * (6.0 * Eigen::Vector3d(0.6, 0.4, 1.0));
  std::mt19937 rng(7);
  std::normal_distribution<double> px(0.0, 1.0);
  auto noisy_track = [&](double baseline) {
    s.clones.clear();
    FeatureTrack tr;
    for (int k = 0; k < 13; ++k) {
      Clone c;
      c.t_cam = 0.1 * k;
      c.q_I_G = c.q_I_G_fej = x.q_I_G;
      c.p_G_I = c.p_G_I_fej = Eigen::Vector3d(baseline * k / 12.0, 0.0, 0.0);
      s.clones.push_back(c);
      double depth = 0;
      const Eigen::Vector2d z =
          project(c.q_I_G, c.p_G_I, cal.q_C_I, cal.p_C_I, cal.model, cal.zeta, p_f, nullptr, &depth);
      tr.obs.push_back(TrackObservation{c.t_cam, 0, z + Eigen::Vector2d(px(rng), px(rng))});
    }
    s.P = Eigen::MatrixXd::Identity(s.size(), s.size());
    return tr;
  };
  auto max_angle_deg = [&](const FeatureTrack& tr) {
    std::vector<Eigen::Vector3d> b;
    for (std::size_t k = 0; k < tr.obs.size(); ++k) {
      const Eigen::Vector2d uv = undistort(cal.model, cal.zeta, tr.obs[k].uv);
      b.push_back((R_C_G0.transpose() * Eigen::Vector3d(uv(0), uv(1), 1.0)).normalized());
    }
    double a = 0;
    for (const auto& d : b) a = std::max(a, std::acos(std::min(1.0, d.dot(b.front()))));
    return a * 180.0 / M_PI;
  };
  const int trials = 400;
  int still_in = 0, still_wide = 0, moving_in = 0;
  for (int i = 0; i < trials; ++i) {
    const FeatureTrack still = noisy_track(0.0);
    still_in += zero_parallax_point(s, still, ZeroParallaxOptions{}).has_value() ? 1 : 0;
    still_wide += max_angle_deg(still) > 0.3 ? 1 : 0;
    moving_in += zero_parallax_point(s, noisy_track(0.20), ZeroParallaxOptions{}).has_value() ? 1 : 0;
  }
  std::printf("standstill: %d / %d pass (%d spread by more than 0.3 deg); 20 cm baseline: %d pass\n", still_in,
              trials, still_wide, moving_in);
  EXPECT_GT(still_in, 0.9 * trials);
  EXPECT_GT(still_wide, 0.5 * trials);
  EXPECT_LT(moving_in, 0.05 * trials);
}

// 3. Table I (full online calibration, FEJ, no ZUPT) with the zero-parallax updates (the default): consistent
// through the hover and after it.
TEST(VioHover, ZeroParallaxUpdatesKeepTheHoverConsistent) {
  const std::string path = traj("MH_05_difficult");
  REQUIRE_DATA(path);
  const int runs = 10;
  std::vector<Acc> acc;
  VioOptions opt;
  opt.zupt.enabled = false;
  for (int k = 0; k < runs; ++k) {
    VioSimConfig cfg;
    cfg.trajectory_path = path;
    cfg.duration = 24.0;
    cfg.seed = 100 + k;
    const VioSimulator sim(cfg);
    const State init = make_initial_state(sim, sim.t_start(), {CameraOptions{}}, InitialSigmas{}, cfg.seed);
    std::size_t i = 0;
    run_vio(sim, opt, init, [&](const RunRecord&, const State& s) { record(acc, i++, s, sim); });
  }
  const auto b = eval::anees_bounds(3, runs);
  const double hover = mean_over(acc, 19.0, 19.6, runs, &Acc::nees_p), after = mean_over(acc, 21.0, 29.0, runs, &Acc::nees_p),
               all = mean_over(acc, 0.0, 1e9, runs, &Acc::nees_p);
  const double rmse_hover = std::sqrt(mean_over(acc, 19.0, 19.6, runs, &Acc::se_p));
  std::printf("zero-parallax updates, %d runs: position ANEES end of hover %.2f, after %.2f, whole %.2f (bounds [%.2f, "
              "%.2f]); RMSE at the end of the hover %.3f m\n", runs, hover, after, all, b.lower, b.upper, rmse_hover);
  EXPECT_TRUE(b.contains(hover)) << hover;
  EXPECT_TRUE(b.contains(after)) << after;
  EXPECT_TRUE(b.contains(all)) << all;
  EXPECT_LT(rmse_hover, 0.1);  // no dead reckoning (0.57 m without, test above)
}
