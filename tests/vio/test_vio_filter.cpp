// The whole MSCKF on simulated data (shortened for CI): NEES consistency over seeded Monte Carlo runs, and
// online calibration from a perturbed start (time offset, extrinsics, intrinsics converge into 3 sigma).
#include <gtest/gtest.h>

#include "vio_test_data.hpp"

#include <cmath>
#include <filesystem>

#include "coopnav/eval/metrics.hpp"
#include "coopnav/vio_sim/run.hpp"

using namespace coopnav;
using namespace coopnav::vio;
using namespace coopnav::vio_sim;

using vio_test::traj;

// Average orientation / position NEES over runs x time inside the 95 % bounds of the average of `runs` 3-dof
// NEES values (Table I parameters, FEJ on, full online calibration from a prior-sampled start).
TEST(VioFilter, ConsistencyMonteCarlo) {
  const std::string path = traj("udel_gore");
  REQUIRE_DATA(path);
  const int runs = 3;
  double nees_o = 0.0, nees_p = 0.0, rmse_o = 0.0, rmse_p = 0.0;
  for (int k = 0; k < runs; ++k) {
    VioSimConfig cfg;
    cfg.trajectory_path = path;
    cfg.duration = 25.0;
    cfg.seed = 100 + k;
    const VioSimulator sim(cfg);
    const State init = make_initial_state(sim, sim.t_start(), {CameraOptions{}}, InitialSigmas{}, cfg.seed);
    const RunResult r = run_vio(sim, VioOptions{}, init);
    ASSERT_GT(r.records.size(), 200u);
    nees_o += r.mean_nees_ori / runs;
    nees_p += r.mean_nees_pos / runs;
    rmse_o += r.rmse_ori_deg / runs;
    rmse_p += r.rmse_pos_m / runs;
    std::printf("run %d: RMSE %.3f deg %.3f m, NEES %.2f %.2f\n", k, r.rmse_ori_deg, r.rmse_pos_m, r.mean_nees_ori,
                r.mean_nees_pos);
  }
  const auto b = eval::anees_bounds(3, runs);
  EXPECT_TRUE(b.contains(nees_o)) << "orientation ANEES " << nees_o << " not in [" << b.lower << ", " << b.upper << "]";
  EXPECT_TRUE(b.contains(nees_p)) << "position ANEES " << nees_p << " not in [" << b.lower << ", " << b.upper << "]";
  EXPECT_LT(rmse_o, 1.0);   // deg over 25 s
  EXPECT_LT(rmse_p, 0.3);   // m
}

TEST(VioFilter, OnlineCalibrationConverges) {
  const std::string path = traj("udel_gore");
  REQUIRE_DATA(path);
  VioSimConfig cfg;
  cfg.trajectory_path = path;
  cfg.duration = 30.0;
  cfg.seed = 42;
  const VioSimulator sim(cfg);
  InitialSigmas s;
  s.t_offset = 0.01;   // 10 ms
  s.ext_theta = 0.02;  // ~1.1 deg
  s.ext_pos = 0.03;    // 3 cm
  s.focal = 5.0;
  s.center = 5.0;
  s.dist = 0.01;
  State init = make_initial_state(sim, sim.t_start(), {CameraOptions{}}, s, 7);
  const CameraCalib& truth = cfg.camera;
  // Force a clearly perturbed start (the draw could be small): at least ~1.5 sigma on the headline parameters.
  init.cams[0].t_offset = truth.t_offset + 1.5 * s.t_offset;
  init.cams[0].zeta(0) = truth.zeta(0) + 1.5 * s.focal;
  init.cams[0].zeta(3) = truth.zeta(3) - 1.5 * s.center;
  init.cams[0].p_C_I = truth.p_C_I + Eigen::Vector3d(1.5, -1.0, 1.0) * s.ext_pos;
  init.cams[0].q_C_I = jpl_retract(truth.q_C_I, Eigen::Vector3d(1.0, 1.5, -1.0) * s.ext_theta);
  auto errors = [&](const State& st) {
    Eigen::VectorXd e(15);
    e << st.cams[0].t_offset - truth.t_offset, jpl_error(truth.q_C_I, st.cams[0].q_C_I),
        truth.p_C_I - st.cams[0].p_C_I, truth.zeta - st.cams[0].zeta;
    return e;
  };
  const Eigen::VectorXd e0 = errors(init);
  const RunResult r = run_vio(sim, VioOptions{}, init);
  const State& st = r.final_state;
  const Eigen::VectorXd e1 = errors(st);
  const int i0 = st.time_offset_index(0);  // calibration block: dt, theta, p, zeta in this order, contiguous
  const Eigen::VectorXd sd = st.P.diagonal().segment(i0, 15).cwiseSqrt();
  std::printf("calib |err| start -> end (3 sigma):\n");
  const char* names[15] = {"dt", "thx", "thy", "thz", "px", "py", "pz", "fx", "fy", "cx", "cy", "d0", "d1", "d2", "d3"};
  for (int i = 0; i < 15; ++i) {
    std::printf("  %-3s %.3e -> %.3e (%.3e)\n", names[i], std::abs(e0(i)), std::abs(e1(i)), 3 * sd(i));
    EXPECT_LT(std::abs(e1(i)), 3.0 * sd(i)) << names[i];
  }
  EXPECT_LT(std::abs(e1(0)), 0.2 * std::abs(e0(0))) << "time offset";
  EXPECT_LT(e1.segment<3>(1).norm(), 0.3 * e0.segment<3>(1).norm()) << "extrinsic rotation";
  EXPECT_LT(e1.segment<3>(4).norm(), 0.5 * e0.segment<3>(4).norm()) << "extrinsic translation";
  EXPECT_LT(e1.segment<4>(7).norm(), 0.3 * e0.segment<4>(7).norm()) << "fx fy cx cy";
  EXPECT_LT(r.rmse_pos_m, 0.5);
}

// Equidistant (fisheye) camera end to end, and a filter with the calibration fixed (not in the state).
TEST(VioFilter, EquidistantCameraAndFixedCalibration) {
  const std::string path = traj("MH_05_difficult");
  REQUIRE_DATA(path);
  for (bool equidistant : {true, false}) {
    VioSimConfig cfg;
    cfg.trajectory_path = path;
    cfg.duration = 12.0;
    cfg.seed = 9;
    if (equidistant) {
      cfg.camera.model = DistortionModel::kEquidistant;
      cfg.camera.zeta << 190.97, 190.97, 254.93, 256.90, 0.0034823, 0.00071503, -0.0020532, 0.00020293;
      cfg.camera.width = cfg.camera.height = 512;
    }
    const VioSimulator sim(cfg);
    CameraOptions co;
    if (!equidistant) co.estimate_time_offset = co.estimate_extrinsics = co.estimate_intrinsics = false;
    const State init = make_initial_state(sim, sim.t_start(), {co}, InitialSigmas{}, 3);
    if (!equidistant) {
      EXPECT_EQ(init.size(), State::kImuSize);
    }
    const RunResult r = run_vio(sim, VioOptions{}, init);
    std::printf("%s: RMSE %.3f deg %.3f m, NEES %.2f %.2f\n", equidistant ? "equidistant, calib online" : "radtan, calib fixed",
                r.rmse_ori_deg, r.rmse_pos_m, r.mean_nees_ori, r.mean_nees_pos);
    EXPECT_LT(r.rmse_ori_deg, 1.0);
    EXPECT_LT(r.rmse_pos_m, 0.3);
    EXPECT_GT(r.features_used, 300);  // ~120 tracks, each used once per window
  }
}

// The zero-velocity detector: at rest in MH_05 (12.5-19 s the platform stands still) and not while flying.
// (Times are spline times, i.e. seconds from the first pose of the file.)
TEST(VioFilter, ZeroVelocityDetection) {
  const std::string path = traj("MH_05_difficult");
  REQUIRE_DATA(path);
  VioSimConfig cfg;
  cfg.trajectory_path = path;
  cfg.duration = 20.0;
  const VioSimulator sim(cfg);
  auto frame_at = [&](double t) {
    const CameraFrame* best = &sim.frames().front();
    for (const auto& f : sim.frames())
      if (std::abs(f.t_cam - t) < std::abs(best->t_cam - t)) best = &f;
    return best;
  };
  int static_hits = 0, moving_hits = 0, n = 0;
  for (double t = 13.0; t < 18.0; t += 0.5, ++n) {
    for (bool moving : {false, true}) {
      const double tt = moving ? t - 6.5 : t;  // 6.5-11 s: flying
      const CameraFrame* f1 = frame_at(tt);
      ASSERT_GT(f1, &sim.frames().front());
      ASSERT_LT(std::abs(f1->t_cam - tt), 0.06);
      const CameraFrame* f0 = f1 - 1;
      const State st = make_initial_state(sim, f1->t_cam, {CameraOptions{}}, InitialSigmas{}, 1, 0.0);
      std::vector<ImuSample> samples;
      for (const auto& s : sim.imu())
        if (s.t > f0->t_cam && s.t <= f1->t_cam) samples.push_back(s);
      const bool at_rest = mean_disparity(*f0, *f1) < ZuptOptions{}.max_disparity &&
                           imu_is_static(st, samples, cfg.noise, ZuptOptions{}.chi2_confidence);
      (moving ? moving_hits : static_hits) += at_rest ? 1 : 0;
    }
  }
  std::printf("ZUPT detector: %d/%d static intervals detected, %d/%d moving intervals (false alarms)\n", static_hits, n,
              moving_hits, n);
  EXPECT_GE(static_hits, n / 3);
  EXPECT_EQ(moving_hits, 0);
}
