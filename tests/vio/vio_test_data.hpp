// Shared set-up of the VIO tests: where the trajectories are, and a skip when they are absent.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace coopnav::vio_test {

/// <data>/trajectories/<name>.txt, <data> = $COOPNAV_DATA_DIR or <source>/../shared/data.
inline std::string traj(const std::string& name) {
  const char* env = std::getenv("COOPNAV_DATA_DIR");
  const std::string data = env && *env ? std::string(env) : std::string(COOPNAV_SOURCE_DIR) + "/../shared/data";
  return data + "/trajectories/" + name + ".txt";
}

}  // namespace coopnav::vio_test

#define REQUIRE_DATA(path) \
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "trajectory data absent: " << (path)
