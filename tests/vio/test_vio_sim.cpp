// Simulator: spline derivatives against finite differences, IMU readings integrate back to the trajectory,
// observations reproduce the map through (8)-(9), determinism from seeds.
#include <gtest/gtest.h>

#include "vio_test_data.hpp"

#include <filesystem>

#include "coopnav/vio/camera_model.hpp"
#include "coopnav/vio/propagator.hpp"
#include "coopnav/vio_sim/vio_simulator.hpp"

using namespace coopnav;
using namespace coopnav::vio;
using namespace coopnav::vio_sim;

using vio_test::traj;

TEST(VioSim, SplineDerivativesMatchFiniteDifferences) {
  const std::string path = traj("udel_gore");
  REQUIRE_DATA(path);
  const BsplineSE3 sp(read_tum(path), 0.05);
  const double h = 1e-5;
  for (double t = sp.t_min() + 1.0; t < sp.t_min() + 20.0; t += 1.37) {
    const SplineSample s = sp.evaluate(t), sp1 = sp.evaluate(t + h), sm1 = sp.evaluate(t - h);
    EXPECT_LT((s.v_G_I - (sp1.p_G_I - sm1.p_G_I) / (2 * h)).norm(), 1e-5 * (1 + s.v_G_I.norm()));
    EXPECT_LT((s.a_G_I - (sp1.v_G_I - sm1.v_G_I) / (2 * h)).norm(), 1e-4 * (1 + s.a_G_I.norm()));
    const Eigen::Vector3d w_fd = log_so3(sm1.R_G_I.transpose() * sp1.R_G_I) / (2 * h);  // body rate
    EXPECT_LT((s.w_I - w_fd).norm(), 1e-5 * (1 + s.w_I.norm()));
  }
}

TEST(VioSim, NoiselessImuIntegratesToTruth) {
  const std::string path = traj("MH_05_difficult");
  REQUIRE_DATA(path);
  VioSimConfig cfg;
  cfg.trajectory_path = path;
  cfg.duration = 5.0;
  cfg.noise.sigma_g = cfg.noise.sigma_a = cfg.noise.sigma_wg = cfg.noise.sigma_wa = 0.0;
  cfg.b_g0 = Eigen::Vector3d(0.01, -0.01, 0.02);
  cfg.b_a0 = Eigen::Vector3d(0.1, 0.05, -0.1);
  const VioSimulator sim(cfg);
  Propagator prop(cfg.noise, false);
  for (const auto& m : sim.imu()) prop.feed(m);
  State st(sim.t_start(), sim.truth(sim.t_start()).imu, {}, {});
  prop.propagate(st, sim.t_start() + 3.0);
  const TruthState tr = sim.truth(st.time);
  EXPECT_LT(jpl_error(tr.imu.q_I_G, st.imu.q_I_G).norm(), 1e-4);
  EXPECT_LT((tr.imu.p_G_I - st.imu.p_G_I).norm(), 5e-3);  // 3 s of dead reckoning on the discretized model
  EXPECT_LT((tr.imu.v_G_I - st.imu.v_G_I).norm(), 5e-3);
}

TEST(VioSim, ObservationsFollowTheModelAndAreDeterministic) {
  const std::string path = traj("udel_gore");
  REQUIRE_DATA(path);
  VioSimConfig cfg;
  cfg.trajectory_path = path;
  cfg.duration = 4.0;
  cfg.pixel_sigma = 0.0;
  cfg.seed = 5;
  const VioSimulator a(cfg), b(cfg);
  ASSERT_EQ(a.frames().size(), b.frames().size());
  ASSERT_GT(a.frames().size(), 30u);
  for (std::size_t k = 0; k < a.frames().size(); ++k) {
    ASSERT_EQ(a.frames()[k].observations.size(), b.frames()[k].observations.size());
    EXPECT_EQ(a.frames()[k].observations.size(), 120u);  // Table I
    for (std::size_t i = 0; i < a.frames()[k].observations.size(); ++i)
      EXPECT_EQ(a.frames()[k].observations[i].uv, b.frames()[k].observations[i].uv);
  }
  // With zero pixel noise every observation is (8)-(9) of its map point at the true pose at t_cam + t_offset.
  const auto& f = a.frames()[10];
  const TruthState tr = a.truth(f.t_cam + cfg.camera.t_offset);
  for (const auto& o : f.observations) {
    const auto& cam = cfg.camera;
    const Eigen::Vector2d z = project(tr.imu.q_I_G, tr.imu.p_G_I, cam.q_C_I, cam.p_C_I, cam.model, cam.zeta,
                                      a.map()[o.id]);
    EXPECT_LT((z - o.uv).norm(), 1e-6);
  }
  // different noise seeds give different pixels, the same map
  VioSimConfig c2 = cfg;
  c2.pixel_sigma = 1.0;
  c2.seed = 6;
  const VioSimulator c(c2);
  EXPECT_EQ(c.num_map_points(), a.num_map_points());
  EXPECT_NE(c.frames()[3].observations[0].uv, a.frames()[3].observations[0].uv);
}

TEST(VioSim, FramePoseIsTheCapturePose) {
  const std::string path = traj("udel_gore");
  REQUIRE_DATA(path);
  VioSimConfig cfg;
  cfg.trajectory_path = path;
  cfg.duration = 3.0;
  cfg.pixel_sigma = 0.0;
  cfg.camera.t_offset = 0.013;  // the capture pose is at IMU time t_cam + C_t_I (7)
  const VioSimulator sim(cfg);
  const auto& cam = cfg.camera;
  for (std::size_t k : {0u, 7u, 20u}) {
    const auto& f = sim.frames()[k];
    const TruthState tr = sim.truth(f.t_cam + cam.t_offset);
    EXPECT_LT(jpl_error(tr.imu.q_I_G, sim.frame_pose(k).q_I_G).norm(), 1e-12);
    EXPECT_LT((tr.imu.p_G_I - sim.frame_pose(k).p_G_I).norm(), 1e-12);
    for (const auto& o : f.observations)
      EXPECT_LT((project(sim.frame_pose(k).q_I_G, sim.frame_pose(k).p_G_I, cam.q_C_I, cam.p_C_I, cam.model,
                         cam.zeta, sim.map()[o.id]) - o.uv).norm(), 1e-9);
  }
  EXPECT_THROW(sim.frame_pose(sim.frames().size()), std::out_of_range);
}
