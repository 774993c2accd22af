// Bit-for-bit check of estimator changes (BENCHMARKS.md, "Speed changes"): runs a scenario in process with
// each algorithm and prints an FNV-1a hash of every estimate (x, P of every robot at every step, as raw
// doubles). Equal hashes before and after a change = the change altered no bit of any result.
//   estimate_digest SCENARIO.yaml [imdcl imdcl_alt ...]
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "coopnav/io/scenario.hpp"
#include "coopnav/protocol/team_runner.hpp"
#include "coopnav/sim/simulator.hpp"

namespace {
struct Fnv {
  std::uint64_t h = 1469598103934665603ull;
  void add(const double* d, std::size_t n) {
    const auto* p = reinterpret_cast<const unsigned char*>(d);
    for (std::size_t i = 0; i < n * sizeof(double); ++i) h = (h ^ p[i]) * 1099511628211ull;
  }
};
}  // namespace

int main(int argc, char** argv) {
  using namespace coopnav;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s SCENARIO [algorithm ...]\n", argv[0]);
    return 2;
  }
  std::vector<std::string> algorithms(argv + 2, argv + argc);
  if (algorithms.empty()) algorithms = {"imdcl", "imdcl_alt", "centralized", "ci"};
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
