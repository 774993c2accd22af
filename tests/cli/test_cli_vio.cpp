// VIO scenarios through the front end: `coopnav mc` (in process) and `coopnav run` (one agent process per robot)
// give the same estimates for the same run; the summary has RMSE, NEES with the chi-square bounds of the run count,
// RPE and the time per frame; a broken VIO scenario is refused with file:line: key.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_test_support.hpp"
#include "../support/test_data.hpp"
#include "../support/test_dir.hpp"

namespace {

namespace fs = std::filesystem;
using namespace coopnav::cli_test;

// configs/scenarios/vio_ci.yaml flies udel_gore.
fs::path udel_gore() { return coopnav::test::data_root() / "trajectories" / "udel_gore.txt"; }

/// Columns 0..1 and 2..6 and 13..26 of vio.csv (frame, t, errors, NEES, poses): everything but the timings.
std::vector<std::string> estimate_columns(const fs::path& csv) {
  std::ifstream f(csv);
  std::vector<std::string> out;
  std::string line;
  std::getline(f, line);
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::string cell, kept;
    for (int c = 0; std::getline(ss, cell, ','); ++c)
      if (c < 10 || c > 12) kept += cell + ",";
    out.push_back(kept);
  }
  return out;
}

}  // namespace

TEST(CliVio, MonteCarloAndProcessesAgree) {
  COOPNAV_NEEDS_DATA(fs::exists(udel_gore()), "trajectory data absent: " << udel_gore().string());
  const coopnav::test::TestDir mc_dir("cli_vio_mc"), pr_dir("cli_vio_run");
  const fs::path &mc = mc_dir, &pr = pr_dir;
  const auto a = run("mc " + scenario("vio_ci.yaml") + " --runs 2 -j 2 --no-plots --save-run 0 --out " + mc.string());
  ASSERT_EQ(a.status, 0) << a.output;
  const auto s = load(mc / "summary.json");
  EXPECT_EQ(s.at("type"), "vio");
  EXPECT_EQ(s.at("runs"), 2);
  ASSERT_EQ(s.at("robots").size(), 2u);
  for (const auto& [id, r] : s.at("robots").items()) {
    EXPECT_EQ(r.at("runs"), 2) << id;
    EXPECT_GT(r.at("frames").get<double>(), 100) << id;
    EXPECT_GT(r.at("ori_rmse_deg").get<double>(), 0.0);
    EXPECT_LT(r.at("ori_rmse_deg").get<double>(), 2.0);
    EXPECT_LT(r.at("pos_rmse_m").get<double>(), 0.5);
    // bounds of the average of 2 runs of 3-dof NEES: chi2_6(0.025)/2 = 0.61867, chi2_6(0.975)/2 = 7.22469 (scipy)
    EXPECT_NEAR(r.at("anees_bounds")[0].get<double>(), 0.61867, 1e-4);
    EXPECT_NEAR(r.at("anees_bounds")[1].get<double>(), 7.22469, 1e-4);
    EXPECT_EQ(r.at("rpe").size(), 2u);
    EXPECT_GT(r.at("rpe")[0].at("segments").get<double>(), 100);
    EXPECT_GT(r.at("ms_per_frame").at("update").get<double>(), 0.0);
  }
  EXPECT_TRUE(fs::exists(mc / "timeseries_msckf.csv"));
  const auto b = run("run " + scenario("vio_ci.yaml") + " --no-plots --out " + pr.string());
  ASSERT_EQ(b.status, 0) << b.output;
  const auto t = load(pr / "summary.json");
  EXPECT_TRUE(t.at("ok").get<bool>());
  EXPECT_EQ(t.at("processes").size(), 2u);
  for (const char* id : {"1", "2"}) {
    const auto mine = estimate_columns(pr / ("agent_" + std::string(id)) / "vio.csv");
    const auto ref = estimate_columns(mc / "run_0" / ("agent_" + std::string(id)) / "vio.csv");
    ASSERT_GT(mine.size(), 100u);
    EXPECT_EQ(mine, ref) << "robot " << id << ": the agent process differs from run 0 in process";
    EXPECT_TRUE(fs::exists(pr / ("agent_" + std::string(id)) / "estimate.tum"));
    EXPECT_GT(fs::file_size(pr / ("agent_" + std::string(id)) / "state.csv"), 1000u);
    // One run: Table II's figure is the mean over frames of |e_k|, the other the RMS; recomputed here from vio.csv.
    double sum_o = 0, sum_p2 = 0, n = 0;
    std::ifstream csv(pr / ("agent_" + std::string(id)) / "vio.csv");
    std::string line;
    std::getline(csv, line);
    while (std::getline(csv, line)) {
      std::stringstream ss(line);
      std::string cell;
      std::vector<double> v;
      while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
      sum_o += v.at(2);
      sum_p2 += v.at(3) * v.at(3);
      n += 1;
    }
    const auto& m = t.at("robots").at(id);
    EXPECT_NEAR(m.at("ori_rmse_deg").get<double>(), sum_o / n, 1e-12);
    EXPECT_NEAR(m.at("pos_rms_all_m").get<double>(), std::sqrt(sum_p2 / n), 1e-12);
  }
}

TEST(CliVio, BrokenScenarioIsRefusedWithFileLineAndKey) {
  const coopnav::test::TestDir f_dir("cli_vio_bad");
  const fs::path f = f_dir / "vio_bad.yaml";
  std::ofstream(f) << "name: bad\ntype: vio\nseed: 1\ntrajectory: ./nothing.txt\nrobots:\n  - id: 1\n";
  for (const char* cmd : {"mc", "run"}) {
    const auto r = run(std::string(cmd) + " " + f.string() + (std::string(cmd) == "mc" ? " --runs 1" : "") + " --no-plots");
    EXPECT_NE(r.status, 0) << cmd;
    EXPECT_NE(r.output.find(f.string() + ":4: trajectory: trajectory file not found"), std::string::npos) << r.output;
  }
  const auto r = run("mc " + scenario("vio_ci.yaml") + " --runs 1 --algorithms imdcl --no-plots");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("'imdcl' is a planar algorithm; a VIO scenario runs one of: msckf, cec_vio, disc_vio"), std::string::npos) << r.output;
}

namespace {

/// The first `seconds` of vio_ci, written to DIR/vio_ci_<s>s.yaml with the trajectory named by its path (the data
/// directory is otherwise found from the scenario file's place).
fs::path short_vio_ci(const fs::path& dir, int seconds) {
  std::ifstream in(scenario("vio_ci.yaml"));
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  const auto at = yaml.find("duration: 15");
  const auto traj = yaml.find("trajectory: udel_gore");
  if (at == std::string::npos || traj == std::string::npos) throw std::runtime_error("vio_ci.yaml changed");
  yaml.replace(at, 12, "duration: " + std::to_string(seconds));
  yaml.replace(traj, 21, "trajectory: " + udel_gore().string());
  const fs::path out = dir / ("vio_ci_" + std::to_string(seconds) + "s.yaml");
  std::ofstream(out) << yaml;
  return out;
}

}  // namespace

// CEC-VIO as processes: two coopnav-agent processes and the centre (coopnav-fusion-center --algorithm cec_vio)
// over Fast DDS equal the same team in process (`coopnav mc`: the nodes on the in-process Bus, themselves equal to
// the math called directly, test_cec_vio_nodes.cpp) to the last printed digit, and the traffic per image is what
// the protocol sends: one FeatureFrame and one CecVioState per robot, one CecVioCorrection per robot back.
TEST(CliVio, CecVioProcessesEqualTheInProcessTeam) {
  COOPNAV_NEEDS_DATA(fs::exists(udel_gore()), "trajectory data absent: " << udel_gore().string());
  const coopnav::test::TestDir mc_dir("cli_cec_mc"), pr_dir("cli_cec_run");
  const fs::path &mc = mc_dir, &pr = pr_dir;
  const auto a = run("mc " + scenario("vio_ci.yaml") + " --algorithms cec_vio --runs 1 --no-plots --save-run 0 --out " +
                     mc.string());
  ASSERT_EQ(a.status, 0) << a.output;
  EXPECT_EQ(load(mc / "summary.json").at("algorithm"), "cec_vio");
  const auto b = run("run " + scenario("vio_ci.yaml") + " --algorithms cec_vio --no-plots --out " + pr.string());
  ASSERT_EQ(b.status, 0) << b.output;
  const auto t = load(pr / "summary.json");
  EXPECT_TRUE(t.at("ok").get<bool>());
  EXPECT_EQ(t.at("processes").size(), 3u);  // two agents and the centre
  std::size_t images = 0;
  for (const char* id : {"1", "2"}) {
    const auto mine = estimate_columns(pr / ("agent_" + std::string(id)) / "vio.csv");
    const auto ref = estimate_columns(mc / "run_0" / ("agent_" + std::string(id)) / "vio.csv");
    ASSERT_GT(mine.size(), 100u);
    EXPECT_EQ(mine, ref) << "robot " << id << ": the processes differ from the in-process team";
    images += mine.size();
    const auto traffic = load(pr / ("agent_" + std::string(id)) / "traffic.json");
    EXPECT_EQ(traffic.at("rejected_messages"), 0);
  }
  const auto centre = load(pr / "fusion_center" / "traffic.json");
  EXPECT_EQ(centre.at("rejected_messages"), 0);
  // Per robot and step: FeatureFrame + CecVioState in, CecVioCorrection out; and each robot's farewell Heartbeat.
  const auto steps = centre.at("steps_completed").get<std::size_t>();
  EXPECT_EQ(steps, images / 2);
  EXPECT_EQ(centre.at("received_total").at("messages").get<std::size_t>(), 2 * 2 * steps + 2);
  EXPECT_EQ(centre.at("sent_total").at("messages").get<std::size_t>(), 2 * steps);
  std::printf("[figure] cec_vio over DDS: %zu robot-images equal in process; centre received %.1f kB and sent %.1f kB "
              "per robot per image\n",
              images, centre.at("received_total").at("bytes").get<double>() / 1e3 / static_cast<double>(images),
              centre.at("sent_total").at("bytes").get<double>() / 1e3 / static_cast<double>(images));
  // The centre in robot 2's process instead (the paper's centering robot): two processes, the same estimates.
  const coopnav::test::TestDir hosted_dir("cli_cec_run_hosted");
  const fs::path& hosted = hosted_dir;
  const auto c = run("run " + scenario("vio_ci.yaml") + " --algorithms cec_vio --centre-on 2 --no-plots --out " +
                     hosted.string());
  ASSERT_EQ(c.status, 0) << c.output;
  EXPECT_EQ(load(hosted / "summary.json").at("processes").size(), 2u);
  for (const char* id : {"1", "2"}) {
    EXPECT_EQ(estimate_columns(hosted / ("agent_" + std::string(id)) / "vio.csv"),
              estimate_columns(mc / "run_0" / ("agent_" + std::string(id)) / "vio.csv"))
        << "robot " << id << " with the centre in robot 2's process";
  }
  const auto host = load(hosted / "agent_2" / "traffic.json");
  EXPECT_TRUE(host.at("runs_centre").get<bool>());
  EXPECT_EQ(host.at("centre").at("steps_completed"), steps);
  EXPECT_EQ(host.at("centre").at("rejected_messages"), 0);
  EXPECT_FALSE(load(hosted / "agent_1" / "traffic.json").at("runs_centre").get<bool>());
  const auto bad = run("run " + scenario("vio_ci.yaml") + " --algorithms cec_vio --centre-on 7 --no-plots");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("--centre-on 7: no such robot in the scenario"), std::string::npos) << bad.output;
}

// DISC-VIO as processes: two coopnav-agent processes over Fast DDS, no centre, equal the same team in process
// (`coopnav mc`: the nodes on the in-process Bus, themselves equal to the math called directly,
// test_disc_vio_nodes.cpp) to the last printed digit; so do they under best-effort QoS with 30 % of every
// process's RTPS messages dropped (the repairs ask again until every message is in). In process the run is
// conservative (every robot's ANEES below the upper 95 % bound, as covariance intersection must make it).
TEST(CliVio, DiscVioProcessesEqualTheInProcessTeamAlsoUnderThirtyPercentLoss) {
  COOPNAV_NEEDS_DATA(fs::exists(udel_gore()), "trajectory data absent: " << udel_gore().string());
  const coopnav::test::TestDir mc_dir("cli_disc_mc"), pr_dir("cli_disc_run"), lossy_dir("cli_disc_lossy");
  const fs::path &mc = mc_dir, &pr = pr_dir, &lossy = lossy_dir;
  const auto a = run("mc " + scenario("vio_ci.yaml") + " --algorithms disc_vio --runs 2 -j 2 --no-plots --save-run 0 --out " +
                     mc.string());
  ASSERT_EQ(a.status, 0) << a.output;
  const auto s = load(mc / "summary.json");
  EXPECT_EQ(s.at("algorithm"), "disc_vio");
  ASSERT_EQ(s.at("robots").size(), 2u);
  for (const auto& [id, r] : s.at("robots").items()) {
    EXPECT_GT(r.at("frames").get<double>(), 100) << id;
    EXPECT_LT(r.at("anees_ori").get<double>(), r.at("anees_bounds")[1].get<double>()) << id;
    EXPECT_LT(r.at("anees_pos").get<double>(), r.at("anees_bounds")[1].get<double>()) << id;
    EXPECT_LT(r.at("pos_rmse_m").get<double>(), 0.5) << id;
  }
  const auto b = run("run " + scenario("vio_ci.yaml") + " --algorithms disc_vio --no-plots --out " + pr.string());
  ASSERT_EQ(b.status, 0) << b.output;
  // Under loss every lost message costs a repair period (0.2 s): the first 5 s of vio_ci, against its own mc run.
  const fs::path short_scenario = short_vio_ci(lossy, 5);
  const auto d = run("mc " + short_scenario.string() + " --algorithms disc_vio --runs 1 --no-plots --save-run 0 --out " +
                     (lossy / "mc").string());
  ASSERT_EQ(d.status, 0) << d.output;
  const auto c = run("run " + short_scenario.string() + " --algorithms disc_vio --no-plots --qos " +
                     std::string(COOPNAV_SOURCE_DIR) + "/configs/qos/profiles.xml:best_effort_udp --dds-loss 30 --out " +
                     (lossy / "run").string());
  ASSERT_EQ(c.status, 0) << c.output;
  EXPECT_EQ(load(pr / "summary.json").at("processes").size(), 2u);  // no centre
  std::size_t images = 0;
  double sent_bytes = 0, sent_messages = 0;
  long dropped = 0, repairs = 0;
  for (const char* id : {"1", "2"}) {
    const auto ref = estimate_columns(mc / "run_0" / ("agent_" + std::string(id)) / "vio.csv");
    ASSERT_GT(ref.size(), 100u);
    EXPECT_EQ(estimate_columns(pr / ("agent_" + std::string(id)) / "vio.csv"), ref)
        << "robot " << id << ": the processes differ from the in-process team";
    const auto short_ref = estimate_columns(lossy / "mc" / "run_0" / ("agent_" + std::string(id)) / "vio.csv");
    EXPECT_GT(short_ref.size(), 30u);
    EXPECT_EQ(estimate_columns(lossy / "run" / ("agent_" + std::string(id)) / "vio.csv"), short_ref)
        << "robot " << id << ": the processes under 30 % loss differ from the in-process team";
    images += ref.size();
    const auto t = load(pr / ("agent_" + std::string(id)) / "traffic.json");
    EXPECT_EQ(t.at("rejected_messages"), 0);
    sent_bytes += t.at("sent_total").at("bytes").get<double>();
    sent_messages += t.at("sent_total").at("messages").get<double>();
    const auto l = load(lossy / "run" / ("agent_" + std::string(id)) / "traffic.json");
    dropped += l.at("injected_loss").at("dropped").get<long>();
    repairs += l.at("repair").at("requested").get<long>();
  }
  EXPECT_GT(dropped, 30);  // the loss was real, and the repairs made up for it
  EXPECT_GT(repairs, 10);
  std::printf("[figure] disc_vio over DDS: %zu robot-images equal in process (also under 30 %% loss: %ld RTPS "
              "messages dropped, %ld repairs); each robot sent %.2f messages and %.1f kB per image\n",
              images, dropped, repairs, sent_messages / static_cast<double>(images),
              sent_bytes / 1e3 / static_cast<double>(images));
}

// CEC-VIO under best-effort QoS with 30 % of every process's RTPS messages dropped: a robot still waiting for its
// correction sends its step's messages again, the centre answers a repeated message of the step it has done with
// the correction again; the run equals the in-process team to the last printed digit (the first 3 s of vio_ci: a
// state and a correction are 180 kB, three RTPS fragments, so most of them need a repair).
TEST(CliVio, CecVioProcessesUnderThirtyPercentLossEqualTheInProcessTeam) {
  COOPNAV_NEEDS_DATA(fs::exists(udel_gore()), "trajectory data absent: " << udel_gore().string());
  const coopnav::test::TestDir dir_("cli_cec_lossy");
  const fs::path& dir = dir_;
  const fs::path short_scenario = short_vio_ci(dir, 3);
  const auto a = run("mc " + short_scenario.string() + " --algorithms cec_vio --runs 1 --no-plots --save-run 0 --out " +
                     (dir / "mc").string());
  ASSERT_EQ(a.status, 0) << a.output;
  const auto b = run("run " + short_scenario.string() + " --algorithms cec_vio --no-plots --qos " +
                     std::string(COOPNAV_SOURCE_DIR) + "/configs/qos/profiles.xml:best_effort_udp --dds-loss 30 --out " +
                     (dir / "run").string());
  ASSERT_EQ(b.status, 0) << b.output;
  long dropped = 0, repairs = 0;
  for (const char* id : {"1", "2"}) {
    const auto ref = estimate_columns(dir / "mc" / "run_0" / ("agent_" + std::string(id)) / "vio.csv");
    EXPECT_GT(ref.size(), 20u);
    EXPECT_EQ(estimate_columns(dir / "run" / ("agent_" + std::string(id)) / "vio.csv"), ref)
        << "robot " << id << ": the processes under 30 % loss differ from the in-process team";
    const auto t = load(dir / "run" / ("agent_" + std::string(id)) / "traffic.json");
    dropped += t.at("injected_loss").at("dropped").get<long>();
    repairs += t.at("repair").at("requested").get<long>();
  }
  EXPECT_GT(dropped, 30);
  EXPECT_GT(repairs, 5);
  std::printf("[figure] cec_vio over DDS under 30 %% loss: equal in process; %ld RTPS messages dropped by the agents, "
              "%ld repairs\n", dropped, repairs);
}
