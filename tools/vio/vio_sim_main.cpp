// coopnav-vio-sim: runs one simulated robot (Table I parameters) through the MSCKF and prints RMSE / NEES
// (averaged over runs) and the time per frame split into propagation / update / marginalization.
//   coopnav-vio-sim --trajectory ../shared/data/trajectories/udel_gore.txt --runs 3 --duration 60
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

#include "coopnav/vio_sim/run.hpp"

using namespace coopnav;

int main(int argc, char** argv) {
  CLI::App app{"Single-robot MSCKF on a simulated trajectory"};
  std::string traj;
  int runs = 1;
  double duration = -1.0, start = 0.0;
  std::uint64_t seed = 1;
  bool no_fej = false, no_calib = false, no_zupt = false;
  int max_clones = 12, features = 120, trace = 0;
  double min_parallax = 0.0;
  app.add_option("--trajectory", traj, "TUM ground truth")->required();
  app.add_option("--runs", runs, "Monte Carlo runs");
  app.add_option("--duration", duration, "seconds (<= 0: whole trajectory)");
  app.add_option("--start", start, "seconds after the trajectory start");
  app.add_option("--seed", seed, "first seed");
  app.add_option("--clones", max_clones, "sliding window");
  app.add_option("--features", features, "features per frame");
  app.add_option("--min-parallax", min_parallax, "deg, reject lower-parallax tracks");
  app.add_option("--trace", trace, "print every N-th frame's errors (0: off)");
  app.add_flag("--no-fej", no_fej, "disable first-estimate Jacobians");
  app.add_flag("--no-calib", no_calib, "do not estimate the calibration online");
  app.add_flag("--no-zupt", no_zupt, "disable zero-velocity updates (as in the paper)");
  CLI11_PARSE(app, argc, argv);

  vio::VioOptions opt;
  opt.max_clones = max_clones;
  opt.msckf.use_fej = !no_fej;
  opt.zupt.enabled = !no_zupt;
  opt.msckf.triangulation.min_parallax_deg = min_parallax;
  vio::CameraOptions co;
  co.estimate_time_offset = co.estimate_extrinsics = co.estimate_intrinsics = !no_calib;
  double so = 0, sp = 0, no = 0, np = 0, tp = 0, tu = 0, tm = 0;
  for (int k = 0; k < runs; ++k) {
    vio_sim::VioSimConfig cfg;
    cfg.trajectory_path = traj;
    cfg.duration = duration;
    cfg.start_offset = start;
    cfg.features_per_frame = features;
    cfg.seed = seed + static_cast<std::uint64_t>(k);
    const vio_sim::VioSimulator sim(cfg);
    const vio::State init = vio_sim::make_initial_state(sim, sim.t_start(), {co}, vio_sim::InitialSigmas{}, cfg.seed);
    const vio_sim::RunResult r = vio_sim::run_vio(sim, opt, init);
    for (std::size_t i = 0; trace > 0 && i < r.records.size(); i += static_cast<std::size_t>(trace)) {
      const auto& q = r.records[i];
      std::printf("  t %7.2f  err %.3f deg %.3f m (sigma %.3f m)  NEES %.2f %.2f  feats %d rej %d%s\n", q.t,
                  q.ori_err_deg, q.pos_err_m, q.pos_sigma_m, q.nees_ori, q.nees_pos, q.features_used,
                  q.features_rejected, q.zupt ? " zupt" : "");
    }
    std::printf("run %d seed %llu: %zu frames (%d zupt), map %zu pts, RMSE %.3f deg %.3f m, NEES ori %.2f pos %.2f, "
                "ms/frame prop %.3f upd %.3f marg %.3f\n",
                k, static_cast<unsigned long long>(cfg.seed), r.records.size(), r.zupt_frames, sim.num_map_points(), r.rmse_ori_deg,
                r.rmse_pos_m, r.mean_nees_ori, r.mean_nees_pos, r.ms_propagation, r.ms_update, r.ms_marginalization);
    std::fflush(stdout);
    so += r.rmse_ori_deg; sp += r.rmse_pos_m; no += r.mean_nees_ori; np += r.mean_nees_pos;
    tp += r.ms_propagation; tu += r.ms_update; tm += r.ms_marginalization;
  }
  std::printf("AVERAGE over %d runs: RMSE %.3f deg %.3f m, NEES ori %.2f pos %.2f, ms/frame prop %.3f upd %.3f marg %.3f\n",
              runs, so / runs, sp / runs, no / runs, np / runs, tp / runs, tu / runs, tm / runs);
  return 0;
}
