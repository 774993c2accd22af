// Front-end measurements of simulated robots from rendered images (issue 19, "Images in, poses out"): every frame of
// a VioSimulator is rendered (render/sim_render.hpp: the map as textured disks, seen from the true capture pose),
// tracked by one FeatureTracker per robot (frontend/feature_tracker.hpp: grid FAST, pyramidal KLT, RANSAC on F;
// Zhu et al., ICRA 2021, sec. V-B), and the tracks replace the simulator's ideal observations
// (VioSimulator::replace_frames). The estimators then run on what a camera would give them: no map ids, track ids
// that end after the window, pixels from KLT instead of the projection + N(0, sigma^2).
//
// Teams (Zhu et al. sec. V-B: features "matched across different robots' images using ORB with 8-point RANSAC"):
// at every image index k, each pair of robots imaging at k is matched by a CrossMatcher (ORB at the tracked
// features, ratio + cross check, RANSAC). A match joins the two tracks into one team-wide feature id (union-find
// over the robots' track ids, processed in time order, pairs in ascending robot order); a join is refused if the
// joined set would hold two tracks of one robot (a robot sees a feature under one id at a time: two would be two
// MSCKF features of one point). A set's id is its smallest track id. CEC-VIO's centre and DISC-VIO's neighbours
// then find common features by these ids, as in the ideal case they do by map ids.
//
// Causality: ids are rewritten for the whole run after all frames are tracked, but a join at image k concerns two
// tracks alive at k; neither has been used by an estimator by then (tracks end after track_window <= clones images
// and are used only once lost), so every estimator sees each track's final id before it uses it.
//
// Deterministic for a seed: the pixel noise of robot r's frame k is stream (r << 32 | k) of `noise_seed` (the
// simulator's run seed by default), the tracker and matcher are deterministic.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "coopnav/frontend/cross_matcher.hpp"
#include "coopnav/frontend/feature_tracker.hpp"
#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/render/sim_render.hpp"
#include "coopnav/vio_sim/team.hpp"

namespace coopnav::rendered_vio {

struct RenderedOptions {
  render::RenderOptions render;        ///< noise_seed is replaced by each robot's run seed unless fixed_noise_seed
  bool fixed_noise_seed = false;       ///< keep render.noise_seed as given (the same image noise in every run)
  frontend::TrackerOptions tracker;    ///< first_id is set per robot (robot index << 40)
  frontend::MatcherOptions matcher;
  bool cross_match = true;             ///< teams: common features by ORB matching (else every track is its own)
  bool keep_log = false;               ///< fill RenderedLog::frames (truth lists and tracks, for scoring)
};

/// The front end's options of a scenario (`simulation: measurements: rendered`, its image_noise, patch_px,
/// max_features; io/vio_scenario.hpp).
RenderedOptions rendered_options(const io::VioScenario& scenario);

/// One robot's frame as the front end saw it, with the renderer's truth (for scoring; keep_log).
struct FrameLog {
  std::vector<frontend::TrackedFeature> features;  ///< the tracker's ids (robot-local)
  std::vector<render::PointTruth> truth;           ///< every map point in the image, by id
};

/// Matches of robots a and b (indices into the team) at image k, the tracker's ids.
struct MatchRound {
  std::size_t k = 0;
  std::size_t a = 0, b = 0;
  int candidates = 0;
  std::vector<frontend::CrossMatch> matches;  ///< after RANSAC
  int joined = 0;                             ///< matches that joined two sets (or were already joined)
};

struct RenderedLog {
  std::vector<std::vector<FrameLog>> frames;  ///< [robot][k] (keep_log only)
  std::vector<MatchRound> rounds;             ///< every pair and image matched
  std::map<std::uint64_t, std::uint64_t> team_id;  ///< track id -> team-wide id (joined tracks only)
  long refused_joins = 0;                     ///< matches whose join would put two tracks of one robot in a set
  long tracks = 0;                            ///< track ids over all robots
  long observations = 0;
  long lost_klt = 0, rejected_ransac = 0, ended_window = 0;  ///< sums of the trackers' FrameTracks counters
  double render_ms = 0.0, track_ms = 0.0, match_ms = 0.0;  ///< totals
};

/// Replaces the frames of every robot of `team` by front-end measurements on its rendered images (one map: disk
/// normals from first_view_normals of all robots). Returns what was done (and with keep_log, what was seen).
RenderedLog render_measurements(vio_sim::VioTeam& team, const RenderedOptions& options);

/// vio_sim::make_team, then render_measurements if the scenario asks for rendered measurements: the team of run r
/// as `coopnav mc` runs it.
vio_sim::VioTeam make_scenario_team(const io::VioScenario& scenario, std::uint64_t run, RenderedLog* log = nullptr);

}  // namespace coopnav::rendered_vio
