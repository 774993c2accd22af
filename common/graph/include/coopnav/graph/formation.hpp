// The statistical study of Indelman, Gurfil, Rivlin, Rotstein (IJRR 2012), section 7.2, in process: two aerial
// robots fly the same straight and level north-heading trajectory, robot I (index 0, the better INS) `lead` seconds
// ahead of robot II (index 1). Each runs the strapdown INS of inertial.hpp and propagates the covariance of its
// 15-state error (55) with Phi = exp(A dt) of (56)-(57) per IMU step. At the times of a schedule (the paper's
// Figure 7 is not in the text; ours has irregular time differences, t_a2 - t_a1 != t_b2 - t_b1), robot II at t3 is
// updated with the three-view measurement (79)-(89) of robot I's images at t1 < t2 and its own image at t3; robot I
// is never updated (as the paper). The cross-covariances come from the graph of section 3.3 (cooperative_graph.hpp),
// the gain from Appendix A (76)-(78), the posterior from (23)-(24); or, in the variant the paper's Figures 11-12
// show, every cross-covariance is taken as zero (in the gain and in the stored posterior).
//
// Truth: flat earth, no rotation; robot i at P(t) = (speed (t + lead_i), 0, -altitude), V = (speed, 0, 0), level and
// north-pointing, so the true body rate is zero and the true specific force is -g. The IMU reads the truth plus the
// constant drift d and bias b drawn per run (Table 2); no white IMU noise (none is needed: Q = 0, see formation.cpp).
// The scene: random ground points, flat ground with a small relief; a downward camera (image x to the right of the
// flight, image y backwards), pixel noise `pixel_sigma`; features are matched across views by their identity.
//
// The along-track bias (the "known trap"). With the plain EKF the Monte Carlo mean of robot II's north error drifts
// negative from the fourth update on (about -56 m at 62.5 s, -255 m at 95 s over seeds 1-20), every run the same way,
// with its pitch error drifting negative and the east gyro drift estimate absorbing it. Checked one by one
// (tests/graph/test_formation.cpp and the diagnostics below): (87) is zero for exact data; H matches finite
// differences of z at the estimates (to 1e-9); the empirical covariance of the pixel noise's effect on z is D R D^T;
// the transition between nodes (the product of the per-step Phi) predicts the INS error to centimetres over
// 10 s; the correction is applied with the conventions of inertial.hpp (error after = error before - K z). The bias
// is deterministic in sign, quadratic in the scale of the initial errors, independent of the pixel sigma (0.1-3 px),
// and it stays when z is replaced by its exact linearization at the true errors (linear_measurement = 2); it goes
// away only when H and D are built from the noise-free lines of sight (linear_measurement = 3, an oracle). So it is
// errors in variables: the gain K(v) is built from the measured lines of sight and is correlated with the pixel
// noise D v it multiplies, E[K(v) z(v)] != 0. bias_compensation subtracts the second-order estimate of that mean;
// with it the mean error stays within the Monte Carlo noise, but robot II's along-track sigma still outgrows the
// filter's from ~45 s on (the pitch / along-track direction is weakly observable with this geometry), see the driver.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <vector>

#include "coopnav/graph/inertial.hpp"
#include "coopnav/graph/three_view.hpp"
#include "coopnav/graph/three_view_update.hpp"

namespace coopnav::graph {

/// The 1-sigma errors of Table 2 of one robot (per axis).
struct RobotErrorSigmas {
  double position = 10.0;      ///< initial position error, m
  double velocity = 0.1;       ///< initial velocity error, m/s
  double attitude_deg = 0.1;   ///< initial attitude error, deg
  double drift_deg_hr = 1.0;   ///< constant gyro drift, deg/hr
  double bias_mg = 1.0;        ///< constant accelerometer bias, mg (1 mg = 9.81e-3 m/s^2)
  /// P0 of (55): diag of the squares in SI units.
  Matrix15d covariance() const;
};

/// One three-view measurement: robot I's images at t1 < t2, robot II's at t3 (robot II is updated at t3). With
/// followers (FormationConfig::followers), any robot `updated` with any other's (`partner`) images; robot indices
/// (0 = robot I, 1 = robot II, 2.. the followers).
struct ThreeViewEvent {
  double t1 = 0.0, t2 = 0.0, t3 = 0.0;
  int updated = 1, partner = 0;
};

/// How the cross-covariances enter the update.
enum class CrossCovarianceUse {
  kGraph,        ///< computed on demand from the graph (section 4), in the gain (76)-(78) and the posterior (23)
  kNeglect,      ///< all taken as zero (the inputs treated as independent), in the gain and the posterior
  kInertialOnly,  ///< no update at all (both robots pure INS)
  /// Section 7.3's comparison: the fixed-lag centralized smoother (fixed_lag_smoother.hpp, (61)-(63)), one EKF of
  /// both robots' current errors and their clones at the image times; every update corrects both robots.
  kFixedLagSmoother
};

/// f = 500 px, 640 x 480: at 500 m a 640 m (across) by 480 m (along) footprint; images 1-3 s apart at 50 m/s
/// overlap by 70-90 %. Image x to the right of the flight, image y backwards, optical axis down.
PinholeCamera formation_downward_camera();
/// Table 2: robot I {10 m, 0.1 m/s, 0.1 deg, 1 deg/hr, 1 mg}, robot II {100 m, 0.3 m/s, 0.1 deg, 10 deg/hr, 10 mg}.
std::array<RobotErrorSigmas, 2> formation_table2();
/// Nine updates of robot II in 100 s, 8-12.5 s apart, t2 - t1 in [0.7, 1.6] s, t3 - t2 in [2.2, 3.1] s (all
/// different): robot II at t3 is where robot I was at t3 - lead, 10-55 m past robot I at t2.
std::vector<ThreeViewEvent> formation_default_schedule();

struct FormationConfig {
  double speed = 50.0;       ///< m/s, north
  double altitude = 500.0;   ///< m above the ground plane (NED down = 0)
  double lead = 2.0;         ///< s, robot I ahead of robot II on the same path
  double imu_rate = 100.0;   ///< Hz
  double duration = 100.0;   ///< s
  PinholeCamera camera = formation_downward_camera();
  double pixel_sigma = 1.0;  ///< px
  std::array<RobotErrorSigmas, 2> sigmas = formation_table2();
  std::vector<ThreeViewEvent> schedule = formation_default_schedule();
  int max_in_all = 30;  ///< N_123 used per measurement (a random subset of the matches)
  int max_in_23 = 10;   ///< N_23
  int max_in_12 = 10;   ///< N_12
  double landmark_density = 4e-4;  ///< ground points per m^2
  double relief = 10.0;            ///< m: ground points at heights uniform in [0, relief] above the plane
  CrossCovarianceUse cross = CrossCovarianceUse::kGraph;
  /// Linearizations of (87) per update: 1 = the plain EKF (at the a priori estimates); more = iterated EKF,
  /// relinearized at robot II's corrected solution (robot I's stay at its estimates) until the correction moves by
  /// less than 1e-6 sigma. See formation.cpp for why one is not enough at robot II's first update.
  int iterations = 1;
  /// Subtract the estimated mean of the correction that comes from the gain being built from the measured lines
  /// of sight (errors in variables; see formation.cpp): E[K(v) z(v)] ~ sigma^2 sum_j (dK/dv_j) D_j.
  bool bias_compensation = true;
  /// Diagnostics (0 = off): 2: z replaced by (89) at the true errors of the three solutions (plus the pixel
  /// noise's own effect on (87) at the true poses), H and D at the true poses with the measured lines of sight;
  /// 3: the same with H and D from the noise-free lines of sight (an oracle: K independent of the pixel noise).
  int linear_measurement = 0;
  /// kFixedLagSmoother: the lag w, clones kept per robot (at its image times; the oldest is marginalized).
  int smoother_window = 30;
  /// Robots beyond the paper's two (indices 2, 3, ...), on the same path, each `behind` s behind the one before it
  /// (the first behind robot II). Only the team run of the nodes takes them (protocol/graph_team.hpp); run() is the
  /// paper's two-robot study and refuses them.
  struct Follower {
    double behind = 2.0;
    RobotErrorSigmas sigmas{100.0, 0.3, 0.1, 10.0, 10.0};
  };
  std::vector<Follower> followers;
  int robots() const { return 2 + static_cast<int>(followers.size()); }
  const RobotErrorSigmas& sigmas_of(int robot) const {
    return robot < 2 ? sigmas[static_cast<std::size_t>(robot)] : followers.at(static_cast<std::size_t>(robot - 2)).sigmas;
  }
  /// s robot `robot` flies ahead of robot II (robot I: lead; robot II: 0; followers: minus the sum of `behind`).
  double ahead_of_II(int robot) const;

};

/// The options of three_view_update that a formation's configuration sets.
ThreeViewUpdateOptions three_view_options(const FormationConfig& config);

/// The state of both robots at one reporting time.
struct FormationSample {
  double time = 0.0;
  bool after_update = false;                   ///< robot II was updated at this time (the sample is a posteriori)
  std::array<Vector15d, 2> error;              ///< error_state(estimate, truth) (55) of robots I and II
  std::array<Matrix15d, 2> P;                  ///< the filters' covariances
  Vector15d inertial_error_II;                 ///< robot II's error had it never been updated (the same run's INS)
};

/// What one update did (for the diagnostics of the driver and the tests).
struct FormationUpdateRecord {
  double t1 = 0.0, t2 = 0.0, t3 = 0.0;
  int n123 = 0, n23 = 0, n12 = 0;
  Vector15d error_before = Vector15d::Zero();  ///< robot II's error at t3 before the correction
  Vector15d predicted_before = Vector15d::Zero();  ///< Phi (from robot II's previous node) times its error there
  Vector15d correction = Vector15d::Zero();    ///< the estimated error K z
  Vector15d error_after = Vector15d::Zero();
  Vector15d correction_I = Vector15d::Zero();  ///< kFixedLagSmoother: robot I's current-state correction
  int iterations = 0;                          ///< linearizations used
  Vector15d bias_compensation = Vector15d::Zero();  ///< subtracted from K z (bias_compensation)
  double innovation_nis = 0.0;                 ///< z^T P_z^-1 z with the full P_z (all cross terms, if used)
};

struct FormationRun {
  std::vector<FormationSample> samples;
  std::vector<FormationUpdateRecord> updates;
};

/// One Monte Carlo run: the truth, the INS of both robots, the graph, the updates of the schedule.
class FormationSimulation {
public:
  FormationSimulation(FormationConfig config, std::uint64_t seed);
  /// Runs to config.duration; samples at t = 0, just before and just after each update, at every multiple of
  /// `sample_every` seconds, and at the end.
  FormationRun run(double sample_every = 5.0);

  /// The ground points of this run (NED).
  const std::vector<Eigen::Vector3d>& landmarks() const { return landmarks_; }
  /// The ground points (indices into landmarks()) of each kind of a match, in its order.
  struct MatchedIds {
    std::vector<long> in_all, in_23, in_12;
  };
  /// The features of three views with the true poses `truth` and pixel noise sigma (ids matched), at most the
  /// configured numbers of each kind (a random subset); `ids`: which ground points they are.
  ThreeViewFeatures match(const std::array<NavState, 3>& truth, double pixel_sigma, std::uint64_t stream,
                          MatchedIds* ids = nullptr);
  /// The true state of robot i at time t (drift and bias: the true constant IMU errors of this run).
  NavState truth(int robot, double t) const;
  /// Robot i's estimate at t = 0 (its Table 2 errors drawn for this run; estimated drift and bias zero).
  NavState initial_estimate(int robot) const;
  /// What robot i's IMU reads at every step (the truth is level and unaccelerated, so it is constant).
  ImuReading imu_reading(int robot) const;
  /// The stream of match() for the images of event k of the schedule.
  static std::uint64_t image_stream(std::size_t event);

private:
  FormationConfig cfg_;
  std::uint64_t seed_;
  std::vector<Eigen::Vector3d> landmarks_;  ///< sorted by north
  std::vector<Eigen::Vector3d> drift_, bias_;
};

/// Monte Carlo statistics at each sample time (the runs must share the schedule and the sampling).
struct FormationRow {
  double time = 0.0;
  bool after_update = false;
  int runs = 0;
  Eigen::Vector3d mean_p_II, sigma_p_II, filter_p_II;  ///< robot II position: mean, std over runs, RMS sqrt(P_ii)
  Eigen::Vector3d mean_v_II, sigma_v_II, filter_v_II;  ///< robot II velocity
  Eigen::Vector3d sigma_p_I, sigma_v_I;                ///< robot I's error sigma
  Eigen::Vector3d mean_p_I;                            ///< robot I's position error mean (robot II follows it)
  Eigen::Vector3d sigma_p_ins_II;                      ///< robot II's error sigma without updates
  Eigen::Vector3d sigma_psi_II, filter_psi_II;         ///< robot II Euler-angle error (rad): std over runs, filter
  Eigen::Vector3d sigma_b_II, filter_b_II;             ///< robot II accelerometer-bias error (m/s^2)
  Eigen::Vector3d filter_v_I;                          ///< robot I's filter velocity sigma (RMS sqrt(P_ii))
  double nees_p_II = 0.0;                              ///< robot II position NEES averaged over runs (3 dof)
  double nees_p_I = 0.0;                               ///< robot I position NEES averaged over runs (3 dof)
};
std::vector<FormationRow> summarize(const std::vector<FormationRun>& runs);

}  // namespace coopnav::graph
