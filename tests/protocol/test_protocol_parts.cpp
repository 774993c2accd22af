// The parts of the interim-master protocol, alone: no estimator, no Bus. Each test states a rule of
// docs/protocol.md and checks the part against it, written out by hand.
#include <gtest/gtest.h>

#include <map>
#include <set>
#include <vector>

#include "Localization.h"
#include "Runtime.h"
#include "coopnav/protocol/algorithm.hpp"
#include "coopnav/protocol/membership.hpp"
#include "coopnav/protocol/repair_cache.hpp"
#include "coopnav/protocol/slot_schedule.hpp"

namespace coopnav::protocol {
namespace {

TEST(SlotSchedule, OrderFormsOnlyOnceEveryLiveMemberAnnounced) {
  SlotSchedule s;
  s.begin_step();
  s.announce(5, 3, 2);
  s.announce(5, 1, 1);
  const std::set<int> live{1, 2, 3};
  EXPECT_FALSE(s.form(5, live, nullptr));  // robot 2 has not announced
  EXPECT_FALSE(s.known());
  EXPECT_FALSE(s.complete());
  s.announce(6, 2, 4);                     // a Heartbeat of the next step does not count for this one
  EXPECT_FALSE(s.form(5, live, nullptr));
  s.announce(5, 2, 0);
  ASSERT_TRUE(s.form(5, live, nullptr));
  // Masters by ascending id, each its count: 1 -> slot 0, 2 -> none, 3 -> slots 1, 2.
  EXPECT_EQ(s.total(), 3);
  EXPECT_EQ(s.master(0), 1);
  EXPECT_EQ(s.master(1), 3);
  EXPECT_EQ(s.master(2), 3);
  EXPECT_EQ(s.first_slot(1), 0);
  EXPECT_EQ(s.first_slot(2), 1);  // a master with no slot starts where the next one does
  EXPECT_EQ(s.first_slot(3), 1);
  EXPECT_EQ(s.first_slot(4), -1);
  EXPECT_FALSE(s.complete());
  for (int i = 0; i < 3; ++i) s.count_applied();
  EXPECT_TRUE(s.complete());
  EXPECT_EQ((*s.counted(5)), (std::map<int, long>{{1, 1}, {2, 0}, {3, 2}}));
}

TEST(SlotSchedule, ADroppedRobotsCountedHeartbeatMakesItAMasterAndOthersAreIgnored) {
  SlotSchedule s;
  s.begin_step();
  s.announce(7, 1, 1);
  s.announce(7, 3, 1);
  s.announce(7, 2, 5);  // robot 2 is no longer live: what it announced does not count ...
  const std::map<int, long> counted{{2, 2}, {1, 9}};  // ... only what the drop's decision counts (and only for
                                                      // robots not live: robot 1's own Heartbeat wins)
  ASSERT_TRUE(s.form(7, {1, 3}, &counted));
  EXPECT_EQ(s.total(), 4);
  EXPECT_EQ(s.master(0), 1);
  EXPECT_EQ(s.master(1), 2);
  EXPECT_EQ(s.master(2), 2);
  EXPECT_EQ(s.master(3), 3);
}

TEST(SlotSchedule, LeavingAndForgetting) {
  SlotSchedule s;
  s.announce_leaving(3, 4);
  s.announce_leaving(5, 2);
  s.announce_leaving(6, 1);
  EXPECT_EQ(s.take_leaving(5), (std::set<int>{2, 4}));  // announced for this step or late for an earlier one
  EXPECT_EQ(s.take_leaving(5), std::set<int>{});
  s.announce(4, 1, 1);
  s.announce(5, 1, 2);
  s.forget_announced_through(4);
  EXPECT_FALSE(s.announced(4, 1));
  EXPECT_EQ(s.announced(5, 1), 2);
  s.forget_before(6);
  EXPECT_FALSE(s.announced(5, 1));
  EXPECT_EQ(s.take_leaving(6), std::set<int>{1});  // forget_before(6) keeps step 6
  s.set_empty();
  EXPECT_TRUE(s.complete());
  EXPECT_EQ(s.total(), 0);
}

TEST(Membership, LeaderIsTheLowestLiveRobotNotSuspected) {
  Membership m({{1, 3}, {2, 3}, {3, 3}, {4, 3}});
  EXPECT_EQ(m.leader(), 1);
  EXPECT_TRUE(m.leads(1));
  m.suspect(1);  // a suspicion alone moves the leadership in this view
  EXPECT_EQ(m.leader(), 2);
  EXPECT_TRUE(m.leads(2));
  EXPECT_TRUE(m.is_live(1));
  EXPECT_TRUE(m.clear_suspicion(1));
  EXPECT_FALSE(m.clear_suspicion(1));
  EXPECT_EQ(m.leader(), 1);
  m.mark_lost(1);
  EXPECT_FALSE(m.is_live(1));
  EXPECT_EQ(m.leader(), 2);
  m.admit(1);
  EXPECT_EQ(m.leader(), 1);
  EXPECT_EQ(m.dim_of(3), 3);
  EXPECT_EQ(m.dim_of(9), 0);
  EXPECT_FALSE(m.is_member(9));
}

TEST(Membership, MinorityIsLessThanHalfOrHalfWithoutTheLowestId) {
  Membership m({{1, 3}, {2, 3}, {3, 3}, {4, 3}});
  EXPECT_FALSE(m.minority());
  m.suspect(3);
  m.suspect(4);  // {1, 2} of 4: half, with robot 1: the majority side
  EXPECT_FALSE(m.minority());
  Membership other({{1, 3}, {2, 3}, {3, 3}, {4, 3}});
  other.suspect(1);
  other.suspect(2);  // {3, 4}: half without robot 1: cut off
  EXPECT_TRUE(other.minority());
  m.mark_lost(2);  // {1} of 4 configured: less than half
  EXPECT_TRUE(m.minority());
  // A robot that left for good still counts in the configured team.
  Membership left({{1, 3}, {2, 3}, {3, 3}});
  EXPECT_TRUE(left.remove(3));
  EXPECT_FALSE(left.remove(3));
  EXPECT_FALSE(left.minority());  // 2 of 3
  left.suspect(2);
  EXPECT_TRUE(left.minority());   // 1 of 3
}

TEST(RepairCache, KeepsWhatWasSentUntilPruned) {
  RepairCache<msg::UpdateMessage> c;
  msg::Heartbeat h;
  h.updates(3);
  c.keep_heartbeat(10, h);
  msg::UpdateMessage u;
  u.order(2);
  c.keep_slot(10, 2, u);
  msg::LandmarkMessage l;
  l.request_id(7);
  c.keep_landmark(11, 0, l);
  ASSERT_NE(c.heartbeat(10), nullptr);
  EXPECT_EQ(c.heartbeat(10)->updates(), 3u);
  EXPECT_EQ(c.heartbeat(11), nullptr);
  ASSERT_NE(c.slot(10, 2), nullptr);
  EXPECT_EQ(c.slot(10, 1), nullptr);
  EXPECT_EQ(c.landmark(11, 0)->request_id(), 7u);
  c.prune(11);  // steps before 11 go
  EXPECT_EQ(c.heartbeat(10), nullptr);
  EXPECT_EQ(c.slot(10, 2), nullptr);
  EXPECT_NE(c.landmark(11, 0), nullptr);
  c.clear();
  EXPECT_EQ(c.landmark(11, 0), nullptr);
  EXPECT_TRUE(c.heartbeats().empty());
}

TEST(AlgorithmRegistry, NamesAliasesAndPropertiesComeFromTheRegistrationLines) {
  std::set<std::string> names;
  for (const auto& a : all_algorithms()) {
    EXPECT_TRUE(names.insert(a.name()).second) << "registered twice: " << a.name();
    EXPECT_EQ(algorithm_from_string(a.name()), a);
    EXPECT_TRUE(a.distributed() || a.spec().run_joint) << a.name() << " can run neither as nodes nor alone";
    for (const auto& alias : a.spec().aliases) EXPECT_EQ(algorithm_from_string(alias), a);
  }
  EXPECT_EQ(names, (std::set<std::string>{"dead_reckoning", "centralized", "imdcl", "imdcl_row", "naive", "ci"}));
  // The visual-inertial algorithms are listed apart (they take other sensor frames).
  std::set<std::string> vio_names;
  for (const auto& a : all_algorithms(Sensors::VisualInertial)) {
    EXPECT_TRUE(vio_names.insert(a.name()).second);
    EXPECT_EQ(a.sensors(), Sensors::VisualInertial);
    EXPECT_FALSE(names.count(a.name())) << a.name() << " listed as both planar and visual-inertial";
  }
  EXPECT_EQ(vio_names, (std::set<std::string>{"msckf", "cec_vio", "disc_vio"}));
  EXPECT_TRUE(algorithm("disc_vio").distributed());
  EXPECT_FALSE(algorithm("disc_vio").needs_fusion_center());  // no centre: the robots talk to each other
  EXPECT_FALSE(algorithm("disc_vio").standalone());
  EXPECT_TRUE(algorithm("msckf").standalone());
  EXPECT_EQ(algorithm("independent"), algorithm("msckf"));
  EXPECT_TRUE(algorithm("cec_vio").needs_fusion_center());
  EXPECT_FALSE(algorithm("cec_vio").standalone());
  // Every algorithm with a centre makes one through the registry; the others have none.
  for (const auto& a : algorithm_registry()) EXPECT_EQ(a.needs_fusion_center, a.make_center != nullptr) << a.name;
  EXPECT_TRUE(algorithm("dead_reckoning").standalone());
  EXPECT_FALSE(algorithm("imdcl").standalone());
  EXPECT_TRUE(algorithm("centralized").needs_fusion_center());
  EXPECT_FALSE(algorithm("imdcl").needs_fusion_center());
  EXPECT_FALSE(algorithm("naive").distributed());
  // Algorithm 3's name before it was named by what it keeps: the same entry, shown by its canonical name.
  EXPECT_EQ(algorithm("imdcl_alt"), algorithm("imdcl_row"));
  EXPECT_EQ(algorithm("imdcl_alt").name(), "imdcl_row");
  EXPECT_STREQ(to_string(algorithm("imdcl_alt")), "imdcl_row");
  try {
    algorithm_from_string("imdcl3");
    FAIL() << "no error for an unknown name";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("imdcl_row (or imdcl_alt)"), std::string::npos) << e.what();  // valid names
  }
}

}  // namespace
}  // namespace coopnav::protocol
