// Where a process's sensor data comes from: a simulated scenario (--scenario, Monte Carlo run --run) or a
// real dataset (--dataset DIR: UTIAS MRCLAM format, with --dataset-config for noise and replay options).
// Agents keep only their own robot's odometry and measurements.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "coopnav/protocol/team_runner.hpp"

namespace coopnav::process {

struct SourceOptions {
  std::string scenario;
  std::string dataset;
  std::string dataset_config;     ///< default: configs/mrclam/dataset6.yaml
  std::vector<double> window;     ///< START,DURATION in s from the dataset's first time stamp
  bool no_landmarks = false;      ///< robot-to-robot measurements only (pure cooperative localization)
  std::uint64_t run = 0;
};

/// --scenario | --dataset, --dataset-config, --window, --no-landmarks, --run.
void add_source_options(CLI::App& app, SourceOptions& options);

/// The arguments that reproduce `options` on another process's command line.
std::vector<std::string> source_arguments(const SourceOptions& options);

struct TeamSource {
  protocol::RunInput input;     ///< steps hold only `only_robot`'s sensors when it is given
  std::string name;             ///< scenario or dataset name
  std::string default_algorithm;
  long num_steps() const { return static_cast<long>(input.steps.size()); }
  std::vector<int> robot_ids() const;
};

/// Throws io::ConfigError / datasets::DatasetError / std::invalid_argument naming what is wrong.
TeamSource load_team_source(const SourceOptions& options, std::optional<int> only_robot = std::nullopt);

}  // namespace coopnav::process
