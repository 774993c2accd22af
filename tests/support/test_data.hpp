// The one rule of the tests that need real data (never committed; docs/conventions.md, "Data"): the data root
// is $COOPNAV_DATA_DIR, else <source>/../shared/data (CI: a fresh clone, the default data directory beside it).
// When the data is absent the test is skipped with its message, or fails with it when COOPNAV_REQUIRE_DATA=1
// (.ci/run sets it, so CI never shows green while the data tests were skipped).
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>

namespace coopnav::test {

inline std::filesystem::path data_root() {
  const char* env = std::getenv("COOPNAV_DATA_DIR");
  if (env && *env) return std::filesystem::path(env);
  return (std::filesystem::path(COOPNAV_SOURCE_DIR) / ".." / "shared" / "data").lexically_normal();
}

/// The EuRoC clip (95 stereo frames of V1_01_easy; the ASL directory, mav0/ below it) and its ground truth.
inline std::filesystem::path euroc_clip() { return data_root() / "euroc_micro"; }
inline std::filesystem::path euroc_clip_truth() { return data_root() / "trajectories" / "V1_01_easy.csv"; }

/// COOPNAV_REQUIRE_DATA set to anything but "" or "0".
inline bool data_required() {
  const char* env = std::getenv("COOPNAV_REQUIRE_DATA");
  return env && *env && std::strcmp(env, "0") != 0;
}

}  // namespace coopnav::test

/// In a test body: unless `present`, skip with the streamed `message` (data absent), or fail with it when
/// COOPNAV_REQUIRE_DATA=1.
#define COOPNAV_NEEDS_DATA(present, message)                                                              \
  if (!(present)) {                                                                                       \
    if (::coopnav::test::data_required()) {                                                               \
      FAIL() << message << " (COOPNAV_REQUIRE_DATA=1: the data must be there; set COOPNAV_DATA_DIR "      \
             << "or put shared/data next to the repository)";                                             \
    } else {                                                                                              \
      GTEST_SKIP() << message << " (skipped; COOPNAV_REQUIRE_DATA=1 makes this a failure)";               \
    }                                                                                                     \
  }
