// Where a process's sensor data comes from: a simulated scenario (--scenario, Monte Carlo run --run: planar,
// `type: vio` visual-inertial, or `type: graph` inertial with three-view images) or a real dataset (--dataset DIR: UTIAS MRCLAM format, with --dataset-config for
// noise and replay options). Agents keep only their own robot's odometry and measurements, or frames.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "coopnav/datasets/mrclam_run.hpp"
#include "coopnav/graph/formation.hpp"
#include "coopnav/io/graph_scenario.hpp"
#include "coopnav/protocol/team_runner.hpp"
#include "coopnav/vio_sim/team.hpp"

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
  /// A visual-inertial scenario's world (the simulators: the truth of every frame); null otherwise.
  std::shared_ptr<const vio_sim::VioTeam> vio_world;
  /// A MRCLAM replay: what it did with the data (readings dropped, by reason); empty otherwise.
  std::optional<datasets::MrclamReplayStats> mrclam_stats;
  long num_steps() const { return static_cast<long>(input.num_steps()); }
  std::vector<int> robot_ids() const;
};

/// The formation of a `type: graph` scenario (io/graph_scenario.hpp).
graph::FormationConfig formation_config(const io::GraphScenario& scenario);

/// Throws io::ConfigError / datasets::DatasetError / std::invalid_argument naming what is wrong.
TeamSource load_team_source(const SourceOptions& options, std::optional<int> only_robot = std::nullopt);

}  // namespace coopnav::process
