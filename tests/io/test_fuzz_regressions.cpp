// Regression tests of what fuzz/fuzz_scenario.cpp found (deploy/fuzz.sh). Each input is the minimized
// crash input, or the smallest scenario with the same defect; each test fails on the code before the fix.
// The crash inputs are also committed in fuzz/corpus/scenario/ (crash-*), which the deterministic fuzz run of
// `make test` replays, and the last test here reads them all.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "coopnav/io/results.hpp"
#include "coopnav/io/scenario.hpp"
#include "../support/test_dir.hpp"

using namespace coopnav;

namespace {

const std::string kScenario =
    "name: t\n"                                                     // 1
    "seed: 1\n"                                                     // 2
    "dt: 0.1\n"                                                     // 3
    "duration: 2\n"                                                 // 4
    "robots:\n"                                                     // 5
    "  - id: 1\n"                                                   // 6
    "    initial_pose: {x: 0, y: 0, heading_deg: 0}\n"              // 7
    "    motion: {type: constant, speed: 0.4, turn_rate_deg: 4}\n"  // 8
    "    odometry_noise: {speed_fraction: 0.1, turn_rate_deg: 1}\n";  // 9

std::string message_of(const std::string& text) {
  try {
    io::parse_scenario(text, "f.yaml");
  } catch (const io::ConfigError& e) {
    return e.what();
  }
  return "(accepted)";
}

}  // namespace

// fuzz_scenario crash 5b268307: a control byte and a NUL in a key of algorithm_options passed yaml-cpp and came
// out of to_json(scenario).dump() as json type_error 316 "invalid UTF-8 byte" (an uncaught exception: the run
// would have died writing summary.json). Now the loader refuses the text, naming line and column.
TEST(ScenarioFuzzRegressions, ControlCharactersInAKeyAreAConfigError) {
  const std::string text = kScenario + "algorithm_options:\n  " + std::string("\x01\x00_weight", 9) + ": optimize\n";
  EXPECT_EQ(message_of(text), "f.yaml:11: column 3: control character 0x1 (YAML allows UTF-8 text of printable characters)");
}

TEST(ScenarioFuzzRegressions, InvalidUtf8IsAConfigErrorWithItsPosition) {
  EXPECT_EQ(message_of("name: M\xfcnchen\n" + kScenario.substr(8)),
            "f.yaml:1: column 8: invalid UTF-8 byte 0xfc (YAML allows UTF-8 text of printable characters)");
  EXPECT_EQ(message_of(kScenario + "algorithm: \xed\xa0\x80\n"),  // an encoded surrogate
            "f.yaml:10: column 12: invalid UTF-8 sequence (YAML allows UTF-8 text of printable characters)");
  EXPECT_EQ(message_of(kScenario + "algorithm: a\x7f\n"),
            "f.yaml:10: column 13: control character 0x7f (YAML allows UTF-8 text of printable characters)");
}

// The check must not refuse what YAML allows: UTF-8 text, tabs, CRLF line ends.
TEST(ScenarioFuzzRegressions, ValidUtf8TabsAndCrlfAreAccepted) {
  std::string text = "name: \"Fahrt M\xc3\xbcnchen \xe2\x9c\x93 \xf0\x9f\x9a\x97\"\r\n" + kScenario.substr(8);
  text += "algorithm_options: {note:\t\"x\"}\n";
  io::Scenario s;
  ASSERT_NO_THROW(s = io::parse_scenario(text, "f.yaml"));
  EXPECT_EQ(s.name, "Fahrt M\xc3\xbcnchen \xe2\x9c\x93 \xf0\x9f\x9a\x97");
  EXPECT_NO_THROW((void)io::to_json(s).dump());
}

// Second line of defence: JSON result files replace invalid UTF-8 instead of throwing after a whole run.
TEST(ScenarioFuzzRegressions, JsonResultFilesTolerateInvalidUtf8) {
  const test::TestDir dir("fuzz_regression");
  const auto path = dir / "summary.json";
  nlohmann::json j;
  j["name"] = std::string("M\xfcnchen");
  ASSERT_NO_THROW(io::write_json_atomic(path, j));
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  EXPECT_NE(ss.str().find("M\xef\xbf\xbdnchen"), std::string::npos) << ss.str();  // U+FFFD in place of 0xfc
}

// Every committed crash input of fuzz_scenario (fuzz/corpus/scenario/crash-*) is now refused with a ConfigError
// that names the file, as the fuzzer demands.
TEST(ScenarioFuzzRegressions, CommittedCrashInputsAreConfigErrors) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::string(COOPNAV_SOURCE_DIR) + "/fuzz/corpus/scenario")) {
    if (e.path().filename().string().rfind("crash-", 0) != 0) continue;
    std::ifstream f(e.path(), std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    ++n;
    try {
      io::parse_scenario(ss.str(), "fuzz.yaml");
      ADD_FAILURE() << e.path() << " was accepted";
    } catch (const io::ConfigError& err) {
      EXPECT_EQ(std::string(err.what()).rfind("fuzz.yaml:", 0), 0u) << e.path() << ": " << err.what();
    }
  }
  EXPECT_GE(n, 2);
}
