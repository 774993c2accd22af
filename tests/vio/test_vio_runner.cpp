// Visual-inertial robots on the runtime every algorithm shares: their frames (data::VisualInertialFrame) go through
// the team runner and the in-process Bus to one "msckf" node each (protocol/msckf_node.hpp), as in the agent
// processes. Reference: each robot's VioEstimator fed by hand straight from its simulator, IMU up to the image's IMU
// time + 20 ms before every image, the way a single-robot MSCKF is driven (no node, no runner, no frames).
#include <gtest/gtest.h>

#include "coopnav/io/scenario.hpp"
#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/protocol/msckf_node.hpp"
#include "coopnav/protocol/team_runner.hpp"
#include "coopnav/sim/simulator.hpp"
#include "coopnav/transport/inprocess_bus.hpp"
#include "coopnav/vio_sim/team.hpp"
#include "vio_test_data.hpp"

using namespace coopnav;

namespace {

std::string scenario(const std::string& name) { return std::string(COOPNAV_SOURCE_DIR) + "/configs/scenarios/" + name; }

/// The team of configs/scenarios/vio_ci.yaml (two robots, 15 s of udel_gore), run 0, shortened to `seconds`.
vio_sim::VioTeam short_team(double seconds) {
  auto s = io::load_vio_scenario(scenario("vio_ci.yaml"));
  s.duration = seconds;
  return vio_sim::make_team(s, 0);
}

struct HandRun {
  std::vector<int> frames;                 ///< indices of the images processed
  std::vector<Eigen::Vector3d> positions;  ///< p_G_I after each
  std::vector<Eigen::Vector4d> orientations;
  Eigen::MatrixXd final_P;
};

HandRun by_hand(const vio_sim::VioSimulator& sim, const vio::VioOptions& options, const vio::State& initial,
                std::size_t frames) {
  vio::VioEstimator est(options, initial);
  HandRun out;
  std::size_t next = 0;
  for (std::size_t k = 0; k < frames; ++k) {
    const auto& f = sim.frames()[k];
    const double t_need = f.t_cam + est.state().cams[f.cam].t_offset;
    if (t_need <= initial.time) continue;
    while (next < sim.imu().size() && sim.imu()[next].t <= t_need + 0.02) est.feed_imu(sim.imu()[next++]);
    est.feed_frame(f);
    out.frames.push_back(static_cast<int>(k));
    out.positions.push_back(est.state().imu.p_G_I);
    out.orientations.push_back(est.state().imu.q_I_G);
  }
  out.final_P = est.state().P;
  return out;
}

/// Every robot's p_G_I, q_I_G after every processed image, from the runner (observer on the msckf nodes).
std::map<int, HandRun> on_runner(const data::RunInput& in) {
  std::map<int, HandRun> out;
  protocol::run_team_in_process(in, protocol::algorithm("msckf"), {}, [&](int id, const protocol::AgentNode& node) {
    const auto& m = dynamic_cast<const protocol::MsckfNode&>(node);
    if (!m.last_frame()) return;
    out[id].frames.push_back(static_cast<int>(m.step() - 1));
    out[id].positions.push_back(m.state().imu.p_G_I);
    out[id].orientations.push_back(m.state().imu.q_I_G);
    out[id].final_P = m.state().P;
  });
  return out;
}

void expect_same(const HandRun& a, const HandRun& b, int id) {
  ASSERT_EQ(a.frames, b.frames) << "robot " << id;
  for (std::size_t k = 0; k < a.frames.size(); ++k) {
    ASSERT_EQ(a.positions[k], b.positions[k]) << "robot " << id << " image " << a.frames[k];  // bit for bit
    ASSERT_EQ(a.orientations[k], b.orientations[k]) << "robot " << id << " image " << a.frames[k];
  }
  EXPECT_EQ(a.final_P, b.final_P) << "robot " << id;
}

}  // namespace

TEST(VioRunner, MsckfNodesOnTheRunnerEqualEachEstimatorFedByHand) {
  REQUIRE_DATA(vio_test::traj("udel_gore"));
  const auto team = short_team(8.0);
  const auto in = vio_sim::run_input(team);
  ASSERT_TRUE(in.visual_inertial());
  ASSERT_EQ(in.num_steps(), team.sims[0].frames().size());
  const auto runner = on_runner(in);
  ASSERT_EQ(runner.size(), team.members.size());
  for (std::size_t i = 0; i < team.members.size(); ++i) {
    const int id = team.members[i].id;
    const auto ref = by_hand(team.sims[i], team.options, team.members[i].initial, team.sims[i].frames().size());
    EXPECT_GT(ref.frames.size(), 60u);
    expect_same(runner.at(id), ref, id);
  }
  // The evaluation path (vio_sim::run_team, used by `coopnav mc`) reports the same poses.
  const auto results = vio_sim::run_team(team);
  for (std::size_t i = 0; i < team.members.size(); ++i) {
    const auto& r = runner.at(team.members[i].id);
    ASSERT_EQ(results[i].records.size(), r.frames.size());
    for (std::size_t k = 0; k < r.frames.size(); ++k) EXPECT_EQ(results[i].records[k].p_est, r.positions[k]);
  }
}

TEST(VioRunner, WhenTheImuArrivesDoesNotChangeTheEstimate) {
  // A node buffers IMU samples and integrates only up to each image's IMU time: all of a robot's IMU delivered
  // with its first frame, or each sample with the first frame after it, gives the estimate of the sliced input.
  REQUIRE_DATA(vio_test::traj("udel_gore"));
  const auto team = short_team(6.0);
  const auto in = vio_sim::run_input(team);
  auto early = in, late = in;
  for (auto& [id, frames] : early.frames) {
    for (std::size_t k = 1; k < frames.size(); ++k) {
      frames[0].imu.insert(frames[0].imu.end(), frames[k].imu.begin(), frames[k].imu.end());
      frames[k].imu.clear();
    }
  }
  for (auto& [id, frames] : late.frames) {
    // Each sample with the first image whose IMU time needs it (t_cam + 0.02 >= t; the time offset starts at 0).
    std::vector<vio::ImuSample> all;
    for (auto& f : frames) {
      all.insert(all.end(), f.imu.begin(), f.imu.end());
      f.imu.clear();
    }
    std::size_t next = 0;
    for (auto& f : frames) {
      while (next < all.size() && all[next].t <= f.image.t_cam + 0.005) f.imu.push_back(all[next++]);
    }
    frames.back().imu.insert(frames.back().imu.end(), all.begin() + static_cast<long>(next), all.end());
  }
  const auto a = on_runner(in), b = on_runner(early);
  for (const auto& [id, run] : a) expect_same(b.at(id), run, id);
  // Starved of the samples between its image and image + 20 ms, the filter integrates less: a different estimate
  // (shows the comparison above can fail).
  const auto c = on_runner(late);
  bool differs = false;
  for (const auto& [id, run] : a) differs = differs || c.at(id).positions != run.positions;
  EXPECT_TRUE(differs);
}

TEST(VioRunner, ARobotWhoseFramesEndLeavesTheTeamAndTheOthersGoOn) {
  REQUIRE_DATA(vio_test::traj("udel_gore"));
  const auto team = short_team(6.0);
  auto in = vio_sim::run_input(team);
  const int shorter = team.members[1].id;
  const std::size_t keep = in.frames.at(shorter).size() / 2;
  in.frames.at(shorter).resize(keep);
  in.leave_step[shorter] = static_cast<long>(keep) + 1;
  const auto r = protocol::run_team_in_process(in, protocol::algorithm("msckf"));
  EXPECT_EQ(r.robots.at(shorter).estimates.size(), keep + 1);  // step 0 and steps 1..keep
  const int other = team.members[0].id;
  EXPECT_EQ(r.robots.at(other).estimates.size(), in.frames.at(other).size() + 1);
  const auto ref = by_hand(team.sims[0], team.options, team.members[0].initial, team.sims[0].frames().size());
  EXPECT_EQ(r.robots.at(other).estimates.back().x.segment<3>(3), ref.positions.back());
  const auto ref_short = by_hand(team.sims[1], team.options, team.members[1].initial, keep);
  EXPECT_EQ(r.robots.at(shorter).estimates.back().x.segment<3>(3), ref_short.positions.back());
  EXPECT_EQ(r.robots.at(shorter).estimates.back().P, ref_short.final_P.topLeftCorner(15, 15));
}

TEST(VioRunner, AFrameOfTheOtherKindIsRefusedByNameAndChangesNothing) {
  REQUIRE_DATA(vio_test::traj("udel_gore"));
  const auto team = short_team(4.0);
  const auto vio_in = vio_sim::run_input(team);
  const sim::Simulator planar(io::load_scenario(scenario("random_8robots.yaml")));
  const auto planar_in = protocol::simulated_run(planar, 0);
  const auto expect_refusal = [](const std::function<void()>& f, const std::string& words) {
    try {
      f();
      ADD_FAILURE() << "no error; expected one naming " << words;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  // The runner: an algorithm on the other kind of input.
  expect_refusal([&] { protocol::run_team_in_process(vio_in, protocol::algorithm("imdcl")); }, "planar");
  expect_refusal([&] { protocol::run_team_in_process(planar_in, protocol::algorithm("msckf")); }, "visual-inertial");
  // A node: the frame of the other kind leaves its estimate as it was.
  transport::InProcessNetwork net;
  auto bus = net.join(team.members[0].id);
  transport::MessageValidator validator(vio_in.description);
  auto msckf = protocol::make_agent_node(protocol::algorithm("msckf"), vio_in.team, vio_in.robots[0], 0, 0.0, *bus,
                                         validator, &vio_in.vio_robots.at(team.members[0].id));
  const auto before = msckf->estimate();
  expect_refusal([&] { msckf->start_frame(planar_in.frame(planar_in.robots[0].id, 0)); }, "planar step");
  EXPECT_EQ(msckf->estimate().x, before.x);
  EXPECT_EQ(msckf->estimate().step, before.step);
  expect_refusal([&] { protocol::make_agent_node(protocol::algorithm("msckf"), vio_in.team, vio_in.robots[0], 0, 0.0,
                                                 *bus, validator); },
                 "no visual-inertial start");
  auto bus2 = net.join(planar_in.robots[0].id);
  transport::MessageValidator v2(planar_in.description);
  auto dr = protocol::make_agent_node(protocol::algorithm("dead_reckoning"), planar_in.team, planar_in.robots[0], 0,
                                      0.0, *bus2, v2);
  const auto dr_before = dr->estimate();
  expect_refusal([&] { dr->start_frame(vio_in.frame(team.members[0].id, 0)); }, "visual-inertial frame");
  EXPECT_EQ(dr->estimate().x, dr_before.x);
  EXPECT_EQ(dr->estimate().step, dr_before.step);
}
