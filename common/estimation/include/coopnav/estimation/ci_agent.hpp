// Loosely coupled covariance-intersection DCL [25] (Carrillo-Arce et al. 2013), as compared in Kia et al.
// Fig. 7. One object per robot, holding only x^i, P^i (no cross-covariances).
//  * relative pose z_ab: master a builds a pose estimate of b, x_b' = x_a (+) z with covariance
//    J_a P^a J_a^T + J_z R J_z^T, and sends it (POSE_ESTIMATE); b fuses it with its own by CI (omega
//    minimizing trace or det). a itself is not updated: under [25] the observer gains nothing from its own
//    pose measurements (robot 3 in Fig. 7).
//  * range, bearing, range+bearing, relative position: a asks b for (x^b, P^b) (landmark-message), updates
//    both estimates and sends b's (DIRECT_UPDATE), which b adopts. Two schemes (CiRelativeScheme):
//    - PerRobot (default): [25]'s CI fusion generalized to partial measurements. Each robot fuses the
//      measurement with its own estimate by partial-observation CI (ci_partial_update), the other robot's
//      uncertainty entering as noise: for a, H = -H~_a and Rz = R + H~_b P^b H~_b^T; for b, H = H~_b and
//      Rz = R + H~_a P^a H~_a^T. "Keep the prior" (omega = 1) is a candidate, so no covariance ever grows by
//      the criterion; the states the measurement does not see (b's heading under range-bearing) are not inflated
//      unless that buys more elsewhere.
//    - JointBound: the CI-bounded EKF update of the pair (C-VIO (26)-(29), ci_bounded_update): the joint
//      covariance is bounded by diag(P^a/omega, P^b/(1-omega)). Every update inflates both robots' unobserved
//      directions by 1/omega or 1/(1-omega); with range-bearing only (nothing observes b's heading) the
//      covariances grow without bound on the MRCLAM data (sigma ~1e3 m after 75 s), so it is kept for comparison.
//  * absolute measurements: the ordinary EKF update of a alone; no message.
#pragma once

#include <cstdint>
#include <optional>

#include "coopnav/estimation/common.hpp"
#include "coopnav/estimation/covariance_intersection.hpp"
#include "coopnav/estimation/messages.hpp"
#include "coopnav/estimation/robot_filter.hpp"

namespace coopnav::estimation {

/// How a relative measurement other than a relative pose updates the two robots (see the file comment).
enum class CiRelativeScheme { PerRobot, JointBound };

struct CiOptions {
  CiCriterion criterion = CiCriterion::Trace;
  CiRelativeScheme relative_scheme = CiRelativeScheme::PerRobot;
  /// If set, this omega is used instead of optimizing (pose fusion: weight of b's own estimate;
  /// PerRobot: weight of each robot's own estimate; JointBound: weight of a).
  std::optional<double> fixed_omega;
  GateOptions gate;
};

class CiAgent {
public:
  explicit CiAgent(RobotInit self, long step0 = 0, double t0 = 0.0, CiOptions options = {});

  /// (16a), (16b).
  void propagate(const OdometrySample& odometry);
  /// b's (x^b, P^b) for a master doing a CI-bounded update (Phi is sent empty: [25] keeps none).
  LandmarkMessage landmark_message(int master) const;
  /// True if the kind needs b's landmark-message first (the DIRECT_UPDATE kinds).
  static bool needs_landmark(MeasurementKind kind);

  /// Master side (see the file comment). Updates this agent where [25] does (absolute kinds, and the CI-bounded
  /// pair update), and returns the message for b if there is one. nullopt: nothing for b (absolute, or gated).
  std::optional<CiMessage> process(const MeasurementSample& measurement, const MeasurementModel& model,
                                   const LandmarkMessage* landmark);
  /// Landmark-robot side: POSE_ESTIMATE -> CI fusion with the own estimate; DIRECT_UPDATE -> adopt.
  /// False if the gate rejected a pose estimate.
  bool apply(const CiMessage& message);

  int id() const { return filter_.id(); }
  long step() const { return filter_.step(); }
  const Eigen::VectorXd& x() const { return filter_.x(); }
  const Eigen::MatrixXd& P() const { return filter_.P(); }
  long gate_rejections() const { return filter_.gate().rejections(); }
  /// This robot's own readings: counts, lockout stretches, recovery events (common.hpp).
  const Gate& gate() const { return filter_.gate(); }
  double last_omega() const { return last_omega_; }

  /// Doubles held (x, P) x 8: O(1).
  std::size_t storage_bytes() const { return filter_.storage_bytes(); }

private:
  RobotFilter filter_;  ///< x^i, P^i (no Phi), step clock, gate; (16a), (16b)
  CiOptions options_;
  double last_omega_ = 0.0;
};

}  // namespace coopnav::estimation
