// The VIO Monte Carlo on rendered images beside the same runs on ideal measurements (docs/IMAGES.md): for every run
// the scenario's team is built once (vio_sim::make_team), copied, and the copy's frames replaced by the front end's
// tracks on rendered images (rendered_vio::render_measurements); the independent MSCKF, CEC-VIO and DISC-VIO run on
// both. Printed: the front end's scores against the renderer's truth (tracks per robot, cross-robot matches, shared
// ids) and per algorithm and robot (the ideal runs' estimator pixel sigma is the simulated one, simulation: pixel_sigma) the time-averaged RMSE and ANEES with their 95 % bounds, ideal | rendered.
// Usage: rendered_vio_figures SCENARIO [--runs M] [--first F] [--duration S] [--robots 1,2,3]
//        [--algorithms msckf,cec,disc] [--rendered-pixel-sigma X] [--jobs J]
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <future>
#include <map>
#include <string>
#include <vector>

#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/rendered_vio/rendered_measurements.hpp"
#include "coopnav/rendered_vio/scoring.hpp"
#include "coopnav/vio_sim/evaluation.hpp"
#include "coopnav/vio_sim/team.hpp"

using namespace coopnav;

namespace {

struct RunOut {
  std::map<std::string, std::vector<vio_sim::RunResult>> ideal, rendered;  // by algorithm, per robot
  std::vector<rendered_vio::TrackScore> tracks;                            // per robot
  rendered_vio::MatchScore matches;
  rendered_vio::SharedScore shared;
  double render_ms = 0, track_ms = 0, match_ms = 0;
  long frames = 0;
  long refused = 0;
};

std::vector<vio_sim::RunResult> run_algorithm(const vio_sim::VioTeam& team, const std::string& a) {
  if (a == "msckf") return vio_sim::run_team(team, "msckf");
  if (a == "cec") return vio_sim::run_cec_team(team);
  return vio_sim::run_disc_team(team, team.disc);
}

RunOut one_run(const io::VioScenario& s, std::uint64_t r, const std::vector<std::string>& algorithms,
               double rendered_pixel_sigma) {
  RunOut out;
  vio_sim::VioTeam ideal = vio_sim::make_team(s, r);
  vio_sim::VioTeam rendered = ideal;
  // The ideal runs' filter is matched to the simulated pixel noise; the rendered runs' takes the scenario's
  // estimator: pixel_sigma (or --rendered-pixel-sigma).
  ideal.options.msckf.pixel_sigma = s.pixel_sigma;
  rendered_vio::RenderedOptions o = rendered_vio::rendered_options(s);
  o.keep_log = true;
  const rendered_vio::RenderedLog log = rendered_vio::render_measurements(rendered, o);
  if (rendered_pixel_sigma > 0) rendered.options.msckf.pixel_sigma = rendered_pixel_sigma;
  for (std::size_t i = 0; i < rendered.sims.size(); ++i) {
    out.tracks.push_back(rendered_vio::score_tracks(rendered.sims[i], log.frames[i]));
    out.frames += static_cast<long>(log.frames[i].size());
  }
  if (rendered.sims.size() > 1) {
    out.matches = rendered_vio::score_matches(rendered, log);
    out.shared = rendered_vio::score_shared_ids(rendered, log);
  }
  out.render_ms = log.render_ms;
  out.track_ms = log.track_ms;
  out.match_ms = log.match_ms;
  out.refused = log.refused_joins;
  for (const auto& a : algorithms) {
    out.ideal[a] = run_algorithm(ideal, a);
    out.rendered[a] = run_algorithm(rendered, a);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"VIO Monte Carlo on rendered images beside ideal measurements (docs/IMAGES.md)"};
  std::string scenario;
  int runs = 10, first = 0, jobs = 2;
  double duration = 0, rendered_pixel_sigma = 0;
  std::vector<int> robots;
  std::vector<std::string> algorithms = {"msckf"};
  app.add_option("scenario", scenario, "VIO scenario YAML")->required();
  app.add_option("--runs", runs, "Monte Carlo runs");
  app.add_option("--first", first, "first run index (seed)");
  app.add_option("--duration", duration, "simulated seconds (0: the scenario's)");
  app.add_option("--robots", robots, "robot ids to keep (default all)")->delimiter(',');
  app.add_option("--algorithms", algorithms, "msckf, cec, disc")->delimiter(',')->check(CLI::IsMember({"msckf", "cec", "disc"}));
  app.add_option("--rendered-pixel-sigma", rendered_pixel_sigma,
                 "estimator pixel sigma on rendered measurements (0: the scenario's estimator: pixel_sigma)");
  app.add_option("--jobs", jobs, "runs in parallel")->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);

  io::VioScenario s = io::load_vio_scenario(scenario);
  if (duration > 0) s.duration = duration;
  if (!robots.empty()) {
    std::vector<io::VioRobotConfig> kept;
    for (const auto& r : s.robots)
      if (std::find(robots.begin(), robots.end(), r.id) != robots.end()) kept.push_back(r);
    s.robots = kept;
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::map<std::string, vio_sim::VioMonteCarlo> mc_ideal, mc_rendered;
  for (const auto& a : algorithms) {
    mc_ideal.emplace(a, vio_sim::VioMonteCarlo(s.rpe_segments));
    mc_rendered.emplace(a, vio_sim::VioMonteCarlo(s.rpe_segments));
  }
  rendered_vio::TrackScore tracks;
  rendered_vio::MatchScore matches;
  rendered_vio::SharedScore shared;
  double render_ms = 0, track_ms = 0, match_ms = 0;
  long frames = 0, refused = 0;
  for (int r0 = first; r0 < first + runs; r0 += jobs) {
    std::vector<std::future<RunOut>> batch;
    for (int r = r0; r < std::min(first + runs, r0 + jobs); ++r)
      batch.push_back(std::async(std::launch::async, one_run, std::cref(s), static_cast<std::uint64_t>(r),
                                 std::cref(algorithms), rendered_pixel_sigma));
    for (std::size_t b = 0; b < batch.size(); ++b) {  // reduced in run order
      RunOut o = batch[b].get();
      for (const auto& t : o.tracks) rendered_vio::add(tracks, t);
      rendered_vio::add(matches, o.matches);
      shared.shared += o.shared.shared;
      shared.correct += o.shared.correct;
      render_ms += o.render_ms, track_ms += o.track_ms, match_ms += o.match_ms, frames += o.frames, refused += o.refused;
      for (const auto& a : algorithms) {
        for (std::size_t i = 0; i < s.robots.size(); ++i) {
          mc_ideal.at(a).add(s.robots[i].id, o.ideal.at(a)[i], 0.0);
          mc_rendered.at(a).add(s.robots[i].id, o.rendered.at(a)[i], 0.0);
        }
      }
      std::fprintf(stderr, "run %d done (%.0f s)\n", r0 + static_cast<int>(b),
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  }
  std::vector<double> e = tracks.errors_px;
  std::sort(e.begin(), e.end());
  std::printf("%s, %zu robots, runs %d..%d, %.1f s\n", s.name.c_str(), s.robots.size(), first, first + runs - 1,
              s.duration);
  std::printf("front end per frame: render %.1f ms, track %.2f ms, match %.2f ms (per image index and pair)\n",
              render_ms / static_cast<double>(frames), track_ms / static_cast<double>(frames),
              matches.rounds ? match_ms / static_cast<double>(matches.rounds) : 0.0);
  std::printf("tracks starting within 2 px of a map point: %ld of %ld, staying within 2 px of it %.4f\n",
              tracks.started_on_point, tracks.tracks, tracks.stay_fraction());
  std::printf("tracks: %ld, precision (all obs within 2 px of one map point) %.4f, >= 3 obs: %ld precision %.4f, "
              "static-point consistent %.4f; recall %.4f (%.0f eligible points and %.1f features per frame); "
              "error median %.3f px, p95 %.3f px\n",
              tracks.tracks, tracks.precision(), tracks.long_tracks, tracks.long_precision(),
              tracks.long_static_fraction(), tracks.recall(), tracks.eligible_per_frame(), tracks.features_per_frame(),
              e.empty() ? 0.0 : e[e.size() / 2], e.empty() ? 0.0 : e[e.size() * 95 / 100]);
  if (matches.rounds) {
    std::printf("cross matches: %ld in %ld rounds (%.1f per pair), labelled %ld, same map id %.4f, geometric %.4f; "
                "shared ids %ld, provably one map point %.4f; refused joins %ld\n",
                matches.matches, matches.rounds, static_cast<double>(matches.matches) / static_cast<double>(matches.rounds),
                matches.labelled, matches.precision(), matches.geometric_fraction(), shared.shared, shared.precision(),
                refused);
  }
  std::printf("| algorithm | robot | RMSE ori deg ideal / rendered | RMSE pos m ideal / rendered | ANEES ori ideal / rendered "
              "| ANEES pos ideal / rendered | bounds |\n|---|---|---|---|---|---|---|\n");
  for (const auto& a : algorithms) {
    for (const auto& rc : s.robots) {
      const auto i = mc_ideal.at(a).summary(rc.id), q = mc_rendered.at(a).summary(rc.id);
      std::printf("| %s | %d | %.3f / %.3f | %.3f / %.3f | %.2f / %.2f | %.2f / %.2f | [%.2f, %.2f] |\n", a.c_str(), rc.id,
                  i.at("ori_rmse_deg").get<double>(), q.at("ori_rmse_deg").get<double>(), i.at("pos_rmse_m").get<double>(),
                  q.at("pos_rmse_m").get<double>(), i.at("anees_ori").get<double>(), q.at("anees_ori").get<double>(),
                  i.at("anees_pos").get<double>(), q.at("anees_pos").get<double>(), i.at("anees_bounds")[0].get<double>(),
                  i.at("anees_bounds")[1].get<double>());
    }
  }
  std::printf("wall %.0f s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return 0;
}
