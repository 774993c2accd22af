// Metrics of one finished run directory (layout in io/results.hpp):
//   reads RUN/agent_<id>/state.csv (t, step, x, P row-major) and RUN/agent_<id>/truth.tum (TUM, yaw from the
//   quaternion), matches every state row to the truth line with the same stamp (|dt| <= tolerance; no match is
//   an error), and computes per robot, over the K matched steps, with e = truth - estimate (heading wrapped):
//     position RMSE  sqrt(1/K sum |e_xy|^2) (m),  heading RMSE (deg),
//     NEES_k = e_k^T P_k^-1 e_k of the pose (dof 3, 3x3 block of P), its average over the steps, and the
//     two-sided 95 % bounds of that average, chi2_{3K}(0.025)/K and chi2_{3K}(0.975)/K (eval::anees_bounds(3, K):
//     the single-run time average treated like an average over K independent samples, Bar-Shalom et al. 5.4).
//   The per-step errors go to RUN/eval/agent_<id>_errors.csv (for plot_run.py); the metrics into
//   RUN/summary.json under "metrics", keeping every other key already there ("traffic", "processes", ...).
#pragma once

#include <Eigen/Dense>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace coopnav::eval_run {

/// A malformed input file: what() is "FILE:LINE: message".
class FormatError : public std::runtime_error {
public:
  FormatError(const std::filesystem::path& file, long line, const std::string& message);
  const std::filesystem::path& file() const { return file_; }
  long line() const { return line_; }

private:
  std::filesystem::path file_;
  long line_;
};

/// One line of state.csv.
struct StateRow {
  double t = 0.0;
  long step = 0;
  Eigen::VectorXd x;
  Eigen::MatrixXd P;
  long line = 0;  ///< line in the file (1-based; line 1 is the header)
};
/// Reads state.csv: header "t,step,x0..x{n-1},P0_0..P{n-1}_{n-1}", then one row per step (n >= 3).
/// Throws FormatError naming file and line (wrong header, wrong field count, a field that is not a number).
std::vector<StateRow> read_state_csv(const std::filesystem::path& path);

/// One line of a planar TUM trajectory: t and (x, y, yaw).
struct TumPose2 {
  double t = 0.0;
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();
  long line = 0;
};
/// Reads "t tx ty tz qx qy qz qw" lines ('#' comments and blank lines skipped); yaw from the quaternion.
/// Throws FormatError naming file and line (field count, not a number, quaternion not of unit norm).
std::vector<TumPose2> read_tum_pose2(const std::filesystem::path& path);

struct EvalOptions {
  double time_tolerance = 1e-6;  ///< s: a state row matches the truth line with |t_truth - t| <= this
  double confidence = 0.95;      ///< of the NEES bounds
  bool write_errors_csv = true;  ///< RUN/eval/agent_<id>_errors.csv
  bool update_summary = true;    ///< RUN/summary.json "metrics"
  bool plots = false;            ///< run tools/plot/plot_run.py (RUN/plots/*.png; a warning if it cannot)
};

/// Metrics of every agent_<id> with a truth.tum (agents without one are listed under "robots_without_truth").
/// Throws std::runtime_error if RUN_DIR has no agent_* directory or none with truth, FormatError on bad files,
/// std::runtime_error naming file, line and stamp if a state row has no truth at its time.
/// Returns the "metrics" object:
///   { "robots": { "<id>": { steps, t_first, t_last, position_rmse_m, heading_rmse_deg, anees,
///                           anees_bounds: [lo, hi] (of the K-step average), anees_inside,
///                           nees_step_bounds: [lo, hi] (one step, chi2_3), nees_inside_fraction,
///                           max_position_error_m, final_position_error_m, state_dim } },
///     "robots_without_truth": [ids], nees_dof: 3, confidence, time_tolerance_s, error_convention,
///     anees_bounds_definition, "plots": ["plots/errors.png", ...] (when plotted) }
nlohmann::json evaluate_run_dir(const std::filesystem::path& run_dir, const EvalOptions& options);
/// Same with default options and `plots`.
nlohmann::json evaluate_run_dir(const std::filesystem::path& run_dir, bool plots);

/// A table robot x {pos RMSE, heading RMSE, ANEES [bounds], steps}. Accepts the "metrics" object or a whole
/// summary.json holding one.
void print_table(const nlohmann::json& metrics, std::ostream& out);
void print_table(const nlohmann::json& metrics);

}  // namespace coopnav::eval_run
