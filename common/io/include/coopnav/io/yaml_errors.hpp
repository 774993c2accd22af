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

}  // namespace coopnav::io
