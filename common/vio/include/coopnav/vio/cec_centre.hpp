// What the centering robot of CEC-VIO keeps between updates (Zhu et al., ICRA 2021, Sec. III): every robot's
// feature measurements of every image, by feature id, and the paper's rules for when a feature is used:
//   independent feature (one robot's track):  it is lost, or it reaches that robot's window (it holds the oldest
//                                             clone of a full window, which is marginalized next);
//   common feature (tracks of several robots): it is lost in all associated robots, or reaches the maximum track
//                                             length in any, or contains the oldest clone of a full window in any.
// A feature used leaves the store; observations older than a robot's window are dropped (no clone left for them).
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "coopnav/vio/cec_vio.hpp"
#include "coopnav/vio/feature.hpp"

namespace coopnav::vio {

/// A robot's sliding window as the centre sees it after the robot cloned its latest image.
struct RobotWindow {
  double latest_t_cam = 0.0;  ///< camera time of the robot's latest image
  bool full = false;          ///< more clones than the window holds: the oldest is marginalized after this update
  double oldest_t_cam = 0.0;  ///< camera time of its oldest clone
};

class CecFeatureCentre {
public:
  /// max_track_length: the maximum track length of the rules (observations of one robot), the window size.
  explicit CecFeatureCentre(int max_track_length) : max_track_length_(max_track_length) {}
  /// One robot's feature message of one image.
  void add(int robot, const CameraFrame& frame);
  /// The features the rules select now, given every robot's window (robots without a window entry count as not
  /// lost and not full), removed from the store; ascending id, each feature's tracks in ascending robot id.
  std::vector<TeamFeature> take_ready(const std::map<int, RobotWindow>& windows);
  /// Drops a robot's observations older than t_cam, and features left with no observation.
  void drop_older_than(int robot, double t_cam);
  std::size_t size() const { return features_.size(); }

private:
  int max_track_length_;
  std::map<std::uint64_t, std::map<int, FeatureTrack>> features_;  ///< id -> robot -> track
};

}  // namespace coopnav::vio
