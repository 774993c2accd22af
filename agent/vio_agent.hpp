// VIO mode of coopnav-agent (a scenario with `type: vio`): this robot's independent MSCKF on the simulated world
// of (scenario, run), no cooperation and no DDS traffic (the C-VIO paper's "OpenVINS" baseline). Every agent builds
// the same world (shared map) from the scenario and keeps its own robot, so `coopnav run` equals `coopnav mc` run
// for run. Writes RUN/agent_<id>/{estimate.tum, truth.tum, state.csv, vio.csv, agent.log, traffic.json}.
#pragma once

#include <csignal>
#include <cstdint>
#include <filesystem>
#include <string>

namespace coopnav::agent {

struct VioAgentOptions {
  std::string scenario;
  std::uint64_t run = 0;
  int id = 0;
  std::filesystem::path out_dir;
  double pace = 0.0;  ///< > 0: real time x pace (frames are released at their time stamps)
};

/// Returns the exit status (0 ok); errors are logged.
int run_vio_agent(const VioAgentOptions& options, const volatile std::sig_atomic_t& stop);

}  // namespace coopnav::agent
