// Twelve separate processes (coopnav-dds-probe) on one host: all discover each other and each
// receives every other's reliable samples, on the default profile and on udp_loopback.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include "../support/test_dir.hpp"
#include "test_helpers.hpp"

extern char** environ;
using namespace std::chrono_literals;

namespace {

struct Result {
  int failures = 0;
  double max_discovery_s = 0;
  double wall_s = 0;
};

Result run_team(const std::string& profile, int team, int domain) {
  const std::string probe = std::string(COOPNAV_BINARY_DIR) + "/bin/coopnav-dds-probe";
  const coopnav::test::TestDir tmp("probe_" + profile);
  const std::string dir = tmp.string();
  std::vector<pid_t> pids;
  const auto start = std::chrono::steady_clock::now();
  for (int id = 1; id <= team; ++id) {
    const std::string out = dir + "/probe_" + profile + "_" + std::to_string(id) + ".log";
    std::vector<std::string> args = {probe, "--qos", coopnav::test::profiles_file() + ":" + profile,
                                     "--id", std::to_string(id), "--team", std::to_string(team),
                                     "--samples", "30", "--domain", std::to_string(domain),
                                     "--team-name", coopnav::test::private_team(),
                                     "--timeout", "90"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    pid_t pid;
    EXPECT_EQ(posix_spawn(&pid, probe.c_str(), &fa, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&fa);
    pids.push_back(pid);
  }
  Result r;
  for (std::size_t i = 0; i < pids.size(); ++i) {
    int status = 0;
    waitpid(pids[i], &status, 0);
    const std::string out = dir + "/probe_" + profile + "_" + std::to_string(i + 1) + ".log";
    std::ifstream f(out);
    std::stringstream text;
    text << f.rdbuf();
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      ++r.failures;
      ADD_FAILURE() << "probe " << i + 1 << " failed:\n" << text.str();
      continue;
    }
    const auto pos = text.str().find("after ");
    if (pos != std::string::npos) r.max_discovery_s = std::max(r.max_discovery_s, std::stod(text.str().substr(pos + 6)));
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace

TEST(DdsMultiProcess, TwelveProcessesDefaultProfile) {
  const auto r = run_team("default", 12, coopnav::test::private_domain(10));
  EXPECT_EQ(r.failures, 0);
  std::printf("[figure] 12 processes, default profile: every process heard all 11 peers within %.3f s "
              "(wall %.2f s)\n", r.max_discovery_s, r.wall_s);
}

TEST(DdsMultiProcess, TwelveProcessesUdpLoopback) {
  const auto r = run_team("udp_loopback", 12, coopnav::test::private_domain(11));
  EXPECT_EQ(r.failures, 0);
  std::printf("[figure] 12 processes, udp_loopback: every process heard all 11 peers within %.3f s "
              "(wall %.2f s)\n", r.max_discovery_s, r.wall_s);
}
