// DISC-VIO against the independent MSCKF of every robot (the paper's "OpenVINS" baseline) on the same simulated
// measurements: Monte Carlo runs FIRST.. of a VIO scenario; per robot the time-averaged RMSE of orientation (deg)
// and position (m), the ANEES of each with its 95 % bounds, DISC-VIO's ratio to the independent filter (the form of
// Table II of Zhu et al.), the estimator's time per frame of both, and what DISC-VIO exchanged.
// Usage: disc_vio_accuracy SCENARIO [--runs M] [--first R] [--graph all|ring|range|none] [--range METRES]
//                          [--weights fixed|trace] [--schedule image|feature] [--duration S] [--neighbour-weight W]
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <map>
#include <string>

#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/vio_sim/evaluation.hpp"
#include "coopnav/vio_sim/team.hpp"

namespace {

double ms_per_frame(const nlohmann::json& s) {
  const auto& m = s["ms_per_frame"];
  return m["propagation"].get<double>() + m["update"].get<double>() + m["marginalization"].get<double>();
}

}  // namespace

int main(int argc, char** argv) {
  using namespace coopnav;
  CLI::App app{"DISC-VIO vs the independent MSCKF on a VIO scenario (Zhu et al., ICRA 2021, Table II form)"};
  std::string scenario, graph, weights, schedule;
  int runs = 3, first = 0;
  double range = 0.0, duration = 0.0, neighbour_weight = 0.0;
  app.add_option("scenario", scenario, "VIO scenario YAML")->required();
  app.add_option("--runs", runs, "Monte Carlo runs");
  app.add_option("--first", first, "first run index (seed)");
  app.add_option("--graph", graph, "communication graph (default: the scenario's disc_vio: graph, else all)")->check(CLI::IsMember({"all", "ring", "range", "none"}));
  app.add_option("--range", range, "radius of the range graph, m (default: the scenario's disc_vio: range_m, else 5)")
      ->check(CLI::PositiveNumber);
  app.add_option("--weights", weights, "CI weights (26) (default: the scenario's disc_vio: weights, else fixed)")
      ->check(CLI::IsMember({"fixed", "trace"}));
  app.add_option("--schedule", schedule,
                 "one CI update per image (default) or per common feature (the paper; diverges on udel_gore); "
                 "default: the scenario's disc_vio: schedule")
      ->check(CLI::IsMember({"feature", "image"}));
  app.add_option("--duration", duration, "simulated seconds (0: the scenario's)");
  app.add_option("--neighbour-weight", neighbour_weight,
                 "fixed CI weight of each neighbour (default: the scenario's disc_vio: neighbour_weight, else the "
                 "paper's 0.008)")
      ->check(CLI::Range(1e-12, 0.5));
  CLI11_PARSE(app, argc, argv);

  auto s = io::load_vio_scenario(scenario);
  if (duration > 0.0) s.duration = duration;
  if (!graph.empty()) s.disc_graph = graph;  // over the scenario's disc_vio: graph, range_m (make_team: VioTeam::comm)
  if (range > 0.0) s.disc_range_m = range;
  if (!weights.empty()) s.disc_weights = weights;  // over the scenario's disc_vio: (make_team: VioTeam::disc)
  if (!schedule.empty()) s.disc_schedule = schedule;
  if (neighbour_weight > 0.0) s.disc_neighbour_weight = neighbour_weight;
  graph = s.disc_graph;
  range = s.disc_range_m;
  weights = s.disc_weights;
  schedule = s.disc_schedule;
  neighbour_weight = s.disc_neighbour_weight;
  vio_sim::VioMonteCarlo ind(s.rpe_segments), disc(s.rpe_segments);
  std::map<int, vio_sim::DiscRobotStats> totals;
  std::map<int, double> sigma_ind, sigma_disc, sigma_ind_last, sigma_disc_last;  // sqrt(tr P_pp): mean, last frame
  double t_ind = 0, t_disc = 0;
  for (int r = first; r < first + runs; ++r) {
    const auto team = vio_sim::make_team(s, static_cast<std::uint64_t>(r));
    auto t0 = std::chrono::steady_clock::now();
    const auto a = vio_sim::run_team(team);
    const double da = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::vector<vio_sim::DiscRobotStats> st;
    t0 = std::chrono::steady_clock::now();
    std::vector<vio_sim::RunResult> b;
    try {
      b = vio_sim::run_disc_team(team, team.disc, &st);
    } catch (const std::runtime_error& e) {
      std::printf("run %d: %s\n", r, e.what());
      return 1;
    }
    const double db = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    t_ind += da;
    t_disc += db;
    for (std::size_t i = 0; i < team.members.size(); ++i) {
      ind.add(team.members[i].id, a[i], da / team.members.size());
      disc.add(team.members[i].id, b[i], db / team.members.size());
      const auto mean_sigma = [](const vio_sim::RunResult& x) {
        double m = 0.0;
        for (const auto& rec : x.records) m += rec.pos_sigma_m;
        return x.records.empty() ? 0.0 : m / static_cast<double>(x.records.size());
      };
      const int id = team.members[i].id;
      sigma_ind[id] += mean_sigma(a[i]) / runs;
      sigma_disc[id] += mean_sigma(b[i]) / runs;
      sigma_ind_last[id] += (a[i].records.empty() ? 0.0 : a[i].records.back().pos_sigma_m) / runs;
      sigma_disc_last[id] += (b[i].records.empty() ? 0.0 : b[i].records.back().pos_sigma_m) / runs;
      auto& T = totals[st[i].id];
      T.id = st[i].id;
      vio_sim::add_disc_stats(T.totals, st[i].totals);
      T.skipped_absent += st[i].skipped_absent;
      T.skipped_out_of_range += st[i].skipped_out_of_range;
      T.skipped_no_clone += st[i].skipped_no_clone;
      T.replies_sent += st[i].replies_sent;
      T.links += st[i].links;
      T.frames += st[i].frames;
    }
    std::fprintf(stderr, "run %d: independent %.1f s, disc_vio %.1f s\n", r, da, db);
  }
  std::printf("%s, runs %d..%d, graph %s%s, weights %s (neighbour %.4g), one CI update per %s\n", s.name.c_str(), first,
              first + runs - 1, graph.c_str(), graph == "range" ? (" " + std::to_string(range) + " m").c_str() : "",
              weights.c_str(), neighbour_weight, schedule.c_str());
  std::printf("| robot | independent deg / m | disc_vio deg / m | ratio ori / pos | ANEES ori / pos independent | "
              "ANEES ori / pos disc_vio | bounds | ms/frame independent / disc_vio |\n|---|---|---|---|---|---|---|---|\n");
  double so = 0, sp = 0, co = 0, cp = 0, ms_a = 0, ms_b = 0;
  for (int id : ind.robots()) {
    const auto a = ind.summary(id), b = disc.summary(id);
    const double ao = a["ori_rmse_deg"], ap = a["pos_rmse_m"], bo = b["ori_rmse_deg"], bp = b["pos_rmse_m"];
    so += ao;
    sp += ap;
    co += bo;
    cp += bp;
    ms_a += ms_per_frame(a);
    ms_b += ms_per_frame(b);
    std::printf("| %d | %.3f / %.3f | %.3f / %.3f | %.2f / %.2f | %.2f / %.2f | %.2f / %.2f | [%.2f, %.2f] | %.2f / %.2f |\n",
                id, ao, ap, bo, bp, bo / ao, bp / ap, a["anees_ori"].get<double>(), a["anees_pos"].get<double>(),
                b["anees_ori"].get<double>(), b["anees_pos"].get<double>(), a["anees_bounds"][0].get<double>(),
                a["anees_bounds"][1].get<double>(), ms_per_frame(a), ms_per_frame(b));
  }
  const double R = static_cast<double>(ind.robots().size());
  std::printf("| mean | %.3f / %.3f | %.3f / %.3f | %.2f / %.2f | | | | %.2f / %.2f (%.2fx) |\n", so / R, sp / R, co / R,
              cp / R, co / so, cp / sp, ms_a / R, ms_b / R, ms_b / ms_a);
  std::printf("wall: independent %.1f s (team runner), disc_vio %.1f s (%.2fx; %d runs, this process, one thread)\n",
              t_ind, t_disc, t_disc / t_ind, runs);
  std::printf("| robot | common in / used / gated / no rows / triangulation / S failed | bottoms used / gated | CI updates per frame | mean L | "
              "mean omega_i | replies received per frame | bytes per reply | skipped absent / out of range / no clone | "
              "links per frame |\n|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& [id, T] : totals) {
    const auto& t = T.totals;
    const double updates = std::max(1, t.ci_updates);
    std::printf("| %d | %d / %d / %d / %d / %d / %d | %d / %d | %.2f | %.2f | %.4f | %.2f | %.0f | %ld / %ld / %ld | %.2f |\n", id,
                t.common_in, t.common_used, t.common_rejected_chi2, t.common_no_rows, t.common_rejected_triangulation,
                t.common_failed, t.bottom_used,
                t.bottom_rejected_chi2, t.ci_updates / std::max(1.0, static_cast<double>(T.frames)),
                t.neighbour_terms / updates, t.omega_i_sum / updates,
                static_cast<double>(t.replies) / std::max<long>(1, T.frames),
                static_cast<double>(t.reply_bytes) / std::max(1, t.replies), T.skipped_absent, T.skipped_out_of_range,
                T.skipped_no_clone, static_cast<double>(T.links) / std::max<long>(1, T.frames));
  }
  std::printf("position sigma sqrt(tr P_pp), m, mean over the run / last frame:");
  for (const auto& [id, v] : sigma_ind)
    std::printf(" robot %d independent %.3f / %.3f, disc_vio %.3f / %.3f;", id, v, sigma_ind_last[id], sigma_disc[id],
                sigma_disc_last[id]);
  std::printf("\n");
  std::printf("disc_vio update by phase, ms per robot and image: ");
  double f = 0, a = 0, c = 0, e = 0, ci = 0;
  for (const auto& [id, T] : totals) {
    f += static_cast<double>(T.frames);
    a += T.totals.ms_independent;
    c += T.totals.ms_common;
    e += T.totals.ms_ekf;
    ci += T.totals.ms_ci;
  }
  std::printf("independent rows %.3f, common systems (20)-(25) %.3f, EKF %.3f, CI (26)-(29) %.3f\n", a / f, c / f, e / f,
              ci / f);
  return 0;
}
