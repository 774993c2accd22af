// DDS Security (issue 6, behavior 7): material made by deploy/make_security.sh (openssl) in a temporary
// directory; participants built from the project's profiles with DdsConfig::security_dir.
//  - a team authenticates and exchanges samples, and its payload never appears in clear on the wire;
//  - participants without a valid certificate (another CA, or no security at all) can neither read
//    nor write coopnav topics;
//  - an authenticated participant whose permissions do not allow publishing update-messages is refused,
//    and none of its samples reach the agents; what it is allowed to publish does reach them.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <thread>

#include <fastrtps/xmlparser/XMLProfileManager.h>

#include "coopnav/transport/dds_bus.hpp"
#include "../support/test_dir.hpp"
#include "test_helpers.hpp"

using namespace coopnav;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

// The material is made once per test program (about 1 s of openssl) and deleted at its exit (it holds keys).
struct Material {
  std::string dir;
  ~Material() {
    if (dir.empty()) return;
    std::error_code ec;
    fs::remove_all(fs::path(dir).parent_path(), ec);  // the test's own directory: material and its log
  }
};

const std::string& material() {
  static const Material m{[] {
    const fs::path d = test::make_temp_dir("security") / "material";
    const std::string cmd = "bash " + std::string(COOPNAV_SOURCE_DIR) + "/deploy/make_security.sh " + d.string() +
                            " --agents 2 --test-material > " + d.string() + ".log 2>&1";
    return std::system(cmd.c_str()) == 0 ? d.string() : std::string();
  }()};
  return m.dir;
}

// Participants of one process would otherwise hand samples over in memory (Fast DDS intraprocess delivery),
// past the transports and their security: these tests want every sample on the wire.
using test::no_intraprocess;

#define REQUIRE_MATERIAL()                                                                              \
  no_intraprocess();                                                                                    \
  if (std::system("command -v openssl > /dev/null 2>&1") != 0) GTEST_SKIP() << "openssl not installed"; \
  ASSERT_FALSE(material().empty()) << "deploy/make_security.sh failed (see its log next to the temp dir)"

transport::DdsConfig secure(const std::string& name, int id, int domain, const std::string& dir = material()) {
  auto c = test::dds_config("udp_loopback", id, domain);
  c.participant_name = name;
  c.security_dir = dir;
  return c;
}

msg::UpdateMessage update(std::uint32_t sender, std::uint64_t seq, double marker) {
  msg::UpdateMessage u;
  u.sender(sender);
  u.seq(seq);
  u.step(1);
  u.r_bar({marker, marker, marker});
  return u;
}

bool wait_for(const std::function<bool()>& done, std::chrono::milliseconds timeout,
              std::initializer_list<transport::DdsBus*> buses) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    for (auto* b : buses) b->poll(10ms);
    if (done()) return true;
  }
  return done();
}

// Counts occurrences of the 8 bytes of `marker` in outgoing RTPS messages.
struct WireWatch {
  explicit WireWatch(double marker) { std::memcpy(pattern, &marker, 8); }
  unsigned char pattern[8];
  std::atomic<long> hits{0}, messages{0};
  std::function<void(const unsigned char*, std::size_t)> tap() {
    return [this](const unsigned char* d, std::size_t n) {
      ++messages;
      for (std::size_t i = 0; i + 8 <= n; ++i) {
        if (std::memcmp(d + i, pattern, 8) == 0) ++hits;
      }
    };
  }
};

// Agent 1 publishes update-messages carrying `marker` until agent 2 has `want` of them (or the timeout).
long exchange(transport::DdsBus& a1, transport::DdsBus& a2, double marker, int want, std::chrono::seconds timeout) {
  long received = 0;
  a2.subscribe<msg::UpdateMessage>([&](const msg::UpdateMessage& u) {
    if (u.sender() == 1 && !u.r_bar().empty() && u.r_bar()[0] == marker) ++received;
  });
  a1.prepare<msg::UpdateMessage>();
  wait_for([&] { return a1.matched("coopnav/UpdateMessage").writer_matched > 0; }, timeout, {&a1, &a2});
  for (int k = 1; k <= want; ++k) a1.publish(update(1, k, marker));
  wait_for([&] { return received >= want; }, timeout, {&a1, &a2});
  return received;
}

}  // namespace

TEST(DdsSecurity, TeamAuthenticatesAndItsPayloadIsEncryptedOnTheWire) {
  REQUIRE_MATERIAL();
  const int domain = test::private_domain(61);
  const double marker = 4.123456789012345e7;
  WireWatch watch(marker);
  auto c1 = secure("coopnav-agent-1", 1, domain);
  c1.wire_tap = watch.tap();
  transport::DdsBus a1(c1);
  transport::DdsBus a2(secure("coopnav-agent-2", 2, domain));
  const long received = exchange(a1, a2, marker, 20, 20s);
  EXPECT_EQ(received, 20) << "the authenticated team did not exchange its samples";
  EXPECT_GT(watch.messages.load(), 0) << "the wire tap saw nothing: the check below would be vacuous";
  EXPECT_EQ(watch.hits.load(), 0) << "the update-message payload went on the wire in clear";
  std::printf("[figure] security: 20/20 update-messages authenticated and delivered; %ld RTPS messages sent, "
              "the payload pattern found in %ld of them\n", watch.messages.load(), watch.hits.load());
}

// The control of the test above: without security the same tap does see the payload.
TEST(DdsSecurity, WithoutSecurityThePayloadIsVisibleOnTheWire) {
  no_intraprocess();
  const int domain = test::private_domain(62);
  const double marker = 4.123456789012345e7;
  WireWatch watch(marker);
  auto c1 = test::dds_config("udp_loopback", 1, domain);
  c1.wire_tap = watch.tap();
  transport::DdsBus a1(c1);
  transport::DdsBus a2(test::dds_config("udp_loopback", 2, domain));
  EXPECT_EQ(exchange(a1, a2, marker, 20, 20s), 20);
  EXPECT_GT(watch.hits.load(), 0) << "the tap does not see payloads, so the encryption check proves nothing";
}

TEST(DdsSecurity, ParticipantsWithoutAValidCertificateCanNeitherReadNorWrite) {
  REQUIRE_MATERIAL();
  const int domain = test::private_domain(63);
  const double team_marker = 1.5, intruder_marker = 666.0;
  transport::DdsBus a1(secure("coopnav-agent-1", 1, domain));
  transport::DdsBus a2(secure("coopnav-agent-2", 2, domain));
  // Another authority's material (certificate, governance and permissions all valid under *its* CA).
  transport::DdsBus foreign(secure("coopnav-intruder", 3, domain, material() + "/untrusted"));
  // No security at all, same domain and profile.
  transport::DdsBus plain(test::dds_config("udp_loopback", 4, domain));
  // Each intruder reads the topic (it also hears its own samples: only the team's count) and writes it.
  long team_samples_at_intruders = 0, intruder_samples_at_agent = 0, team_received = 0;
  for (auto* b : {&foreign, &plain}) {
    b->subscribe<msg::UpdateMessage>([&](const msg::UpdateMessage& u) {
      team_samples_at_intruders += !u.r_bar().empty() && u.r_bar()[0] == team_marker;
    });
    b->prepare<msg::UpdateMessage>();
  }
  a2.subscribe<msg::UpdateMessage>([&](const msg::UpdateMessage& u) {
    if (u.r_bar().empty()) return;
    intruder_samples_at_agent += u.r_bar()[0] == intruder_marker;
    team_received += u.r_bar()[0] == team_marker;
  });
  a1.prepare<msg::UpdateMessage>();
  // The team works (control) while the intruders publish all along, as robot 1 and in sequence.
  std::uint64_t seq = 0;
  const auto end = std::chrono::steady_clock::now() + 6s;
  while (std::chrono::steady_clock::now() < end) {
    ++seq;
    foreign.publish(update(1, seq, intruder_marker));
    plain.publish(update(1, seq, intruder_marker));
    if (a1.matched("coopnav/UpdateMessage").writer_matched > 0) a1.publish(update(1, seq, team_marker));
    for (auto* b : {&a1, &a2, &foreign, &plain}) b->poll(20ms);
  }
  EXPECT_GT(team_received, 0) << "the team itself did not communicate: the test would prove nothing";
  EXPECT_EQ(intruder_samples_at_agent, 0) << "an agent accepted a sample from a participant without a valid certificate";
  EXPECT_EQ(team_samples_at_intruders, 0) << "a participant without a valid certificate read the team's samples";
  // Matching: the team's writer and reader see each other only; each intruder sees only itself.
  EXPECT_EQ(a1.matched("coopnav/UpdateMessage").writer_matched, 1);
  EXPECT_EQ(a2.matched("coopnav/UpdateMessage").reader_matched, 1);
  for (auto* b : {&foreign, &plain}) {
    EXPECT_EQ(b->matched("coopnav/UpdateMessage").writer_matched, 1) << "an intruder matched a team endpoint";
    EXPECT_EQ(b->matched("coopnav/UpdateMessage").reader_matched, 1) << "an intruder matched a team endpoint";
  }
  std::printf("[figure] security: team delivered %ld samples; untrusted-CA and unsecured participants published %llu "
              "each: %ld reached the agent, they read %ld of the team's\n", team_received,
              static_cast<unsigned long long>(seq), intruder_samples_at_agent, team_samples_at_intruders);
}

TEST(DdsSecurity, AuthenticatedParticipantNotPermittedToPublishUpdatesIsRefused) {
  REQUIRE_MATERIAL();
  const int domain = test::private_domain(64);
  transport::DdsBus agent(secure("coopnav-agent-1", 1, domain));
  transport::DdsBus rogue(secure("coopnav-rogue", 110, domain));  // permissions: publish coopnav/Heartbeat only
  long heartbeats = 0, updates = 0;
  agent.subscribe<msg::Heartbeat>([&](const msg::Heartbeat& h) { heartbeats += h.sender() == 110; });
  agent.subscribe<msg::UpdateMessage>([&](const msg::UpdateMessage&) { ++updates; });
  // Its own access control refuses the writer.
  EXPECT_THROW(rogue.prepare<msg::UpdateMessage>(), std::runtime_error);
  // What it may publish arrives (so it is authenticated and the agent listens).
  rogue.prepare<msg::Heartbeat>();
  std::uint64_t seq = 0;
  wait_for([&] {
    msg::Heartbeat h;
    h.sender(110);
    h.seq(++seq);
    h.role(msg::TOOL);
    rogue.publish(h);
    return heartbeats > 0;
  }, 20s, {&agent, &rogue});
  EXPECT_GT(heartbeats, 0) << "the authenticated rogue's permitted heartbeats never arrived: the test proves nothing";
  EXPECT_EQ(updates, 0);
}

// A rogue whose software skips its own check (its governance, signed by the team CA, turns write access
// control off for coopnav/UpdateMessage only): its writer is created, but the agent checks the rogue's signed
// permissions itself and never matches it; its heartbeats (permitted, same governance rule) still arrive.
TEST(DdsSecurity, AgentsEnforceThePermissionsOfARogueThatSkipsItsOwnCheck) {
  REQUIRE_MATERIAL();
  const int domain = test::private_domain(65);
  transport::DdsBus agent(secure("coopnav-agent-1", 1, domain));
  transport::DdsBus rogue(secure("coopnav-rogue", 110, domain, material() + "/no_local_check"));
  long updates = 0, heartbeats = 0;
  agent.subscribe<msg::UpdateMessage>([&](const msg::UpdateMessage&) { ++updates; });
  agent.subscribe<msg::Heartbeat>([&](const msg::Heartbeat& h) { heartbeats += h.sender() == 110; });
  rogue.prepare<msg::UpdateMessage>();  // not refused locally any more
  rogue.prepare<msg::Heartbeat>();
  std::uint64_t seq = 0;
  const auto end = std::chrono::steady_clock::now() + 6s;
  while (std::chrono::steady_clock::now() < end) {
    ++seq;
    rogue.publish(update(1, seq, 7.0));
    msg::Heartbeat h;
    h.sender(110);
    h.seq(seq);
    h.role(msg::TOOL);
    rogue.publish(h);
    agent.poll(20ms);
    rogue.poll(0ms);
  }
  EXPECT_GT(heartbeats, 0) << "the rogue's permitted heartbeats never arrived: the refusal below would prove nothing";
  EXPECT_EQ(updates, 0) << "an agent accepted update-messages from a participant not permitted to publish them";
  EXPECT_EQ(rogue.matched("coopnav/UpdateMessage").writer_matched, 0);
  std::printf("[figure] security: rogue without publish permission sent %llu update-messages: %ld accepted; "
              "its permitted heartbeats accepted: %ld\n", static_cast<unsigned long long>(seq), updates, heartbeats);
}
