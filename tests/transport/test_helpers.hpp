// Shared helpers of the transport tests.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <random>
#include <string>

#include <fastrtps/xmlparser/XMLProfileManager.h>

#include "coopnav/transport/dds_bus.hpp"

namespace coopnav::test {

/// A DDS domain of its own for this test process, so concurrent test runs never see each other.
inline int private_domain(int offset = 0) { return 1 + (static_cast<int>(::getpid()) * 31 + offset) % 230; }

/// Participants of this process talk over the wire, not by Fast DDS' intra-process delivery (for wire taps).
inline void no_intraprocess() {
  eprosima::fastrtps::LibrarySettingsAttributes l;
  l.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(l);
}

inline std::string profiles_file() { return std::string(COOPNAV_SOURCE_DIR) + "/configs/qos/profiles.xml"; }

/// A team (DDS partition) of its own for this test process, on top of the domain: two suites whose private domains
/// coincide (two clones at once) still exchange no sample, and count none of each other's participants.
inline const std::string& private_team() {
  static const std::string team = [] {
    std::random_device rd;
    char buf[40];
    std::snprintf(buf, sizeof buf, "test-%d-%08x", static_cast<int>(::getpid()), rd());
    return std::string(buf);
  }();
  return team;
}

inline transport::DdsConfig dds_config(const std::string& profile, int participant_id, int domain) {
  transport::DdsConfig c;
  c.team = private_team();
  c.profiles_file = profiles_file();
  c.profile = profile;
  c.participant_id = participant_id;
  c.domain_id = domain;
  return c;
}

}  // namespace coopnav::test
