// Monte Carlo evaluation of VIO runs (the ov_eval role), shared by `coopnav mc` (runs in process) and
// `coopnav run` (one run, read back from the agents' vio.csv files):
//   * RMSE over runs per frame k:  RMSE_k = sqrt(1/M sum_r |e_r,k|^2), orientation in deg, position in m; the
//     figure of Table II is the time average  1/K sum_k RMSE_k  (also reported: the RMS over all runs and frames);
//   * ANEES per frame of orientation and of position (3 dof each):  1/M sum_r e^T P^-1 e, with the two-sided 95 %
//     chi-square bounds for M runs  [chi2_3M(0.025)/M, chi2_3M(0.975)/M]  (eval::anees_bounds);
//   * RPE (eval/rpe.hpp) for each segment length, pooled over runs;
//   * time per frame by phase (propagation + cloning, update, marginalization) and the real-time factor
//     (simulated seconds / compute seconds);
//   * calibration: per frame, RMSE over runs and mean filter sigma of each of the 15 calibration parameters
//     (run.hpp order), and the first run's error and sigma (the convergence figure).
// Frames are aligned by index (every run of a scenario has the same camera times).
#pragma once

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "coopnav/vio_sim/run.hpp"

namespace coopnav::vio_sim {

class VioMonteCarlo {
public:
  explicit VioMonteCarlo(std::vector<double> rpe_segments) : segments_(std::move(rpe_segments)) {}
  /// Adds one run of one robot (call in run order for bit-identical sums). compute_s: its wall time.
  void add(int robot, const RunResult& run, double compute_s);
  int runs(int robot) const;
  std::vector<int> robots() const;
  /// Summary of one robot (see the header comment for the definitions).
  nlohmann::json summary(int robot) const;
  /// Per-frame CSV of every robot: frame,t,robot,runs,ori_rmse_deg,pos_rmse_m,anees_ori,anees_pos,
  /// first_ori_err_deg,first_pos_err_m,first_nees_ori,first_nees_pos, the first run's true and estimated
  /// positions (first_{x,y,z}_true, first_{x,y,z}_est), then per calibration parameter P:
  /// rmse_P, sigma_P (mean over runs), first_err_P, first_sigma_P (SI units: s, rad, m, px).
  void write_timeseries(const std::filesystem::path& path) const;

private:
  struct Robot {
    std::vector<int> n;
    std::vector<double> t, ori2, pos2, nees_o, nees_p, first_o, first_p, first_no, first_np;
    std::vector<CalibVector> calib2, calib_sigma, first_calib, first_sigma;
    std::vector<Eigen::Vector3d> first_p_true, first_p_est;
    std::vector<std::vector<double>> rpe_t, rpe_r;  ///< per segment length, pooled over runs
    int runs = 0;
    double frames = 0, ms_prop = 0, ms_upd = 0, ms_marg = 0, sim_seconds = 0, compute_s = 0;
    double features_used = 0, rejected_chi2 = 0;
  };
  std::vector<double> segments_;
  std::map<int, Robot> robots_;
};

/// Names of the calibration parameters in CalibVector order (dt, th_x.. , p_x.., fx, fy, cx, cy, k1..k4).
const std::vector<std::string>& calib_names();

/// One row per frame with every RunRecord field, full precision (the agent's vio.csv).
void write_records_csv(const std::filesystem::path& path, const std::vector<RunRecord>& records);
/// Reads a file written by write_records_csv. Throws std::runtime_error naming file and line on bad content.
std::vector<RunRecord> read_records_csv(const std::filesystem::path& path);

}  // namespace coopnav::vio_sim
