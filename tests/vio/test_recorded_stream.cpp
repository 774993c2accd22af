// A recorded OpenVINS stream through coopnav's MSCKF (vio_sim/recorded_stream.hpp): the run input carries every
// measurement once and starts where OpenVINS started, the settings are the README's, the evaluation reproduces the
// README's OpenVINS figures from openvins_estimate.csv, state.csv round-trips, and a short run tracks the truth.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>

#include "../support/test_data.hpp"
#include "../support/test_dir.hpp"
#include "coopnav/io/results.hpp"
#include "coopnav/vio_sim/recorded_stream.hpp"
#include "coopnav/vio_sim/vio_simulator.hpp"

namespace fs = std::filesystem;
using namespace coopnav;
using namespace coopnav::vio_sim;

namespace {

fs::path stream_dir(const std::string& name) { return coopnav::test::data_root() / "openvins_streams" / name; }

const datasets::OpenVinsStream* udel_s0() {
  static const std::unique_ptr<datasets::OpenVinsStream> s = [] {
    const fs::path d = stream_dir("udel_gore_s0");
    return datasets::is_openvins_stream(d.string())
               ? std::make_unique<datasets::OpenVinsStream>(datasets::read_openvins_stream(d.string()))
               : nullptr;
  }();
  return s.get();
}

#define REQUIRE_UDEL_S0(var)                          \
  const datasets::OpenVinsStream* var = udel_s0();    \
  COOPNAV_NEEDS_DATA(var, "OpenVINS stream udel_gore_s0 not found at " << stream_dir("udel_gore_s0").string())

/// The first `frames` frames of a stream (truth and OpenVINS estimate cut alike, IMU up to the last frame + 0.2 s).
datasets::OpenVinsStream first_frames(const datasets::OpenVinsStream& s, std::size_t frames) {
  datasets::OpenVinsStream c = s;
  c.frames.resize(frames);
  c.truth.resize(frames);
  if (c.openvins.size() > frames) c.openvins.resize(frames);
  const double end = c.frames.back().t_cam + 0.2;
  while (!c.imu.empty() && c.imu.back().t > end) c.imu.pop_back();
  return c;
}

// The second row of issue 16: extrinsics and intrinsics estimated, from camera.yaml's true values with coopnav's
// default prior; the time offset stays fixed (the evaluation pairs the state's time with the frame's).
TEST(RecordedStream, OnlineCalibrationStartsAtTheTrueValuesWithTheDefaultPrior) {
  REQUIRE_UDEL_S0(s);
  const vio::State fixed = stream_initial_state(*s);
  const vio::State calib = stream_initial_state(*s, true);
  EXPECT_EQ(fixed.size(), vio::State::kImuSize);
  ASSERT_EQ(calib.size(), vio::State::kImuSize + 6 + 8);
  EXPECT_LT(calib.time_offset_index(0), 0);
  EXPECT_EQ(calib.cams[0].q_C_I, s->calibration.cams[0].q_C_I);
  EXPECT_EQ(calib.cams[0].zeta, s->calibration.cams[0].zeta);
  EXPECT_EQ((calib.P.topLeftCorner<15, 15>() - fixed.P).norm(), 0.0);
  const vio_sim::InitialSigmas g;
  const int e = calib.extrinsics_index(0), z = calib.intrinsics_index(0);
  EXPECT_DOUBLE_EQ(calib.P(e, e), g.ext_theta * g.ext_theta);
  EXPECT_DOUBLE_EQ(calib.P(e + 3, e + 3), g.ext_pos * g.ext_pos);
  EXPECT_DOUBLE_EQ(calib.P(z, z), g.focal * g.focal);
  EXPECT_DOUBLE_EQ(calib.P(z + 2, z + 2), g.center * g.center);
  EXPECT_DOUBLE_EQ(calib.P(z + 7, z + 7), g.dist * g.dist);
  EXPECT_EQ(calib.P.topRightCorner(15, 14).norm(), 0.0);
  const auto in = stream_run_input(*s, 1, true);
  EXPECT_EQ(in.vio_robots.at(1).initial.size(), calib.size());
}

TEST(RecordedStream, RunInputCarriesEveryMeasurementOnceFromTheInitialState) {
  REQUIRE_UDEL_S0(s);
  const auto in = stream_run_input(*s, 1);
  ASSERT_TRUE(in.visual_inertial());
  ASSERT_EQ(in.num_steps(), 1702u);
  std::size_t imu = 0, obs = 0;
  double last_t = -1;
  for (std::size_t k = 0; k < in.frames.at(1).size(); ++k) {
    const auto& f = in.frames.at(1)[k];
    EXPECT_EQ(f.image.t_cam, s->frames[k].t_cam);
    EXPECT_EQ(f.image.observations.size(), s->frames[k].observations.size());
    obs += f.image.observations.size();
    for (const auto& m : f.imu) {
      EXPECT_GT(m.t, last_t);
      last_t = m.t;
      // Every sample a frame's propagation needs has arrived with it (the node integrates to t_cam + 0.02 s).
      if (k > 0) {
        EXPECT_GT(m.t, in.frames.at(1)[k - 1].image.t_cam + 0.02);
      }
    }
    imu += f.imu.size();
  }
  EXPECT_EQ(imu, s->imu.size());
  EXPECT_EQ(obs, s->observation_count());
  EXPECT_EQ(in.frames.at(1)[0].image.observations[0].uv, s->frames[0].observations[0].uv);  // raw pixels

  const auto& robot = in.vio_robots.at(1);
  const auto& x0 = robot.initial;
  EXPECT_EQ(x0.time, s->initial.t);
  EXPECT_EQ(x0.imu.q_I_G, s->initial.imu.q_I_G);
  EXPECT_EQ(x0.imu.p_G_I, s->initial.imu.p_G_I);
  EXPECT_EQ(x0.imu.v_G_I, s->initial.imu.v_G_I);
  EXPECT_EQ(x0.size(), vio::State::kImuSize) << "calibration held fixed: no calibration block";
  EXPECT_EQ(x0.P, Eigen::MatrixXd(s->initial_variance.asDiagonal()));
  EXPECT_EQ(x0.cams.at(0).zeta, s->calibration.cams.at(0).zeta);
  EXPECT_EQ(x0.cams.at(0).q_C_I, s->calibration.cams.at(0).q_C_I);
  // The README's estimator settings.
  const auto& o = robot.options;
  EXPECT_EQ(o.max_clones, 12);
  EXPECT_TRUE(o.msckf.use_fej);
  EXPECT_EQ(o.msckf.chi2_multiplier, 1.0);
  EXPECT_EQ(o.msckf.chi2_confidence, 0.95);
  EXPECT_EQ(o.msckf.pixel_sigma, 1.0);
  EXPECT_FALSE(o.zupt.enabled);
  EXPECT_EQ(o.noise.sigma_g, s->calibration.imu_noise.sigma_g);
  EXPECT_EQ(o.noise.gravity, 9.81);
}

// coopnav's evaluation of openvins_estimate.csv gives the figures the README reports for OpenVINS (computed there by
// ov_eval): the error and covariance conventions agree.
TEST(RecordedStream, EvaluationReproducesTheReadmeFiguresOfOpenVins) {
  REQUIRE_UDEL_S0(s);
  const auto ev = evaluate_trajectory(openvins_poses(*s), s->truth);
  ASSERT_EQ(ev.frames.size(), 1702u);
  EXPECT_NEAR(ev.rmse_ori_deg, 0.416, 0.0005);
  EXPECT_NEAR(ev.rmse_pos_m, 0.160, 0.0005);
  EXPECT_NEAR(ev.anees_ori, 1.85, 0.005);
  EXPECT_NEAR(ev.anees_pos, 1.24, 0.005);
  EXPECT_NEAR(ev.bounds.lower, 0.2158, 1e-3);  // chi2_3(0.025), one run
  EXPECT_NEAR(ev.bounds.upper, 9.348, 1e-3);
}

// The yaw / tilt split of the orientation error: an estimate rotated about G's z axis (gravity) from a tilted true
// attitude has only yaw error; rotated about a horizontal G axis, only tilt. Rotations built with Eigen's AngleAxis.
TEST(RecordedStream, OrientationErrorSplitsIntoYawAboutGravityAndTilt) {
  const Eigen::Matrix3d R_G_I = (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 0).normalized()))
                                    .toRotationMatrix();  // IMU to G, tilted
  datasets::StreamState truth;
  truth.imu.q_I_G = vio::rot_to_jpl(R_G_I.transpose());
  const auto estimate_rotated_in_G = [&](double t, const Eigen::Vector3d& axis_G, double angle_rad) {
    PoseWithCovariance e;
    e.t = t;
    const Eigen::Matrix3d R_G_I_est = Eigen::AngleAxisd(angle_rad, axis_G).toRotationMatrix() * R_G_I;
    e.q_I_G = vio::rot_to_jpl(R_G_I_est.transpose());
    return e;
  };
  const double d = M_PI / 180.0;
  std::vector<datasets::StreamState> truths;
  for (double t : {0.0, 1.0, 2.0}) {
    truth.t = t;
    truths.push_back(truth);
  }
  const auto ev = evaluate_trajectory({estimate_rotated_in_G(0.0, Eigen::Vector3d::UnitZ(), 1.0 * d),
                                       estimate_rotated_in_G(1.0, Eigen::Vector3d::UnitX(), 0.5 * d),
                                       estimate_rotated_in_G(2.0, Eigen::Vector3d(0, 3, 4).normalized(), 2.0 * d)},
                                      truths);
  EXPECT_NEAR(std::abs(ev.frames[0].yaw_err_deg), 1.0, 1e-9);
  EXPECT_NEAR(ev.frames[0].tilt_err_deg, 0.0, 1e-6);
  EXPECT_NEAR(ev.frames[1].yaw_err_deg, 0.0, 1e-9);
  EXPECT_GT(ev.frames[0].yaw_err_deg * ev.frames[2].yaw_err_deg, 0.0);  // both rotated positively about G-z
  EXPECT_NEAR(ev.frames[1].tilt_err_deg, 0.5, 1e-9);
  EXPECT_NEAR(std::abs(ev.frames[2].yaw_err_deg), 2.0 * 0.8, 1e-9);  // the axis' G-z component is 4/5
  EXPECT_NEAR(ev.frames[2].tilt_err_deg, 2.0 * 0.6, 1e-9);
  EXPECT_NEAR(ev.rmse_ori_deg * ev.rmse_ori_deg, ev.rmse_yaw_deg * ev.rmse_yaw_deg + ev.rmse_tilt_deg * ev.rmse_tilt_deg,
              1e-12);
  EXPECT_NEAR(ev.rmse_yaw_deg, std::sqrt((1.0 + 0.0 + 1.6 * 1.6) / 3.0), 1e-9);
}

TEST(RecordedStream, EvaluationNamesAnEstimateWithoutTruth) {
  REQUIRE_UDEL_S0(s);
  auto poses = openvins_poses(*s);
  poses[5].t += 0.01;
  try {
    (void)evaluate_trajectory(poses, s->truth);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no ground truth"), std::string::npos) << e.what();
  }
}

// 30 s of udel_gore: coopnav's filter tracks the truth, and its state.csv (the agents' result file) evaluates to the
// same figures as the in-memory records.
TEST(RecordedStream, ShortRunTracksTheTruthAndStateCsvRoundTrips) {
  REQUIRE_UDEL_S0(s);
  const auto cut = first_frames(*s, 300);
  const coopnav::test::TestDir dir("recorded_stream");
  const fs::path csv = dir.path() / "state.csv";
  std::vector<PoseWithCovariance> poses;
  {
    io::StateCsvWriter w(csv, vio::State::kImuSize);
    const auto run = run_stream(cut, [&](const StreamFrameRecord& r) {
      w.write(r.pose.t, r.frame + 1, r.x, r.P);
      poses.push_back(r.pose);
    });
    ASSERT_EQ(run.records.size(), 300u);
    EXPECT_GT(run.ms_per_frame(), 0.0);
    EXPECT_GT(run.records.back().result.msckf.features_used, 10);
  }
  const auto ev = evaluate_trajectory(poses, cut.truth);
  const auto ov = evaluate_trajectory(openvins_poses(cut), cut.truth);
  std::printf("first 30 s: coopnav %.3f deg %.3f m NEES %.2f / %.2f; OpenVINS %.3f deg %.3f m NEES %.2f / %.2f\n",
              ev.rmse_ori_deg, ev.rmse_pos_m, ev.anees_ori, ev.anees_pos, ov.rmse_ori_deg, ov.rmse_pos_m, ov.anees_ori,
              ov.anees_pos);
  EXPECT_LT(ev.rmse_ori_deg, 1.0);
  EXPECT_LT(ev.rmse_pos_m, 0.3);
  EXPECT_TRUE(ev.bounds.contains(ev.anees_ori));
  // Position: the 5 cm prior dominates the first 30 s (both filters' NEES ~0.24, near the lower bound): no lower test.
  EXPECT_LT(ev.anees_pos, ev.bounds.upper);
  const auto back = evaluate_trajectory(read_state_csv_poses(csv), cut.truth);
  EXPECT_NEAR(back.rmse_ori_deg, ev.rmse_ori_deg, 1e-9);
  EXPECT_NEAR(back.rmse_pos_m, ev.rmse_pos_m, 1e-12);
  EXPECT_NEAR(back.anees_ori, ev.anees_ori, 1e-6);
  EXPECT_NEAR(back.anees_pos, ev.anees_pos, 1e-9);
}

}  // namespace
