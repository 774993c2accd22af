// CEC-VIO as nodes on the Bus (protocol/cec_vio_node.hpp): three robots and the centre exchange FeatureFrame,
// CecVioState and CecVioCorrection through the team runner, every message through the validation layer and the
// state's wire form (vio_convert.hpp). Reference: vio_sim::run_cec_team, the same math called directly with no
// node, no message and no conversion (itself equal to a brute-force joint MSCKF: test_cec_vio_team.cpp). The two
// must agree to the last bit. Then what a node does with a malformed message: it refuses it, names why, and no
// estimate changes.
#include <gtest/gtest.h>

#include <random>

#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/protocol/algorithm.hpp"
#include "coopnav/protocol/cec_vio_node.hpp"
#include "coopnav/protocol/convert.hpp"
#include "coopnav/protocol/team_runner.hpp"
#include "coopnav/protocol/vio_convert.hpp"
#include "coopnav/transport/inprocess_bus.hpp"
#include "coopnav/vio_sim/team.hpp"
#include "vio_team_compare.hpp"
#include "vio_test_data.hpp"

using namespace coopnav;

namespace {

vio_sim::VioTeam udel_gore(double seconds) {
  auto s = io::load_vio_scenario(std::string(COOPNAV_SOURCE_DIR) + "/configs/scenarios/vio_udel_gore.yaml");
  s.duration = seconds;
  return vio_sim::make_team(s, 0);
}

}  // namespace

TEST(CecVioNodes, ThreeRobotsAndACentreOnTheBusEqualTheInProcessMathBitForBit) {
  REQUIRE_DATA(vio_test::traj("udel_gore"));
  const auto team = udel_gore(4.0);
  ASSERT_EQ(team.members.size(), 3u);
  const auto on_bus = vio_sim::run_team(team, "cec_vio");
  const auto direct = vio_sim::run_cec_team(team);
  int compared = 0, used = 0;
  ASSERT_NO_FATAL_FAILURE(vio_test::expect_bit_equal_runs(team, on_bus, direct, &compared, &used));
  EXPECT_GT(compared, 90);  // 3 robots x ~38 images
  EXPECT_GT(used, 500);     // features were used: the updates happened on both paths
}

// Best-effort QoS: 30 % of the deliveries dropped (seeded). The robots send their step's messages again while they
// wait, the centre answers a repeated message of the step it has done with the correction again: the run is the run
// without loss, bit for bit.
TEST(CecVioNodes, UnderThirtyPercentLossTheRepairsMakeItTheSameRunToTheLastBit) {
  REQUIRE_DATA(vio_test::traj("udel_gore"));
  const auto team = udel_gore(3.0);
  const auto in = vio_sim::run_input(team);
  using Trace = std::map<int, std::vector<std::pair<Eigen::Vector3d, Eigen::MatrixXd>>>;
  const auto run = [&](const protocol::InProcessFaults& faults, long* repair_rounds) {
    Trace t;
    const auto r = protocol::run_team_in_process(in, protocol::algorithm("cec_vio"), faults,
                                                 [&](int id, const protocol::AgentNode& node) {
      const auto& n = dynamic_cast<const protocol::CecVioNode&>(node);
      t[id].emplace_back(n.state().imu.p_G_I, n.state().P);
    });
    *repair_rounds = r.repair_rounds;
    return t;
  };
  long clean_rounds = 0, lossy_rounds = 0;
  const Trace clean = run({}, &clean_rounds);
  protocol::InProcessFaults faults;
  std::mt19937_64 rng(11);
  std::bernoulli_distribution lose(0.3);
  long dropped = 0;
  faults.drop = [&](int, int, std::string_view) { return lose(rng) ? (++dropped, true) : false; };
  faults.max_repair_rounds = 200;
  const Trace lossy = run(faults, &lossy_rounds);
  EXPECT_EQ(clean_rounds, 0);
  EXPECT_GT(lossy_rounds, 10);
  EXPECT_GT(dropped, 50);
  ASSERT_EQ(lossy.size(), 3u);
  for (const auto& [id, steps] : clean) {
    ASSERT_EQ(lossy.at(id).size(), steps.size()) << "robot " << id;
    for (std::size_t k = 0; k < steps.size(); ++k) {
      ASSERT_EQ(lossy.at(id)[k].first, steps[k].first) << "robot " << id << " step " << k + 1;
      ASSERT_EQ(lossy.at(id)[k].second, steps[k].second) << "robot " << id << " step " << k + 1;
    }
  }
}

namespace {

/// One CEC-VIO robot node on a bus, with a rogue participant that can speak as the centre.
struct OneRobot {
  vio_sim::VioTeam team = udel_gore(2.0);
  data::RunInput in = vio_sim::run_input(team);
  transport::InProcessNetwork net;
  std::unique_ptr<transport::InProcessBus> bus = net.join(1), rogue_bus = net.join();
  transport::MessageValidator validator{in.description};
  std::unique_ptr<protocol::CecVioNode> node;
  OneRobot() {
    node = std::make_unique<protocol::CecVioNode>(in.team, 1, in.vio_robots.at(1), 0, *bus, validator);
  }
};

}  // namespace

TEST(CecVioNodes, ARobotRefusesAMalformedOrMismatchedCorrectionAndKeepsItsState) {
  REQUIRE_DATA(vio_test::traj("udel_gore"));
  OneRobot r;
  // Step through images until one is cloned (the filter starts after the first images).
  std::size_t k = 0;
  for (; k < r.in.frames.at(1).size(); ++k) {
    r.node->start_frame(r.in.frame(1, k));
    r.net.run_until_idle();
    if (!r.node->step_done()) break;
  }
  ASSERT_FALSE(r.node->step_done()) << "no image was cloned";
  const vio::State before = r.node->state();
  protocol::StampedPublisher centre(*r.rogue_bus, r.in.team.fusion_center_id);
  auto correction = [&](const vio::State& s) {
    msg::CecVioCorrection c;
    c.target(1);
    c.window(protocol::to_msg(s));
    return c;
  };
  vio::State nan = before;
  nan.imu.p_G_I.x() = std::numeric_limits<double>::quiet_NaN();
  vio::State fewer = before;
  fewer.clones.pop_back();
  fewer.P = before.P.topLeftCorner(fewer.size(), fewer.size());
  vio::State other = before;
  other.clones.back().t_cam += 0.05;
  for (const auto& bad : {nan, fewer, other}) {
    centre.publish(correction(bad), r.node->step(), 0.0);
    r.net.run_until_idle();
    EXPECT_FALSE(r.node->step_done());
  }
  EXPECT_EQ(r.node->rejected_corrections() + r.validator.rejected_total(), 3);
  EXPECT_EQ(r.node->state().P, before.P);
  EXPECT_EQ(r.node->state().imu.p_G_I, before.imu.p_G_I);
  // A correction from someone who is not the centre is ignored; the centre's good one completes the step.
  protocol::StampedPublisher impostor(*r.rogue_bus, 2);
  vio::State moved = before;
  moved.imu.p_G_I.x() += 1.0;
  impostor.publish(correction(moved), r.node->step(), 0.0);
  r.net.run_until_idle();
  EXPECT_FALSE(r.node->step_done());
  centre.publish(correction(moved), r.node->step(), 0.0);
  r.net.run_until_idle();
  EXPECT_TRUE(r.node->step_done());
  EXPECT_EQ(r.node->state().imu.p_G_I, moved.imu.p_G_I);
}

TEST(CecVioNodes, TheCentreRefusesAStateThatDoesNotFitTheRobotAndWaitsForOneThatDoes) {
  REQUIRE_DATA(vio_test::traj("udel_gore"));
  const auto team = udel_gore(2.0);
  data::RunInput in = vio_sim::run_input(team);
  transport::InProcessNetwork net;
  auto centre_bus = net.join(), robot_bus = net.join(1);
  transport::MessageValidator centre_validator{in.description};
  const auto centre = protocol::make_center_node(protocol::algorithm("cec_vio"), {in, 0, 0.0, *centre_bus, centre_validator});
  auto& cec = dynamic_cast<protocol::CecVioCentreNode&>(*centre);
  std::vector<msg::CecVioCorrection> got;
  robot_bus->subscribe<msg::CecVioCorrection>([&](const msg::CecVioCorrection& c) { got.push_back(c); });
  std::map<int, std::unique_ptr<protocol::StampedPublisher>> robots;
  for (const auto& m : team.members) robots[m.id] = std::make_unique<protocol::StampedPublisher>(*robot_bus, m.id);
  auto send = [&](int id, const vio::State& s) {
    msg::FeatureFrame f;
    robots.at(id)->publish(f, 1, 0.0);
    msg::CecVioState st;
    st.window(protocol::to_msg(s));
    robots.at(id)->publish(st, 1, s.time);
    net.run_until_idle();
  };
  vio::State wrong = team.members[0].initial;
  wrong.P = Eigen::MatrixXd::Identity(wrong.size() + 6, wrong.size() + 6);  // P of a state with one more clone
  send(team.members[0].id, wrong);
  send(team.members[1].id, team.members[1].initial);
  send(team.members[2].id, team.members[2].initial);
  EXPECT_EQ(cec.rejected_states(), 1);
  EXPECT_EQ(cec.step(), 0);
  EXPECT_TRUE(got.empty());
  EXPECT_NE(cec.status().find(std::to_string(team.members[0].id)), std::string::npos) << cec.status();
  send(team.members[0].id, team.members[0].initial);
  EXPECT_EQ(cec.step(), 1);
  ASSERT_EQ(got.size(), 3u);  // no image was cloned: every robot gets its state back unchanged
  const vio::State back = protocol::from_msg(got[0].window(), team.members[0].initial);
  EXPECT_EQ(back.P, team.members[0].initial.P);
}
