// Pieces every cooperative-localization estimator shares, so that all of them treat a measurement
// exactly alike (Kia, Rounds, Martinez, "Cooperative Localization for Mobile Agents", IEEE CSM 2016):
//
//  * the linearization of a measurement with the sign convention of (6):
//        H~_a = -d h_ab / d x_a,   H~_b = +d h_ab / d x_b,   r^a = z - h (wrapped by the model), (5a)
//  * absolute measurements (absolute position, known landmark) by robot a: we set b := a,
//    H~_a := 0 and H~_b := d h / d x_a. Then every formula of Algorithms 1-3 keeps its shape
//    (with H~_a = 0 all a-terms vanish; see "after (6)" in the paper), and the estimators that keep
//    Gamma_a and Gamma_b separately must use it once only when a == b (no double counting);
//  * known landmark: R is replaced by R + J_l Sigma_l J_l^T, J_l = d h / d landmark
//    (KnownLandmarkModel::effective_noise);
//  * the square-root factor S^-1/2 of the innovation covariance: with the Cholesky factor S = L L^T we
//    use W := L^-T, so S^-1 = W W^T. In Algorithm 2/3 every S^-1/2 appears as "X S^-1/2" on the right
//    of Gamma and as r_bar = "S^-1/2 r" which we take as W^T r. Then
//        K_i = (P_ib H~_b^T - P_ia H~_a^T) S^-1 = Phi^i Gamma_i W^T,
//        K_i S K_j^T = Phi^i Gamma_i (W^T S W) Gamma_j^T Phi^jT = Phi^i Gamma_i Gamma_j^T Phi^jT  (W^T S W = I),
//        K_i r = Phi^i Gamma_i (W^T r) = Phi^i Gamma_i r_bar,
//    so (13)/(27c)/(33c), (15)/(27a)/(33a) and (27b)/(33b) hold exactly with a non-symmetric S^-1/2;
//  * the optional chi-square gate on r^T S^-1 r = |r_bar|^2, identical in all estimators;
//  * (16a)/(16b) propagation of one robot and its step / time bookkeeping.
#pragma once

#include <Eigen/Dense>
#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "coopnav/models/measurement_model.hpp"
#include "coopnav/models/motion_model.hpp"
#include "coopnav/models/sensor_data.hpp"

namespace coopnav::estimation {

using models::MeasurementKind;
using models::MeasurementModel;
using models::MeasurementSample;
using models::MotionModel;
using models::OdometrySample;

/// Initial state of one robot (Algorithm 1 initialization; (20), (28)).
struct RobotInit {
  int id = 0;
  std::shared_ptr<const MotionModel> motion;
  Eigen::VectorXd x0;  ///< x^{i+}(0), size n^i = motion->state_dim()
  Eigen::MatrixXd P0;  ///< P^{i+}(0), n^i x n^i
};

/// The rule that keeps a hard gate from locking a robot out (an over-confident filter whose heading error exceeds what
/// its covariance admits rejects exactly the readings that would correct it, and stays lost). Decided by each
/// observer from its own gate outcomes and its own clock only, so every estimator, centralized or decentralized,
/// applies it identically and without new messages:
///  * a lockout stretch of robot a starts at the first rejection of one of a's own readings (a as observer: its
///    landmark readings and the robot-to-robot readings it takes) after an accepted one, and ends at the next
///    accepted one;
///  * when, within a stretch, a's readings have been rejected for at least `after_s` seconds (from the first
///    rejection of the stretch, or from the previous recovery event) and at least `min_rejections` times, a
///    recovery event fires;
///  * the event adds Q_extra = alpha D, D = diag(position_sigma_max^2, position_sigma_max^2, heading_sigma_max^2),
///    to a's own covariance block P^a at its next propagation, as extra process noise G Q G^T in (16b). alpha in
///    (0, 1] is the least for which the reading that fired the event would have looked typical:
///    r^T (S + alpha H_a D H_a^T)^-1 r <= n_z (the chi-square mean; H_a = dh/dx_a, the observer's own Jacobian),
///    found by bisection; 1 (the cap) if even that is not enough. So the inflation is sized to the error the
///    readings show, not fixed: a 30 deg heading error gets about 20 deg of heading sigma, a 70 deg one the cap.
///    Noise independent of everything else enters P^a only (no cross-covariance), so in IMDCL it touches P^a
///    alone and is exact for the joint filter: Algorithm 2/3 stays equal to Algorithm 1 (S, r and H_a are the
///    same to round-off in every exact estimator). If a stays locked out the events repeat every `after_s`.
struct GateRecoveryOptions {
  bool enabled = false;
  double after_s = 5.0;            ///< s with all of the robot's readings rejected (> 0)
  int min_rejections = 10;         ///< and at least this many rejected readings (>= 1)
  double position_sigma_max = 1.0;  ///< m: cap of the sigma added to x and y per event (>= 0)
  double heading_sigma_max = 1.5707963267948966;  ///< rad: cap of the sigma added to the heading (>= 0; 90 deg)
};
/// Throws std::invalid_argument naming the field (`<prefix>after_s`, ...) of a value out of range or not finite.
void validate(const GateRecoveryOptions& options, const std::string& prefix = "gate.recovery.");

/// Optional chi-square gate on every update: reject when r^T S^-1 r > chi2_{n_z}(probability).
/// Off by default. Every estimator applies it at the same point (after S is formed), so that with the
/// same options they accept the same measurements and stay equal.
struct GateOptions {
  bool enabled = false;
  double probability = 0.997;
  GateRecoveryOptions recovery;  ///< only with `enabled`
};

/// What the gate saw of one observer's own readings.
struct ObserverGateStats {
  long accepted = 0;
  long rejected = 0;
  long recovery_events = 0;
  double longest_lockout_s = 0.0;  ///< longest stretch, first to last rejected reading, with none accepted
};

/// One recovery event (GateRecoveryOptions), for the log and summary.json of the process that holds the gate.
struct RecoveryEvent {
  int robot = 0;
  long step = 0;
  double t = 0.0;          ///< the filter's time of the rejection that fired it (s)
  double locked_s = 0.0;   ///< how long the robot had been locked out then (from the stretch's first rejection)
  long rejected = 0;       ///< rejected readings in the stretch so far
  double alpha = 0.0;      ///< the fraction of the cap added (GateRecoveryOptions)
  double position_sigma = 0.0, heading_sigma = 0.0;  ///< what was added (m, rad; 1 sigma)
};

/// One of the observer's own readings as the gate sees it: the innovation r, its covariance S, and the
/// observer's own Jacobian H_a = dh/dx_a (n_z x 3; its sign does not matter), for sizing a recovery.
struct OwnReading {
  const Eigen::MatrixXd& S;
  const Eigen::VectorXd& r;
  const Eigen::MatrixXd& H_own;
  double mahalanobis2;
};

class Gate {
public:
  explicit Gate(GateOptions options = {}) : options_(options) {}
  /// True if the update is to be used. Counts rejections. A reading that is not the observer's own (CI's fusion
  /// of a pose estimate another robot sent): no lockout bookkeeping.
  bool accept(double mahalanobis2, int dim);
  /// The same for one of `observer`'s own readings at its step / time: also keeps the lockout bookkeeping of the
  /// recovery rule (GateRecoveryOptions) and the per-observer counts.
  bool accept(const OwnReading& reading, int observer, long step, double t);
  /// The extra process noise (3 x 3, Pose2Layout) that a recovery event of `robot` has left for its next
  /// propagation, and clears it; false if none is due. Throws if due for a state of another size than 3.
  bool take_recovery_noise(int robot, int state_dim, Eigen::MatrixXd* Q_extra);
  /// alpha of GateRecoveryOptions for `reading` (exposed for the tests).
  static double recovery_fraction(const OwnReading& reading, const Eigen::Matrix3d& D);

  long rejections() const { return rejections_; }
  const GateOptions& options() const { return options_; }
  const std::map<int, ObserverGateStats>& by_observer() const { return stats_; }
  /// Every recovery event so far, in the order they fired.
  const std::vector<RecoveryEvent>& recovery_events() const { return events_; }

private:
  struct Lockout {
    bool active = false;         ///< in a stretch of rejections
    double first_t = 0.0;        ///< first rejection of the stretch
    double since_t = 0.0;        ///< first rejection of the stretch, or the last event
    long rejected = 0;           ///< in the stretch
    long rejected_since = 0;     ///< since since_t
    Eigen::MatrixXd noise;       ///< an event's Q_extra waiting for the next propagation (empty: none)
  };
  GateOptions options_;
  long rejections_ = 0;
  std::vector<double> thresholds_;  ///< cache by dimension
  std::map<int, ObserverGateStats> stats_;
  std::map<int, Lockout> lockout_;
  std::vector<RecoveryEvent> events_;
};
/// A measurement linearized at the current estimates, with the signs of (6).
struct Linearization {
  int a = 0;              ///< observer (interim master)
  int b = 0;              ///< landmark robot; == a for absolute measurements
  bool absolute = false;  ///< true for kinds with no second robot
  Eigen::VectorXd r;      ///< (5a) r^a = z - h(x_a^-, x_b^-), angles wrapped
  Eigen::MatrixXd Ht_a;   ///< (6) H~_a = -dh/dx_a (n_z x n_a); zero for absolute measurements
  Eigen::MatrixXd Ht_b;   ///< (6) H~_b = +dh/dx_b (n_z x n_b); dh/dx_a for absolute measurements
  Eigen::MatrixXd R;      ///< R^a, plus J_l Sigma_l J_l^T for a known landmark
};

/// Linearizes `m` with `model` at x_a (observer) and x_b (landmark robot; ignored/null for absolute kinds).
/// Throws std::invalid_argument on kind mismatch or a missing x_b.
Linearization linearize(const MeasurementSample& m, const MeasurementModel& model, const Eigen::VectorXd& x_a,
                        const Eigen::VectorXd* x_b);

/// S^-1/2 as described in the file comment: S = L L^T, W = L^-T, r_bar = W^T r.
struct Whitened {
  Eigen::MatrixXd W;      ///< S^-1/2 on the right: S^-1 = W W^T
  Eigen::VectorXd r_bar;  ///< W^T r (the r_bar^a of (15))
  double mahalanobis2 = 0.0;  ///< r^T S^-1 r = |r_bar|^2
};
/// Throws std::runtime_error if S is not positive definite.
Whitened whiten(const Eigen::MatrixXd& S, const Eigen::VectorXd& r);

/// One robot's (16a)/(16b): x^- = f(x^+, u), P^- = F P^+ F^T + G Q G^T; returns F for (16c)/(21).
struct PropagationResult {
  Eigen::VectorXd x;
  Eigen::MatrixXd P;
  Eigen::MatrixXd F;
};
PropagationResult propagate_robot(const MotionModel& motion, const Eigen::VectorXd& x, const Eigen::MatrixXd& P,
                                  const OdometrySample& odometry, double dt);

/// Step / time bookkeeping of one robot: odometry with step k+1 moves a filter at step k to k+1.
/// dt = odometry.t - t(k). Throws std::invalid_argument on a step out of sequence or dt < 0.
struct StepClock {
  long step = 0;
  double t = 0.0;
  double advance(const OdometrySample& odometry, int robot);
  void require_step(long measurement_step, int robot) const;
};

/// Bytes of a dense matrix / vector of doubles, for the storage accounting of the agents.
inline std::size_t doubles_bytes(const Eigen::MatrixXd& m) { return static_cast<std::size_t>(m.size()) * 8; }

}  // namespace coopnav::estimation
