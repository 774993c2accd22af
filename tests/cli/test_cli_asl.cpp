// `coopnav run --dataset DIR` on a EuRoC directory (the real clip euroc_micro; issue 19): the result files of one
// algorithm and of a team of two, summary.json, the table, and the error without ground truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>

#include "../support/test_data.hpp"
#include "../support/test_dir.hpp"
#include "cli_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using namespace coopnav::cli_test;

fs::path micro() { return coopnav::test::euroc_clip(); }
fs::path truth() { return coopnav::test::euroc_clip_truth(); }

#define REQUIRE_CLIP()                                                                                     \
  COOPNAV_NEEDS_DATA(fs::is_directory(micro() / "mav0") && fs::is_regular_file(truth()),                   \
                     "EuRoC clip " << micro().string() << " or its ground truth " << truth().string() << " is absent")

int lines(const fs::path& p) {
  const std::string s = slurp(p);
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

}  // namespace

TEST(CliAsl, RunWritesTumFilesAndTheFiguresOfTheField) {
  REQUIRE_CLIP();
  coopnav::test::TestDir dir("cli_asl");
  const auto out = dir.path() / "run";
  const auto r = run("run --dataset " + micro().string() + " --ground-truth " + truth().string() + " --out " +
                     out.string() + " --algorithms msckf,disc_vio");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("matches per stereo pair"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("disc_vio"), std::string::npos) << r.output;
  for (const char* a : {"msckf", "disc_vio"}) {
    for (int id : {1, 2}) {
      const auto agent = out / a / ("agent_" + std::to_string(id));
      for (const char* f : {"estimate.tum", "estimate_aligned.tum", "truth.tum"}) EXPECT_EQ(lines(agent / f), 94) << agent / f;
      EXPECT_EQ(lines(agent / "state.csv"), 95) << agent;  // with its header
    }
  }
  const auto s = load(out / "summary.json");
  EXPECT_EQ(s["type"], "asl");
  EXPECT_EQ(s["input"]["front_end"]["cam0"]["frames"], 95);
  EXPECT_GT(s["input"]["cross_matching"]["precision"].get<double>(), 0.95);
  EXPECT_EQ(s["input"]["skipped_data_csv_lines"]["cam1"].size(), 4u);
  const auto& m = s["algorithms"]["msckf"]["robots"]["1"];
  EXPECT_EQ(m["camera"], "cam0");
  EXPECT_EQ(m["ate"]["alignment"], "first_pose");
  EXPECT_LT(m["ate"]["position_rmse_m"].get<double>(), 0.05);
  EXPECT_EQ(m["rpe_time"][0]["segment_s"], 1.0);
  EXPECT_GT(m["rpe_time"][0]["segments"].get<int>(), 0);
  EXPECT_TRUE(fs::exists(out / "msckf" / "summary.json"));
}

TEST(CliAsl, WithoutGroundTruthTheRunIsRefusedNamingWhatIsMissing) {
  REQUIRE_CLIP();
  coopnav::test::TestDir dir("cli_asl_nogt");
  const auto r = run("run --dataset " + micro().string() + " --out " + (dir.path() / "run").string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("state_groundtruth_estimate0/data.csv"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--ground-truth"), std::string::npos) << r.output;
  const auto bad = run("run --dataset " + micro().string() + " --ground-truth " + truth().string() +
                       " --algorithms imdcl --out " + (dir.path() / "run2").string());
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("msckf, cec_vio or disc_vio"), std::string::npos) << bad.output;
}
