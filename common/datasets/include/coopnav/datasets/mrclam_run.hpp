// The MRCLAM dataset as the input of one team run (data::RunInput), the same object the simulator
// produces (protocol::simulated_run), so every algorithm - dead reckoning, centralized (Kia et al.
// Algorithm 1), IMDCL (Algorithms 2 and 3), naive CL, CI - runs on the real data unchanged, in process or
// as agent processes.
//
// Time handling (the choice every algorithm shares):
//   * Times are seconds from Dataset::time_origin() (the earliest time stamp of any robot file). The run's
//     window is [start, start + K dt] with K = floor(duration / dt); step k is at t_k = start + k dt, and
//     StepData::t = k dt (time since the window start, as the estimators count it).
//   * Odometry: the published (v, omega) are piecewise constant between their time stamps (zero-order hold;
//     before the first sample of a robot (v, omega) = 0, after its last the last value holds). u(k), applied
//     from t_k to t_{k+1} (OdometrySample{step = k+1}), is the time average of that held signal over
//     [t_k, t_{k+1}]: the integral of the commanded inputs over the step, so no sample is lost or counted twice.
//     Q(k) is evaluated at u(k) (sigma_v(v), sigma_omega(omega) of MrclamNoise).
//   * Measurements: a measurement taken at time t is assigned to the step whose time is nearest at or after
//     it, k = ceil((t - start) / dt) (a measurement exactly at t_k belongs to step k), and is processed
//     with the states x(k). Measurements with k < 1 or k > K are outside the window.
//     In the delta = t_k - t < dt between, the observer turns by up to |omega| dt (1.1 deg at 1 rad/s against a
//     bearing sigma of 0.6 deg), so by default (compensate_observer_motion) the reading is moved to t_k with
//     the observer's own held odometry over [t, t_k]: with its motion (d, dtheta) in its body frame at t, the
//     target at q = range [cos b, sin b] in that frame is at R(dtheta)^T (q - d) at t_k. This is the reading
//     the observer would have taken at t_k if the target did not move: exact for a landmark up to the
//     odometry's error over delta (sigma_omega sqrt(dt delta) = 0.1 deg), and for a robot target it leaves the
//     target's own motion over delta, at most 0.3 m/s * dt = 6 mm. It uses only the observer's files, so the
//     replay stays separable.
//     Every measurement of the window lands in exactly one step; within a step they are in canonical order
//     (models::canonical_less: observer, kind, target). If one observer sees the same target twice within one
//     step (rare at 2.6-6.3 Hz and dt = 0.02 s) only the earlier reading is kept (counted as a duplicate), so
//     the canonical order is total and every algorithm, centralized and IMDCL alike, processes the same
//     measurements in the same step and order.
//   * Truth at every step: ground truth linearly interpolated (heading along the shorter arc) between the two
//     Vicon samples around t_k; initial estimates x(0) = truth at the start, P(0) = diag(initial_sigma^2).
//   * Default window: from the latest first odometry / ground-truth sample of the selected robots to the
//     earliest last one (dataset 6: Robot1's ground truth ends at 771.9 s, so the default run is
//     15.94 s ... 771.87 s, K = 37796 steps of 0.02 s).
//
// Measurements: range-bearing (z = [range, bearing], R = diag(sigma_range^2, sigma_bearing^2)).
//   * to a robot of the run: models::MeasurementKind::RangeBearing (relative; target = the robot's id);
//   * to a landmark (only if with_landmarks): KnownLandmark with the published position and covariance
//     diag(sigma_x^2, sigma_y^2) (the filters add J_l Sigma_l J_l^T to R);
//   * barcodes of subjects that are neither (a robot not in the run, a landmark with with_landmarks = false)
//     are dropped and counted.
// The chi-square gate is on by default at probability 0.997 (chi2_2 = 11.6): MRCLAM has misread barcodes and
// reflections (range/bearing residuals beyond 5 robust sigma in a few percent of the readings, see
// coopnav-mrclam-noise); 0.997 rejects 0.3 % of the good ones.
//
// Separability: the RunInput for the whole team is built deterministically (robots in ascending id, records
// in file order, no hashing, no randomness), and robot i's odometry and measurements depend only on robot i's
// files (and which robots are in the run), so an agent process can build the same RunInput and keep its own.
#pragma once

#include <Eigen/Dense>
#include <map>
#include <optional>
#include <vector>

#include "coopnav/datasets/mrclam.hpp"
#include "coopnav/data/run_input.hpp"

namespace coopnav::datasets {

/// Odometry noise as functions of the measured input:
///   sigma_v(v)         = sqrt(v_abs^2 + (v_fraction |v|)^2)                  (m/s)
///   sigma_omega(omega) = sqrt(omega_abs^2 + (omega_fraction |omega|)^2)     (rad/s)
/// These are the sigmas of the per-step input u(k) at the run's dt (white across steps).
struct OdometryNoise {
  double v_abs = 0.005;
  double v_fraction = 0.1;
  double omega_abs = 0.035;
  double omega_fraction = 0.1;
  double v_sigma(double v) const;
  double omega_sigma(double omega) const;
};

struct MrclamNoise {
  OdometryNoise odometry;
  double range_sigma = 0.1;     ///< m
  double bearing_sigma = 0.05;  ///< rad
};

struct MrclamOptions {
  std::optional<double> start;     ///< s from Dataset::time_origin(); default: see the file comment
  std::optional<double> duration;  ///< s; default: to the end of the default window
  double dt = 0.02;                ///< s
  bool with_landmarks = true;      ///< false: robot-to-robot measurements only (pure CL)
  bool robot_to_robot = true;      ///< false: landmarks only (each robot alone, no cooperation)
  std::vector<int> robots;         ///< robots of the run (ascending); empty: every robot of the dataset
  MrclamNoise noise;
  /// sigma of the initial estimate (x, y in m, heading in rad) around the ground truth at the start.
  Eigen::Vector3d initial_sigma{0.02, 0.02, 0.0174532925199432958};
  /// On, with the recovery rule (estimation/common.hpp, GateRecoveryOptions) on: real data is never the data the
  /// noise was estimated on, and an over-confident filter with a hard gate can lose a robot for good.
  estimation::GateOptions gate{true, 0.997, estimation::GateRecoveryOptions{true}};
  estimation::CiOptions ci;  ///< its gate is set to `gate`
  /// Move each reading from its stamp to its step's time with the observer's own odometry (file comment).
  bool compensate_observer_motion = true;
  /// s between an odometry record's stamp and the motion it commands (MRCLAM's odometry is the commanded v, omega).
  double odometry_delay = 0.0;
};

/// What the replay did with the data.
struct MrclamReplayStats {
  double start = 0.0;       ///< s from the time origin
  double end = 0.0;         ///< start + steps * dt
  double time_origin = 0.0; ///< Unix s
  long steps = 0;           ///< K
  long landmark_measurements = 0;  ///< KnownLandmark samples in the RunInput
  long robot_measurements = 0;     ///< RangeBearing samples in the RunInput
  long outside_window = 0;         ///< readings before/after the window
  long landmarks_disabled = 0;     ///< landmark readings dropped because with_landmarks = false
  long robots_disabled = 0;        ///< robot readings dropped because robot_to_robot = false
  long unknown_target = 0;         ///< barcodes of subjects neither a landmark nor a robot of the run
  long duplicates = 0;             ///< same observer and target twice in one step: later ones dropped
  long ignored_barcodes = 0;       ///< from the reader: barcodes not in Barcodes.dat (all robots of the run)
  double max_compensated_turn = 0.0;  ///< rad, largest |dtheta| of the observer-motion compensation
  std::map<int, double> max_truth_gap;  ///< robot -> longest ground-truth gap inside the window (s)
};

/// The run's input (see the file comment). Throws std::invalid_argument for bad options (dt <= 0, a window
/// outside the data, an unknown robot).
data::RunInput mrclam_run_input(const Dataset& dataset, const MrclamOptions& options,
                                    MrclamReplayStats* stats = nullptr);

/// The steps' common time base, as mrclam_run_input uses it.
struct MrclamWindow {
  double start = 0.0;  ///< s from the time origin
  long steps = 0;      ///< K
  double dt = 0.0;
  double time_of(long k) const { return start + static_cast<double>(k) * dt; }  ///< s from the origin
};
MrclamWindow mrclam_window(const Dataset& dataset, const MrclamOptions& options);

/// Ground truth linearly interpolated at `t` (Unix s): heading along the shorter arc, wrapped to (-pi, pi].
/// Outside the samples the first / last pose holds. `groundtruth` must be non-empty and in time order.
Eigen::Vector3d interpolate_pose(const std::vector<PoseRecord>& groundtruth, double t);

/// The motion of a robot from t0 to t1 (s from `origin`'s time base: record time - origin, t0 <= t1) under its
/// zero-order-held odometry, integrated exactly arc by arc (constant v, omega between samples), in its body frame
/// at t0: [dx, dy, dtheta]. Before the first sample (v, omega) = 0.
Eigen::Vector3d held_odometry_motion(const std::vector<OdometryRecord>& odometry, double origin, double t0, double t1);

/// A range-bearing reading taken at a pose moved to the pose reached after `motion` ([dx, dy, dtheta] in the body
/// frame of the first): the target's [range, bearing] from the second pose, the target held still.
Eigen::Vector2d move_reading(const Eigen::Vector2d& range_bearing, const Eigen::Vector3d& motion);

/// Step to which a reading at `t` (s from the origin) belongs: ceil((t - start)/dt) with a 1e-9 step tolerance
/// (a reading at t_k to within round-off belongs to step k).
long mrclam_step_of(const MrclamWindow& window, double t);

}  // namespace coopnav::datasets

namespace coopnav::datasets {

/// The lag between MRCLAM's odometry (commanded v, omega) and the motion it causes, from the ground truth: the
/// delay d in [0, max_delay] (grid step `step`) that minimizes, over windows of `window_s` in [start, end] (s from
/// the time origin) of every robot, the RMS of (heading change of the truth - integral of the held commanded
/// omega over the window shifted by d) / window_s. Windows across a ground-truth gap longer than 0.1 s are skipped.
struct OdometryDelayEstimate {
  double delay = 0.0;                          ///< s
  std::vector<std::pair<double, double>> rms;  ///< (delay, RMS omega error in rad/s) on the grid
  long windows = 0;
  /// The RMS at the grid point nearest `delay`.
  double rms_at(double delay) const;
};
OdometryDelayEstimate estimate_odometry_delay(const Dataset& dataset, double start, double end, double window_s = 0.5,
                                              double max_delay = 0.5, double step = 0.01);

}  // namespace coopnav::datasets
