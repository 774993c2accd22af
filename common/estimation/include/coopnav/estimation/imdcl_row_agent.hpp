// IMDCL with one row of Pi per agent, Kia et al. Algorithm 3 (the algorithm `imdcl_row`; `imdcl_alt` is accepted
// as an alias): one object per robot. Agent i keeps only its own x^i, P^i, Phi^i and its own row of Pi,
// Pi^i_ij for j != i (28): O(N) storage, O(N) messages.
//   landmark robot b: landmark_message(a, id)  (30) (x^b-, Phi^b, P^b-, Pi^b_bj for j not in {a, b})
//   interim master a: make_update(...)         (31a)-(31d), update-message (32) (a, b, r_bar, Gamma_1..Gamma_N)
//   every agent:      apply(update)            (33a)-(33c)
// Absolute measurements: landmark_robot = a, no landmark-message, H~_a = 0 (common.hpp).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "coopnav/estimation/common.hpp"
#include "coopnav/estimation/imdcl_agent.hpp"  // TeamMember
#include "coopnav/estimation/messages.hpp"
#include "coopnav/estimation/robot_filter.hpp"

namespace coopnav::estimation {

class ImdclRowAgent {
public:
  /// (28) Phi^i(0) = I, Pi^i_ij(0) = 0.
  ImdclRowAgent(RobotInit self, std::vector<TeamMember> team, long step0 = 0, double t0 = 0.0,
                GateOptions gate = {});

  /// (29): (16a), (16b) and Phi^i(k+1) = F^i(k) Phi^i(k).
  void propagate(const OdometrySample& odometry);
  /// (30) landmark-message, with Pi^b_bj for every j not in {master, b} (pi_ids ascending).
  LandmarkMessage landmark_message(int master) const;
  /// (31a)-(31d), (32). nullopt if gated.
  std::optional<RowUpdateMessage> make_update(const MeasurementSample& measurement, const MeasurementModel& model,
                                              const LandmarkMessage* landmark);
  /// (33a)-(33c).
  void apply(const RowUpdateMessage& update);
  /// Robot `id` leaves for good: drop Pi^i_i,id.
  void remove_robot(int id);
  /// Robot `m` (re)joins: Pi^i_im = 0 (zero cross-covariance).
  void add_robot(const TeamMember& m);

  int id() const { return filter_.id(); }
  long step() const { return filter_.step(); }
  const Eigen::VectorXd& x() const { return filter_.x(); }
  const Eigen::MatrixXd& P() const { return filter_.P(); }
  const Eigen::MatrixXd& Phi() const { return filter_.Phi(); }
  /// Pi^i_ij.
  const Eigen::MatrixXd& Pi(int j) const;
  std::vector<int> team() const;
  long gate_rejections() const { return filter_.gate().rejections(); }
  /// This robot's own readings: counts, lockout stretches, recovery events (common.hpp).
  const Gate& gate() const { return filter_.gate(); }

  /// Doubles held (x, P, Phi, Pi^i_ij) x 8 bytes: O(N).
  std::size_t storage_bytes() const;

private:
  RobotFilter filter_;                  ///< x^i, P^i, Phi^i, step clock, gate; (29), (30) base, (33a), (33b)
  std::vector<TeamMember> team_;        ///< ascending id
  std::map<int, Eigen::MatrixXd> pi_;  ///< Pi^i_ij, j != i
};

}  // namespace coopnav::estimation
