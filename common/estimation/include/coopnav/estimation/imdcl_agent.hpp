// Interim-master decentralized cooperative localization (IMDCL), Kia et al. Algorithm 2: one object per robot.
// Each agent i keeps its own x^i, P^i, Phi^i and a local copy Pi^i_jl of every pair j < l of the team
// (upper triangle, (20)); Pi^i_lj := (Pi^i_jl)^T. If all agents start like the centralized EKF and apply
// the same update-messages in the same order, x^i and P^i equal Algorithm 1's, and
// P_ij = Phi^i Pi_ij Phi^jT ((9), (13)).
//
// Per step: every agent propagate()s (21); then for each measurement of the step, in canonical order:
//   landmark robot b: landmark_message(a, id)                         (23)
//   interim master a: make_update(measurement, model, &landmark)      (24a)-(24c), (25)
//   every agent, a and b included: apply(update)                      (26), (27a)-(27c)
// A second update of the same step uses the values the first one produced (sequential updating), so each
// landmark-message must be made after the previous update was applied.
// Absolute measurements by a: no landmark-message; landmark_robot = a, H~_a = 0, Gamma_a = Gamma_b
// (common.hpp), and the update is applied once to a.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <utility>
#include <vector>

#include "coopnav/estimation/common.hpp"
#include "coopnav/estimation/messages.hpp"
#include "coopnav/estimation/robot_filter.hpp"

namespace coopnav::estimation {

/// A member of the team as every agent needs to know it: id and state size n^j.
struct TeamMember {
  int id = 0;
  int dim = 0;
};

class ImdclAgent {
public:
  /// `team` lists every robot (including this one). Phi^i(0) = I, Pi^i_jl(0) = 0 (20).
  ImdclAgent(RobotInit self, std::vector<TeamMember> team, long step0 = 0, double t0 = 0.0, GateOptions gate = {});

  /// (21): x^i-, P^i- by (16a)/(16b) and Phi^i(k+1) = F^i(k) Phi^i(k). Pi^i unchanged (22).
  void propagate(const OdometrySample& odometry);

  /// (23) landmark-message (x^b-, Phi^b, P^b-) for the interim master `master`.
  LandmarkMessage landmark_message(int master) const;

  /// Interim master: (24a)-(24c) and the update-message (25). `landmark` is b's landmark-message (null for
  /// absolute kinds). Does not change this agent: it applies the message like everybody else.
  /// Returns nullopt if the chi-square gate rejected the measurement (nobody updates).
  std::optional<UpdateMessage> make_update(const MeasurementSample& measurement, const MeasurementModel& model,
                                           const LandmarkMessage* landmark);

  /// Every agent, master included: (26) Gamma_j for j not in {a, b}, then (27a)-(27c).
  void apply(const UpdateMessage& update);

  /// Robot `id` leaves the team for good: its Pi pairs are dropped (marginalization). Not for oneself.
  void remove_robot(int id);
  /// Robot `m` (re)joins: Pi_jm = 0 for every j of the team, i.e. zero cross-covariance (rejoin).
  void add_robot(const TeamMember& m);
  /// Overwrites Pi^i_jl (j != l, both in the team) with the copy another agent sent (TeamSnapshot): every
  /// agent's copy of Pi is the same (20)-(27), so an agent that (re)joins takes it from a peer.
  void set_Pi(int j, int l, const Eigen::MatrixXd& pi);

  int id() const { return filter_.id(); }
  long step() const { return filter_.step(); }
  const Eigen::VectorXd& x() const { return filter_.x(); }
  const Eigen::MatrixXd& P() const { return filter_.P(); }
  const Eigen::MatrixXd& Phi() const { return filter_.Phi(); }
  /// Pi^i_jl for any j != l of the team (transposed from the stored upper triangle if j > l).
  Eigen::MatrixXd Pi(int j, int l) const;
  /// The cross-covariance P_jl = Phi^j Pi_jl Phi^lT (9)/(13), given the two robots' Phi.
  Eigen::MatrixXd cross_covariance(int j, const Eigen::MatrixXd& Phi_j, int l, const Eigen::MatrixXd& Phi_l) const;
  std::vector<int> team() const;
  long gate_rejections() const { return filter_.gate().rejections(); }
  /// This robot's own readings: counts, lockout stretches, recovery events (common.hpp).
  const Gate& gate() const { return filter_.gate(); }

  /// Doubles held (x, P, Phi, every Pi) x 8 bytes: O(N^2).
  std::size_t storage_bytes() const;

private:
  int dim_of(int id) const;
  bool in_team(int id) const;

  RobotFilter filter_;  ///< x^i, P^i, Phi^i, step clock, gate; (21), (23), (27a), (27b)
  std::vector<TeamMember> team_;  ///< ascending id
  std::map<std::pair<int, int>, Eigen::MatrixXd> pi_;  ///< Pi^i_jl for j < l (ids)
};

}  // namespace coopnav::estimation
