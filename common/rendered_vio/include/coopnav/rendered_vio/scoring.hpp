// Scores of the front end on rendered images against the renderer's truth (render::PointTruth: every map point's
// noise-free pixel (8)-(9), depth, occlusion) and the simulator's true capture poses: nothing here uses what the
// front end computed to judge it.
//
// Tracks. A track is associated with the nearest non-occluded map point to its first observation; it is correct if
// every observation lies within tolerance_px of that point's true pixel in its frame (and the point is not occluded
// there). Since the disks carry more corners than their centre (docs/RENDER.md, "Not done"), many tracks start
// off every centre; `stay_fraction` is the precision of the tracking proper: of the tracks that start within
// tolerance_px of a map point, the share that stay on it. Recall: of the eligible (frame, map point) pairs -- visible, unoccluded, a disk of at least min_radius_px,
// border_px inside the image -- the fraction some track observes within tolerance_px through its associated point.
// The tracker holds at most max_features per image while 220-500 points are visible, so the recall is bounded by
// max_features / eligible per image (reported as `eligible_per_frame`).
// A second, wider test: a track is static if a 3D point exists whose projections into the true cameras lie within
// tolerance_px of all its observations (linear triangulation, then the reprojection) -- what an MSCKF needs; it
// also accepts tracks on the disks' other texture corners, which are static 3D points but no map point's centre.
//
// Matches. Each end of a cross-robot match is labelled with the map id of the nearest non-occluded truth point
// within tolerance_px of its pixel (no such point: unlabelled); a labelled match is correct if both ends carry the
// same id. And every match, labelled or not, is tested geometrically: the two true rays must meet in a point in front
// of both cameras that projects within tolerance_px of both pixels.
#pragma once

#include <vector>

#include "coopnav/rendered_vio/rendered_measurements.hpp"

namespace coopnav::rendered_vio {

struct ScoreOptions {
  double tolerance_px = 2.0;
  double min_radius_px = 5.0;  ///< recall: points drawn at least this big
  int border_px = 8;           ///< recall: points this far inside the image (the tracker's border)
};

struct TrackScore {
  long tracks = 0;           ///< track ids
  long correct = 0;          ///< all observations on one map point
  long started_on_point = 0;  ///< tracks whose first observation is within tolerance of a map point's pixel
  long stayed_on_point = 0;   ///< of those, the correct ones (KLT did not drift off)
  long long_tracks = 0;      ///< tracks of >= 3 observations (the ones an MSCKF can triangulate)
  long long_correct = 0;
  long long_static = 0;      ///< of the long tracks: consistent with one static 3D point
  long observations = 0;
  long eligible = 0;         ///< (frame, point) pairs a tracker could have tracked
  long eligible_tracked = 0;
  long frames = 0;
  std::vector<double> errors_px;  ///< |pixel - truth| of every observation of a correct track
  double precision() const { return tracks ? static_cast<double>(correct) / static_cast<double>(tracks) : 0.0; }
  double stay_fraction() const {
    return started_on_point ? static_cast<double>(stayed_on_point) / static_cast<double>(started_on_point) : 0.0;
  }
  double long_precision() const {
    return long_tracks ? static_cast<double>(long_correct) / static_cast<double>(long_tracks) : 0.0;
  }
  double long_static_fraction() const {
    return long_tracks ? static_cast<double>(long_static) / static_cast<double>(long_tracks) : 0.0;
  }
  double recall() const { return eligible ? static_cast<double>(eligible_tracked) / static_cast<double>(eligible) : 0.0; }
  double eligible_per_frame() const { return frames ? static_cast<double>(eligible) / static_cast<double>(frames) : 0.0; }
  double features_per_frame() const {
    return frames ? static_cast<double>(observations) / static_cast<double>(frames) : 0.0;
  }
};

/// The tracks of one robot (log.frames[robot], keep_log) scored against its renderer's truth and true poses.
TrackScore score_tracks(const vio_sim::VioSimulator& sim, const std::vector<FrameLog>& frames,
                        const ScoreOptions& options = {});
/// Sums of two scores (e.g. over robots or runs).
void add(TrackScore& total, const TrackScore& s);

struct MatchScore {
  long matches = 0;
  long labelled = 0;  ///< both ends within tolerance of a map point
  long correct = 0;   ///< labelled with the same map id
  long geometric = 0; ///< of all matches: the true rays meet (see above)
  long rounds = 0;    ///< robot pairs and images matched
  double precision() const { return labelled ? static_cast<double>(correct) / static_cast<double>(labelled) : 0.0; }
  double geometric_fraction() const {
    return matches ? static_cast<double>(geometric) / static_cast<double>(matches) : 0.0;
  }
};

/// Every cross-robot match of `log` (keep_log) against the truth of `team` (the team render_measurements rendered).
MatchScore score_matches(const vio_sim::VioTeam& team, const RenderedLog& log, const ScoreOptions& options = {});
void add(MatchScore& total, const MatchScore& s);

/// Team-wide feature ids (after joining) that robots share, and of those whose tracks all lie on one map point:
/// the common features CEC-VIO and DISC-VIO get, scored. A shared id is correct if the tracks joined under it are
/// associated (as above) with one map point.
struct SharedScore {
  long shared = 0;
  long correct = 0;
  double precision() const { return shared ? static_cast<double>(correct) / static_cast<double>(shared) : 0.0; }
};
SharedScore score_shared_ids(const vio_sim::VioTeam& team, const RenderedLog& log, const ScoreOptions& options = {});

}  // namespace coopnav::rendered_vio
