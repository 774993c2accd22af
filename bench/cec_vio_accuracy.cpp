// CEC-VIO against the independent MSCKF of every robot (the paper's "OpenVINS" baseline) on the same simulated
// measurements: M Monte Carlo runs of a VIO scenario from run index FIRST, per robot the time-averaged RMSE of
// orientation (deg) and position (m), the ANEES of each with its 95 % bounds, and CEC-VIO's ratio to the
// independent filter (the form of Table II of Zhu et al.). Usage: cec_vio_accuracy SCENARIO [M] [FIRST]
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/vio_sim/evaluation.hpp"
#include "coopnav/vio_sim/team.hpp"

int main(int argc, char** argv) {
  using namespace coopnav;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s SCENARIO [runs] [first run]\n", argv[0]);
    return 2;
  }
  const auto s = io::load_vio_scenario(argv[1]);
  const int runs = argc > 2 ? std::stoi(argv[2]) : 3;
  const int first = argc > 3 ? std::stoi(argv[3]) : 0;
  vio_sim::VioMonteCarlo ind(s.rpe_segments), cec(s.rpe_segments);
  double t_ind = 0, t_cec = 0;
  std::vector<std::size_t> last_factor_bytes;
  // Team time per frame by phase (ms, summed over the robots; CEC-VIO's update is the centre's), over all runs.
  struct Phases {
    double propagation = 0, update = 0, marginalization = 0;
    int runs = 0;
    void add(const std::vector<vio_sim::RunResult>& team) {
      for (const auto& r : team) {
        propagation += r.ms_propagation;
        update += r.ms_update;
        marginalization += r.ms_marginalization;
      }
      ++runs;
    }
  } ph_ind, ph_cec;
  for (int r = first; r < first + runs; ++r) {
    const auto team = vio_sim::make_team(s, static_cast<std::uint64_t>(r));
    auto t0 = std::chrono::steady_clock::now();
    const auto a = vio_sim::run_team(team);
    const double da = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    t0 = std::chrono::steady_clock::now();
    const auto b = vio_sim::run_cec_team(team);
    const double db = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    last_factor_bytes.clear();
    for (const auto& rr : b) last_factor_bytes.push_back(rr.factor_bytes_peak);
    ph_ind.add(a);
    ph_cec.add(b);
    t_ind += da;
    t_cec += db;
    for (std::size_t i = 0; i < team.members.size(); ++i) {
      ind.add(team.members[i].id, a[i], da / team.members.size());
      cec.add(team.members[i].id, b[i], db / team.members.size());
    }
    std::fprintf(stderr, "run %d: independent %.1f s, cec_vio %.1f s\n", r, da, db);
  }
  std::printf("%s, runs %d..%d\n", s.name.c_str(), first, first + runs - 1);
  std::printf("| robot | independent deg / m | cec_vio deg / m | ratio ori / pos | ANEES ori / pos independent | ANEES ori / pos cec_vio | bounds |\n|---|---|---|---|---|---|---|\n");
  double so = 0, sp = 0, co = 0, cp = 0;
  for (int id : ind.robots()) {
    const auto a = ind.summary(id), b = cec.summary(id);
    const double ao = a["ori_rmse_deg"], ap = a["pos_rmse_m"], bo = b["ori_rmse_deg"], bp = b["pos_rmse_m"];
    so += ao; sp += ap; co += bo; cp += bp;
    std::printf("| %d | %.3f / %.3f | %.3f / %.3f | %.2f / %.2f | %.2f / %.2f | %.2f / %.2f | [%.2f, %.2f] |\n", id, ao, ap,
                bo, bp, bo / ao, bp / ap, a["anees_ori"].get<double>(), a["anees_pos"].get<double>(),
                b["anees_ori"].get<double>(), b["anees_pos"].get<double>(), a["anees_bounds"][0].get<double>(),
                a["anees_bounds"][1].get<double>());
  }
  std::printf("| mean | %.3f / %.3f | %.3f / %.3f | %.2f / %.2f | | | |\n", so / ind.robots().size(), sp / ind.robots().size(),
              co / ind.robots().size(), cp / ind.robots().size(), co / so, cp / sp);
  std::printf("wall: independent %.1f s, cec_vio %.1f s (%d runs, this process, one thread)\n", t_ind, t_cec, runs);
  // Each robot's storage of cross-covariance factors: one sigma_ij per other robot, O(N) in the team size (13).
  std::printf("cec_vio factor storage per robot, peak bytes over the last run:");
  for (std::size_t i = 0; i < last_factor_bytes.size(); ++i) std::printf(" %zu", last_factor_bytes[i]);
  std::printf(" (%zu robots)\n", last_factor_bytes.size());
  for (const auto* p : {&ph_ind, &ph_cec}) {
    std::printf("%s team ms per frame: propagation+cloning %.3f, update %.3f, marginalization %.3f\n",
                p == &ph_ind ? "independent" : "cec_vio", p->propagation / p->runs, p->update / p->runs,
                p->marginalization / p->runs);
  }
  return 0;
}
