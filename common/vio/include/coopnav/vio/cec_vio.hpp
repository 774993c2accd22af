// CEC-VIO, the centralized-equivalent cooperative VIO of Zhu, Yang, Ren, Huang, "Cooperative Visual-Inertial
// Odometry" (ICRA 2021), Sec. III: the estimation math, in plain functions on explicit inputs.
// Robot side, with no message: propagation (12) with its factors (14), stochastic cloning (15) with its factors,
// marginalization of a clone (cross_factors.hpp). Centre side: the team's joint covariance reproduced from the
// robots' covariances and factors (16), the EKF update (19) of the joint state (the stacked, nullspace-projected
// and compressed system of (17)-(19) is its input), and the new cross-covariances decomposed again by (13).
// Equal to one joint-state MSCKF of all robots (tests/vio/test_cec_vio.cpp: a brute-force joint filter).
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <utility>
#include <vector>

#include "coopnav/vio/cross_factors.hpp"
#include "coopnav/vio/feature.hpp"
#include "coopnav/vio/propagator.hpp"
#include "coopnav/vio/state.hpp"
#include "coopnav/vio/updater_msckf.hpp"

namespace coopnav::vio {

/// Robot i alone: propagates its state to IMU time t (12) and its factors with the same Phi (14). Returns the
/// bias-corrected angular velocity at t (for the clone Jacobian).
Eigen::Vector3d cec_propagate(Propagator& propagator, State& state, CrossFactors& factors, double t);
/// Robot i alone: stochastic cloning (15) of its state and its factors, sigma_ij <- [sigma_ij; J_i sigma_ij].
void cec_augment_clone(State& state, CrossFactors& factors, int cam, double t_cam, const Eigen::Vector3d& w_hat);
/// Robot i alone: marginalizes its oldest clone from its state and drops the clone's rows of its factors.
void cec_marginalize_oldest_clone(State& state, CrossFactors& factors);

/// One robot as the centre sees it at an update: its state (mean and P_ii) and its factors, both updated in place.
struct CecMember {
  int id = 0;
  State* state = nullptr;
  CrossFactors* factors = nullptr;
};

/// Offset of each member's error state in the joint state (members in the given order), and the joint size last.
std::vector<int> joint_offsets(const std::vector<CecMember>& team);

/// (16): the joint error-state covariance: P_ii on the diagonal, P_ij = sigma_ij sigma_ji^T off it.
/// std::invalid_argument for a member without state or factors, an id listed twice, or factors that do not fit.
Eigen::MatrixXd joint_covariance(const std::vector<CecMember>& team);

/// (19) on the joint state: r = H dx + n, n ~ N(0, R), H over the joint error state (joint_offsets), R full SPD.
/// K = P H^T S^-1, each x_i <- x_i (+) (K r)_i, P+ = P - K S K^T; P_ii+ goes back to each state, and every new
/// P_ij+ is decomposed by (13): sigma_ij = P_ij+ at the member with the lower id, sigma_ji = I at the other.
/// Throws std::invalid_argument for wrong sizes, non-finite H, r or R, an R that is not SPD, or a bad team, and
/// std::runtime_error if S is not positive definite: in every case no state and no factor has changed.
void joint_update(const std::vector<CecMember>& team, const Eigen::MatrixXd& H, const Eigen::VectorXd& r,
                  const Eigen::MatrixXd& R);

/// A feature at the centre: the track of every robot that observed it (one robot: an independent feature; more:
/// a common feature). Robots are named by id and must be members of the team.
struct TeamFeature {
  std::uint64_t id = 0;
  std::vector<std::pair<int, FeatureTrack>> tracks;
};

/// (17) and (18) of one feature over the joint error state (joint_offsets): triangulated from every robot's
/// observations that have a clone (triangulate(tracks)), each robot's rows from its own clones and calibration
/// (feature_linear_system) with the feature linearized at one point for all (with FEJ: from the first listed
/// robot's anchor clone, fej_feature_point), stacked, then the Givens nullspace projection of H_f. r and H have
/// 2m - 3 rows. False if fewer than options.min_observations observations have a clone, the triangulation fails
/// (no zero-parallax fallback here) or a depth is not positive. std::invalid_argument for a robot not in the team.
bool joint_feature_system(const std::vector<CecMember>& team, const TeamFeature& feature, const MsckfOptions& options,
                          Eigen::VectorXd& r, Eigen::MatrixXd& H);

/// The centre's update (17)-(19): every feature's joint system, each through the chi-square gate against the joint
/// covariance (16), stacked, compressed by QR when taller than the joint state, one joint_update with R = sigma^2 I.
MsckfStats joint_msckf_update(const std::vector<CecMember>& team, const std::vector<TeamFeature>& features,
                              const MsckfOptions& options);

}  // namespace coopnav::vio
