// Validation on unseen data and the fit of the odometry noise (issue 17, "A noise model that fits").
//
// Time split. A run is cut in time into a training part and a held-out (test) part, each a window
// [start, end] in s from the dataset's time origin. The noise and every tuning come from the training part only;
// what a training estimate reads of the data is the records in [start, end] plus the ground-truth samples
// bracketing the ends (within NoiseEstimationOptions::max_truth_gap = 0.1 s of them, else the window is skipped),
// so records more than that after the training end cannot change it (tested by corrupting them).
//
// Odometry noise scale. The odometry errors of MRCLAM are time-correlated, so the white per-step sigma scaled from
// a 1 s window (mrclam_noise.hpp) makes the filters over-confident. The model fitted here keeps the shape of the
// estimated sigma(u) and scales Q by c^2 (every sigma by c), with c chosen on the training part so that the
// centralized EKF (Kia et al. Algorithm 1, the exact filter IMDCL equals) is consistent by one of two statistics:
//   * NIS (needs no ground truth, so it also runs on a user's data): the mean of r^T S^-1 r over the readings the
//     chi-square gate accepted, with r and S of (17) at the moment of the update. For a consistent filter each is
//     chi2_{n_z}, truncated at the gate's threshold g = chi2_{n_z}(p): its mean is
//         E[X | X <= g] = n_z F_{n_z + 2}(g) / F_{n_z}(g)          (x f_n(x) = n f_{n+2}(x)),
//     1.965 for n_z = 2 and p = 0.997. That is the target.
//   * NEES (needs ground truth): the mean over robots and steps of e^T P^-1 e of the pose (3 dof): target 3.
// Both statistics fall as c grows (a larger Q, a larger S and P), so c is found by a bracketing root search on
// log c (Illinois variant of regula falsi, on log statistic - log target), each evaluation one run of the EKF.
// The same search with R scaled by c^2 as well (ScaleFitOptions::measurements) is a covariance inflation: on
// MRCLAM dataset 6 the NIS of the white model is already below its target while the pose NEES is 20-35, so no Q
// alone fits and the model chosen by the held-out figures (NoiseModelKind::kInflate, docs/MRCLAM.md "Train / test") inflates
// Q and R together to pose NEES 3.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "coopnav/data/run_input.hpp"
#include "coopnav/datasets/mrclam_noise.hpp"
#include "coopnav/datasets/mrclam_run.hpp"

namespace coopnav::datasets {

/// [start, end], s from the dataset's time origin.
struct TimeWindow {
  double start = 0.0;
  double end = 0.0;
  double duration() const { return end - start; }
};

/// Parses "START,END" (s). Throws std::invalid_argument "<option>: ..." for anything else: not two numbers,
/// NaN or infinite values, end <= start.
TimeWindow parse_time_window(const std::string& text, const std::string& option);

struct TimeSplit {
  TimeWindow train, test;
};

/// Checks a split against the data's window `data` (both parts inside it, non-empty, not overlapping: the test part
/// starts at or after the end of the training part or ends at or before its start). Throws std::invalid_argument
/// naming the option ("--train" / "--test") at fault.
void validate_split(const TimeSplit& split, const TimeWindow& data, const std::string& train_option = "--train",
                    const std::string& test_option = "--test");

/// The default split: the replay's default window (mrclam_window with no start/duration), first half / second half.
TimeSplit default_split(const Dataset& dataset, const MrclamOptions& options);

/// The replay options for one window (start, duration = end - start); everything else from `base`.
MrclamOptions options_for(const MrclamOptions& base, const TimeWindow& window);

/// Multiplies every odometry sample's Q by factor^2 (every sigma by `factor`).
void scale_odometry_noise(data::RunInput& input, double factor);
/// Multiplies every reading's R by factor^2 (the landmark position covariance is left as published).
void scale_measurement_noise(data::RunInput& input, double factor);
/// The same for the noise parameters: every sigma of sigma_v(v), sigma_omega(omega) times `factor`.
OdometryNoise scaled(const OdometryNoise& noise, double factor);

/// Mean of a chi2_dof variable truncated to [0, chi2_dof(probability)].
double truncated_chi2_mean(int dof, double probability);

/// Consistency of the centralized EKF over a planar run input (see the file comment).
struct Consistency {
  long accepted = 0, rejected = 0;
  long accepted_landmark = 0, accepted_robot = 0;
  double mean_nis = 0.0;           ///< over accepted readings
  double mean_nis_landmark = 0.0;  ///< KnownLandmark readings
  double mean_nis_robot = 0.0;     ///< robot-to-robot readings
  double nis_target = 0.0;         ///< truncated_chi2_mean(n_z, gate probability) (n_z of the readings; 2 here)
  double anees = 0.0;              ///< mean pose NEES over robots and steps 0..K (NaN without truth)
  std::vector<double> position_rmse;  ///< per robot (ascending id), m (empty without truth)
};
/// Runs CentralizedEkf over `input` (propagate every robot, then the step's readings in canonical order, gate of
/// input.team.gate). Throws std::invalid_argument for a visual-inertial input or one whose readings have
/// different dimensions.
Consistency centralized_consistency(const data::RunInput& input);

enum class FitTarget { kNis, kNees };
const char* to_string(FitTarget target);
/// "nis" or "nees"; throws std::invalid_argument naming `option`.
FitTarget parse_fit_target(const std::string& text, const std::string& option);

struct ScaleFitOptions {
  FitTarget target = FitTarget::kNis;
  double min_scale = 0.25, max_scale = 16.0;  ///< search bracket for c
  double tolerance = 0.01;                    ///< stop when |log(statistic / target)| < tolerance
  int max_evaluations = 20;
  /// false: c scales Q only; true: Q and R alike (every sigma of the model times c: a covariance inflation that,
  /// gate aside, leaves the estimates unchanged and scales P by c^2).
  bool measurements = false;
  /// With `measurements`: keep the gate's decisions those of c = 1 (gate_probability_kept), instead of letting the
  /// inflated S widen the gate c times (in sigmas).
  bool keep_gate = false;
};

/// The gate probability whose chi2_dof threshold is that of `probability` divided by c^2: with R and Q inflated by
/// c^2 (and P with them) it rejects what the gate at `probability` rejected at c = 1.
double gate_probability_kept(double probability, int dof, double c);

struct ScaleFit {
  double scale = 1.0;
  bool bracketed = true;  ///< false: the target is outside [min_scale, max_scale]; `scale` is the nearer end
  double target = 0.0;
  Consistency at_scale;   ///< the EKF's statistics at `scale`
  std::vector<std::pair<double, double>> evaluations;  ///< (c, statistic) in the order evaluated
};

/// The statistic of `target` from a consistency run.
double statistic(const Consistency& c, FitTarget target);

/// Fits c on `train` (its Q and R as built, i.e. c = 1 is the model as estimated). Throws std::invalid_argument for bad
/// options (non-positive or NaN bracket, min >= max, tolerance <= 0).
ScaleFit fit_noise_scale(const data::RunInput& train, const ScaleFitOptions& options);

/// The root search alone, on any decreasing positive function f(c) (for tests): c with f(c) = target.
ScaleFit fit_scale(const std::function<Consistency(double)>& run, const ScaleFitOptions& options);

/// The noise models compared on held-out data (all estimated on one window of the data):
///   white:  the white per-step sigma of mrclam_noise.hpp at W = NoiseEstimationOptions::window (as before);
///   window: the same estimate at the W of NoiseEstimationOptions::windows whose centralized NIS on the window is
///           nearest its target (the time scale at which the filter's innovations are consistent);
///   nis:    white, every odometry sigma times c fitted so that the centralized EKF's mean NIS of the accepted
///           readings equals its target (no ground truth needed for the fit);
///   nees:   the same with the mean pose NEES (target 3);
///   inflate: every sigma of the white model, odometry, range and bearing alike, times c fitted so that the mean pose
///           NEES is 3: a covariance inflation for the time-correlated errors. The gate probability is unchanged, so
///           in sigmas of the white model the gate is c times wider (it rejects far fewer readings);
///   inflate_kept_gate: the same, with the gate probability lowered so that it keeps the white model's decisions
///           (gate_probability_kept): then the estimates stay those of the white model (but for the initial
///           covariance, not inflated) and only P changes.
/// Range and bearing sigmas are those of the white estimate in every model but inflate.
enum class NoiseModelKind { kWhite, kWindow, kNis, kNees, kInflate, kInflateKeptGate };
const char* to_string(NoiseModelKind kind);
/// "white", "window", "nis", "nees", "inflate" or "inflate_kept_gate"; throws std::invalid_argument naming `option`.
NoiseModelKind parse_noise_model(const std::string& text, const std::string& option);

struct NoiseModel {
  NoiseModelKind kind = NoiseModelKind::kWhite;
  MrclamNoise noise;        ///< what the replay uses
  NoiseReport report;       ///< the estimate at W = NoiseEstimationOptions::window on the window
  double window_s = 0.0;    ///< W of the sigma (window: the chosen W)
  double scale = 1.0;       ///< c (nis, nees, inflate)
  ScaleFit fit;             ///< nis, nees, inflate: the search
  std::vector<std::pair<double, double>> nis_by_window;  ///< window: (W, centralized mean NIS)
  double nis_target = 0.0;  ///< window: the NIS target
  double gate_probability = 0.0;  ///< the gate the replay must use with this model (inflate_kept_gate: lowered)
  std::string method;       ///< one paragraph for the config's provenance
};

/// Estimates the noise on `window` of the data only (noise report, and every run of the fit on the replay of that
/// window, clipped to the replay's default window, with `replay`'s other options) and builds the model of `kind`.
/// The odometry sigmas' constant parts are floored at 1e-3 (Q positive definite at rest).
NoiseModel fit_noise_model(const Dataset& dataset, const TimeWindow& window, NoiseModelKind kind,
                           const MrclamOptions& replay, const NoiseEstimationOptions& estimation,
                           const ScaleFitOptions& fit = {});

}  // namespace coopnav::datasets
