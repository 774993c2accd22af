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

/// One robot's track of a feature that several robots observe (a common feature of Zhu et al.), with its state.
struct RobotTrack {
  const State* state = nullptr;
  const FeatureTrack* track = nullptr;
};
/// Triangulated G_p_f from every robot's observations that have a clone in that robot's state, all states in one
/// world frame G; the first robot's first observation is the reference of max_distance.
std::optional<Eigen::Vector3d> triangulate(const std::vector<RobotTrack>& tracks,
                                           const TriangulationOptions& options = {});

/// Tracks that fail triangulation because the platform stands still (issue 8, the MH_05 hover). Not in OpenVINS nor
/// in the C-VIO paper. Such a track still says that the camera did not translate relative to the scene; dropping it
/// makes the filter dead-reckon through a standstill, and after 8 s of it the first updates of the returning
/// features are far outside the linear range of (17)-(19) (docs/VIO.md). A track is taken as zero-parallax if its
/// observations are explained, within the pixel noise, by a single direction in G (a point at infinity seen from
/// the clones' current rotation estimates): sum_j |z_j - w(R_C_Gj d)|^2 / pixel_sigma^2 below the chi-square
/// quantile of 2m - 2 degrees of freedom (d: the mean of the G bearings, 2 parameters). It is then placed at `depth`
/// along the anchor's (first observation's) ray and used like any other: the nullspace projection (18) removes its
/// 3D error to first order, and with a parallax at the level of the pixel noise the depth only enters through the
/// translation, which is ~0 (the MH_05 results do not change between 3 m and 15 m, docs/VIO.md).
/// The test is in pixels, where the noise is: a fixed angle between bearings (0.3 deg before, issue 16) is below
/// what 1 px of noise gives over a 13-view track after undistortion towards the image corners, so that most of a
/// standstill's tracks fell between that angle and the triangulation's condition gate and were dropped.
struct ZeroParallaxOptions {
  bool enabled = true;
  double pixel_sigma = 1.0;   ///< px, the measurement noise (the MSCKF sets its own, MsckfOptions::pixel_sigma)
  double confidence = 0.95;   ///< of the chi-square test of the single-direction fit
  double depth = 5.0;         ///< m, nominal depth of the linearization point along the anchor's ray
};

/// The linearization point of a zero-parallax track (see ZeroParallaxOptions), or nullopt if a single direction
/// does not explain its observations, it has fewer than 2 observations with a clone, or the options are disabled.
std::optional<Eigen::Vector3d> zero_parallax_point(const State& state, const FeatureTrack& track,
                                                   const ZeroParallaxOptions& options);

}  // namespace coopnav::vio
