// DISC-VIO, the fully distributed cooperative VIO of Zhu, Yang, Ren, Huang, "Cooperative Visual-Inertial
// Odometry" (ICRA 2021), Sec. IV: every robot keeps only its own state and updates it with covariance
// intersection (CI) where its neighbours' states enter. The estimation math, in plain functions on explicit inputs.
//
// A common feature f, triggered at robot i (lost, or it reaches the window, as an independent feature would be):
//   * one triangulation from every robot's observations (triangulate(std::vector<RobotTrack>)), one
//     linearization point for every robot's rows (with FEJ: fej_feature_point of robot i's anchor clone);
//   * (20)/(22): each robot's own system r = H_x dx + H_f dp_f + n over its own clones (feature_linear_system);
//   * (21)/(23): Givens rotations zero H_f below row 3 (the rotations of nullspace_project_givens), applied to
//     H_x and r: a top subsystem (3 rows, H_1,x, H_1,f, r_1) and a bottom one (2m-3 rows, H_2,f = 0);
//   * the bottom of (21) involves robot i alone: an ordinary EKF row block of robot i, stacked with robot i's
//     independent features (the standard MSCKF rows, updater_msckf.hpp) in one EKF update (19);
//   * (24): robot i's and its neighbours' top systems stacked, block-diagonal in the states, and (25) projected
//     onto the left nullspace of the stacked H̄_f (Givens again): r' = Σ_o H̄'_o,x dx_o + n', n' ~ N(0, σ² I);
//   * (26)-(29): the CI update of robot i's state alone, with weights ω_o > 0, Σ ω_o = 1:
//       S      = Σ_o (1/ω_o) H̄'_o P_o H̄'_o^T + R                                           (29)
//       δx_i   = (1/ω_i) P_i H̄'_i^T S^-1 r'                                                 (27)
//       P_i+   = P_i/ω_i − (1/ω_i²) P_i H̄'_i^T S^-1 H̄'_i P_i                                 (28)
//     i.e. the EKF update of the stacked state with the CI bound Diag(P_i/ω_i, ..., P_jL/ω_jL) (26) in place of
//     the unknown joint covariance, robot i's block of it. A χ² gate on (25) with this S.
// Weights: fixed, ω_j = 0.008 per neighbour and ω_i = 1 − Σ ω_j (the paper, Sec. V), or trace-optimal: the
// ω minimizing tr(P_i+) of (28), searched along ω_j = (1 − ω_i)/L (the neighbours share the rest equally; the
// full simplex is not searched): a grid of ω_i with 1 − ω_i log-spaced in [1e-4, 1 − 1e-4] plus the fixed-weight
// point, then golden-section search on log(1 − ω_i) between the grid neighbours of the best grid point. Never
// worse than the fixed weights (that point is a candidate), a local optimum in general ((28) is not convex in ω).
//
// Order of the updates at robot i and the residual correction (our choice; the paper does not say): first the one
// EKF update (19) with the independent features and the bottoms of (21), then the CI update(s) of the common
// features (see Schedule). Every system was linearized before any of these updates, so before each CI update its
// residual is corrected by the first-order change of the state since the linearization, r' ← r' − H̄'_i,x Δx_i,
// Δx_i the sum of every correction applied so far (the EKF's and the earlier CI updates'; additive in the error
// state, exact in the linear model and to first order with the retraction; with FEJ H̄'_i,x is the Jacobian the
// filter's linear model uses anyway).
// The neighbours' errors have not changed (their replies are fixed snapshots). The gate and S use robot i's current
// covariance. The noise of the tops is independent of the bottoms' (the rotation is orthogonal, n ~ N(0, σ² I)),
// so using the bottom in the EKF first does not correlate it with n'.
//
// A neighbour's reply (NeighbourReply, one per neighbour and image) carries what robot i needs of robot j for the
// common features it asks about and nothing else: j's clones that saw them (stamps, poses, first estimates), j's
// camera calibration, the covariance of the variables their Jacobians touch (the extrinsics and intrinsics that j
// estimates, then those clones) and j's observations of them at those clones. A CI update of one feature uses the
// block of that covariance its own observations touch. validate_reply rejects a malformed reply before any state
// changes.
//
// Schedule (DiscOptions::schedule): the paper's one CI update per common feature (kPerFeature), or all the
// common features of an image in one CI update (kPerImage, the default: their (25) stacked, the neighbours the union of
// their N_f, one set of weights, each feature gated with its own rows of S). With fixed weights every CI update
// scales all of P_i by 1/ω_i, also in the directions no measurement reaches (global position and yaw, unobservable
// in VIO), and gets back at most the ω_j-weighted neighbours' information there: with the 10-20 common features
// per image of three robots on one path, the paper's schedule makes those variances grow geometrically and the
// filter diverges within a minute on udel_gore; one CI update per image stays bounded and conservative and gives
// the paper's accuracy gains (docs/disc_vio.md has the figures). Both are (26)-(29) exactly; they differ
// in how often the 1/ω_i inflation is paid.
#pragma once

#include <Eigen/Dense>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "coopnav/vio/feature.hpp"
#include "coopnav/vio/state.hpp"
#include "coopnav/vio/state_helper.hpp"
#include "coopnav/vio/updater_msckf.hpp"

namespace coopnav::vio {

// ---------------------------------------------------------------------------------------------------------------
// (20)-(25): the split of one robot's system and the stacked, projected common system.

/// One robot's system (20)/(22) after the Givens rotations of (21)/(23). t = min(3, rows) top rows.
struct FeatureSplit {
  Eigen::VectorXd r_top;      ///< r_1 (t)
  Eigen::MatrixXd H_x_top;    ///< H_1,x (t x columns of H_x)
  Eigen::MatrixXd H_f_top;    ///< H_1,f (t x 3), upper triangular
  Eigen::VectorXd r_bottom;   ///< r_2 (rows - t)
  Eigen::MatrixXd H_x_bottom; ///< H_2,x (rows - t x columns of H_x)
  Eigen::MatrixXd H_f_bottom; ///< the rotated H_f below row 3: zero up to round-off (H_2,f = 0 of (21)); for checks
};

/// (21): Givens rotations zeroing H_f (rows x 3) below row 3, applied to H_x and r (the same rotations, in the same
/// order, as nullspace_project_givens: the bottom is the MSCKF's (18) of this track). std::invalid_argument for
/// inconsistent sizes or an H_f that does not have 3 columns.
FeatureSplit split_feature_system(Eigen::MatrixXd H_f, Eigen::MatrixXd H_x, Eigen::VectorXd r);

/// One robot's top subsystem for (24), H_x over that robot's sent columns only.
struct TopSystem {
  Eigen::VectorXd r;  ///< r_o1
  Eigen::MatrixXd H_x;  ///< H_o1,x
  Eigen::MatrixXd H_f;  ///< H_o1,f
};

/// (23) for a neighbour, of whose system only the top enters (24): Q_1^T (H_x, r) and Q_1^T H_f (upper triangular),
/// Q_1 the first min(3, rows) columns of a Householder QR of H_f (rows x 3). The same top as split_feature_system's up
/// to an orthogonal change of basis of its rows, which (24)-(29) do not see; a third of the arithmetic of the Givens
/// rotations, which would also produce the bottom. std::invalid_argument for inconsistent sizes.
TopSystem feature_top(const Eigen::MatrixXd& H_f, const Eigen::MatrixXd& H_x, const Eigen::VectorXd& r);

/// (25): r' = Σ_o H'_o dx_o + n'.
struct ProjectedCommonSystem {
  Eigen::VectorXd r;
  std::vector<Eigen::MatrixXd> H;  ///< H̄'_o,x per robot, in the order of the tops (robot i first)
};

/// (24) then (25): the tops stacked (H̄_x block-diagonal, H̄_f stacked) and projected onto the left nullspace of
/// H̄_f by Givens rotations. Rows: Σ rows(tops) − 3; empty if that is not positive. std::invalid_argument for
/// inconsistent sizes.
ProjectedCommonSystem stack_and_project(const std::vector<TopSystem>& tops);

// ---------------------------------------------------------------------------------------------------------------
// (26)-(29): the CI update of robot i.

/// A neighbour's term of (25) and (29): H̄'_j,x over the variables it sent, and their covariance P_j.
struct CiNeighbourTerm {
  Eigen::MatrixXd H;  ///< rows x d_j
  Eigen::MatrixXd P;  ///< d_j x d_j
};

/// System (25) as robot i holds it: r' = H̄'_i dx_i[vars_i] + Σ_j H̄'_j dx_j + n', n' ~ N(0, R).
struct CiSystem {
  Eigen::VectorXd r;
  std::vector<StateVariable> vars_i;  ///< robot i's variables that H_i covers, in its column order
  Eigen::MatrixXd H_i;                ///< rows x Σ sizes of vars_i
  std::vector<CiNeighbourTerm> neighbours;
  Eigen::MatrixXd R;
};

enum class CiWeighting { kFixed, kTraceOptimal };

struct CiOptions {
  CiWeighting weighting = CiWeighting::kFixed;
  double neighbour_weight = 0.008;  ///< ω_j of the fixed weights (Sec. V); ω_i = 1 − L ω_j
  int grid_points = 24;             ///< trace-optimal: grid of 1 − ω_i, log-spaced in [1e-4, 1 − 1e-4]
  int golden_iterations = 40;       ///< trace-optimal: golden-section steps after the grid
};

struct CiWeights {
  double omega_i = 1.0;
  std::vector<double> omega_j;  ///< per neighbour, in the order of CiSystem::neighbours
};

/// The paper's fixed weights for L neighbours: ω_j = neighbour_weight, ω_i = 1 − L neighbour_weight.
/// std::invalid_argument if that leaves ω_i <= 0 or neighbour_weight <= 0.
CiWeights fixed_ci_weights(int neighbours, double neighbour_weight);

/// tr(P_i+) of (28) for the weights ω_i and ω_j = (1 − ω_i)/L (what the trace-optimal search minimizes);
/// +inf if S is not positive definite.
double ci_posterior_trace(const Eigen::MatrixXd& P_i, const CiSystem& system, double omega_i);

/// The trace-optimal weights (see the file comment for the search). Fixed weights if there is no neighbour.
CiWeights trace_optimal_ci_weights(const Eigen::MatrixXd& P_i, const CiSystem& system, const CiOptions& options);

/// The weights of `options` for `system`.
CiWeights ci_weights(const Eigen::MatrixXd& P_i, const CiSystem& system, const CiOptions& options);

struct CiUpdate {
  Eigen::VectorXd dx_i;  ///< (27), over robot i's whole error state
  Eigen::MatrixXd P_i;   ///< (28), robot i's whole covariance
  Eigen::MatrixXd S;     ///< (29)
  double mahalanobis2 = 0.0;  ///< r'^T S^-1 r'
  CiWeights weights;
};

/// (27)-(29) for robot i's covariance P_i (n x n) and system (25). Pure: nothing is applied.
/// std::invalid_argument (naming what) for inconsistent sizes, variables outside P_i, non-finite input, weights that
/// are not positive or do not sum to 1; std::runtime_error if S is not positive definite.
CiUpdate ci_update(const Eigen::MatrixXd& P_i, const CiSystem& system, const CiWeights& weights);

// ---------------------------------------------------------------------------------------------------------------
// A neighbour's reply, and robot i's update.

/// What robot j sends robot i at one image for the common features robot i asks about: the part of j's state those
/// features touch, taken from j's state after this image's propagation and cloning and before any of this image's
/// updates. One reply per neighbour and image (a clone seen by several of the features travels once).
struct NeighbourReply {
  int robot = 0;                           ///< j
  std::vector<CameraCalib> cams;           ///< j's calibration (every camera; the means)
  std::vector<CameraOptions> cam_options;  ///< which parts j estimates (the columns of P)
  std::vector<Clone> clones;               ///< j's clones that saw the features, oldest first (with first estimates)
  std::vector<FeatureTrack> tracks;        ///< j's observations of each feature (ascending id), each at one of the clones
  /// Covariance of j's variables in this order: per camera (ascending) its extrinsics (6) if estimated, then its
  /// intrinsics (8) if estimated; then the clones (6 each) in the order of `clones`.
  Eigen::MatrixXd P;
};

/// Rows/columns of NeighbourReply::P for these cameras and this many clones.
int reply_covariance_size(const std::vector<CameraOptions>& cam_options, std::size_t clones);

/// Bytes the reply takes on the wire, counted as the IDL would carry it: doubles 8, integers 4 (feature ids 8),
/// each clone 15 doubles, each camera 16 doubles, 3 integers and 3 flags, each observation 3 doubles and an
/// integer, the covariance as a full Matrix (2 integers + d² doubles).
std::size_t reply_wire_bytes(const NeighbourReply& reply);

/// What robot i asks robot j about one feature: the camera times of j's observations that robot i has heard of.
struct FeatureRequest {
  std::uint64_t feature = 0;
  std::vector<double> stamps;
};

/// Robot j's reply from its state and its own observations (`observations`: by feature id, any order) for the
/// requested features: for each, its observations at the requested stamps that still have a clone in `state`.
/// A feature left with no such observation is left out (j no longer holds a clone of it; `left_out` counts them);
/// nullopt if every feature is.
std::optional<NeighbourReply> make_neighbour_reply(int robot, const State& state,
                                                   const std::map<std::uint64_t, FeatureTrack>& observations,
                                                   const std::vector<FeatureRequest>& requests,
                                                   int* left_out = nullptr);

/// Throws std::invalid_argument naming the robots and what is wrong: a reply from `self` or from a robot not in
/// `team`, a track of a feature robot i did not ask about (`features`) or two tracks of one feature, a camera list
/// and options of different lengths or no camera, a non-finite or non-unit value, clones not strictly increasing in
/// time, an empty track, an observation of an unknown camera or at a time without a clone in the reply (a clone the
/// sender no longer holds), a covariance of the wrong size, non-finite, not symmetric, or failing the necessary
/// conditions of positive semi-definiteness (a non-negative diagonal, |P_ab|² <= P_aa P_bb; a factorization per
/// reply would cost more than the update, and S of (29) is checked there).
void validate_reply(const NeighbourReply& reply, const std::vector<std::uint64_t>& features, int self,
                    const std::vector<int>& team);

/// How the common features of one image enter robot i's state.
enum class CiSchedule {
  kPerFeature,  ///< the paper: one CI update (26)-(29) per common feature, one after the other
  kPerImage,    ///< all of them in one CI update: their systems (25) stacked, one set of weights over their neighbours
};

struct DiscOptions {
  MsckfOptions msckf;  ///< pixel noise, gate, FEJ, triangulation (the independent filter's settings)
  CiOptions ci;
  CiSchedule schedule = CiSchedule::kPerImage;  ///< see the file comment: the paper's kPerFeature diverges here
};

struct DiscStats {
  MsckfStats independent;  ///< robot i's independent features (and common ones without a reply), as the MSCKF
  int common_in = 0;       ///< common features with at least one neighbour's track
  int common_used = 0;     ///< common features whose (25) entered a CI update
  int common_rejected_triangulation = 0;  ///< multi-robot triangulation or a depth failed
  int common_rejected_chi2 = 0;           ///< the gate on (25) with S of (29)
  int common_no_rows = 0;  ///< (25) empty (the tops have 3 rows in all): only the bottom of (21) could be used
  int common_failed = 0;   ///< S of (29) not positive definite (skipped)
  int bottom_used = 0;     ///< bottoms of (21) in the EKF update
  int bottom_rejected_chi2 = 0;
  int ekf_rows = 0;        ///< rows of the EKF update before compression (independent + bottoms)
  int ci_updates = 0;      ///< CI updates applied (one per feature, or one per image)
  int ci_rows = 0;         ///< rows of all CI updates
  int neighbour_terms = 0;  ///< Σ L over the CI updates applied
  double omega_i_sum = 0.0;  ///< Σ ω_i over the CI updates applied
  std::size_t reply_bytes = 0;  ///< reply_wire_bytes of the replies received
  int replies = 0;
  // Time by phase (wall clock, ms): the independent features' rows; the common features' systems (triangulation,
  // (20)-(25)); the EKF update; the CI update(s).
  double ms_independent = 0.0, ms_common = 0.0, ms_ekf = 0.0, ms_ci = 0.0;
};

/// Robot i's DISC-VIO update for one image.
class DiscUpdater {
public:
  /// self: robot i's id; team: every robot id robot i may hear from.
  DiscUpdater(int self, std::vector<int> team, DiscOptions options);
  /// independent: robot i's tracks to use that no neighbour has observed; common: its tracks to use that neighbours
  /// have observed; replies: at most one per neighbour, with the neighbours' tracks of (some of) the common
  /// features. Validates every reply first (validate_reply, and one reply per robot; std::invalid_argument, state
  /// untouched), then: the EKF update of the independent features and the bottoms of (21), then the CI update(s)
  /// (26)-(29) of the common features in the order given (see the file comment). A common feature that no reply
  /// has a track of is used as an independent one. Each track is used once.
  DiscStats update(State& state, const std::vector<FeatureTrack>& independent, const std::vector<FeatureTrack>& common,
                   const std::vector<NeighbourReply>& replies) const;
  int self() const { return self_; }
  const DiscOptions& options() const { return options_; }

private:
  int self_;
  std::vector<int> team_;
  DiscOptions options_;
};

}  // namespace coopnav::vio
