// What the front-end tests share: running the `coopnav` executable (COOPNAV_EXE) or a shell command with its
// exit status and output, and reading result files.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace coopnav::cli_test {

namespace fs = std::filesystem;

struct Result {
  int status = -1;
  std::string output;
};

/// Runs a shell command line, stdout and stderr together.
inline Result sh(const std::string& command) {
  const std::string cmd = command + " 2>&1";
  Result r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) r.output += buf;
  const int status = pclose(p);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// Runs `coopnav ARGS`.
inline Result run(const std::string& args) { return sh(std::string(COOPNAV_EXE) + " " + args); }

inline std::string scenario(const char* name) {
  return std::string(COOPNAV_SOURCE_DIR) + "/configs/scenarios/" + name;
}

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline nlohmann::json load(const fs::path& p) { return nlohmann::json::parse(slurp(p)); }

}  // namespace coopnav::cli_test
