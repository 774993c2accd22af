// Shared helpers of the transport tests.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <random>
#include <regex>
#include <string>
#include <vector>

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

/// The participant profiles the shipped file defines, in file order (so a new profile is covered by the tests that
/// go over all of them).
inline std::vector<std::string> shipped_profiles() {
  std::ifstream f(profiles_file());
  const std::string xml((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  static const std::regex participant(R"re(<participant profile_name="([^"]+)")re");
  std::vector<std::string> names;
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), participant); it != std::sregex_iterator(); ++it) {
    names.push_back((*it)[1]);
  }
  return names;
}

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
