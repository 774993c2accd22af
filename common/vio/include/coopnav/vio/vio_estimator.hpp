// Single-robot MSCKF VIO (the ov_msckf "VioManager" role). Per image (Sec. III-A/B of the C-VIO paper):
//   1. propagate the IMU state to the image's IMU time t_cam + C_t_I_hat        (10)-(12)
//   2. stochastic cloning with the time-offset Jacobian                         (15)
//   3. MSCKF update with the features that were lost, and (if the window is full) with the features seen by the
//      oldest clone (they reached the window length)                           (17)-(19)
//   4. marginalize the oldest clone when more than max_clones remain.
// If the platform is detected at rest (updater_zupt.hpp), steps 2-4 are replaced by a zero-velocity update.
// Pure: explicit inputs (IMU samples, camera frames), explicit outputs (FrameResult, state()); no I/O.
#pragma once

#include <memory>

#include "coopnav/vio/feature.hpp"
#include "coopnav/vio/propagator.hpp"
#include "coopnav/vio/state.hpp"
#include "coopnav/vio/updater_msckf.hpp"
#include "coopnav/vio/updater_zupt.hpp"

namespace coopnav::vio {

struct VioOptions {
  ImuNoise noise;            ///< Table I
  int max_clones = 12;       ///< Table I
  MsckfOptions msckf;        ///< pixel noise 1 px, FEJ on (Table I)
  ZuptOptions zupt;          ///< zero-velocity updates while standing still (not in the paper; off: as the paper)
};

struct FrameResult {
  MsckfStats msckf;
  bool zupt = false;              ///< the image was static: zero-velocity update instead of clone + MSCKF
  double t_propagation_ms = 0.0;  ///< propagation + cloning
  double t_update_ms = 0.0;       ///< triangulation + MSCKF update
  double t_marginalization_ms = 0.0;
};

class VioEstimator {
public:
  /// initial: the state at its time with its prior covariance (no clones).
  VioEstimator(const VioOptions& options, State initial);
  void feed_imu(const ImuSample& sample) { propagator_.feed(sample); }
  /// Processes one image; the IMU samples up to t_cam + C_t_I_hat must have been fed.
  FrameResult feed_frame(const CameraFrame& frame);
  const State& state() const { return state_; }
  State& mutable_state() { return state_; }
  const VioOptions& options() const { return options_; }

private:
  VioOptions options_;
  State state_;
  Propagator propagator_;
  MsckfUpdater updater_;
  FeatureDatabase features_;
  CameraFrame previous_;
  bool has_previous_ = false;
};

}  // namespace coopnav::vio
