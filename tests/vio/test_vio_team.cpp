// Teams in one world (VioSimulator::team, vio_sim/team.hpp): a copied trajectory sits where the offset puts it,
// its IMU sees the same motion (a yaw about gravity changes neither body rates nor specific force), all robots
// observe one map (common features have the same ids), and the scenario -> team mapping keeps Table I.
#include <gtest/gtest.h>

#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/vio/camera_model.hpp"
#include "coopnav/vio_sim/team.hpp"
#include "vio_test_data.hpp"

using namespace coopnav;
using namespace coopnav::vio;
using namespace coopnav::vio_sim;
using vio_test::traj;

TEST(VioTeam, OffsetCopySharesTheMapAndTheMotion) {
  const std::string path = traj("MH_05_difficult");
  REQUIRE_DATA(path);
  VioSimConfig a;
  a.trajectory_path = path;
  a.duration = 6.0;
  a.noise.sigma_g = a.noise.sigma_a = a.noise.sigma_wg = a.noise.sigma_wa = 0.0;
  a.pixel_sigma = 0.0;
  a.robot_id = 1;
  VioSimConfig b = a;
  b.robot_id = 2;
  b.world_yaw = 30.0 * M_PI / 180.0;
  b.world_offset = Eigen::Vector3d(2.0, 1.0, 0.5);
  const auto team = VioSimulator::team({a, b});
  ASSERT_EQ(team.size(), 2u);
  const VioSimulator &s1 = team[0], &s2 = team[1];
  // Pose of the copy: p2 = Rz p1 + offset, R2 = Rz R1 (computed here with Eigen's AngleAxis).
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(b.world_yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (double t = s1.t_start(); t < s1.t_end(); t += 0.37) {
    const auto x1 = s1.truth(t).imu, x2 = s2.truth(t).imu;
    EXPECT_LT((x2.p_G_I - (Rz * x1.p_G_I + b.world_offset)).norm(), 1e-9);
    EXPECT_LT((x2.R_I_G().transpose() - Rz * x1.R_I_G().transpose()).norm(), 1e-9);
    EXPECT_LT((x2.v_G_I - Rz * x1.v_G_I).norm(), 1e-9);
  }
  // Noiseless IMU readings are identical: body rates and specific force do not change under a yaw about gravity.
  ASSERT_EQ(s1.imu().size(), s2.imu().size());
  for (std::size_t i = 0; i < s1.imu().size(); i += 50) {
    EXPECT_LT((s1.imu()[i].w_m - s2.imu()[i].w_m).norm(), 1e-9);
    EXPECT_LT((s1.imu()[i].a_m - s2.imu()[i].a_m).norm(), 1e-7);
  }
  // One map; every observation of either robot is the projection of that map point through its own true pose.
  ASSERT_EQ(s1.map().size(), s2.map().size());
  EXPECT_EQ(s1.map(), s2.map());
  std::set<std::size_t> seen1, seen2;
  for (const auto* s : {&s1, &s2}) {
    for (std::size_t k = 0; k < s->frames().size(); k += 7) {
      const auto& f = s->frames()[k];
      const auto tr = s->truth(f.t_cam + s->config().camera.t_offset).imu;
      const auto& cam = s->config().camera;
      for (const auto& o : f.observations) {
        const Eigen::Vector2d z = project(tr.q_I_G, tr.p_G_I, cam.q_C_I, cam.p_C_I, cam.model, cam.zeta, s->map()[o.id]);
        EXPECT_LT((z - o.uv).norm(), 1e-6);
        (s == &s1 ? seen1 : seen2).insert(o.id);
      }
    }
  }
  std::size_t common = 0;
  for (auto id : seen1) common += seen2.count(id);
  EXPECT_GT(common, 20u) << "robots 2 m apart should share map points";
  // A lone robot 2 makes its own map (different from the shared one).
  const VioSimulator alone(b);
  EXPECT_NE(alone.map().size(), s1.map().size());
}

TEST(VioTeam, ScenarioGivesTableIAndIndependentNoise) {
  const std::string path = traj("udel_gore");
  REQUIRE_DATA(path);
  const std::string yaml = "name: t\ntype: vio\nseed: 4\ntrajectory: " + path +
                           "\nduration: 4\nrobots:\n  - id: 3\n  - id: 1\n    offset: {x: 1, yaw_deg: 5}\n";
  const io::VioScenario s = io::parse_vio_scenario(yaml, "t.yaml");
  ASSERT_EQ(s.robot_ids(), (std::vector<int>{1, 3}));
  const VioTeam team = make_team(s, 0);
  const VioOptions& o = team.options;
  EXPECT_EQ(o.max_clones, 12);
  EXPECT_TRUE(o.msckf.use_fej);
  EXPECT_DOUBLE_EQ(o.noise.sigma_g, 1.6968e-4);
  EXPECT_DOUBLE_EQ(o.noise.sigma_wg, 1.9393e-5);
  EXPECT_DOUBLE_EQ(o.noise.sigma_a, 2.0e-3);
  EXPECT_DOUBLE_EQ(o.noise.sigma_wa, 3.0e-3);
  EXPECT_DOUBLE_EQ(o.msckf.pixel_sigma, 1.0);
  EXPECT_FALSE(o.zupt.enabled);
  const auto& c = team.sims[0].config();
  EXPECT_DOUBLE_EQ(c.cam_rate, 10.0);
  EXPECT_DOUBLE_EQ(c.imu_rate, 200.0);
  EXPECT_EQ(c.features_per_frame, 120);
  EXPECT_EQ(team.sims[0].frames().front().observations.size(), 120u);
  // Same run twice: bit-identical; another run: other noise; the two robots: independent noise.
  const VioTeam again = make_team(s, 0), other = make_team(s, 1);
  EXPECT_EQ(team.sims[1].imu()[10].w_m, again.sims[1].imu()[10].w_m);
  EXPECT_NE(team.sims[1].imu()[10].w_m, other.sims[1].imu()[10].w_m);
  const Eigen::Vector3d n0 = team.sims[0].imu()[10].w_m - team.sims[0].truth(team.sims[0].imu()[10].t).imu.b_g;
  const Eigen::Vector3d n1 = team.sims[1].imu()[10].w_m - team.sims[1].truth(team.sims[1].imu()[10].t).imu.b_g;
  EXPECT_GT((n0 - n1).norm(), 1e-7);  // same motion (yaw copy), different noise
  EXPECT_EQ(team.sims[0].map(), team.sims[1].map());
  EXPECT_NE(team.members[0].initial.imu.p_G_I - team.sims[0].truth(team.sims[0].t_start()).imu.p_G_I,
            team.members[1].initial.imu.p_G_I - team.sims[1].truth(team.sims[1].t_start()).imu.p_G_I);
}
