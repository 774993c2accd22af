// Errors in configuration files.
#pragma once

#include <stdexcept>
#include <string>

namespace coopnav::io {

/// A configuration file is wrong. The message reads
///   <file>:<line>: <key path>: <what was expected / found>
/// e.g. "kia_fig3.yaml:23: robots[2].odometry_noise.turn_rate_deg: expected a finite number >= 0, got '-1'".
/// line is 1-based (0 when unknown, e.g. the file cannot be opened); key_path uses dots and [i] for sequences.
class ConfigError : public std::runtime_error {
public:
  ConfigError(std::string file, std::string key_path, int line, const std::string& what);
  const std::string& file() const { return file_; }
  const std::string& key_path() const { return key_path_; }
  int line() const { return line_; }
  /// The part after "<key path>: ".
  const std::string& detail() const { return detail_; }

private:
  std::string file_, key_path_;
  int line_;
  std::string detail_;
};

/// YAML text must be UTF-8 of printable characters (YAML 1.2, sections 5.1-5.2). yaml-cpp does not check
/// this and passes e.g. control bytes in keys on into strings that later break JSON output (found by
/// fuzz/fuzz_scenario.cpp). Throws ConfigError "<file>:<line>: column <c>: <what>" on the first bad character.
void check_yaml_characters(const std::string& text, const std::string& file_name);

}  // namespace coopnav::io
