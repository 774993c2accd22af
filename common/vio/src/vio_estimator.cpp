#include "coopnav/vio/vio_estimator.hpp"

#include <chrono>

#include "coopnav/vio/state_helper.hpp"

namespace coopnav::vio {
namespace {
double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

VioEstimator::VioEstimator(const VioOptions& options, State initial)
    : options_(options),
      state_(std::move(initial)),
      propagator_(options.noise, options.msckf.use_fej),
      updater_(options.msckf) {}

FrameResult VioEstimator::feed_frame(const CameraFrame& frame) {
  FrameResult res;
  auto t0 = std::chrono::steady_clock::now();
  const double t_imu = frame.t_cam + state_.cams[frame.cam].t_offset;  // (7)
  if (t_imu <= state_.time) return res;  // image before the current state time (start-up only): skip it
  const double t_prev = state_.time;
  const Eigen::Vector3d w_hat = propagator_.propagate(state_, t_imu);
  if (options_.zupt.enabled && has_previous_) {
    const bool at_rest =
        mean_disparity(previous_, frame) < options_.zupt.max_disparity &&
        imu_is_static(state_, propagator_.samples(t_prev, t_imu), options_.noise, options_.zupt.chi2_confidence);
    previous_ = frame;
    if (at_rest && zero_velocity_update(state_, options_.zupt.sigma_v, options_.zupt.chi2_confidence)) {
      res.zupt = true;
      res.t_propagation_ms = ms_since(t0);
      return res;
    }
  }
  previous_ = frame;
  has_previous_ = true;
  augment_clone(state_, frame.cam, frame.t_cam, w_hat);
  res.t_propagation_ms = ms_since(t0);

  t0 = std::chrono::steady_clock::now();
  features_.add(frame);
  std::vector<FeatureTrack> to_update = features_.take_lost(frame.t_cam);
  const bool full = static_cast<int>(state_.clones.size()) > options_.max_clones;
  if (full) {
    auto old = features_.take_observed_at(state_.clones.front().t_cam);
    for (auto& tr : old) to_update.push_back(std::move(tr));
  }
  res.msckf = updater_.update(state_, to_update);
  res.t_update_ms = ms_since(t0);

  t0 = std::chrono::steady_clock::now();
  while (static_cast<int>(state_.clones.size()) > options_.max_clones) {
    marginalize_oldest_clone(state_);
  }
  if (!state_.clones.empty()) features_.drop_older_than(state_.clones.front().t_cam);
  res.t_marginalization_ms = ms_since(t0);
  return res;
}

}  // namespace coopnav::vio
