// Rendered measurements (rendered_vio/rendered_measurements.hpp): the front end's tracks and cross-robot matches on
// rendered images, judged by the renderer's truth (every map point's noise-free pixel and occlusion) and the
// simulator's true poses and map ids, which the front end never sees; and an MSCKF on them against the truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <string>

#include "../vio/vio_test_data.hpp"
#include "coopnav/rendered_vio/rendered_measurements.hpp"
#include "coopnav/rendered_vio/scoring.hpp"

using namespace coopnav;
using namespace coopnav::rendered_vio;
using vio_test::traj;

namespace {

// udel_gore from its start, `robots` robots (the second on a copy 0.5 m and 5 deg off, as configs/vio_ci.yaml).
io::VioScenario scenario(double duration, int robots, const std::string& measurements = "rendered") {
  std::string yaml = "name: t\ntype: vio\nseed: 2\ntrajectory: " + traj("udel_gore") +
                     "\nduration: " + std::to_string(duration) + "\nrobots:\n  - id: 1\n";
  if (robots > 1) yaml += "  - id: 2\n    offset: {x: 0.5, y: 0.5, z: 0.0, yaw_deg: 5}\n";
  if (robots > 2) yaml += "  - id: 3\n    offset: {x: -0.5, y: 0.4, z: 0.2, yaw_deg: -4}\n";
  yaml += "simulation: {measurements: " + measurements + "}\n";
  return io::parse_vio_scenario(yaml, "test.yaml");
}

vio_sim::VioTeam rendered_team(const io::VioScenario& s, std::uint64_t run, RenderedLog& log) {
  vio_sim::VioTeam team = vio_sim::make_team(s, run);
  RenderedOptions o = rendered_options(s);
  o.keep_log = true;
  log = render_measurements(team, o);
  return team;
}

}  // namespace

// Tracks on 3 s of rendered images: nearly all lie on one map point to 2 px over their whole life, and nearly all
// of the long ones on one static 3D point through the true cameras.
TEST(RenderedVio, TracksLieOnTheMapPoints) {
  REQUIRE_DATA(traj("udel_gore"));
  RenderedLog log;
  const auto s = scenario(3.0, 1);
  const auto team = rendered_team(s, 0, log);
  const TrackScore t = score_tracks(team.sims[0], log.frames[0]);
  std::vector<double> e = t.errors_px;
  std::sort(e.begin(), e.end());
  std::printf("lost by KLT %ld, rejected by RANSAC %ld, ended by the window %ld; started on a map point %ld, stayed %.3f\n",
              log.lost_klt, log.rejected_ransac, log.ended_window, t.started_on_point, t.stay_fraction());
  std::printf("tracks %ld, on one map point %.3f (>= 3 obs: %ld, %.3f; static %.3f), recall %.3f "
              "(%.0f eligible and %.0f features per frame), error median %.3f px p95 %.3f px\n",
              t.tracks, t.precision(), t.long_tracks, t.long_precision(), t.long_static_fraction(), t.recall(),
              t.eligible_per_frame(), t.features_per_frame(), e[e.size() / 2], e[e.size() * 95 / 100]);
  // Measured (docs/IMAGES.md): 0.98 static, 0.87 stay, 0.28 on a map point, recall 0.29, median 0.94 px.
  EXPECT_GT(t.tracks, 150);
  EXPECT_GT(t.features_per_frame(), 140.0);
  EXPECT_GE(t.long_static_fraction(), 0.95);
  EXPECT_GE(t.stay_fraction(), 0.80);
  EXPECT_GT(t.started_on_point, 200);
  EXPECT_GE(t.precision(), 0.20);
  EXPECT_GE(t.recall(), 0.22);
  EXPECT_LT(e[e.size() / 2], 1.2);
  // The frames the estimator gets are those tracks: same pixels, ids unique per frame, times of the simulator.
  ASSERT_EQ(team.sims[0].frames().size(), log.frames[0].size());
  for (std::size_t k = 0; k < log.frames[0].size(); ++k) {
    const auto& f = team.sims[0].frames()[k];
    ASSERT_EQ(f.observations.size(), log.frames[0][k].features.size());
    std::set<std::uint64_t> ids;
    for (std::size_t j = 0; j < f.observations.size(); ++j) {
      ids.insert(f.observations[j].id);
      EXPECT_EQ(f.observations[j].uv, log.frames[0][k].features[j].pixel);
    }
    EXPECT_EQ(ids.size(), f.observations.size());
  }
}

// Two robots 0.7 m apart: cross-robot matches carry the same map id at both ends, and the team-wide ids they make
// join tracks of one map point; every frame still has unique ids; the same seed gives the same frames.
TEST(RenderedVio, CrossRobotMatchesFindCommonMapPoints) {
  REQUIRE_DATA(traj("udel_gore"));
  RenderedLog log;
  const auto s = scenario(2.0, 2);
  const auto team = rendered_team(s, 0, log);
  const MatchScore m = score_matches(team, log);
  const SharedScore sh = score_shared_ids(team, log);
  std::printf("matches %ld in %ld rounds (%.1f per image pair), labelled %ld, same map id %.4f, geometric %.4f; "
              "shared ids %ld, on one map point %.4f; refused joins %ld\n",
              m.matches, m.rounds, static_cast<double>(m.matches) / static_cast<double>(m.rounds), m.labelled,
              m.precision(), m.geometric_fraction(), sh.shared, sh.precision(), log.refused_joins);
  // Measured (docs/IMAGES.md): 10.9 per pair, 0.76 same map id of 54 labelled, 0.83 geometric, 82 shared ids.
  EXPECT_GT(m.matches, 5 * m.rounds);
  EXPECT_GT(m.labelled, 20);
  EXPECT_GE(m.precision(), 0.65);
  EXPECT_GE(m.geometric_fraction(), 0.75);
  EXPECT_GT(sh.shared, 40);
  // shared ids are in the robots' frames: an id of robot 1's range appears in robot 2's frames
  long shared_in_frames = 0;
  for (const auto& f : team.sims[1].frames())
    for (const auto& o : f.observations) shared_in_frames += (o.id >> 40) == 0 ? 1 : 0;
  EXPECT_GT(shared_in_frames, 0);
  // deterministic
  RenderedLog again;
  const auto team2 = rendered_team(s, 0, again);
  for (std::size_t i = 0; i < 2; ++i) {
    ASSERT_EQ(team.sims[i].frames().size(), team2.sims[i].frames().size());
    for (std::size_t k = 0; k < team.sims[i].frames().size(); ++k) {
      const auto& a = team.sims[i].frames()[k].observations;
      const auto& b = team2.sims[i].frames()[k].observations;
      ASSERT_EQ(a.size(), b.size());
      for (std::size_t j = 0; j < a.size(); ++j) {
        EXPECT_EQ(a[j].id, b[j].id);
        EXPECT_EQ(a[j].uv, b[j].uv);
      }
    }
  }
}

// An MSCKF on 8 s of rendered measurements stays near the truth and consistent. Bounds from the ideal figures: on
// ideal measurements (1 px) robot 1 of vio_ci gives 0.037 m and 0.18 deg over 15 s (runs 4-13, docs/IMAGES.md);
// 0.15 m and 0.6 deg are 4x and 3x that, and the ANEES bound 9 is 3x the 3-dof value (a filter that ignores its
// own error, or runs on wrong tracks, is far above). Measured here: 0.035 m, 0.10 deg, NEES 1.6 / 3.7.
TEST(RenderedVio, MsckfOnRenderedImagesStaysBoundedAndConsistent) {
  REQUIRE_DATA(traj("udel_gore"));
  const auto s = scenario(8.0, 1);
  const auto team = make_scenario_team(s, 1);
  const auto r = vio_sim::run_team(team, "msckf").at(0);
  std::printf("rendered msckf 8 s: rmse %.4f deg %.4f m, mean NEES ori %.2f pos %.2f, features used %d\n", r.rmse_ori_deg,
              r.rmse_pos_m, r.mean_nees_ori, r.mean_nees_pos, r.features_used);
  EXPECT_GT(r.features_used, 500);
  EXPECT_LT(r.rmse_pos_m, 0.15);
  EXPECT_LT(r.rmse_ori_deg, 0.6);
  EXPECT_LT(r.mean_nees_pos, 9.0);
  EXPECT_LT(r.mean_nees_ori, 9.0);
}

TEST(RenderedVio, ReplaceFramesChecksTimes) {
  REQUIRE_DATA(traj("udel_gore"));
  auto team = vio_sim::make_team(scenario(3.0, 1, "ideal"), 0);
  auto frames = team.sims[0].frames();
  frames.pop_back();
  EXPECT_THROW(team.sims[0].replace_frames(frames), std::invalid_argument);
  frames = team.sims[0].frames();
  frames[1].t_cam += 1e-3;
  EXPECT_THROW(team.sims[0].replace_frames(frames), std::invalid_argument);
}
