// The statistical study of Indelman et al. (IJRR 2012), section 7.2, in process (formation.hpp): Monte Carlo runs of
// the two-robot formation, robot II updated by three-view measurements with robot I's images, with the graph's
// cross-covariances and with them neglected. Per sample time: robot II's mean error, error sigma over runs and filter
// sigma (RMS of sqrt(P_ii)) per axis, robot I's error sigma, robot II's position NEES averaged over the runs with
// its two-sided 95 % chi-square bounds (3 dof, N runs). The seeds are split: parameters were chosen on the first
// part (seeds 1-50 by default), the rest (51-100) is reported separately as held out.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "coopnav/graph/formation.hpp"
#include "coopnav/stats/chi_square.hpp"

namespace {

using coopnav::graph::CrossCovarianceUse;
using coopnav::graph::FormationConfig;
using coopnav::graph::FormationRow;
using coopnav::graph::FormationRun;
using coopnav::graph::FormationSimulation;

struct Variant {
  const char* name;
  CrossCovarianceUse use;
  bool compensate;
};

std::vector<FormationRun> monte_carlo(const FormationConfig& cfg, int first, int last, double sample_every, double* seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<FormationRun> runs;
  for (int seed = first; seed <= last; ++seed)
    runs.push_back(FormationSimulation(cfg, static_cast<std::uint64_t>(seed)).run(sample_every));
  *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return runs;
}

void print_table(const std::vector<FormationRow>& rows, int first, int last, const char* what, bool velocity) {
  const int n = last - first + 1;
  const double lo = coopnav::stats::chi2_quantile(0.025, 3.0 * n) / n, hi = coopnav::stats::chi2_quantile(0.975, 3.0 * n) / n;
  std::printf("\n### %s: seeds %d-%d (%d runs)%s\n\n", what, first, last, n, velocity ? ", velocity (m/s)" : ", position (m)");
  if (!velocity) {
    std::printf("NEES: robot II position, averaged over runs; 95%% bounds [%.2f, %.2f]\n\n", lo, hi);
    std::printf("| t (s) | | mean N | mean E | mean D | sigma N | sigma E | sigma D | filt N | filt E | filt D | I sigma N | I sigma E | I sigma D | INS-only II sigma N | NEES |\n");
    std::printf("|---:|:--|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  } else {
    std::printf("| t (s) | | mean VN | mean VE | mean VD | sigma VN | sigma VE | sigma VD | filt VN | filt VE | filt VD | I sigma VN | I sigma VE | I sigma VD |\n");
    std::printf("|---:|:--|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  }
  for (const FormationRow& r : rows) {
    const char* tag = r.after_update ? "+" : " ";
    if (!velocity) {
      const bool out = r.nees_p_II < lo || r.nees_p_II > hi;
      std::printf("| %.1f | %s | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.2f%s |\n", r.time, tag,
                  r.mean_p_II.x(), r.mean_p_II.y(), r.mean_p_II.z(), r.sigma_p_II.x(), r.sigma_p_II.y(), r.sigma_p_II.z(),
                  r.filter_p_II.x(), r.filter_p_II.y(), r.filter_p_II.z(), r.sigma_p_I.x(), r.sigma_p_I.y(), r.sigma_p_I.z(),
                  r.sigma_p_ins_II.x(), r.nees_p_II, out ? " *" : "");
    } else {
      std::printf("| %.1f | %s | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f |\n", r.time, tag,
                  r.mean_v_II.x(), r.mean_v_II.y(), r.mean_v_II.z(), r.sigma_v_II.x(), r.sigma_v_II.y(), r.sigma_v_II.z(),
                  r.filter_v_II.x(), r.filter_v_II.y(), r.filter_v_II.z(), r.sigma_v_I.x(), r.sigma_v_I.y(), r.sigma_v_I.z());
    }
  }
}

constexpr double kRadToDeg = 57.29577951308232;
constexpr double kMg = 9.81e-3;

/// Section 7.3 (Figs. 13-16): the graph method and the fixed-lag centralized smoother side by side.
void print_comparison(const std::vector<FormationRow>& g, const std::vector<FormationRow>& s, int first, int last, const char* what) {
  const int n = last - first + 1;
  const double lo = coopnav::stats::chi2_quantile(0.025, 3.0 * n) / n, hi = coopnav::stats::chi2_quantile(0.975, 3.0 * n) / n;
  const auto flag = [&](double v) { return (v < lo || v > hi) ? " *" : ""; };
  std::printf("\n### %s: seeds %d-%d (%d runs). G = graph method (robot II only, (76)-(78)), S = fixed-lag smoother (61)-(63)\n\n",
              what, first, last, n);
  std::printf("Robot II position error sigma over runs (m) and position NEES (95%% bounds [%.2f, %.2f]); robot I position NEES\n\n", lo, hi);
  std::printf("| t (s) | | G sigma N | S sigma N | G sigma E | S sigma E | G sigma D | S sigma D | G filt N | S filt N | G NEES II | S NEES II | G NEES I | S NEES I |\n");
  std::printf("|---:|:--|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (std::size_t k = 0; k < g.size(); ++k) {
    const FormationRow &a = g[k], &b = s[k];
    std::printf("| %.1f | %s | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.2f%s | %.2f%s | %.2f%s | %.2f%s |\n", a.time,
                a.after_update ? "+" : " ", a.sigma_p_II.x(), b.sigma_p_II.x(), a.sigma_p_II.y(), b.sigma_p_II.y(), a.sigma_p_II.z(),
                b.sigma_p_II.z(), a.filter_p_II.x(), b.filter_p_II.x(), a.nees_p_II, flag(a.nees_p_II), b.nees_p_II, flag(b.nees_p_II),
                a.nees_p_I, flag(a.nees_p_I), b.nees_p_I, flag(b.nees_p_I));
  }
  std::printf("\nRobot II Euler-angle error sigma (deg) and accelerometer-bias error sigma (mg) over runs\n\n");
  std::printf("| t (s) | | G phi | S phi | G theta | S theta | G psi | S psi | G b_x | S b_x | G b_y | S b_y | G b_z | S b_z |\n");
  std::printf("|---:|:--|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (std::size_t k = 0; k < g.size(); ++k) {
    const FormationRow &a = g[k], &b = s[k];
    std::printf("| %.1f | %s | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f |\n", a.time,
                a.after_update ? "+" : " ", kRadToDeg * a.sigma_psi_II.x(), kRadToDeg * b.sigma_psi_II.x(),
                kRadToDeg * a.sigma_psi_II.y(), kRadToDeg * b.sigma_psi_II.y(), kRadToDeg * a.sigma_psi_II.z(),
                kRadToDeg * b.sigma_psi_II.z(), a.sigma_b_II.x() / kMg, b.sigma_b_II.x() / kMg, a.sigma_b_II.y() / kMg,
                b.sigma_b_II.y() / kMg, a.sigma_b_II.z() / kMg, b.sigma_b_II.z() / kMg);
  }
  std::printf("\nRobot I velocity error sigma over runs and filter sigma (m/s)\n\n");
  std::printf("| t (s) | | G VN | S VN | G VE | S VE | G VD | S VD | G filt VN | S filt VN | G filt VD | S filt VD |\n");
  std::printf("|---:|:--|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (std::size_t k = 0; k < g.size(); ++k) {
    const FormationRow &a = g[k], &b = s[k];
    std::printf("| %.1f | %s | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f |\n", a.time, a.after_update ? "+" : " ",
                a.sigma_v_I.x(), b.sigma_v_I.x(), a.sigma_v_I.y(), b.sigma_v_I.y(), a.sigma_v_I.z(), b.sigma_v_I.z(), a.filter_v_I.x(),
                b.filter_v_I.x(), a.filter_v_I.z(), b.filter_v_I.z());
  }
}

}  // namespace

int run_main(int argc, char** argv) {
  CLI::App app{"Indelman et al. (IJRR 2012) section 7.2: two-robot formation, three-view updates of robot II"};
  int first = 1, split = 50, last = 100;
  double sample_every = 10.0, imu_rate = 100.0;
  std::string variant = "all";
  int iterations = 1, linear = 0, window = 30;
  bool velocity = true, diagnostics = false;
  app.add_option("--first", first, "first seed")->check(CLI::PositiveNumber);
  app.add_option("--split", split, "last seed of the tuning part (the rest is reported as held out)");
  app.add_option("--last", last, "last seed")->check(CLI::PositiveNumber);
  app.add_option("--sample-every", sample_every, "s between the samples besides the updates")->check(CLI::PositiveNumber);
  app.add_option("--imu-rate", imu_rate, "Hz")->check(CLI::PositiveNumber);
  app.add_option("--variant", variant, "graph (with the bias compensation), neglect (cross-covariances neglected, with the "
                 "compensation), plain (graph, plain EKF without the compensation), smoother (section 7.3's fixed-lag centralized smoother, with the "
                 "compensation), all (the four), or compare (graph and smoother side by side, Figs. 13-16)")
      ->check(CLI::IsMember({"graph", "neglect", "plain", "smoother", "all", "compare"}));
  app.add_option("--window", window, "smoother lag w: clones kept per robot (at its image times)")->check(CLI::PositiveNumber);
  app.add_option("--iterations", iterations, "linearizations per update (1 = EKF, more = iterated)")->check(CLI::PositiveNumber);
  app.add_option("--linear-measurement", linear, "diagnostic: 2 = z by (89) at the true errors, 3 = also H, D from noise-free lines of sight")
      ->check(CLI::Range(0, 3));
  app.add_flag("!--no-velocity", velocity, "omit the velocity tables");
  app.add_flag("--diagnostics", diagnostics, "print every update of the first seed");
  CLI11_PARSE(app, argc, argv);
  if (split < first || split > last) split = last;

  FormationConfig cfg;
  cfg.imu_rate = imu_rate;
  cfg.iterations = iterations;
  cfg.linear_measurement = linear;
  cfg.smoother_window = window;
  std::printf("# Section 7.2 formation: %.0f m/s north at %.0f m, robot I %.1f s ahead, IMU %.0f Hz, %.0f s, camera f=%.0f px %dx%d, "
              "%.1f px noise, up to %d/%d/%d features N123/N23/N12\n",
              cfg.speed, cfg.altitude, cfg.lead, cfg.imu_rate, cfg.duration, cfg.camera.fx, cfg.camera.width, cfg.camera.height,
              cfg.pixel_sigma, cfg.max_in_all, cfg.max_in_23, cfg.max_in_12);
  std::printf("# schedule (t1, t2, t3):");
  for (const auto& e : cfg.schedule) std::printf(" (%.1f, %.1f, %.1f)", e.t1, e.t2, e.t3);
  std::printf("\n# '+' = just after robot II's update at that time; '*' = NEES outside its 95%% bounds\n");

  if (variant == "compare") {
    const std::pair<int, int> parts[2] = {{first, split}, {split + 1, last}};
    for (int p = 0; p < 2; ++p) {
      const auto [a, b] = parts[p];
      if (a > b) continue;
      double sg = 0.0, ss = 0.0;
      cfg.cross = CrossCovarianceUse::kGraph;
      const auto g = coopnav::graph::summarize(monte_carlo(cfg, a, b, sample_every, &sg));
      cfg.cross = CrossCovarianceUse::kFixedLagSmoother;
      const auto s = coopnav::graph::summarize(monte_carlo(cfg, a, b, sample_every, &ss));
      print_comparison(g, s, a, b, p == 0 ? "graph vs smoother, bias compensation (tuning seeds)" : "graph vs smoother, bias compensation (HELD OUT)");
      std::printf("\n(%.1f s graph, %.1f s smoother for %d runs)\n", sg, ss, b - a + 1);
    }
    return 0;
  }
  std::vector<Variant> variants;
  if (variant == "graph" || variant == "all") variants.push_back({"graph cross-covariances, bias compensation", CrossCovarianceUse::kGraph, true});
  if (variant == "neglect" || variant == "all") variants.push_back({"cross-covariances neglected, bias compensation", CrossCovarianceUse::kNeglect, true});
  if (variant == "plain" || variant == "all") variants.push_back({"graph cross-covariances, plain EKF (no compensation)", CrossCovarianceUse::kGraph, false});
  if (variant == "smoother" || variant == "all")
    variants.push_back({"fixed-lag centralized smoother, bias compensation", CrossCovarianceUse::kFixedLagSmoother, true});
  for (const Variant& var : variants) {
    cfg.cross = var.use;
    cfg.bias_compensation = var.compensate;
    const char* vname = var.name;
    if (diagnostics) {
      const FormationRun r = FormationSimulation(cfg, static_cast<std::uint64_t>(first)).run(sample_every);
      std::printf("\n## %s: the updates of seed %d (robot II error before -> after, correction K z; position m)\n\n", vname, first);
      std::printf("| t1 | t2 | t3 | N123 | N23 | N12 | before N | E | D | K z N | E | D | after N | E | D | NIS/rows |\n|");
      for (int c = 0; c < 16; ++c) std::printf("---:|");
      std::printf("\n");
      for (const auto& u : r.updates) {
        const int rows = u.n123 + u.n23 + u.n12;
        std::printf("| %.2f | %.2f | %.2f | %d | %d | %d | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.2f |\n", u.t1, u.t2, u.t3,
                    u.n123, u.n23, u.n12, u.error_before(0), u.error_before(1), u.error_before(2), u.correction(0), u.correction(1),
                    u.correction(2), u.error_after(0), u.error_after(1), u.error_after(2), u.innovation_nis / rows);
      }
    }
    const std::pair<int, int> parts[2] = {{first, split}, {split + 1, last}};
    for (int p = 0; p < 2; ++p) {
      const auto [a, b] = parts[p];
      if (a > b) continue;
      double seconds = 0.0;
      const auto rows = coopnav::graph::summarize(monte_carlo(cfg, a, b, sample_every, &seconds));
      const std::string what = std::string(vname) + (p == 0 ? " (tuning seeds)" : " (HELD OUT)");
      print_table(rows, a, b, what.c_str(), false);
      if (velocity) print_table(rows, a, b, what.c_str(), true);
      std::printf("\n(%.1f s for %d runs)\n", seconds, b - a + 1);
    }
  }
  return 0;
}

int main(int argc, char** argv) {
  try {
    return run_main(argc, argv);
  } catch (const std::exception& e) {  // e.g. a smoother lag (--window) too short for the schedule
    std::fprintf(stderr, "graph_formation: %s\n", e.what());
    return 1;
  }
}
