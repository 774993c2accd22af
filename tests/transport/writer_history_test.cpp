// A writer's history stays one contiguous run of sequence numbers, however long the run (issue 13).
// Fast DDS 2.9.1 sends, on every periodic heartbeat, a GAP for every hole between the first and the last
// sample of a writer's history, and the reader pays a syscall per sequence number of it (DESIGN.md). A writer
// that holds several instances replaced at different rates gets such a hole, growing with the run: the fusion
// center's Estimate, once keyed by robot too, when a robot leaves the team. What a late reader gets
// (TRANSIENT_LOCAL) is exactly the writer's history, so this checks the history itself, not the timing:
// with the old key it got 8020 samples spread over 12079 sequence numbers (or nothing in 60 s).
#include <gtest/gtest.h>

#include <chrono>
#include <set>
#include <thread>

#include "coopnav/transport/messages.hpp"
#include "test_helpers.hpp"

using namespace coopnav;
using namespace std::chrono_literals;

namespace {

msg::Estimate estimate(std::uint64_t seq, long long step, std::uint32_t robot) {
  msg::Estimate e;
  e.sender(0);  // the fusion center
  e.seq(seq);
  e.step(step);
  e.stamp(0.02 * static_cast<double>(step));
  e.robot(robot);
  e.x({1.0, 2.0, 0.5});
  e.P().rows(3);
  e.P().cols(3);
  e.P().data(std::vector<double>(9, 0.01));
  return e;
}

}  // namespace

// The center's pattern of a run in which robot 2 leaves: three robots' estimates per step, then two, for more
// steps than the history holds. A late reader must get one contiguous run of the last samples, none older.
TEST(WriterHistory, StaysContiguousWhenARobotStopsBeingEstimated) {
  const int domain = test::private_domain(41);
  transport::DdsBus center(test::dds_config("default", 0, domain));
  const int depth = center.history_depth();
  ASSERT_GT(depth, 0) << "the shipped profile keeps the last samples (KEEP_LAST)";
  center.prepare<msg::Estimate>();
  std::uint64_t seq = 0;
  long long step = 0;
  for (; step < 20; ++step) {
    for (std::uint32_t robot : {1u, 2u, 3u}) center.publish(estimate(++seq, step, robot));
  }
  // Robots 1 and 3 alone until each has written more than the depth.
  for (const long long end = step + depth / 2 + depth + 10; step < end; ++step) {
    for (std::uint32_t robot : {1u, 3u}) center.publish(estimate(++seq, step, robot));
  }
  const std::uint64_t written = seq;

  transport::DdsBus late(test::dds_config("default", 1, domain));
  std::set<std::uint64_t> got;
  late.subscribe<msg::Estimate>([&](const msg::Estimate& e) { got.insert(e.seq()); });
  // A reliable reader gets a writer's samples in order, so once the newest is in, the whole history is.
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (!got.count(written) && std::chrono::steady_clock::now() < deadline) late.poll(20ms);
  late.poll(100ms);
  ASSERT_TRUE(got.count(written)) << "the late reader did not get the newest sample in 60 s (got " << got.size()
                                  << "; matched writers " << late.matched("coopnav/Estimate").reader_matched << ")";
  EXPECT_LE(got.size(), static_cast<std::size_t>(depth))
      << "the writer holds more than its depth: samples of a robot no longer estimated stayed behind";
  EXPECT_EQ(*got.rbegin() - *got.begin() + 1, got.size())
      << "the history has holes (first " << *got.begin() << ", last " << *got.rbegin() << ", " << got.size()
      << " samples): the writer sends GAPs for them on every heartbeat";
  std::printf("[figure] Estimate writer after %llu samples (robot 2 left at step 20): a late reader got %zu samples, "
              "seq %llu..%llu (depth %d)\n",
              static_cast<unsigned long long>(written), got.size(), static_cast<unsigned long long>(*got.begin()),
              static_cast<unsigned long long>(*got.rbegin()), depth);
}

// Every writer publishes only its own sender's messages, so no type needs a DDS key, and none has one: Fast DDS'
// per-instance KEEP_LAST replacement can leave an old sample in a writer's history for good (seen on the Heartbeat
// writer of an agent, idl/Common.idl), a growing hole; without a key KEEP_LAST always drops the oldest sample.
TEST(WriterHistory, NoMessageTypeHasAKey) {
  int types = 0;
  transport::for_each_message_type([&](auto sample) {
    using T = decltype(sample);
    typename transport::TopicTraits<T>::PubSubType type;
    EXPECT_FALSE(type.m_isGetKeyDefined) << transport::TopicTraits<T>::name << " has a key";
    ++types;
  });
  EXPECT_GE(types, 20);
}
