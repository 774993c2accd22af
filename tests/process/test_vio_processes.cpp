// Cooperative VIO as processes under a fault: the CEC-VIO centre (coopnav-fusion-center --algorithm cec_vio) is
// SIGKILLed mid-run. Every robot must finish its run, say in its log that the centre is lost, have equalled the
// in-process team (vio_sim::run_team "cec_vio") up to the kill, and go on from there as an independent MSCKF from its
// last state: its estimates then leave the cooperative ones but stay consistent with the truth. DISC-VIO likewise
// with an agent killed, and on a range graph of four agents (equal to the in-process math bit for bit).
#include "process_test_support.hpp"

#include <sstream>

#include "../support/test_data.hpp"
#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/vio_sim/evaluation.hpp"
#include "coopnav/vio_sim/team.hpp"

using namespace coopnav;

TEST(VioProcessFaults, CecVioCentreKilledRobotsGoOnAsIndependentFilters) {
  const auto traj = test::data_root() / "trajectories" / "udel_gore.txt";
  COOPNAV_NEEDS_DATA(std::filesystem::exists(traj), "trajectory data absent: " << traj.string());
  const test::TestDir out_dir("mp_cec_centre_kill");
  const std::filesystem::path& out = out_dir;
  process::LaunchSpec spec;
  spec.bin_dir = std::string(COOPNAV_BINARY_DIR) + "/bin";
  spec.scenario = test::scenario_path("vio_ci.yaml");
  spec.algorithm = "cec_vio";
  spec.robots = {1, 2};
  spec.fusion_center = true;
  spec.out_dir = out;
  spec.domain = test::private_domain(41);
  spec.log_level = "info";
  spec.timeout = std::chrono::seconds(120);
  spec.kill_center = true;
  spec.kill_at_step = 60;
  const auto team = vio_sim::make_team(io::load_vio_scenario(spec.scenario), 0);
  const long frames = static_cast<long>(team.sims.front().frames().size());
  const auto result = process::launch_team(spec, frames);
  ASSERT_TRUE(result.ok()) << test::failure_report(result, out);
  const auto reference = vio_sim::run_team(team, "cec_vio");
  for (std::size_t i = 0; i < team.members.size(); ++i) {
    const int id = team.members[i].id;
    const auto dir = out / ("agent_" + std::to_string(id));
    const auto rows = vio_sim::read_records_csv(dir / "vio.csv");
    const auto& ref = reference[i].records;
    ASSERT_EQ(rows.size(), ref.size()) << "robot " << id << " did not finish its run";
    std::size_t first_alone = rows.size();
    for (std::size_t k = 0; k < rows.size(); ++k) {
      if (rows[k].p_est != ref[k].p_est || rows[k].q_est.coeffs() != ref[k].q_est.coeffs()) {
        first_alone = k;
        break;
      }
    }
    EXPECT_GE(first_alone, 55u) << "robot " << id << ": differed from the team before the kill";
    ASSERT_LT(first_alone, rows.size()) << "robot " << id << ": the kill changed nothing";
    double nees = 0, worst = 0;
    for (std::size_t k = first_alone; k < rows.size(); ++k) {
      nees += rows[k].nees_pos;
      worst = std::max(worst, rows[k].pos_err_m);
    }
    nees /= static_cast<double>(rows.size() - first_alone);
    EXPECT_LT(worst, 0.5) << "robot " << id;
    EXPECT_LT(nees, 3 * 3.0) << "robot " << id << ": alone, its 3-dof position NEES should stay near 3";
    std::ifstream log(dir / "agent.log");
    const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("CEC-VIO centre lost"), std::string::npos) << "robot " << id;
    std::printf("[figure] CEC-VIO centre SIGKILLed at step 60: robot %d alone from image %zu of %zu, worst position "
                "error after %.3f m, mean position NEES %.2f\n",
                id, first_alone, rows.size(), worst, nees);
  }
}

// DISC-VIO as processes under a fault: robot 3's agent is SIGKILLed mid-run. Robots 1 and 2 must finish, say in their
// logs that the neighbour is lost, have equalled the in-process team up to the kill, and go on cooperating between
// themselves: no longer asking robot 3, still consistent with the truth.
TEST(VioProcessFaults, DiscVioAgentKilledTheOthersStopAskingItAndGoOnConsistent) {
  const auto traj = test::data_root() / "trajectories" / "udel_gore.txt";
  COOPNAV_NEEDS_DATA(std::filesystem::exists(traj), "trajectory data absent: " << traj.string());
  const test::TestDir out_dir("mp_disc_agent_kill");
  const std::filesystem::path& out = out_dir;
  // The first 12 s of vio_udel_gore (three robots), the trajectory named by its path.
  const auto scenario = out / "vio_udel_gore_12s.yaml";
  {
    std::ifstream in(test::scenario_path("vio_udel_gore.yaml"));
    std::stringstream text;
    text << in.rdbuf();
    std::string yaml = text.str();
    const auto at = yaml.find("trajectory: udel_gore");
    ASSERT_NE(at, std::string::npos);
    yaml.replace(at, 21, "trajectory: " + traj.string() + "\nduration: 12");
    std::ofstream(scenario) << yaml;
  }
  process::LaunchSpec spec;
  spec.bin_dir = std::string(COOPNAV_BINARY_DIR) + "/bin";
  spec.scenario = scenario;
  spec.algorithm = "disc_vio";
  spec.robots = {1, 2, 3};
  spec.out_dir = out / "run";
  spec.domain = test::private_domain(43);
  spec.log_level = "info";
  spec.timeout = std::chrono::seconds(180);
  spec.kill_robot = 3;
  spec.kill_at_step = 50;
  spec.pace = 2.0;  // 20 images/s: the kill lands at step 50 and not after the run (lockstep runs ~40 images/s)
  const auto team = vio_sim::make_team(io::load_vio_scenario(scenario), 0);
  const long frames = static_cast<long>(team.sims.front().frames().size());
  const auto result = process::launch_team(spec, frames);
  ASSERT_TRUE(result.ok()) << test::failure_report(result, spec.out_dir);
  const auto reference = vio_sim::run_team(team, "disc_vio");
  for (std::size_t i = 0; i < 2; ++i) {
    const int id = team.members[i].id;
    const auto dir = spec.out_dir / ("agent_" + std::to_string(id));
    const auto rows = vio_sim::read_records_csv(dir / "vio.csv");
    const auto& ref = reference[i].records;
    ASSERT_EQ(rows.size(), ref.size()) << "robot " << id << " did not finish its run";
    std::size_t first_without = rows.size();
    for (std::size_t k = 0; k < rows.size(); ++k) {
      if (rows[k].p_est != ref[k].p_est || rows[k].q_est.coeffs() != ref[k].q_est.coeffs()) {
        first_without = k;
        break;
      }
    }
    EXPECT_GE(first_without, 45u) << "robot " << id << ": differed from the team before the kill";
    ASSERT_LT(first_without, rows.size()) << "robot " << id << ": the kill changed nothing";
    double nees = 0, worst = 0;
    for (std::size_t k = first_without; k < rows.size(); ++k) {
      nees += rows[k].nees_pos;
      worst = std::max(worst, rows[k].pos_err_m);
    }
    nees /= static_cast<double>(rows.size() - first_without);
    EXPECT_LT(worst, 0.5) << "robot " << id;
    EXPECT_LT(nees, 3 * 3.0) << "robot " << id << ": its 3-dof position NEES should stay near 3 or below (CI)";
    std::ifstream log(dir / "agent.log");
    const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("DISC-VIO neighbour 3 lost"), std::string::npos) << "robot " << id;
    std::printf("[figure] DISC-VIO robot 3 SIGKILLed at step 50: robot %d without it from image %zu of %zu, worst "
                "position error after %.3f m, mean position NEES %.2f\n",
                id, first_without, rows.size(), worst, nees);
  }
}

// DISC-VIO processes on a communication graph from the scenario (disc_vio: {graph: ring}, then {graph: range,
// range_m: 2}): four coopnav-agent processes over Fast DDS (the project's profile), each building the world and so
// the links (for range from the true positions) itself, no truth travelling, hear and ask only their ring
// neighbours or the robots within 2 m at each image and never wait for the others; one out of range may run ahead.
// Every estimate equals run_disc_team of the same team to the last bit; the ring kept 2 of 3 links, the radius cut
// links and skipped neighbours of common features.
TEST(VioProcesses, DiscVioRingAndRangeGraphsOfFourAgentsEqualTheInProcessMathBitForBit) {
  const auto traj = test::data_root() / "trajectories" / "udel_gore.txt";
  COOPNAV_NEEDS_DATA(std::filesystem::exists(traj), "trajectory data absent: " << traj.string());
  const test::TestDir out_dir("mp_disc_graph");
  const std::filesystem::path& out = out_dir;
  for (const std::string graph : {"ring", "range"}) {
    SCOPED_TRACE("graph " + graph);
    const auto scenario = out / ("vio_udel_gore_" + graph + "4.yaml");  // robots 1-4 of vio_udel_gore_team8, 3 s
    std::ofstream(scenario) << "name: vio_udel_gore_" << graph << "4\ntype: vio\nseed: 1\ntrajectory: " << traj.string()
                            << "\nduration: 3\nrobots:\n"
                               "  - id: 1\n"
                               "  - id: 2\n    offset: {x: 1.0, y: -1.0, z: 0.0, yaw_deg: 10}\n"
                               "  - id: 3\n    offset: {x: -1.0, y: 1.0, z: 0.5, yaw_deg: -10}\n"
                               "  - id: 4\n    offset: {x: 2.0, y: 0.0, z: 0.0, yaw_deg: 5}\n"
                               "disc_vio: {graph: " << graph << ", range_m: 2.0}\n";
    const auto team = vio_sim::make_team(io::load_vio_scenario(scenario), 0);
    ASSERT_EQ(vio::to_string(team.comm.graph), graph);
    std::vector<vio_sim::DiscRobotStats> stats;
    const auto reference = vio_sim::run_disc_team(team, {}, &stats);
    long links = 0, frames = 0, out_of_range = 0;
    for (const auto& s : stats) {
      links += s.links;
      frames += s.frames;
      out_of_range += s.skipped_out_of_range;
    }
    if (graph == "ring") {
      ASSERT_EQ(links, frames * 2);
    } else {
      ASSERT_LT(links, frames * 3) << "the radius cut no link";
      ASSERT_GT(out_of_range, 0) << "no neighbour of a common feature was out of range";
    }
    process::LaunchSpec spec;
    spec.bin_dir = std::string(COOPNAV_BINARY_DIR) + "/bin";
    spec.scenario = scenario;
    spec.algorithm = "disc_vio";
    spec.robots = {1, 2, 3, 4};
    spec.out_dir = out / graph;
    spec.domain = test::private_domain(graph == "ring" ? 44 : 45);
    spec.log_level = "info";
    spec.timeout = std::chrono::seconds(120);
    const long num_frames = static_cast<long>(team.sims.front().frames().size());
    const auto result = process::launch_team(spec, num_frames);
    ASSERT_TRUE(result.ok()) << test::failure_report(result, spec.out_dir);
    std::size_t images = 0;
    for (std::size_t i = 0; i < team.members.size(); ++i) {
      const int id = team.members[i].id;
      const auto rows = vio_sim::read_records_csv(spec.out_dir / ("agent_" + std::to_string(id)) / "vio.csv");
      const auto& ref = reference[i].records;
      ASSERT_EQ(rows.size(), ref.size()) << "robot " << id << " did not finish its run";
      for (std::size_t k = 0; k < rows.size(); ++k) {
        ASSERT_EQ(rows[k].p_est, ref[k].p_est) << "robot " << id << " image " << k;
        ASSERT_EQ(rows[k].q_est.coeffs(), ref[k].q_est.coeffs()) << "robot " << id << " image " << k;
      }
      images += rows.size();
    }
    std::printf("[figure] disc_vio, 4 agent processes, graph %s: %zu robot-images equal run_disc_team; %ld links over "
                "%ld robot-images (all-to-all %ld), %ld neighbours skipped out of range\n",
                graph.c_str(), images, links, frames, frames * 3, out_of_range);
  }
}
