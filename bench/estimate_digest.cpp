// Bit-for-bit check of estimator changes (BENCHMARKS.md, "Speed changes"): runs a scenario in process with
// each algorithm and prints an FNV-1a hash of every estimate (x, P of every robot at every step, as raw
// doubles). Equal hashes before and after a change = the change altered no bit of any result.
//   estimate_digest SCENARIO.yaml [imdcl imdcl_row ...]
// A VIO scenario (type: vio) runs the Monte Carlo of `coopnav mc` (independent MSCKF per robot) over runs
// 0..R-1 and hashes every frame's pose estimate and NEES and every robot's final state and covariance:
//   estimate_digest VIO_SCENARIO.yaml [R]     (R = 5 by default)
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "coopnav/io/scenario.hpp"
#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/protocol/team_runner.hpp"
#include "coopnav/sim/simulator.hpp"
#include "coopnav/vio_sim/run.hpp"
#include "coopnav/vio_sim/team.hpp"

namespace {
struct Fnv {
  std::uint64_t h = 1469598103934665603ull;
  void add(const double* d, std::size_t n) {
    const auto* p = reinterpret_cast<const unsigned char*>(d);
    for (std::size_t i = 0; i < n * sizeof(double); ++i) h = (h ^ p[i]) * 1099511628211ull;
  }
};

int vio_digest(const std::string& path, int runs) {
  using namespace coopnav;
  const auto scenario = io::load_vio_scenario(path);
  Fnv f;
  std::size_t frames = 0;
  for (int run = 0; run < runs; ++run) {
    const auto team = vio_sim::make_team(scenario, static_cast<std::uint64_t>(run));
    for (const auto& r : vio_sim::run_team(team)) {
      for (const auto& q : r.records) {
        const double v[] = {q.t, q.nees_ori, q.nees_pos, q.p_est.x(), q.p_est.y(), q.p_est.z(),
                            q.q_est.w(), q.q_est.x(), q.q_est.y(), q.q_est.z()};
        f.add(v, sizeof v / sizeof v[0]);
        ++frames;
      }
      f.add(r.final_state.P.data(), static_cast<std::size_t>(r.final_state.P.size()));
    }
  }
  std::printf("%-12s %016llx (%d runs, %zu frames)\n", "msckf", static_cast<unsigned long long>(f.h), runs, frames);
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace coopnav;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s SCENARIO [algorithm ...]\n", argv[0]);
    return 2;
  }
  if (io::is_vio_scenario(argv[1])) return vio_digest(argv[1], argc > 2 ? std::stoi(argv[2]) : 5);
  std::vector<std::string> algorithms(argv + 2, argv + argc);
  if (algorithms.empty()) algorithms = {"imdcl", "imdcl_row", "centralized", "ci"};
  const sim::Simulator sim(io::load_scenario(argv[1]));
  const auto input = protocol::simulated_run(sim, 0);
  for (const auto& name : algorithms) {
    const auto result = protocol::run_team_in_process(input, protocol::algorithm_from_string(name));
    Fnv f;
    std::size_t n = 0;
    for (const auto& [id, track] : result.robots) {
      for (const auto& e : track.estimates) {
        f.add(e.x.data(), static_cast<std::size_t>(e.x.size()));
        f.add(e.P.data(), static_cast<std::size_t>(e.P.size()));
        ++n;
      }
    }
    std::printf("%-12s %016llx (%zu estimates)\n", name.c_str(), static_cast<unsigned long long>(f.h), n);
  }
  return 0;
}
