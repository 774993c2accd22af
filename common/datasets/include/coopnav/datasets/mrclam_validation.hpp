// Every algorithm on one run input, in this process (protocol::run_team_in_process, the runner `coopnav mc` and
// the MrclamRun tests use), and the figures of the train / test tables of coopnav-mrclam-noise --validate
// (noise_fit.hpp): per robot position RMSE (m), heading RMSE (deg), ANEES (mean pose NEES over the steps, 3 dof),
// and the gate's rejections. The 95 % bounds of one run's time-averaged NEES are those of one chi2_3 draw,
// eval::anees_bounds(3, 1) = [0.216, 9.35]: the steps' NEES are strongly correlated in time, so they cannot be
// counted as independent runs.
#pragma once

#include <string>
#include <vector>

#include "coopnav/data/run_input.hpp"
#include "coopnav/eval/metrics.hpp"
#include "coopnav/protocol/algorithm.hpp"

namespace coopnav::datasets {

struct RobotFigures {
  int id = 0;
  double position_rmse = 0.0, heading_rmse_deg = 0.0, anees = 0.0;
  long gated = -1;  ///< rejections by the robot's own node (-1: a central gate, counted in the total only)
};

struct AlgorithmFigures {
  std::string algorithm;
  std::vector<RobotFigures> robots;  ///< ascending id
  long gate_rejections = 0;          ///< every robot (and the fusion center)
  double wall_s = 0.0;
  double max_position_rmse() const;
  double max_heading_rmse_deg() const;
  double max_anees() const;
  double min_anees() const;
};

/// Runs each algorithm over `input` (which must carry truth). Throws what the runner throws.
std::vector<AlgorithmFigures> evaluate_algorithms(const data::RunInput& input,
                                                  const std::vector<protocol::Algorithm>& algorithms);

/// The algorithms of the tables: dead_reckoning, centralized, imdcl, ci, naive.
std::vector<protocol::Algorithm> validation_algorithms();

/// A markdown table: one row per algorithm, cells "pos m / heading deg / ANEES", then the gated total.
std::string markdown_table(const std::vector<AlgorithmFigures>& figures);

}  // namespace coopnav::datasets
