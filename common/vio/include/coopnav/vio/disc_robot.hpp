// One DISC-VIO robot's bookkeeping (Zhu et al., Sec. IV), the same for the in-process team (vio_sim::run_disc_team)
// and the robot node over a Bus (protocol/disc_vio_node.hpp): its own state only, its tracks, its observations kept
// for its replies, what it heard of its neighbours' images, and the order of one image:
//   1. propagate_and_clone: (12), (15) and the image's observations into its tracks;
//   2. hear: each linked neighbour's observations (feature ids at the neighbour's image time) and oldest clone;
//   3. take_ready: the tracks to use now (lost, or reaching the window), classified: a track some neighbour was
//      heard to observe is common and asked of those neighbours (FeatureRequest per neighbour), the rest independent;
//   4. the neighbours' replies come from their states after step 1 (make_neighbour_reply on a snapshot);
//   5. update (DiscUpdater: EKF of the independent features and the bottoms of (21), then (26)-(29)), then
//      finish_image: marginalization to the window and dropping what is older than the oldest clone.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <vector>

#include "coopnav/vio/disc_vio.hpp"
#include "coopnav/vio/feature.hpp"
#include "coopnav/vio/propagator.hpp"
#include "coopnav/vio/vio_estimator.hpp"

namespace coopnav::vio {

class DiscVioRobot {
public:
  DiscVioRobot(int id, State initial, std::vector<int> team, const VioOptions& options, const DiscOptions& disc);

  int id() const { return id_; }
  const State& state() const { return state_; }
  /// Its own observations in its window (what its replies are made of).
  const std::map<std::uint64_t, FeatureTrack>& seen() const { return seen_; }
  Propagator& propagator() { return propagator_; }

  /// 1. (12) up to t_imu (the caller fed the IMU samples) and (15) of the image, its observations into the tracks.
  void propagate_and_clone(const CameraFrame& frame, double t_imu);
  /// 2. A linked neighbour's image: the ids it observed at its camera time t_cam, and its oldest clone.
  void hear(int neighbour, const std::vector<std::uint64_t>& ids, double t_cam, double neighbour_oldest_clone);

  /// Whether robot i can ask neighbour j now.
  enum class Reach { kYes, kAbsent, kOutOfRange };
  struct Ready {
    std::vector<FeatureTrack> independent, common;
    std::map<int, std::vector<FeatureRequest>> requests;  ///< neighbour id -> what it is asked (ascending id)
    long skipped_absent = 0, skipped_out_of_range = 0;    ///< neighbours of common tracks that could not be asked
  };
  /// 3. The tracks to use at the image t_cam. What the neighbours were heard to observe of a common track is used
  /// now (asked of those it can reach) and forgotten.
  Ready take_ready(double t_cam, const std::function<Reach(int)>& reach);
  /// 5. The update with the replies (at most one per neighbour, in ascending id). std::invalid_argument for a
  /// malformed reply (state untouched), as DiscUpdater::update.
  DiscStats update(const std::vector<FeatureTrack>& independent, const std::vector<FeatureTrack>& common,
                   const std::vector<NeighbourReply>& replies);
  /// 5. Marginalization down to the window, and what is older than the oldest clone dropped.
  void finish_image();

private:
  int id_;
  State state_;
  int max_clones_;
  Propagator propagator_;
  DiscUpdater updater_;
  FeatureDatabase tracks_;                       ///< its tracks, consumed by its updates (as VioEstimator's)
  std::map<std::uint64_t, FeatureTrack> seen_;   ///< its observations in its window, kept for its replies
  /// Neighbours' observations heard: feature id -> neighbour id -> camera times of the observations.
  std::map<std::uint64_t, std::map<int, std::vector<double>>> heard_;
  std::map<int, double> neighbour_oldest_;  ///< each neighbour's oldest clone time, from its latest image
};

/// The frame's record of a DISC-VIO image: the independent filter's counts plus the common features', the rows of
/// both updates, the time by phase.
FrameResult disc_frame_result(const DiscStats& ds, double ms_propagation, double ms_update, double ms_marginalization);

/// a += b, field by field (the counts and times of several images or robots).
void add_disc_stats(DiscStats& a, const DiscStats& b);

}  // namespace coopnav::vio
