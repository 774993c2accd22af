// `coopnav run` end to end: agent processes over DDS, summary.json with metrics, traffic and exit codes;
// a failing process makes the command fail; a broken scenario is refused before anything starts.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "cli_test_support.hpp"
#include "../support/test_data.hpp"
#include "../support/test_dir.hpp"

namespace {

namespace fs = std::filesystem;
using namespace coopnav::cli_test;

std::string domain(int offset) { return std::to_string(100 + (static_cast<int>(::getpid()) + 11 * offset) % 120); }

}  // namespace

TEST(CliRun, RunsAgentProcessesAndWritesTheSummary) {
  const coopnav::test::TestDir out_dir("cli_run");
  const fs::path& out = out_dir;
  const auto r = run("run " + scenario("random_8robots.yaml") + " --algorithms imdcl,centralized --no-plots --out " +
                     out.string() + " --domain " + domain(1));
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* alg : {"imdcl", "centralized"}) {
    const auto s = load(out / alg / "summary.json");
    EXPECT_EQ(s.at("algorithm"), alg);
    EXPECT_TRUE(s.at("ok").get<bool>());
    EXPECT_EQ(s.at("metrics").at("robots").size(), 8u);
    for (const auto& [name, p] : s.at("processes").items()) EXPECT_EQ(p.at("exit_code"), 0) << name;
    EXPECT_EQ(s.at("processes").size(), std::string(alg) == "centralized" ? 9u : 8u);
    EXPECT_GT(s.at("traffic").at("agent_1").at("sent_total").at("messages").get<double>(), 0);
    // Robot 8 leaves the team at t = 30 s of 60 s.
    const auto steps8 = s.at("metrics").at("robots").at("8").at("steps").get<long>();
    const auto steps1 = s.at("metrics").at("robots").at("1").at("steps").get<long>();
    EXPECT_LT(steps8, steps1);
  }
  EXPECT_NE(r.output.find("pos RMSE m"), std::string::npos) << r.output;
  // Centralized and IMDCL are the same filter: the same RMSE to every digit.
  const auto a = load(out / "imdcl" / "summary.json").at("metrics").at("robots");
  const auto b = load(out / "centralized" / "summary.json").at("metrics").at("robots");
  for (const auto& [id, m] : a.items()) {
    EXPECT_NEAR(m.at("position_rmse_m").get<double>(), b.at(id).at("position_rmse_m").get<double>(), 1e-12) << id;
  }
}

TEST(CliRun, OldNameImdclAltRunsAlgorithm3UnderItsCanonicalName) {
  const coopnav::test::TestDir out_dir("cli_run_alias");
  const fs::path& base = out_dir;
  // kia_fig3 cut to 20 s (robot 1 measures robot 2 from 10 s on).
  std::string text = slurp(scenario("kia_fig3.yaml"));
  const auto at = text.find("\nduration: 300\n");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 15, "\nduration: 20\n");
  const fs::path short_scenario = base / "kia_fig3_20s.yaml";
  std::ofstream(short_scenario) << text;

  const fs::path out = base / "run";
  auto r = run("run " + short_scenario.string() + " --algorithms imdcl_alt,dead_reckoning --no-plots --out " +
               out.string() + " --domain " + domain(3));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_FALSE(fs::exists(out / "imdcl_alt"));
  const auto s = load(out / "imdcl_row" / "summary.json");
  EXPECT_EQ(s.at("algorithm"), "imdcl_row");
  EXPECT_TRUE(s.at("ok").get<bool>());
  EXPECT_EQ(s.at("metrics").at("robots").size(), 3u);
  EXPECT_NE(r.output.find("imdcl_row"), std::string::npos) << r.output;

  // A reference written under the old name is found in a multi-algorithm reference directory.
  const fs::path ref = base / "ref";
  fs::create_directories(ref);
  fs::copy(out / "imdcl_row", ref / "imdcl_alt", fs::copy_options::recursive);
  fs::copy(out / "dead_reckoning", ref / "dead_reckoning", fs::copy_options::recursive);
  const fs::path again = base / "again";
  r = run("run " + short_scenario.string() + " --algorithms imdcl_row,dead_reckoning --no-plots --out " +
          again.string() + " --compare-to " + ref.string() + " --domain " + domain(3));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto c = load(again / "imdcl_row" / "summary.json").at("compare_to");
  EXPECT_EQ(c.at("reference"), (ref / "imdcl_alt").string());
  EXPECT_EQ(c.at("reference_algorithm"), "imdcl_row");
  EXPECT_LT(c.at("max_rel_difference").get<double>(), 1e-9) << c.dump();
}

TEST(CliRun, AFailingProcessFailsTheCommand) {
  const coopnav::test::TestDir out_dir("cli_run_fail");
  const fs::path& out = out_dir;
  const auto r = run("run " + scenario("kia_fig3.yaml") + " --algorithm imdcl --no-plots --out " + out.string() +
                     " --qos " + COOPNAV_SOURCE_DIR + "/configs/qos/profiles.xml:no_such_profile --domain " + domain(2));
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("agent_1 exited with 1"), std::string::npos) << r.output;
  std::ifstream err(out / "agent_1" / "stderr.log");
  std::string text((std::istreambuf_iterator<char>(err)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("no such participant profile"), std::string::npos) << text;
}

TEST(CliRun, BrokenScenarioIsRefusedUpFront) {
  const coopnav::test::TestDir bad_dir("cli_broken");
  const fs::path bad = bad_dir / "broken.yaml";
  std::ofstream(bad) << "name: x\nseed: 1\ndt: -0.1\nduration: 10\nrobots: []\n";
  const auto r = run("run " + bad.string() + " --no-plots");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("broken.yaml"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("dt"), std::string::npos) << r.output;
}

TEST(CliRun, NaiveHasNoDistributedForm) {
  const coopnav::test::TestDir naive_dir("cli_naive");
  const auto r = run("run " + scenario("kia_fig3.yaml") + " --algorithm naive --no-plots --out " +
                     naive_dir.string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("coopnav mc"), std::string::npos) << r.output;
}

TEST(CliRun, NamespaceProfileInSeparateNetworkNamespacesEqualsInProcess) {
  if (::geteuid() != 0) GTEST_SKIP() << "SKIPPED: needs root to create network namespaces (ip netns)";
  if (std::system("ip netns add coopnav-probe-ns >/dev/null 2>&1 && ip netns del coopnav-probe-ns") != 0) {
    GTEST_SKIP() << "SKIPPED: this machine cannot create network namespaces";
  }
  const coopnav::test::TestDir out_dir("cli_run_netns");
  const fs::path& out = out_dir;
  const std::string prefix = "cnt" + std::to_string(::getpid() % 10000);
  // Every agent in its own namespace, UDP on its veth only, unicast peers: the namespace profile.
  auto r = run("run " + scenario("random_8robots.yaml") + " --algorithm imdcl --no-plots --netns " + prefix +
               " --out " + (out / "ns").string());
  ASSERT_EQ(r.status, 0) << r.output;
  // The same scenario and seed over the default profile on this host.
  r = run("run " + scenario("random_8robots.yaml") + " --algorithm imdcl --no-plots --out " + (out / "host").string() +
          " --domain " + domain(3));
  ASSERT_EQ(r.status, 0) << r.output;
  for (int id = 1; id <= 8; ++id) {
    const auto f = "agent_" + std::to_string(id) + "/state.csv";
    std::ifstream a(out / "ns" / f), b(out / "host" / f);
    const std::string ta((std::istreambuf_iterator<char>(a)), std::istreambuf_iterator<char>());
    const std::string tb((std::istreambuf_iterator<char>(b)), std::istreambuf_iterator<char>());
    EXPECT_FALSE(ta.empty());
    EXPECT_EQ(ta, tb) << "robot " << id << ": the namespace run differs from the host run";
  }
  EXPECT_NE(load(out / "ns" / "summary.json").at("qos").get<std::string>().find(":namespace"), std::string::npos);
  // Nothing left behind.
  EXPECT_NE(std::system(("ip netns list | grep -q '^" + prefix + "-'").c_str()), 0);
}

TEST(CliRun, MrclamDatasetOverDdsImdclEqualsCentralized) {
  const fs::path data = coopnav::test::data_root() / "mrclam" / "MRCLAM_Dataset6";
  COOPNAV_NEEDS_DATA(fs::exists(data / "Barcodes.dat"), "MRCLAM dataset 6 not found at " << data.string());
  const coopnav::test::TestDir out_dir("cli_run_mrclam");
  const fs::path& out = out_dir;
  // Five agent processes, each fed by its own robot's files; 20 s of the real run with landmarks.
  const auto r = run("run --dataset " + data.string() + " --window 200,20 --algorithms imdcl,centralized,dead_reckoning"
                     " --no-plots --out " + out.string() + " --domain " + domain(4));
  ASSERT_EQ(r.status, 0) << r.output;
  for (int id = 1; id <= 5; ++id) {
    const auto f = "agent_" + std::to_string(id) + "/state.csv";
    std::ifstream a(out / "imdcl" / f), b(out / "centralized" / f);
    std::string la, lb;
    std::getline(a, la);
    std::getline(b, lb);
    double worst = 0;
    long rows = 0;
    while (std::getline(a, la) && std::getline(b, lb)) {
      std::stringstream sa(la), sb(lb);
      std::string ta, tb;
      while (std::getline(sa, ta, ',') && std::getline(sb, tb, ',')) {
        const double x = std::stod(ta), y = std::stod(tb);
        worst = std::max(worst, std::abs(x - y) / std::max(1.0, std::abs(y)));
      }
      ++rows;
    }
    EXPECT_EQ(rows, 1001) << id;
    EXPECT_LE(worst, 1e-9) << "robot " << id;
  }
  // Gate rejections per robot: counted by the fusion center (centralized) and by each interim master (IMDCL),
  // two independent tallies of the same decisions since the filters are equal.
  const auto gi = load(out / "imdcl" / "summary.json").at("gate_rejections_by_robot");
  const auto gc = load(out / "centralized" / "summary.json").at("gate_rejections_by_robot");
  long total = 0;
  for (int id = 1; id <= 5; ++id) {
    const auto key = std::to_string(id);
    EXPECT_EQ(gi.at(key).get<long>(), gc.at(key).get<long>()) << "robot " << id;
    total += gc.at(key).get<long>();
  }
  std::printf("gate rejections in the window: %ld (%s)\n", total, gc.dump().c_str());
  // The gate per robot with the recovery rule's figures: the same tallies from the center and from the agents.
  const auto si = load(out / "imdcl" / "summary.json"), sc = load(out / "centralized" / "summary.json");
  for (int id = 1; id <= 5; ++id) {
    const auto key = std::to_string(id);
    EXPECT_EQ(si.at("gate_by_robot").at(key), sc.at("gate_by_robot").at(key)) << "robot " << id;
    EXPECT_EQ(sc.at("gate_by_robot").at(key).at("rejected").get<long>(), gc.at(key).get<long>()) << "robot " << id;
    EXPECT_EQ(sc.at("rejected_readings").at("chi_square_gate").at("by_robot").at(key).get<long>(), gc.at(key).get<long>());
  }
  // Rejections by reason: together with the readings used they account for every reading line of the robots'
  // measurement files (counted here from the files themselves).
  long lines = 0;
  for (int id = 1; id <= 5; ++id) {
    std::ifstream f(data / ("Robot" + std::to_string(id) + "_Measurement.dat"));
    for (std::string l; std::getline(f, l);) {
      if (l.find_first_not_of(" \t\r") != std::string::npos && l[l.find_first_not_of(" \t")] != '#') ++lines;
    }
  }
  const auto rr = sc.at("rejected_readings");
  long accounted = rr.at("used").at("landmark_readings").get<long>() + rr.at("used").at("robot_readings").get<long>();
  for (const char* k : {"unknown_barcode", "subject_outside_run", "landmarks_disabled", "robot_readings_disabled",
                        "outside_window", "duplicate_in_step"}) {
    accounted += rr.at(k).get<long>();
  }
  EXPECT_EQ(accounted, lines) << rr.dump();
  EXPECT_GT(rr.at("outside_window").get<long>(), 0);  // a 20 s window of a 756 s run
  EXPECT_NE(r.output.find("readings rejected: unknown barcode"), std::string::npos);
  const auto imdcl = load(out / "imdcl" / "summary.json").at("metrics").at("robots");
  const auto dr = load(out / "dead_reckoning" / "summary.json").at("metrics").at("robots");
  for (const auto& [id, m] : imdcl.items()) {
    EXPECT_LT(m.at("position_rmse_m").get<double>(), dr.at(id).at("position_rmse_m").get<double>()) << id;
  }
}
