// DISC-VIO as robot nodes on the Bus (protocol/disc_vio_node.hpp): three robots exchange FeatureFrame,
// FeatureRequest and NeighbourReply through the team runner, every message through the validation layer and the
// reply's wire form (vio_convert.hpp). Reference: vio_sim::run_disc_team, the same math called directly with no
// node and no message. Then the faults of the issue: 30 % loss with repairs (the same run, to the last bit), a
// robot killed mid-run and one that leaves (the others go on, consistent), and malformed replies (refused, no
// estimate changes).
#include <gtest/gtest.h>

#include <random>

#include "coopnav/eval/metrics.hpp"
#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/protocol/algorithm.hpp"
#include "coopnav/protocol/disc_vio_node.hpp"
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

/// What a node run gives per robot: the record of every image (errors and NEES against the truth) and the
/// filter's covariance after it.
struct NodeRun {
  std::map<int, std::vector<vio_sim::RunRecord>> records;
  std::map<int, std::vector<Eigen::MatrixXd>> P;
  std::map<int, std::vector<long>> replies;  ///< the node's replies received so far, after each image
  std::map<int, long> skipped_absent, skipped_out_of_range;  ///< the node's counts after its last image
  protocol::TeamRunResult result;
};

NodeRun run_nodes(const vio_sim::VioTeam& team, const data::RunInput& in, const protocol::InProcessFaults& faults) {
  NodeRun out;
  std::map<int, std::size_t> index;
  std::vector<vio_sim::FrameEvaluator> evaluate;
  for (std::size_t i = 0; i < team.members.size(); ++i) {
    index[team.members[i].id] = i;
    evaluate.emplace_back(team.sims[i]);
  }
  out.result = protocol::run_team_in_process(in, protocol::algorithm("disc_vio"), faults,
                                             [&](int id, const protocol::AgentNode& node) {
    const auto& n = dynamic_cast<const protocol::DiscVioNode&>(node);
    if (!n.last_frame()) return;
    out.records[id].push_back(evaluate[index.at(id)].record(static_cast<int>(n.step() - 1), n.state(), *n.last_frame()));
    out.P[id].push_back(n.state().P);
    out.replies[id].push_back(n.totals().replies);
    out.skipped_absent[id] = n.skipped_absent();
    out.skipped_out_of_range[id] = n.skipped_out_of_range();
  });
  return out;
}

}  // namespace

TEST(DiscVioNodes, ThreeRobotsOnTheBusEqualTheInProcessMathBitForBit) {
  REQUIRE_DATA(vio_test::traj("udel_gore"));
  const auto team = udel_gore(6.0);
  ASSERT_EQ(team.members.size(), 3u);
  const auto on_bus = vio_sim::run_team(team, "disc_vio");
  std::vector<vio_sim::DiscRobotStats> stats;
  const auto direct = vio_sim::run_disc_team(team, {}, &stats);
  const auto alone = vio_sim::run_team(team, "msckf");
  int compared = 0, used = 0, differs_from_alone = 0;
  ASSERT_NO_FATAL_FAILURE(vio_test::expect_bit_equal_runs(team, on_bus, direct, &compared, &used));
  for (std::size_t i = 0; i < direct.size(); ++i) {
    differs_from_alone += on_bus[i].final_state.P != alone[i].final_state.P;
    // The robots did cooperate: replies came and common features entered CI updates.
    EXPECT_GT(stats[i].totals.replies, 20) << "robot " << team.members[i].id;
    EXPECT_GT(stats[i].totals.common_used, 20) << "robot " << team.members[i].id;
  }
  EXPECT_GT(compared, 150);  // 3 robots x ~58 images
  EXPECT_EQ(differs_from_alone, 3);
}

// The CI options of the scenario's disc_vio: section (weights, neighbour_weight) reach every node: the nodes equal
// run_disc_team with the team's options bit for bit, and the options mattered (the run differs from the default's).
TEST(DiscVioNodes, TheScenariosCiWeightsReachTheNodesAndTheyEqualTheInProcessMathBitForBit) {
  REQUIRE_DATA(vio_test::traj("udel_gore"));
  for (const auto& [weights, neighbour_weight] : {std::pair<std::string, double>{"trace", 0.008}, {"fixed", 0.02}}) {
    SCOPED_TRACE("weights " + weights + ", neighbour_weight " + std::to_string(neighbour_weight));
    auto s = io::load_vio_scenario(std::string(COOPNAV_SOURCE_DIR) + "/configs/scenarios/vio_udel_gore.yaml");
    s.duration = 3.0;
    s.disc_weights = weights;
    s.disc_neighbour_weight = neighbour_weight;
    const auto team = vio_sim::make_team(s, 0);
    EXPECT_EQ(team.disc.ci.weighting,
              weights == "trace" ? vio::CiWeighting::kTraceOptimal : vio::CiWeighting::kFixed);
    const auto on_bus = vio_sim::run_team(team, "disc_vio");
    std::vector<vio_sim::DiscRobotStats> stats;
    const auto direct = vio_sim::run_disc_team(team, team.disc, &stats);
    const auto paper = vio_sim::run_disc_team(team, {});  // fixed weights of 0.008
    int compared = 0, used = 0, differs = 0;
    ASSERT_NO_FATAL_FAILURE(vio_test::expect_bit_equal_runs(team, on_bus, direct, &compared, &used));
    for (std::size_t i = 0; i < direct.size(); ++i) {
      differs += direct[i].final_state.P != paper[i].final_state.P;
      const auto& t = stats[i].totals;
      EXPECT_GT(t.common_used, 5) << "robot " << team.members[i].id;
      if (weights == "fixed") {  // ω_i = 1 − L ω_j with this ω_j
        EXPECT_NEAR(t.omega_i_sum, t.ci_updates - neighbour_weight * t.neighbour_terms, 1e-9 * t.ci_updates);
      }
    }
    EXPECT_GT(compared, 60);
    EXPECT_EQ(differs, 3) << "the scenario's CI options changed nothing";
  }
}

namespace {

/// Robots 1..n of vio_udel_gore_team8 (offset copies of one trajectory, 1.4-3.2 m apart), the first `seconds`,
/// with the communication graph of the scenario's disc_vio section.
vio_sim::VioTeam team8(int n, double seconds, const std::string& graph, double range_m) {
  auto s = io::load_vio_scenario(std::string(COOPNAV_SOURCE_DIR) + "/configs/scenarios/vio_udel_gore_team8.yaml");
  s.robots.resize(static_cast<std::size_t>(n));
  s.duration = seconds;
  s.disc_graph = graph;
  s.disc_range_m = range_m;
  return vio_sim::make_team(s, 0);
}

}  // namespace

// Five robots (a ring of three would be all-to-all) in a ring and in a range graph whose links come and go: the
// nodes hear and ask only the neighbours linked at that step (CommLinks, the one decision of run_disc_team), count
// the others out of range and never wait for them. The radio is cut for real: every DISC-VIO delivery between two
// robots unlinked at that step is dropped, with no repair rounds, so a node that waited for an unlinked neighbour
// would stall the step. The run still equals run_disc_team bit for bit, skip counts included.
TEST(DiscVioNodes, RingAndRangeGraphsOfFiveRobotsEqualTheInProcessMathAndNeverWaitForTheUnlinked) {
  REQUIRE_DATA(vio_test::traj("udel_gore"));
  for (const auto& [graph, range_m] : {std::pair<std::string, double>{"ring", 5.0}, {"range", 2.0}}) {
    SCOPED_TRACE("graph " + graph);
    const auto team = team8(5, 3.0, graph, range_m);
    ASSERT_EQ(team.members.size(), 5u);
    std::vector<vio_sim::DiscRobotStats> stats;
    const auto direct = vio_sim::run_disc_team(team, {}, &stats);
    const auto in = vio_sim::run_input(team);
    ASSERT_TRUE(in.team.comm);
    const vio::CommLinks links = vio_sim::comm_links(team);
    long current_step = 1, cut = 0;
    protocol::InProcessFaults faults;
    faults.drop = [&](int from, int to, std::string_view topic) {
      const bool drop = topic.find("Heartbeat") == std::string_view::npos && !links.linked(current_step, from, to);
      cut += drop;
      return drop;
    };
    faults.after_delivery = [&](long step, transport::InProcessNetwork&, const std::map<int, protocol::AgentNode*>&) {
      current_step = step + 1;
    };
    const NodeRun run = run_nodes(team, in, faults);
    long links_used = 0, frames = 0, out_of_range = 0, common_used = 0;
    for (std::size_t i = 0; i < team.members.size(); ++i) {
      const int id = team.members[i].id;
      const auto& recs = run.records.at(id);
      const auto& ref = direct[i].records;
      ASSERT_EQ(recs.size(), ref.size()) << "robot " << id;
      for (std::size_t k = 0; k < ref.size(); ++k) {
        ASSERT_EQ(recs[k].frame, ref[k].frame);
        ASSERT_EQ(recs[k].p_est, ref[k].p_est) << "robot " << id << " frame " << ref[k].frame;
        ASSERT_EQ(recs[k].q_est.coeffs(), ref[k].q_est.coeffs()) << "robot " << id << " frame " << ref[k].frame;
        ASSERT_EQ(recs[k].nees_pos, ref[k].nees_pos) << "robot " << id << " frame " << ref[k].frame;
        ASSERT_EQ(recs[k].features_used, ref[k].features_used) << "robot " << id << " frame " << ref[k].frame;
      }
      EXPECT_EQ(run.P.at(id).back(), direct[i].final_state.P) << "robot " << id;
      EXPECT_EQ(run.skipped_out_of_range.at(id), stats[i].skipped_out_of_range) << "robot " << id;
      EXPECT_EQ(run.skipped_absent.at(id), stats[i].skipped_absent) << "robot " << id;
      links_used += stats[i].links;
      frames += stats[i].frames;
      out_of_range += stats[i].skipped_out_of_range;
      common_used += stats[i].totals.common_used;
    }
    // The graph mattered: fewer links than all-to-all, messages cut, and still cooperation.
    EXPECT_GT(cut, 100);
    EXPECT_LT(links_used, frames * 4);
    EXPECT_GT(common_used, 20);
    if (graph == "ring") {
      EXPECT_EQ(links_used, frames * 2);  // each robot the previous and the next id, at every image
    } else {
      EXPECT_GT(links_used, frames * 1);
      EXPECT_GT(out_of_range, 0) << "no neighbour of a common feature was ever out of range";
    }
    std::printf("[figure] disc_vio nodes, 5 robots, graph %s (range_m %.1f): %ld links over %ld robot-images "
                "(all-to-all %ld), %ld neighbours skipped out of range, %ld deliveries cut, %ld common features used\n",
                graph.c_str(), range_m, links_used, frames, frames * 4, out_of_range, cut, common_used);
  }
}

TEST(DiscVioNodes, UnderThirtyPercentLossTheRepairsMakeItTheSameRunToTheLastBit) {
  REQUIRE_DATA(vio_test::traj("udel_gore"));
  const auto team = udel_gore(4.0);
  const auto in = vio_sim::run_input(team);
  const NodeRun clean = run_nodes(team, in, {});
  protocol::InProcessFaults faults;
  std::mt19937_64 rng(7);
  std::bernoulli_distribution lose(0.3);
  long dropped = 0, passed = 0;
  faults.drop = [&](int, int, std::string_view) {
    const bool d = lose(rng);
    (d ? dropped : passed) += 1;
    return d;
  };
  faults.max_repair_rounds = 200;
  const NodeRun lossy = run_nodes(team, in, faults);
  EXPECT_GT(dropped, 200);
  EXPECT_NEAR(static_cast<double>(dropped) / static_cast<double>(dropped + passed), 0.3, 0.05);
  EXPECT_GT(lossy.result.repair_rounds, 20);
  for (const auto& [id, recs] : clean.records) {
    ASSERT_EQ(lossy.records.at(id).size(), recs.size()) << "robot " << id;
    for (std::size_t k = 0; k < recs.size(); ++k) {
      ASSERT_EQ(lossy.records.at(id)[k].p_est, recs[k].p_est) << "robot " << id << " image " << recs[k].frame;
      ASSERT_EQ(lossy.P.at(id)[k], clean.P.at(id)[k]) << "robot " << id << " image " << recs[k].frame;
    }
    EXPECT_GT(clean.replies.at(id).back(), 10) << "robot " << id;
  }
}

namespace {

/// The mean position NEES of a robot's images from `from` on, and the 99 % two-sided bound of such a mean if the
/// filter were consistent (3 dof, frames treated as independent: loose, but an overconfident filter is far above).
void expect_consistent_after(const std::vector<vio_sim::RunRecord>& recs, int from, int robot) {
  double sum = 0.0;
  int n = 0;
  for (const auto& r : recs) {
    if (r.frame < from) continue;
    sum += r.nees_pos;
    ++n;
  }
  ASSERT_GT(n, 10) << "robot " << robot;
  const auto bounds = eval::anees_bounds(3, n, 0.99);
  EXPECT_LT(sum / n, bounds.upper) << "robot " << robot << " after image " << from;
}

}  // namespace

TEST(DiscVioNodes, ARobotKilledOrLeavingMidRunIsNoLongerAskedAndTheOthersGoOnConsistent) {
  REQUIRE_DATA(vio_test::traj("udel_gore"));
  const auto team = udel_gore(8.0);
  for (const bool killed : {true, false}) {
    SCOPED_TRACE(killed ? "robot 3 killed at step 40" : "robot 3 leaves at step 40");
    auto in = vio_sim::run_input(team);
    protocol::InProcessFaults faults;
    if (killed) {
      faults.death = protocol::InProcessFaults::Death{40, 3, 1, {1}, {}};  // its frame out, its request to robot 1 only
    } else {
      in.leave_step[3] = 40;
    }
    const NodeRun run = run_nodes(team, in, faults);
    for (int id : {1, 2}) {
      const auto& recs = run.records.at(id);
      ASSERT_EQ(recs.back().frame + 1, static_cast<int>(team.sims[static_cast<std::size_t>(id - 1)].frames().size()))
          << "robot " << id << " did not finish";
      // Robots 1 and 2 still exchange replies after robot 3 has gone.
      const auto& rep = run.replies.at(id);
      EXPECT_GT(rep.back(), rep[rep.size() - 20]) << "robot " << id;
      expect_consistent_after(recs, 40, id);
    }
    EXPECT_LE(run.records.at(3).back().frame, 39);
  }
}

namespace {

/// Robot 1's node alone on a bus with a stand-in for robot 2 that reports observing every feature robot 1 sees,
/// so that robot 1 asks it about its common features.
struct OneRobotAndAStandIn {
  vio_sim::VioTeam team = udel_gore(3.0);
  data::RunInput in = vio_sim::run_input(team);
  transport::InProcessNetwork net;
  std::unique_ptr<transport::InProcessBus> bus = net.join(1), other = net.join(2);
  transport::MessageValidator validator{in.description};
  std::unique_ptr<protocol::DiscVioNode> node;
  protocol::StampedPublisher robot2{*other, 2}, robot3{*other, 3};
  std::vector<msg::FeatureRequest> asked;
  OneRobotAndAStandIn() {
    node = std::make_unique<protocol::DiscVioNode>(in.team, 1, in.vio_robots.at(1), 0, *bus, validator,
                                                   vio::DiscOptions{in.vio_robots.at(1).options.msckf, {}, vio::CiSchedule::kPerImage});
    other->subscribe<msg::FeatureRequest>([&](const msg::FeatureRequest& r) { asked.push_back(r); });
    robot3.publish(msg::Heartbeat{}, 0, 0.0);
    msg::Heartbeat gone;
    gone.role(msg::AGENT);
    gone.done(true);
    robot3.publish(gone, 1, 0.0);  // robot 3 is not in this test
    net.run_until_idle();
  }
  /// Steps robot 1 until it asks robot 2 something; false if it never does.
  bool step_until_asked() {
    for (std::size_t k = static_cast<std::size_t>(node->step()); k < in.frames.at(1).size(); ++k) {
      const auto f = in.frame(1, k);
      node->start_frame(f);
      msg::FeatureFrame mine;
      for (const auto& o : std::get<data::VisualInertialFrame>(f).image.observations) {
        msg::FeatureObservation m;
        m.feature_id(o.id);
        mine.features().push_back(m);
      }
      mine.imaged(true);
      mine.oldest_clone(node->state().clones.empty() ? 0.0 : node->state().clones.front().t_cam);
      robot2.publish(mine, node->step(), std::get<data::VisualInertialFrame>(f).image.t_cam);
      net.run_until_idle();
      if (!node->step_done()) return true;
      asked.clear();
    }
    return false;
  }
};

}  // namespace

TEST(DiscVioNodes, ARobotRefusesAMalformedReplyAndUsesItsFeaturesWithoutIt) {
  REQUIRE_DATA(vio_test::traj("udel_gore"));
  // Reference: robot 2 answers with an empty reply (it holds none of the features). Each malformed reply must be
  // refused, count as no reply and change nothing: the same state after the step as the reference.
  OneRobotAndAStandIn honest;
  ASSERT_TRUE(honest.step_until_asked());
  const long step = honest.node->step();
  msg::NeighbourReply empty;
  empty.requester(1);
  honest.robot2.publish(empty, step, 0.0);
  honest.net.run_until_idle();
  ASSERT_TRUE(honest.node->step_done());
  const auto spoil = [](int kind, vio::NeighbourReply good) {
    switch (kind) {
      case 0: good.P(0, 0) = std::numeric_limits<double>::quiet_NaN(); break;       // not finite
      case 1: good.tracks[0].id += 123456789; break;                               // a feature not asked
      case 2: good.tracks[0].obs[0].t_cam -= 0.5; break;                           // at a clone it does not send
      case 3: good.P = Eigen::MatrixXd::Identity(3, 3); break;                     // P of the wrong size
      case 4: good.P(0, 1) = 1.0; break;                                           // not symmetric
      case 5: good.clones.push_back(good.clones[0]); good.P = Eigen::MatrixXd::Identity(good.P.rows() + 6, good.P.rows() + 6); break;  // clones not increasing
    }
    auto m = protocol::to_msg(good);
    if (kind == 6) m.clone_poses().pop_back();  // wire sizes
    return m;
  };
  for (int kind = 0; kind <= 6; ++kind) {
    SCOPED_TRACE("malformed reply " + std::to_string(kind));
    OneRobotAndAStandIn attacked;
    ASSERT_TRUE(attacked.step_until_asked());
    ASSERT_EQ(attacked.node->step(), step);
    ASSERT_FALSE(attacked.asked.empty());
    const auto ask = attacked.asked.back().asks().front();
    vio::NeighbourReply good;  // well formed: one clone and the asked feature observed at it
    good.robot = 2;
    good.cams = attacked.node->state().cams;
    for (int c = 0; c < attacked.node->state().num_cams(); ++c) good.cam_options.push_back(attacked.node->state().cam_options(c));
    good.clones = {attacked.node->state().clones.back()};
    good.tracks = {{ask.feature_id(), {{good.clones[0].t_cam, 0, Eigen::Vector2d(300, 200)}}}};
    const int d = vio::reply_covariance_size(good.cam_options, 1);
    good.P = Eigen::MatrixXd::Identity(d, d) * 1e-4;
    auto bad = spoil(kind, good);
    bad.requester(1);
    attacked.robot2.publish(bad, step, 0.0);
    attacked.net.run_until_idle();
    EXPECT_EQ(attacked.node->rejected_messages() + static_cast<long>(attacked.validator.rejected_total()), 1);
    if (attacked.validator.rejected_total() > 0) {
      // Refused by the validation layer (wire form): as if it had not arrived; the robot still waits, and the
      // stand-in's (empty) answer to a repair completes the step.
      EXPECT_FALSE(attacked.node->step_done());
      attacked.robot2.publish(empty, step, 0.0);
      attacked.net.run_until_idle();
    }
    EXPECT_TRUE(attacked.node->step_done());  // refused by the node: no reply, the step goes on without it
    EXPECT_EQ(attacked.node->state().P, honest.node->state().P);
    EXPECT_EQ(attacked.node->state().imu.p_G_I, honest.node->state().imu.p_G_I);
  }
}
