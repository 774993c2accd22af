// `coopnav run --dataset STREAM` and `coopnav mc --dataset DIR` on a recorded OpenVINS stream (issue 16): the
// result files, summary.json with both estimators' figures (OpenVINS's as its README reports them), the table, and
// a broken stream refused with the file, line and column named.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "cli_test_support.hpp"
#include "../support/test_data.hpp"
#include "../support/test_dir.hpp"

namespace {

namespace fs = std::filesystem;
using namespace coopnav::cli_test;

fs::path udel_s0() { return coopnav::test::data_root() / "openvins_streams" / "udel_gore_s0"; }

#define REQUIRE_UDEL_S0() \
  COOPNAV_NEEDS_DATA(fs::exists(udel_s0() / "imu.csv"), "OpenVINS stream not found at " << udel_s0().string())

TEST(CliStream, RunWritesResultFilesAndComparesWithOpenVins) {
  REQUIRE_UDEL_S0();
  const coopnav::test::TestDir dir("cli_stream_run");
  const fs::path out = dir.path() / "run";
  const auto r = run("run --dataset " + udel_s0().string() + " --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* f : {"agent_1/estimate.tum", "agent_1/truth.tum", "agent_1/state.csv", "agent_1/vio.csv", "errors.csv"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const auto s = load(out / "summary.json");
  EXPECT_EQ(s["stream"], "udel_gore_s0");
  EXPECT_EQ(s["frames"], 1702);
  EXPECT_EQ(s["coopnav"]["frames"], 1702);
  EXPECT_LT(s["coopnav"]["ori_rmse_deg"].get<double>(), 1.0);
  EXPECT_LT(s["coopnav"]["pos_rmse_m"].get<double>(), 0.5);
  EXPECT_GT(s["coopnav"]["ms_per_frame"].get<double>(), 0.0);
  EXPECT_NEAR(s["openvins"]["ori_rmse_deg"].get<double>(), 0.416, 5e-4);  // its README
  EXPECT_NEAR(s["openvins"]["pos_rmse_m"].get<double>(), 0.160, 5e-4);
  EXPECT_NEAR(s["openvins"]["ms_per_frame"].get<double>(), 5.29, 1e-9);   // timing.txt
  EXPECT_NE(r.output.find("OpenVINS"), std::string::npos) << r.output;
  EXPECT_EQ(slurp(out / "agent_1" / "estimate.tum").find("nan"), std::string::npos);
}

TEST(CliStream, McOverAFolderPrintsStreamsAndTheTrajectoryMean) {
  REQUIRE_UDEL_S0();
  const coopnav::test::TestDir dir("cli_stream_mc");
  // A folder with one stream (a link to it: the data is never copied).
  fs::create_directories(dir.path() / "set");
  fs::create_directory_symlink(udel_s0(), dir.path() / "set" / "udel_gore_s0");
  const auto r = run("mc --dataset " + (dir.path() / "set").string() + " --out " + (dir.path() / "mc").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("udel_gore mean (1)"), std::string::npos) << r.output;
  const auto s = load(dir.path() / "mc" / "summary.json");
  EXPECT_TRUE(s["streams"].contains("udel_gore_s0"));
  EXPECT_EQ(s["means"]["udel_gore"]["coopnav"]["streams"], 1);
  EXPECT_NEAR(s["means"]["udel_gore"]["openvins"]["ori_rmse_deg"].get<double>(), 0.416, 5e-4);
}

TEST(CliStream, ABrokenStreamIsRefusedNamingFileLineAndColumn) {
  REQUIRE_UDEL_S0();
  const coopnav::test::TestDir dir("cli_stream_broken");
  const fs::path st = dir.path() / "broken_s0";
  fs::create_directories(st);
  for (const char* f : {"imu.csv", "camera.yaml", "groundtruth.csv", "initial_state.csv"})
    fs::create_symlink(udel_s0() / f, st / f);
  std::ofstream(st / "features.csv") << "t,cam,id,u,v,un\n";
  const auto r = run("run --dataset " + st.string() + " --out " + (dir.path() / "run").string());
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("features.csv:1: missing column 'vn'"), std::string::npos) << r.output;
  const auto m = run("mc --dataset " + dir.path().string() + " --out " + (dir.path() / "mc").string());
  EXPECT_EQ(m.status, 1) << m.output;
  EXPECT_NE(m.output.find("features.csv:1: missing column 'vn'"), std::string::npos) << m.output;
}

// A stream is one run of the MSCKF: the scenario's options would be ignored, so they are refused with their name.
TEST(CliStream, McRefusesTheScenarioOptionsWithADataset) {
  for (const std::string opt : {"--runs 3", "--algorithms cec_vio", "--jobs 2", "--seed-offset 4", "--robots 1"}) {
    const auto r = run("mc --dataset " + fs::temp_directory_path().string() + " " + opt);
    EXPECT_NE(r.status, 0) << opt;
    EXPECT_NE(r.output.find(opt.substr(0, opt.find(' '))), std::string::npos) << opt << ": " << r.output;
    EXPECT_NE(r.output.find("excludes"), std::string::npos) << opt << ": " << r.output;
  }
}

TEST(CliStream, McWithoutScenarioOrDatasetSaysWhatToGive) {
  const auto r = run("mc");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("--dataset"), std::string::npos) << r.output;
}

}  // namespace
