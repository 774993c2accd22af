// One simulated robot through the MSCKF (the ov_eval-style bookkeeping of a run): feeds the simulator's IMU and
// images to a VioEstimator in time order and records, after every image, the orientation / position errors
// (deg, m), their NEES (3 dof each, quat.hpp error convention) and the time per frame by phase.
#pragma once

#include <vector>

#include "coopnav/vio/vio_estimator.hpp"
#include "coopnav/vio_sim/vio_simulator.hpp"

namespace coopnav::vio_sim {

struct RunRecord {
  double t = 0.0;         ///< IMU time of the estimate
  double ori_err_deg = 0.0;
  double pos_err_m = 0.0;
  double nees_ori = 0.0;
  double nees_pos = 0.0;
  double pos_sigma_m = 0.0;  ///< sqrt(trace P_pp)
  int features_used = 0;
  int features_rejected = 0;  ///< chi2 + triangulation
  bool zupt = false;
};

struct RunResult {
  std::vector<RunRecord> records;
  double rmse_ori_deg = 0.0;
  double rmse_pos_m = 0.0;
  double mean_nees_ori = 0.0;
  double mean_nees_pos = 0.0;
  double ms_propagation = 0.0;  ///< mean per frame
  double ms_update = 0.0;
  double ms_marginalization = 0.0;
  int features_used = 0;
  int features_rejected_chi2 = 0;
  int zupt_frames = 0;  ///< images handled by a zero-velocity update
  vio::State final_state;
};

/// Runs the estimator from `initial` (at IMU time initial.time, which must be >= sim.t_start()).
RunResult run_vio(const VioSimulator& sim, const vio::VioOptions& options, const vio::State& initial);

}  // namespace coopnav::vio_sim
