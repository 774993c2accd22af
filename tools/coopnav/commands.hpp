// Sub-commands of the `coopnav` front end; each file registers one on the CLI11 app.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "coopnav/process/launcher.hpp"

namespace coopnav::cli {

/// `coopnav run SCENARIO`: one agent process per robot (+ fusion center), results, summary, plots.
void add_run_command(CLI::App& app);
/// `coopnav mc SCENARIO --runs M`: Monte Carlo in-process through the in-process Bus.
void add_mc_command(CLI::App& app);
/// `coopnav eval RUN_DIR`: metrics and plots recomputed from result files.
void add_eval_command(CLI::App& app);

/// Options of `coopnav mc` (mc.cpp), planar and VIO scenarios alike.
struct McOptions {
  std::string scenario;
  int runs = 0;
  std::string algorithms;
  std::string out;
  int jobs = 0;
  std::uint64_t seed_offset = 0;
  bool plots = true;
  int save_run = -1;        ///< run index (0-based) whose result files are written as run directories
  std::vector<int> robots;  ///< VIO scenarios: keep only these robots (empty: all); the map is then made by these only
  std::vector<std::string> datasets;  ///< --dataset: recorded OpenVINS streams (or folders of them) instead of a scenario
  bool online_calibration = false;    ///< --online-calibration (with --dataset): calibration estimated, not fixed
};
/// VIO scenarios (`type: vio`): `coopnav mc` and `coopnav run` dispatch here (vio.cpp).
void run_vio_mc(const McOptions& options);
struct VioRunOptions {
  std::string scenario;
  std::string algorithms;
  std::string qos;
  std::string out;
  std::uint64_t run = 0;
  double pace = 0.0;
  bool plots = true;
  int timeout_s = 1800;
  std::string log_level = "warn";
  int centre_on = 0;  ///< the centre in agent R's process (0: coopnav-fusion-center)
  double dds_loss = 0.0;  ///< --dds-loss of every process
};
void run_vio_processes(const VioRunOptions& options);
/// The launch of a scenario's agents with the options of `coopnav run` (vio.cpp): binaries beside this one, the
/// scenario, the algorithm, the output directory, QoS, domain 0, run, pace, log level, timeout.
process::LaunchSpec scenario_launch_spec(const VioRunOptions& options, const std::string& algorithm,
                                         const std::filesystem::path& out);
/// Graph scenarios (`type: graph`): `coopnav mc` and `coopnav run` dispatch here (graph.cpp); the process run takes
/// the same options as a VIO one (centre_on unused).
void run_graph_mc(const McOptions& options);
void run_graph_processes(const VioRunOptions& options);

/// Recorded OpenVINS streams (stream.cpp): `coopnav run --dataset STREAM` and `coopnav mc --dataset DIR...`.
void run_openvins_stream(const std::string& dataset, const std::string& out, bool plots);
void run_openvins_streams_mc(const std::vector<std::string>& datasets, const std::string& out, bool plots,
                             bool online_calibration = false);

/// EuRoC / TUM VI directories (ASL layout; asl.cpp): `coopnav run --dataset DIR`, in process.
struct AslRunCliOptions {
  std::string dataset;
  std::string out;
  std::string ground_truth;             ///< --ground-truth: a CSV when the directory has none
  std::vector<std::string> algorithms;  ///< msckf (cam0), cec_vio, disc_vio (cam0 + cam1)
  std::vector<double> window;           ///< --window START,DURATION (s from the first cam0 image)
  bool zupt = false;                    ///< --zupt
};
void run_asl_dataset(const AslRunCliOptions& options);

/// Exit status of the command that ran (commands set it; main returns it).
int& exit_status();

}  // namespace coopnav::cli
