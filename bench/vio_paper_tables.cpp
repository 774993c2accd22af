// The experiments of Zhu et al. (ICRA 2021) on our simulator: per Monte Carlo run, the independent MSCKF of every
// robot, DISC-VIO and CEC-VIO on the same simulated measurements (one VioTeam per run). Prints, every
// --report-every runs and at the end:
//   * Table II: per robot and on average the time-averaged RMSE of orientation (deg) and position (m), and each
//     cooperative algorithm's ratio to the independent filter;
//   * Fig. 1: the ANEES of orientation and position of every robot with the two-sided 95 % chi-square bounds of the
//     runs so far, and the fraction of frames whose NEES average is inside them (per-frame series in --timeseries);
//   * Table III form: the RPE (mean translation m / rotation deg) per segment length;
//   * Fig. 4: the team's time per frame by phase (ms), for what it is worth on a loaded machine.
// Usage: vio_paper_tables SCENARIO [--runs M] [--first R] [--report-every K] [--timeseries PREFIX]
//                         [--algorithms msckf,disc_vio,cec_vio]
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/vio_sim/evaluation.hpp"
#include "coopnav/vio_sim/team.hpp"

namespace {

using coopnav::vio_sim::VioMonteCarlo;

struct Algorithm {
  std::string name;
  VioMonteCarlo mc;
  double wall_s = 0.0;
};

void report(const std::string& scenario, int first, int done, std::vector<Algorithm>& algs) {
  std::printf("\n## %s, runs %d..%d (%d runs)\n", scenario.c_str(), first, first + done - 1, done);
  const auto& base = algs.front().mc;
  std::printf("\nTable II (deg / m; ratio to %s ori / pos)\n| robot |", algs.front().name.c_str());
  for (const auto& a : algs) std::printf(" %s |", a.name.c_str());
  for (std::size_t k = 1; k < algs.size(); ++k) std::printf(" %s ratio |", algs[k].name.c_str());
  std::printf("\n|---|");
  for (std::size_t k = 0; k < 2 * algs.size() - 1; ++k) std::printf("---|");
  std::printf("\n");
  std::vector<double> so(algs.size(), 0.0), sp(algs.size(), 0.0);
  for (int id : base.robots()) {
    std::printf("| R%d |", id);
    std::vector<double> o, p;
    for (std::size_t k = 0; k < algs.size(); ++k) {
      const auto s = algs[k].mc.summary(id);
      o.push_back(s["ori_rmse_deg"].get<double>());
      p.push_back(s["pos_rmse_m"].get<double>());
      so[k] += o.back();
      sp[k] += p.back();
      std::printf(" %.3f / %.3f |", o.back(), p.back());
    }
    for (std::size_t k = 1; k < algs.size(); ++k) std::printf(" %.2f / %.2f |", o[k] / o[0], p[k] / p[0]);
    std::printf("\n");
  }
  const double n = static_cast<double>(base.robots().size());
  std::printf("| average |");
  for (std::size_t k = 0; k < algs.size(); ++k) std::printf(" %.3f / %.3f |", so[k] / n, sp[k] / n);
  for (std::size_t k = 1; k < algs.size(); ++k) std::printf(" %.2f / %.2f |", so[k] / so[0], sp[k] / sp[0]);
  std::printf("\n\nFig. 1 (ANEES ori / pos over the run; fraction of frames inside the bounds ori / pos)\n");
  for (const auto& a : algs)
    for (int id : base.robots()) {
      const auto s = a.mc.summary(id);
      std::printf("%-9s R%d: ANEES %.2f / %.2f, bounds [%.2f, %.2f], inside %.2f / %.2f\n", a.name.c_str(), id,
                  s["anees_ori"].get<double>(), s["anees_pos"].get<double>(), s["anees_bounds"][0].get<double>(),
                  s["anees_bounds"][1].get<double>(), s["anees_ori_inside_fraction"].get<double>(),
                  s["anees_pos_inside_fraction"].get<double>());
    }
  std::printf("\nRPE (mean translation m / rotation deg, per segment length)\n");
  for (const auto& a : algs)
    for (int id : base.robots()) {
      const auto s = a.mc.summary(id);
      std::printf("%-9s R%d:", a.name.c_str(), id);
      for (const auto& r : s["rpe"])
        std::printf(" %gm %.3f / %.3f;", r["length_m"].get<double>(), r["translation_m"]["mean"].get<double>(),
                    r["rotation_deg"]["mean"].get<double>());
      std::printf("\n");
    }
  std::printf("\nFig. 4 (team ms per frame: propagation+cloning / update / marginalization; wall s per run)\n");
  for (const auto& a : algs) {
    double pr = 0, up = 0, ma = 0;
    for (int id : base.robots()) {
      const auto m = a.mc.summary(id)["ms_per_frame"];
      pr += m["propagation"].get<double>();
      up += m["update"].get<double>();
      ma += m["marginalization"].get<double>();
    }
    std::printf("%-9s %.3f / %.3f / %.3f (total %.3f); %.1f s per run\n", a.name.c_str(), pr, up, ma, pr + up + ma,
                a.wall_s / done);
  }
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace coopnav;
  CLI::App app{"Table II, Fig. 1, Fig. 4 and the RPE of Zhu et al. (ICRA 2021) on a simulated VIO scenario"};
  std::string scenario, timeseries, algorithms = "msckf,disc_vio,cec_vio";
  int runs = 50, first = 0, every = 10;
  app.add_option("scenario", scenario, "VIO scenario YAML")->required();
  app.add_option("--runs", runs, "Monte Carlo runs");
  app.add_option("--first", first, "first run index (seed)");
  app.add_option("--report-every", every, "print the tables after every K runs");
  app.add_option("--timeseries", timeseries, "write PREFIX_<algorithm>.csv (per frame RMSE and ANEES)");
  app.add_option("--algorithms", algorithms, "comma-separated; the first is the reference of the ratios");
  CLI11_PARSE(app, argc, argv);

  const auto s = io::load_vio_scenario(scenario);
  std::vector<Algorithm> algs;
  for (std::size_t b = 0; b <= algorithms.size();) {
    const auto e = std::min(algorithms.find(',', b), algorithms.size());
    const auto name = algorithms.substr(b, e - b);
    if (name != "msckf" && name != "disc_vio" && name != "cec_vio") {
      std::fprintf(stderr, "unknown algorithm '%s' (msckf, disc_vio, cec_vio)\n", name.c_str());
      return 2;
    }
    algs.push_back(Algorithm{name, VioMonteCarlo(s.rpe_segments)});
    b = e + 1;
  }
  for (int r = first; r < first + runs; ++r) {
    const auto team = vio_sim::make_team(s, static_cast<std::uint64_t>(r));
    std::fprintf(stderr, "run %d:", r);
    for (auto& a : algs) {
      const auto t0 = std::chrono::steady_clock::now();
      const auto res = a.name == "cec_vio"    ? vio_sim::run_cec_team(team)
                       : a.name == "disc_vio" ? vio_sim::run_disc_team(team)
                                              : vio_sim::run_team(team);
      const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      a.wall_s += dt;
      for (std::size_t i = 0; i < team.members.size(); ++i)
        a.mc.add(team.members[i].id, res[i], dt / static_cast<double>(team.members.size()));
      std::fprintf(stderr, " %s %.1f s", a.name.c_str(), dt);
    }
    std::fprintf(stderr, "\n");
    const int done = r - first + 1;
    if (every > 0 && done % every == 0 && done < runs) report(s.name, first, done, algs);
  }
  report(s.name, first, runs, algs);
  if (!timeseries.empty())
    for (const auto& a : algs) a.mc.write_timeseries(timeseries + "_" + a.name + ".csv");
  return 0;
}
