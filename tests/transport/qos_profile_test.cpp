// Every shipped QoS profile builds a participant whose announced locators are all loopback or
// shared memory, with no multicast at all (the namespace profile: only the interface it is given).
// Locators are read from the other side of discovery: an observer participant in a private domain.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <thread>

#include "../support/test_dir.hpp"
#include "test_helpers.hpp"

using namespace coopnav;
using namespace std::chrono_literals;

namespace {

/// The observer keeps only the locators its own transports can use: give it shared memory to see those.
std::vector<std::string> locators_seen_by_observer(transport::DdsConfig under_test, const std::string& observer_profile = "shm") {
  const int domain = under_test.domain_id;
  transport::DdsBus observer(test::dds_config(observer_profile, 90, domain));
  transport::DdsBus bus(under_test);
  const auto end = std::chrono::steady_clock::now() + 15s;
  while (observer.discovered_locators().empty() && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(50ms);
  }
  auto found = observer.discovered_locators();
  EXPECT_EQ(found.size(), 1u) << "the observer must see exactly the participant under test";
  return found.empty() ? std::vector<std::string>{} : found.begin()->second;
}

void expect_local_only(const std::vector<std::string>& locators, bool shm_allowed) {
  ASSERT_FALSE(locators.empty());
  bool metatraffic = false, user = false;
  for (const auto& l : locators) {
    EXPECT_EQ(l.find("multicast"), std::string::npos) << l;
    const bool loopback = l.find("UDPv4:127.0.0.1:") != std::string::npos;
    const bool shm = l.find("SHM:") != std::string::npos;
    EXPECT_TRUE(loopback || (shm_allowed && shm)) << l;
    metatraffic = metatraffic || l.rfind("metatraffic-unicast", 0) == 0;
    user = user || l.rfind("user-unicast", 0) == 0;
  }
  EXPECT_TRUE(metatraffic);
  EXPECT_TRUE(user);
}

}  // namespace

TEST(QosProfiles, DefaultIsUdpOnLoopbackOnly) {
  // No shared memory by default: a SIGKILLed peer can abort the survivors through it (profiles.xml).
  const auto l = locators_seen_by_observer(test::dds_config("default", 5, test::private_domain(2)));
  expect_local_only(l, false);
}

TEST(QosProfiles, ShmIsSharedMemoryAndLoopbackOnly) {
  const auto l = locators_seen_by_observer(test::dds_config("shm", 5, test::private_domain(8)));
  expect_local_only(l, true);
  EXPECT_TRUE(std::any_of(l.begin(), l.end(), [](const std::string& s) { return s.find("SHM:") != std::string::npos; }))
      << "the shm profile announces no shared-memory locator";
}

TEST(QosProfiles, UdpLoopbackIsUdpOnLoopbackOnly) {
  const auto l = locators_seen_by_observer(test::dds_config("udp_loopback", 5, test::private_domain(3)));
  expect_local_only(l, false);
}

TEST(QosProfiles, BestEffortIsUdpOnLoopbackOnly) {
  const auto l = locators_seen_by_observer(test::dds_config("best_effort", 5, test::private_domain(4)));
  expect_local_only(l, false);
}

TEST(QosProfiles, BestEffortUdpIsUdpOnLoopbackOnly) {
  const auto l = locators_seen_by_observer(test::dds_config("best_effort_udp", 5, test::private_domain(5)));
  expect_local_only(l, false);
}

TEST(QosProfiles, NamespaceUsesOnlyTheInterfaceItIsGiven) {
  // The only interface a test may use outside its own namespaces is loopback: give it that.
  auto c = test::dds_config("namespace", 5, test::private_domain(6));
  c.interface_address = "127.0.0.1";
  c.peers = {"127.0.0.1"};
  const auto l = locators_seen_by_observer(c);
  expect_local_only(l, false);
}

TEST(QosProfiles, RefusesBuiltinTransportsAndNamesWhatIsMissing) {
  const test::TestDir tmp("qos_builtin");
  const std::string file = (tmp / "builtin.xml").string();
  std::ofstream(file) << R"(<?xml version="1.0" encoding="UTF-8"?>
<dds><profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="leaky"><rtps><useBuiltinTransports>true</useBuiltinTransports></rtps></participant>
</profiles></dds>)";
  transport::DdsConfig c;
  c.profiles_file = file;
  c.profile = "leaky";
  try {
    transport::DdsBus bus(c);
    FAIL() << "a participant with the built-in transports was created";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("built-in transports"), std::string::npos) << e.what();
  }
  c = test::dds_config("no_such_profile", 5, test::private_domain(7));
  try {
    transport::DdsBus bus(c);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'no_such_profile': no such participant profile"), std::string::npos)
        << e.what();
  }
  c.profiles_file = "/nonexistent/profiles.xml";
  try {
    transport::DdsBus bus(c);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("file not found"), std::string::npos) << e.what();
  }
}

TEST(QosProfiles, ParseQosArgument) {
  auto c = transport::parse_qos_argument("/x/y.xml:udp_loopback");
  EXPECT_EQ(c.profiles_file, "/x/y.xml");
  EXPECT_EQ(c.profile, "udp_loopback");
  c = transport::parse_qos_argument("/x/y.xml");
  EXPECT_EQ(c.profile, "default");
}
