// Zero-velocity update (the ov_msckf UpdaterZeroVelocity role; not in the C-VIO paper, whose MSCKF cannot
// triangulate anything while the platform stands still: EuRoC MH_05 rests for ~8 s in the middle).
// Detection over the IMU samples of the last image interval, at rest  w_m = b_g + n_g,  a_m = b_a + R_I_G g + n_a:
//   r_k = [w_m,k - b_g ; a_m,k - b_a - R_I_G g],
//   S_k = diag(sigma_g^2/dt I + P_bg,  sigma_a^2/dt I + P_ba + [R_I_G g]x P_theta [R_I_G g]x^T),
//   static if  sum_k r_k^T S_k^-1 r_k < chi2_{6N}(confidence)  and the mean pixel disparity of the features seen
//   in both images is below max_disparity.
// Update: the pseudo-measurement 0 = v_G_I + n_v, n_v ~ N(0, sigma_v^2 I), with its own chi-square gate; no clone
// is added for a static image (as in OpenVINS), so the window keeps its baseline.
#pragma once

#include <vector>

#include "coopnav/vio/feature.hpp"
#include "coopnav/vio/propagator.hpp"
#include "coopnav/vio/state.hpp"

namespace coopnav::vio {

struct ZuptOptions {
  bool enabled = true;
  double chi2_confidence = 0.95;
  double max_disparity = 3.0;  ///< px, mean over the features seen in both images (1 px noise: ~1.8 px at rest)
  double sigma_v = 0.01;       ///< m/s, noise of the zero-velocity pseudo-measurement
};

/// The IMU test of the header (samples already bias-free of nothing: raw readings).
bool imu_is_static(const State& state, const std::vector<ImuSample>& samples, const ImuNoise& noise,
                   double confidence);
/// Mean pixel displacement of the ids present in both frames; a large value if fewer than 10 are shared.
double mean_disparity(const CameraFrame& previous, const CameraFrame& current);
/// The zero-velocity EKF update; returns false if its chi-square gate rejects it.
bool zero_velocity_update(State& state, double sigma_v, double confidence);

}  // namespace coopnav::vio
