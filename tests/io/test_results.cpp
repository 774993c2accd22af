// Result files: full precision, TUM format, and complete lines after a SIGKILL.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "coopnav/io/results.hpp"
#include "../support/test_dir.hpp"

using namespace coopnav;
namespace fs = std::filesystem;

namespace {
std::vector<std::string> lines_of(const fs::path& p) {
  std::ifstream f(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(f, l);) out.push_back(l);
  return out;
}
std::vector<double> numbers(const std::string& line, char sep) {
  std::vector<double> out;
  std::stringstream ss(line);
  for (std::string tok; std::getline(ss, tok, sep);) out.push_back(std::stod(tok));
  return out;
}
}  // namespace

TEST(Results, StateCsvRoundTripsExactly) {
  const test::TestDir dir_dir("results_exact");
  const fs::path& dir = dir_dir;
  Eigen::VectorXd x(3);
  x << 0.1, -1.0 / 3.0, M_PI;
  Eigen::MatrixXd P(3, 3);
  P << 1e-300, 2, 3, 4, 5.000000000000001, 6, 7, 8, 9;
  {
    io::AgentFiles files(dir, 4, 3, true);
    files.state.write(12.3, 123, x, P);
    files.estimate.write_pose2(12.3, x);
  }
  const auto csv = lines_of(io::agent_dir(dir, 4) / "state.csv");
  ASSERT_EQ(csv.size(), 2u);
  EXPECT_EQ(csv[0].substr(0, 16), "t,step,x0,x1,x2,");
  const auto v = numbers(csv[1], ',');
  ASSERT_EQ(v.size(), 2u + 3 + 9);
  EXPECT_EQ(v[0], 12.3);
  EXPECT_EQ(v[1], 123);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(v[2 + i], x(i));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_EQ(v[5 + 3 * i + j], P(i, j));  // row-major

  const auto tum = lines_of(io::agent_dir(dir, 4) / "estimate.tum");
  ASSERT_EQ(tum.size(), 1u);
  const auto t = numbers(tum[0], ' ');
  ASSERT_EQ(t.size(), 8u);
  EXPECT_EQ(t[3], 0.0);  // z
  const double yaw = 2 * std::atan2(t[6], t[7]);
  EXPECT_NEAR(yaw, M_PI, 1e-15);
  EXPECT_NEAR(t[4] * t[4] + t[5] * t[5] + t[6] * t[6] + t[7] * t[7], 1.0, 1e-15);
  EXPECT_TRUE(fs::exists(io::agent_dir(dir, 4) / "truth.tum"));
}

TEST(Results, KilledWriterLeavesCompleteLines) {
  const test::TestDir dir_dir("results_kill");
  const fs::path& dir = dir_dir;
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    io::AgentFiles files(dir, 1, 3, false);
    for (long k = 0; k < 500; ++k) {
      files.state.write(0.1 * k, k, Eigen::Vector3d::Constant(k), Eigen::Matrix3d::Identity());
    }
    ::kill(::getpid(), SIGKILL);  // no destructor, no flush at exit
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  const auto csv = lines_of(io::agent_dir(dir, 1) / "state.csv");
  ASSERT_EQ(csv.size(), 501u);
  EXPECT_EQ(numbers(csv.back(), ',').size(), 14u);
  EXPECT_EQ(numbers(csv.back(), ',')[1], 499);
}

TEST(Results, SummaryIsWrittenAtomically) {
  const test::TestDir p_dir("summary_atomic");
  const fs::path p = p_dir / "summary.json";
  io::write_json_atomic(p, {{"rmse", 0.25}, {"robots", {1, 2, 3}}});
  std::ifstream f(p);
  const auto j = nlohmann::json::parse(f);
  EXPECT_EQ(j.at("rmse").get<double>(), 0.25);
  EXPECT_FALSE(fs::exists(p.string() + ".tmp"));
}
