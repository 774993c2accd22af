// Twelve separate processes (coopnav-dds-probe) on one host: all discover each other and each
// receives every other's reliable samples, on the default profile (UDP) and on shm. And liveliness: a
// peer that never polls its bus stays alive, a SIGKILLed one is lost by its beats, not by the DDS lease.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <thread>

#include "../support/child_process.hpp"
#include "../support/test_dir.hpp"
#include "test_helpers.hpp"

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
  std::vector<std::unique_ptr<coopnav::test::ChildProcess>> probes;
  const auto start = std::chrono::steady_clock::now();
  for (int id = 1; id <= team; ++id) {
    const std::string out = dir + "/probe_" + profile + "_" + std::to_string(id) + ".log";
    probes.push_back(std::make_unique<coopnav::test::ChildProcess>(
        std::vector<std::string>{probe, "--qos", coopnav::test::profiles_file() + ":" + profile, "--id",
                                 std::to_string(id), "--team", std::to_string(team), "--samples", "30", "--domain",
                                 std::to_string(domain), "--team-name", coopnav::test::private_team(), "--timeout",
                                 "90"},
        out));
    EXPECT_TRUE(probes.back()->started()) << "probe " << id << " not started";
  }
  Result r;
  for (std::size_t i = 0; i < probes.size(); ++i) {
    const int code = probes[i]->wait(std::chrono::seconds(120));
    const std::string out = dir + "/probe_" + profile + "_" + std::to_string(i + 1) + ".log";
    std::ifstream f(out);
    std::stringstream text;
    text << f.rdbuf();
    if (code != 0) {
      ++r.failures;
      ADD_FAILURE() << "probe " << i + 1 << " failed (exit " << code << "):\n" << text.str();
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

TEST(DdsMultiProcess, TwelveProcessesSharedMemory) {
  const auto r = run_team("shm", 12, coopnav::test::private_domain(11));
  EXPECT_EQ(r.failures, 0);
  std::printf("[figure] 12 processes, shm profile: every process heard all 11 peers within %.3f s "
              "(wall %.2f s)\n", r.max_discovery_s, r.wall_s);
}

// DdsBus liveliness (dds_bus.cpp): a peer process that holds its participant but never polls (a busy process)
// stays alive well past the beat timeout and the old 4 s lease; SIGKILLed, it is lost within the beat timeout
// (+ margin) while Fast DDS still lists its participant: the loss came from the missing beats, not from the
// participant lease (kept longer than any run: its expiry path can abort the survivor in Fast DDS 2.9.1).
TEST(DdsMultiProcess, SigkilledPeerIsLostByItsBeatsNotByTheLease) {
  // Reliable and best effort; not shm, where a peer killed while it holds a shared-memory mutex can abort the
  // watcher itself (profiles.xml).
  for (const char* profile : {"default", "best_effort"}) {
    SCOPED_TRACE(profile);
    const int domain = coopnav::test::private_domain(50 + (profile[0] == 'b'));
    auto config = coopnav::test::dds_config(profile, 1, domain);
    config.participant_name = "coopnav-watcher";
    coopnav::transport::DdsBus bus(config);
    const std::string probe = std::string(COOPNAV_BINARY_DIR) + "/bin/coopnav-dds-probe";
    const coopnav::test::TestDir tmp(std::string("probe_idle_") + profile);
    const std::string log = (tmp / "probe.log").string();
    // The probe in the bus's team (partition): its beats travel only there.
    coopnav::test::ChildProcess peer({probe, "--qos", coopnav::test::profiles_file() + ":" + profile, "--id", "2",
                                      "--team", "2", "--domain", std::to_string(domain), "--team-name",
                                      coopnav::test::private_team(), "--idle", "120"},
                                     log);
    ASSERT_TRUE(peer.started());
    const std::string name = "coopnav-dds-probe-2";
    auto alive = [&] {
      const auto m = bus.participants_by_name();
      const auto it = m.find(name);
      return it != m.end() && it->second;
    };
    const auto t0 = std::chrono::steady_clock::now();
    while (!alive() && std::chrono::steady_clock::now() - t0 < 30s) bus.poll(10ms);
    ASSERT_TRUE(alive()) << "never heard the probe's beats";
    // Busy but alive: 1.5 beat timeouts (6 s, more than the old 4 s lease) without a poll on its side.
    const auto busy_end = std::chrono::steady_clock::now() + 3 * config.alive_timeout / 2;
    while (std::chrono::steady_clock::now() < busy_end) {
      bus.poll(10ms);
      ASSERT_TRUE(alive()) << "an idle but live peer was taken for dead";
    }
    ASSERT_TRUE(peer.kill(SIGKILL));
    const auto killed = std::chrono::steady_clock::now();
    while (alive() && std::chrono::steady_clock::now() - killed < 20s) bus.poll(10ms);
    const double lost_after = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
    EXPECT_FALSE(alive());
    const double timeout_s = std::chrono::duration<double>(config.alive_timeout).count();
    EXPECT_GE(lost_after, timeout_s - 0.3);  // not before its last beat was due
    EXPECT_LE(lost_after, timeout_s + 1.5);
    // The DDS participant of the dead peer is still there: the lease did not (and will not) expire in a run.
    EXPECT_EQ(bus.peer_count(), 1u);
    EXPECT_TRUE(bus.participants_by_name().count(name));
    std::printf("[figure] %s: SIGKILLed peer lost after %.2f s (beat timeout %.1f s), its DDS participant still "
                "listed\n", profile, lost_after, timeout_s);
  }
}
