// Noise of the MRCLAM sensors, estimated against the Vicon ground truth (the tool coopnav-mrclam-noise).
//
// Odometry. The time is cut into consecutive windows of W seconds. In each, the true forward speed and turn
// rate come from the differentiated ground truth,
//     v_gt = (p(b) - p(a)) . [cos th_m, sin th_m] / W,   th_m = heading halfway,   omega_gt = wrap(th(b) - th(a)) / W,
// and the odometry's are the time averages of the zero-order-held readings over [a, b] (exactly what the replay
// feeds a filter over the same interval). e = odometry - truth. Robust spread: sigma = 1.4826 MAD(e).
// The replay's filter models the input noise as white from step to step of dt; white noise of sigma_dt per step
// averages to sigma_dt sqrt(dt / W) over W, so the per-step sigma equivalent to the drift observed over W is
//     sigma_dt = sigma_W sqrt(W / dt).
// The odometry of MRCLAM is strongly correlated in time (commanded velocities, wheel slip), so this depends on
// W; W = 1 s (the order of the time between two measurements of one robot) matches the drift the filter must
// cover between updates. The tool prints the table over W so the choice is visible.
// The functions sigma(u) = sqrt(abs^2 + (fraction |u|)^2) are fitted by least squares of sigma^2 over bins of
// |u| (robust sigma per bin); also reported: the constant sigma alone and the fraction of |u| alone
// (1.4826 median(|e| / |u|) over windows with |u| above a threshold).
//
// Range and bearing. For every reading of a landmark (published position) or of a robot with ground truth:
// e_range = range - |p_t - p_o|, e_bearing = wrap(bearing - (atan2(p_t - p_o) - th_o)), all at the reading's time
// (ground truth interpolated; readings where an observer's or target's ground truth has a gap > max_truth_gap
// around it are skipped). Robust: median, sigma = 1.4826 MAD; outliers: |e - median| > outlier_k sigma
// in range or bearing; the sigma recommended for R is the standard deviation of the inliers (the chi-square gate
// handles the outliers).
#pragma once

#include <map>
#include <optional>
#include <vector>

#include "coopnav/datasets/mrclam.hpp"
#include "coopnav/datasets/mrclam_run.hpp"

namespace coopnav::datasets {

struct NoiseEstimationOptions {
  std::optional<double> start;     ///< s from the time origin; default: the whole data
  std::optional<double> duration;  ///< s
  double window = 1.0;             ///< W (s)
  std::vector<double> windows{0.1, 0.2, 0.5, 1.0, 2.0, 5.0};  ///< the W of the report table
  double dt = 0.02;                ///< the replay step the odometry sigmas are scaled to (s)
  double outlier_k = 5.0;          ///< outliers: beyond this many robust sigmas
  double max_truth_gap = 0.1;      ///< s: skip windows / readings with a longer ground-truth gap
  double moving_v = 0.02;          ///< m/s: windows slower than this are left out of the v fraction
  double moving_omega = 0.05;      ///< rad/s: likewise for omega
  double odometry_delay = 0.0;     ///< s: each odometry record is compared with the motion this long after its stamp
};

struct RobustStats {
  long n = 0;
  double median = 0.0;
  double sigma = 0.0;             ///< 1.4826 MAD
  double inlier_mean = 0.0;
  double inlier_std = 0.0;        ///< standard deviation of the inliers
  double outlier_fraction = 0.0;  ///< |e - median| > outlier_k sigma
};
/// Robust statistics of `e` (empty: n = 0).
RobustStats robust_stats(std::vector<double> e, double outlier_k);

struct SigmaFit {
  double constant = 0.0;  ///< sigma alone (1.4826 MAD of all e)
  double fraction = 0.0;  ///< fraction of |u| alone
  double abs = 0.0;       ///< fitted sigma(u) = sqrt(abs^2 + (fit_fraction |u|)^2)
  double fit_fraction = 0.0;
};

struct OdometryNoiseReport {
  long windows = 0;
  RobustStats v, omega;   ///< errors at W (m/s, rad/s)
  SigmaFit v_fit, omega_fit;  ///< at W
  /// W -> (sigma_v, sigma_omega) at W and scaled to dt.
  std::map<double, std::pair<double, double>> sigma_at_window, sigma_at_dt;
};

struct MeasurementNoiseReport {
  RobustStats range, bearing;  ///< m, rad
  double outlier_fraction = 0.0;  ///< outlier in range or bearing
  long n = 0;
};

struct NoiseReport {
  double start = 0.0, end = 0.0;  ///< s from the origin
  std::map<int, OdometryNoiseReport> odometry_by_robot;
  OdometryNoiseReport odometry;   ///< all robots pooled
  MeasurementNoiseReport landmarks, robots, all;
  /// The values for the replay: odometry fit scaled to dt, inlier sigmas of all readings.
  MrclamNoise recommended;
};

NoiseReport estimate_mrclam_noise(const Dataset& dataset, const NoiseEstimationOptions& options);

}  // namespace coopnav::datasets
