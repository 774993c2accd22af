// MSCKF update, eqs. (17)-(19) of the C-VIO paper (Mourikis & Roumeliotis, ICRA 2007 [21]):
//   r   = H_x dx + H_f dp_f + n                                  (17)  stacked over the clones that saw f
//   N^T r = N^T H_x dx + N^T n   (N: left nullspace of H_f)       (18)
//   r'  = H_x' dx + n'                                            (19)
// N^T is applied as the Givens rotations that zero H_f below its first 3 rows (paper eq. (21) uses the same
// rotations); the rotated rows 3.. are (19). A track that fails triangulation but whose parallax is within the
// pixel noise (a standstill) is linearized at a nominal depth instead of being dropped (feature.hpp,
// ZeroParallaxOptions; not in the paper). Each feature passes a chi-square gate (95 % by default), then all
// features are stacked and, if rows > state size, compressed by a QR of H (Householder); one EKF update follows.
// FEJ: the Jacobians w.r.t. clone poses and the feature use the clones' first estimates, and the feature is
// linearized at its position relative to the anchor clone (first observation) re-placed with the anchor's first
// estimate, so all Jacobians of one feature share one configuration; the residual uses the current estimates
// (OpenVINS habit). The time offset enters through the clones (state_helper.hpp, eq. (15)).
#pragma once

#include <Eigen/Dense>
#include <optional>
#include <vector>

#include "coopnav/vio/feature.hpp"
#include "coopnav/vio/state.hpp"

namespace coopnav::vio {

/// Linearized system (17) of one feature: r (2m), H_x (2m x size()), H_f (2m x 3), over its m observations
/// that have a clone. Returns false if fewer than 2 observations remain or a depth is not positive.
bool feature_linear_system(const State& state, const FeatureTrack& track, const Eigen::Vector3d& p_G_f, bool use_fej,
                           Eigen::VectorXd& r, Eigen::MatrixXd& H_x, Eigen::MatrixXd& H_f);
/// The same with the Jacobians' linearization point of the feature given (the residual is at p_G_f): a feature
/// common to several robots is linearized at one point for all (cec_vio.hpp). With use_fej the clones enter at
/// their first estimates. False if fewer than `min_observations` observations have a clone or a depth is not positive.
bool feature_linear_system(const State& state, const FeatureTrack& track, const Eigen::Vector3d& p_G_f,
                           const Eigen::Vector3d& p_G_f_lin, bool use_fej, Eigen::VectorXd& r, Eigen::MatrixXd& H_x,
                           Eigen::MatrixXd& H_f, int min_observations = 2);
/// The FEJ linearization point of a feature at p_G_f: its position in the anchor clone (the first observation with
/// a clone in `state`) by the current estimates, placed with the anchor's first estimate; nullopt without a clone.
std::optional<Eigen::Vector3d> fej_feature_point(const State& state, const FeatureTrack& track,
                                                 const Eigen::Vector3d& p_G_f);

/// (18): Givens rotations that zero H_f below row 3, applied to H_f, H_x and r in place; then H_x and r keep
/// only the rows 3.. (the nullspace projection). Requires H_f.rows() > 3.
void nullspace_project_givens(Eigen::MatrixXd& H_f, Eigen::MatrixXd& H_x, Eigen::VectorXd& r);

/// Measurement compression: if H has more rows than columns, replaces (H, r) by (R_1, Q_1^T r) of H = Q R.
void compress_measurements(Eigen::MatrixXd& H, Eigen::VectorXd& r);

struct MsckfOptions {
  double pixel_sigma = 1.0;  ///< pixel noise std (Table I: 1 px)
  double chi2_confidence = 0.95;
  double chi2_multiplier = 1.0;
  int min_observations = 3;
  bool use_fej = true;
  TriangulationOptions triangulation;
  ZeroParallaxOptions zero_parallax;  ///< tracks of a standstill (feature.hpp; not in the paper, on by default)
};

struct MsckfStats {
  int features_in = 0;
  int features_used = 0;
  int rejected_triangulation = 0;
  int zero_parallax = 0;  ///< features that entered through zero_parallax_point (counted in features_in)
  int rejected_chi2 = 0;
  int rows = 0;  ///< rows of the stacked (19) before compression
};

/// One track's rows of the MSCKF update: triangulation (or the zero-parallax point), (17), the nullspace projection
/// (18) and the chi-square gate; false if the track is not used. Counts features_in (tracks with at least
/// min_observations clones), zero_parallax, rejected_triangulation, rejected_chi2, and rows and features_used for a
/// track used. MsckfUpdater::update and DISC-VIO's independent features both go through it.
bool msckf_track_rows(const State& state, const FeatureTrack& track, const MsckfOptions& options, MsckfStats& stats,
                      Eigen::VectorXd& r, Eigen::MatrixXd& H_x);

class MsckfUpdater {
public:
  explicit MsckfUpdater(const MsckfOptions& options) : options_(options) {}
  /// Uses every track once (the tracks are consumed by the caller afterwards).
  MsckfStats update(State& state, const std::vector<FeatureTrack>& tracks) const;
  const MsckfOptions& options() const { return options_; }

private:
  MsckfOptions options_;
};

/// chi2 quantile (cached per dof), via coopnav::stats::chi2_quantile.
double chi2_threshold(int dof, double confidence);

}  // namespace coopnav::vio
