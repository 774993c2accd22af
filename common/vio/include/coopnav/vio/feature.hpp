// Feature tracks and their triangulation (the G_p_f of (9), (17)).
// Triangulation from all clones that saw the feature: the linear solution of
//   sum_j (I - b_j b_j^T) (p_f - G_p_Cj) = 0      (b_j: unit bearing of observation j in G)
// then Gauss-Newton on the normalized-coordinate reprojection error of all observations.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "coopnav/vio/state.hpp"

namespace coopnav::vio {

struct FeatureObservation {
  std::uint64_t id = 0;                          ///< map point id (track id)
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  ///< distorted pixel
};

struct CameraFrame {
  double t_cam = 0.0;  ///< camera clock
  int cam = 0;
  std::vector<FeatureObservation> observations;
};

struct TrackObservation {
  double t_cam = 0.0;
  int cam = 0;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
};

struct FeatureTrack {
  std::uint64_t id = 0;
  std::vector<TrackObservation> obs;  ///< time-ordered
};

/// Tracks by id (deterministic order).
class FeatureDatabase {
public:
  void add(const CameraFrame& frame);
  /// Removes and returns the tracks whose last observation is older than t_cam (lost tracks).
  std::vector<FeatureTrack> take_lost(double t_cam);
  /// Removes and returns the tracks with an observation at camera time t_cam (e.g. the oldest clone).
  std::vector<FeatureTrack> take_observed_at(double t_cam);
  /// Drops observations older than t_cam (no clone left for them) and empty tracks.
  void drop_older_than(double t_cam);
  std::size_t size() const { return tracks_.size(); }

private:
  std::map<std::uint64_t, FeatureTrack> tracks_;
};

struct TriangulationOptions {
  int gauss_newton_iterations = 10;
  double min_depth = 0.1;        ///< m, in every observing camera
  double max_distance = 100.0;   ///< m, from the first camera
  double max_condition = 1e4;    ///< of the linear system
  double min_parallax_deg = 0.0; ///< largest angle between two bearings of the track must exceed this
};

/// Triangulated G_p_f from the observations of `track` that have a clone in `state` (current estimates).
std::optional<Eigen::Vector3d> triangulate(const State& state, const FeatureTrack& track,
                                           const TriangulationOptions& options = {});

}  // namespace coopnav::vio
