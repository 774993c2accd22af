// What an agent writes while it runs, in RUN/agent_<id>/: a line per step as it completes, and at the end what
// needs the whole run. Planar: estimate.tum (x, y, theta), state.csv (x, P), truth.tum where the truth is known.
// Visual-inertial: estimate.tum and truth.tum (3D poses), state.csv (the IMU block, protocol::imu_estimate) per
// processed image, and at the end vio.csv (vio_sim::RunRecord per image, as `coopnav mc --save-run`).
#pragma once

#include <filesystem>
#include <memory>

#include "coopnav/process/team_source.hpp"
#include "coopnav/protocol/agent_node.hpp"

namespace coopnav::agent {

class ResultFiles {
public:
  virtual ~ResultFiles() = default;
  /// The node's estimate before the first step (a planar run's step 0; nothing for a visual-inertial one).
  virtual void start(const protocol::AgentNode& node) = 0;
  /// After every completed step.
  virtual void record(const protocol::AgentNode& node) = 0;
  virtual void finish() {}
};

/// `append`: continue the files of a previous run of this robot (--resume; planar only).
std::unique_ptr<ResultFiles> make_result_files(const process::TeamSource& source, const std::filesystem::path& run_dir,
                                               int id, bool append);

}  // namespace coopnav::agent
