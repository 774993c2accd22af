// The same conformance tests run against both Bus implementations: in-process and Fast DDS (two
// participants in this process, default profile, a private domain).
#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <vector>

#include "coopnav/transport/inprocess_bus.hpp"
#include "test_helpers.hpp"

using namespace coopnav;
using namespace std::chrono_literals;

namespace {

/// Two endpoints and a way to make progress until a condition holds.
struct Pair {
  virtual ~Pair() = default;
  transport::Bus* a = nullptr;
  transport::Bus* b = nullptr;
  /// Polls both until pred() or the deadline; returns pred().
  virtual bool pump_until(const std::function<bool()>& pred, std::chrono::milliseconds deadline) = 0;
  virtual void wait_matched() {}
};

struct InProcessPair : Pair {
  transport::InProcessNetwork net;
  std::unique_ptr<transport::InProcessBus> ea = net.join(), eb = net.join();
  InProcessPair() {
    a = ea.get();
    b = eb.get();
  }
  bool pump_until(const std::function<bool()>& pred, std::chrono::milliseconds) override {
    net.run_until_idle();
    return pred();
  }
};

struct DdsPair : Pair {
  std::unique_ptr<transport::DdsBus> ea, eb;
  DdsPair() {
    const int domain = test::private_domain(1);
    ea = std::make_unique<transport::DdsBus>(test::dds_config("default", 1, domain));
    eb = std::make_unique<transport::DdsBus>(test::dds_config("default", 2, domain));
    a = ea.get();
    b = eb.get();
  }
  bool pump_until(const std::function<bool()>& pred, std::chrono::milliseconds deadline) override {
    const auto end = std::chrono::steady_clock::now() + deadline;
    while (!pred() && std::chrono::steady_clock::now() < end) {
      a->poll(5ms);
      b->poll(5ms);
    }
    return pred();
  }
};

msg::Heartbeat beat(std::uint32_t sender, std::uint64_t seq) {
  msg::Heartbeat h;
  h.sender(sender);
  h.seq(seq);
  h.step(static_cast<long long>(seq));
  h.stamp(0.5 * seq);
  h.role(msg::AGENT);
  return h;
}

using Factory = std::function<std::unique_ptr<Pair>()>;

class BusConformance : public ::testing::TestWithParam<std::pair<const char*, Factory>> {};

}  // namespace

TEST_P(BusConformance, EverySubscriberGetsEverySampleInOrder) {
  auto p = GetParam().second();
  std::vector<std::uint64_t> at_a, at_b;
  p->a->subscribe<msg::Heartbeat>([&](const msg::Heartbeat& h) { at_a.push_back(h.seq()); });
  p->b->subscribe<msg::Heartbeat>([&](const msg::Heartbeat& h) {
    EXPECT_EQ(h.stamp(), 0.5 * h.seq());
    at_b.push_back(h.seq());
  });
  // Reliable + transient-local: samples written before matching still arrive (DDS).
  for (std::uint64_t s = 1; s <= 50; ++s) p->a->publish(beat(1, s));
  ASSERT_TRUE(p->pump_until([&] { return at_a.size() == 50 && at_b.size() == 50; }, 10s))
      << "a got " << at_a.size() << ", b got " << at_b.size();
  for (std::uint64_t s = 1; s <= 50; ++s) {
    EXPECT_EQ(at_a[s - 1], s);  // own participant receives its samples too
    EXPECT_EQ(at_b[s - 1], s);
  }
}

TEST_P(BusConformance, CallbacksRunOnlyInsidePoll) {
  auto p = GetParam().second();
  int got = 0;
  p->b->subscribe<msg::Heartbeat>([&](const msg::Heartbeat&) { ++got; });
  p->a->publish(beat(1, 1));
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(got, 0);
  ASSERT_TRUE(p->pump_until([&] { return got == 1; }, 10s));
}

TEST_P(BusConformance, TopicsAreSeparateAndStatisticsCountBytes) {
  auto p = GetParam().second();
  int beats = 0, updates = 0;
  p->b->subscribe<msg::Heartbeat>([&](const msg::Heartbeat&) { ++beats; });
  p->b->subscribe<msg::UpdateMessage>([&](const msg::UpdateMessage& u) {
    EXPECT_EQ(u.r_bar().size(), 3u);
    ++updates;
  });
  msg::UpdateMessage u;
  u.sender(1);
  u.seq(1);
  u.r_bar({1, 2, 3});
  p->a->publish(u);
  p->a->publish(beat(1, 1));
  p->a->publish(beat(1, 2));
  ASSERT_TRUE(p->pump_until([&] { return beats == 2 && updates == 1; }, 10s));
  const auto& sent = p->a->statistics().sent;
  EXPECT_EQ(sent.at("coopnav/Heartbeat").messages, 2u);
  EXPECT_EQ(sent.at("coopnav/UpdateMessage").messages, 1u);
  EXPECT_EQ(sent.at("coopnav/UpdateMessage").bytes, transport::serialized_size(u));
  const auto& rec = p->b->statistics().received;
  EXPECT_EQ(rec.at("coopnav/Heartbeat").bytes, 2 * transport::serialized_size(beat(1, 1)));
}

TEST_P(BusConformance, ManySubscribersOnOneEndpoint) {
  auto p = GetParam().second();
  int first = 0, second = 0;
  p->b->subscribe<msg::Heartbeat>([&](const msg::Heartbeat&) { ++first; });
  p->b->subscribe<msg::Heartbeat>([&](const msg::Heartbeat&) { ++second; });
  p->a->publish(beat(1, 1));
  ASSERT_TRUE(p->pump_until([&] { return first == 1 && second == 1; }, 10s));
}

INSTANTIATE_TEST_SUITE_P(
    Buses, BusConformance,
    ::testing::Values(
        std::make_pair("InProcess", Factory([] { return std::unique_ptr<Pair>(new InProcessPair()); })),
        std::make_pair("FastDds", Factory([] { return std::unique_ptr<Pair>(new DdsPair()); }))),
    [](const auto& info) { return std::string(info.param.first); });

// Two teams on one domain (DdsConfig::team): the partitions keep their samples apart, and participants_by_name()
// and peer_count() count only the own team, although the other team's participants are discovered as
// participants (partitions act on endpoints only). Agent 2 of team B has the same participant name and sender id
// as agent 2 of team A: when A's agent 2 leaves, A must see it gone although B's namesake is still there.
TEST(DdsTeams, AnotherTeamOnTheDomainIsNeitherHeardNorCounted) {
  const int domain = test::private_domain(2);
  auto config = [&](const std::string& team, int participant_id, const std::string& name) {
    auto c = test::dds_config("default", participant_id, domain);
    c.team = team;
    c.participant_name = name;
    return c;
  };
  const std::string team_a = test::private_team() + "-a", team_b = test::private_team() + "-b";
  auto a1 = std::make_unique<transport::DdsBus>(config(team_a, 1, "coopnav-agent-1"));
  auto a2 = std::make_unique<transport::DdsBus>(config(team_a, 2, "coopnav-agent-2"));
  auto b1 = std::make_unique<transport::DdsBus>(config(team_b, 3, "coopnav-agent-1"));
  auto b2 = std::make_unique<transport::DdsBus>(config(team_b, 4, "coopnav-agent-2"));
  std::vector<std::uint64_t> at_a1, at_b1;
  a1->subscribe<msg::Heartbeat>([&](const msg::Heartbeat& h) { at_a1.push_back(h.seq()); });
  b1->subscribe<msg::Heartbeat>([&](const msg::Heartbeat& h) { at_b1.push_back(h.seq()); });
  a2->prepare<msg::Heartbeat>();
  b2->prepare<msg::Heartbeat>();
  std::vector<transport::DdsBus*> all = {a1.get(), a2.get(), b1.get(), b2.get()};
  auto pump_until = [&](const std::function<bool()>& pred) {
    const auto end = std::chrono::steady_clock::now() + 15s;
    while (!pred() && std::chrono::steady_clock::now() < end) {
      for (auto* b : all) b->poll(2ms);
    }
    return pred();
  };
  // Everyone discovered everyone (2 of each team at a1 and b1), and the Heartbeat endpoints matched in each team.
  ASSERT_TRUE(pump_until([&] {
    return a1->peer_count() == 1 && a1->other_team_participants() == 2 && b1->peer_count() == 1 &&
           b1->other_team_participants() == 2 && a1->matched("coopnav/Heartbeat").reader_matched == 1 &&
           b1->matched("coopnav/Heartbeat").reader_matched == 1 && a2->matched("coopnav/Heartbeat").writer_matched == 1 &&
           b2->matched("coopnav/Heartbeat").writer_matched == 1;
  })) << "a1: " << a1->peer_count() << " of its team, " << a1->other_team_participants() << " others";
  for (std::uint64_t k = 1; k <= 5; ++k) {
    a2->publish(beat(2, k));
    b2->publish(beat(2, 100 + k));
  }
  ASSERT_TRUE(pump_until([&] { return at_a1.size() >= 5 && at_b1.size() >= 5; }));
  for (auto* b : all) b->poll(200ms);  // anything of the other team would have arrived by now too
  EXPECT_EQ(at_a1, (std::vector<std::uint64_t>{1, 2, 3, 4, 5}));
  EXPECT_EQ(at_b1, (std::vector<std::uint64_t>{101, 102, 103, 104, 105}));
  EXPECT_EQ(a1->matched("coopnav/Heartbeat").reader_matched, 1);
  EXPECT_EQ(a1->participants_by_name(), (std::map<std::string, bool>{{"coopnav-agent-2", true}}));

  all = {a1.get(), b1.get(), b2.get()};
  a2.reset();  // leaves: its participant is removed at once
  ASSERT_TRUE(pump_until([&] { return !a1->participants_by_name().at("coopnav-agent-2"); }))
      << "team A still counts a 'coopnav-agent-2' as alive: team B's";
  EXPECT_EQ(a1->peer_count(), 0u);
  EXPECT_EQ(b1->participants_by_name(), (std::map<std::string, bool>{{"coopnav-agent-2", true}}));
}
