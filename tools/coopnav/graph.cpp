// Graph scenarios (`type: graph`, io/graph_scenario.hpp: the section 7.2 formation of Indelman et al.) through the
// ordinary front end:
//   `coopnav mc S --runs M [--algorithms graph,graph_neglect,ins]`: Monte Carlo in this process (threads over runs,
//       reduced in run order), the team runner on the in-process Bus, one graph node per robot; per algorithm the
//       table of robot II's (and robot I's) errors against the filters' sigma and the position NEES (Figs. 8-12).
//   `coopnav run S [--algorithms graph]`: one coopnav-agent process per robot over Fast DDS; at the end every agent's
//       state.csv is compared, number for number, with the in-process run of the same seed, and the digests of the
//       robots' copies of the graph with each other.
// Outputs in DIR: summary.json (and, for run, the agents' files).
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include "commands.hpp"
#include "mc_output.hpp"
#include "ordered_parallel.hpp"
#include "coopnav/io/graph_scenario.hpp"
#include "coopnav/io/results.hpp"
#include "coopnav/process/launcher.hpp"
#include "coopnav/process/team_source.hpp"
#include "coopnav/protocol/algorithm.hpp"
#include "coopnav/protocol/graph_node.hpp"
#include "coopnav/protocol/graph_team.hpp"
#include "coopnav/protocol/team_runner.hpp"
#include "coopnav/stats/chi_square.hpp"
#include "progress.hpp"

namespace coopnav::cli {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using protocol::kFormationRobotI;
using protocol::kFormationRobotII;

std::vector<protocol::Algorithm> graph_algorithms(const std::string& list, const char* fallback) {
  std::vector<protocol::Algorithm> out;
  std::string valid;
  for (const auto& a : protocol::all_algorithms(protocol::Sensors::Inertial)) valid += (valid.empty() ? "" : ", ") + a.name();
  std::stringstream in(list.empty() ? std::string(fallback) : list);
  for (std::string name; std::getline(in, name, ',');) {
    const auto a = protocol::algorithm_from_string(name);
    if (a.sensors() != protocol::Sensors::Inertial)
      throw std::invalid_argument("--algorithms: '" + name + "' does not run on a graph scenario; one of: " + valid);
    out.push_back(a);
  }
  return out;
}

/// One run as the formation's samples: every `every` steps and at every step of an update of robot II.
graph::FormationRun as_formation_run(const data::RunInput& in, const protocol::TeamRunResult& r, long every) {
  std::set<long> update_steps;  // the step after the one whose broadcast asked for the views
  const auto& steps_II = in.inertial_steps.at(kFormationRobotII);
  for (std::size_t k = 0; k < steps_II.size(); ++k)
    if (!steps_II[k].requests.empty()) update_steps.insert(static_cast<long>(k) + 1);
  graph::FormationRun out;
  const std::size_t K = in.num_steps();
  for (std::size_t k = 0; k <= K; ++k) {
    const long step = static_cast<long>(k);
    if (step % every != 0 && !update_steps.count(step) && k != K) continue;
    graph::FormationSample s;
    s.time = static_cast<double>(k) * in.dt;
    s.after_update = update_steps.count(step) > 0;
    for (std::size_t i = 0; i < 2; ++i) {
      const int id = i == 0 ? kFormationRobotI : kFormationRobotII;
      const protocol::StepEstimate& e = r.robots.at(id).estimates.at(k);
      s.error[i] = graph::error_state(data::nav_state(e.x), data::nav_state(in.truth.at(id).at(k)));
      s.P[i] = e.P;
    }
    s.inertial_error_II.setZero();
    out.samples.push_back(s);
  }
  return out;
}

nlohmann::json rows_json(const std::vector<graph::FormationRow>& rows) {
  nlohmann::json j = nlohmann::json::array();
  const auto v = [](const Eigen::Vector3d& x) { return std::vector<double>{x(0), x(1), x(2)}; };
  for (const auto& r : rows) {
    j.push_back({{"t", r.time}, {"after_update", r.after_update}, {"runs", r.runs},
                 {"II_position_mean", v(r.mean_p_II)}, {"II_position_sigma", v(r.sigma_p_II)},
                 {"II_position_filter_sigma", v(r.filter_p_II)}, {"II_velocity_sigma", v(r.sigma_v_II)},
                 {"II_velocity_filter_sigma", v(r.filter_v_II)}, {"I_position_mean", v(r.mean_p_I)}, {"I_position_sigma", v(r.sigma_p_I)},
                 {"I_velocity_sigma", v(r.sigma_v_I)}, {"I_velocity_filter_sigma", v(r.filter_v_I)},
                 {"II_position_nees", r.nees_p_II}, {"I_position_nees", r.nees_p_I}});
  }
  return j;
}

void print_rows(const std::string& algorithm, const std::vector<graph::FormationRow>& rows, int runs) {
  const double lo = stats::chi2_quantile(0.025, 3 * runs) / runs, hi = stats::chi2_quantile(0.975, 3 * runs) / runs;
  std::printf("\n%s: robot II position error, m (north, east, down): Monte Carlo mean and sigma over %d runs, filter sigma;"
              " position NEES (95%% bounds [%.2f, %.2f])\n", algorithm.c_str(), runs, lo, hi);
  std::printf("%7s %1s %26s %26s %26s %8s %8s %8s\n", "t s", "", "mean", "sigma", "filter sigma", "NEES II", "NEES I",
              "I mean N");
  for (const auto& r : rows) {
    const bool out = r.nees_p_II < lo || r.nees_p_II > hi;
    std::printf("%7.1f %1s %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f %7.2f%s %8.2f %8.2f\n", r.time,
                r.after_update ? "+" : "", r.mean_p_II(0), r.mean_p_II(1), r.mean_p_II(2), r.sigma_p_II(0), r.sigma_p_II(1),
                r.sigma_p_II(2), r.filter_p_II(0), r.filter_p_II(1), r.filter_p_II(2), r.nees_p_II, out ? "!" : " ",
                r.nees_p_I, r.mean_p_I(0));
  }
  std::fflush(stdout);
}

}  // namespace

void run_graph_mc(const McOptions& o) {
  const io::GraphScenario s = io::load_graph_scenario(o.scenario);
  const auto algorithms = graph_algorithms(o.algorithms, "graph,graph_neglect,ins");
  if (o.runs < 1) throw std::invalid_argument("--runs must be >= 1");
  const fs::path out = o.out.empty() ? fs::path("runs") / ("mc_" + s.name + "_" + utc_stamp("%Y%m%d-%H%M%S")) : fs::path(o.out);
  fs::create_directories(out);
  const int jobs = o.jobs > 0 ? o.jobs : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const graph::FormationConfig cfg = process::formation_config(s);
  const long every = std::max(1L, std::lround(5.0 / s.step));
  nlohmann::json summary;
  summary["type"] = "graph";
  summary["scenario"] = io::to_json(s);
  summary["runs"] = o.runs;
  summary["seeds"] = {s.seed + o.seed_offset, s.seed + o.seed_offset + static_cast<std::uint64_t>(o.runs) - 1};
  summary["metadata"] = {{"tool", "coopnav mc"}, {"created_utc", utc_stamp("%Y-%m-%dT%H:%M:%SZ")},
                         {"optimized_build", kOptimizedBuild},
                         {"definitions", "errors: error_state(estimate, truth) of graph/inertial.hpp (estimate - truth); "
                                         "sigma: standard deviation over runs; filter sigma: RMS over runs of sqrt(P_ii); "
                                         "NEES: position, 3 dof, averaged over runs; '+': just after an update of robot II"}};
  for (const auto& algorithm : algorithms) {
    struct Outcome {
      graph::FormationRun run;
      bool digests_equal = true;
      long updates = 0, left_out = 0;
      std::map<int, double> nees, final_error, final_filter;  // per robot: time-averaged position NEES; at the end
    };
    std::map<int, double> nees, final_ms, final_filter_ms;
    std::vector<graph::FormationRun> runs;
    long unequal = 0, updates = 0;
    const auto t0 = Clock::now();
    Progress progress(static_cast<std::size_t>(o.runs));
    ordered_parallel(
        static_cast<std::size_t>(o.runs), jobs,
        [&](std::size_t i) {
          const data::RunInput in = protocol::formation_run_input(cfg, s.seed + o.seed_offset + i, s.step, s.horizon_s);
          std::map<int, std::uint64_t> digest;
          Outcome r;
          const auto result = protocol::run_team_in_process(in, algorithm, {}, [&](int id, const protocol::AgentNode& n) {
            const auto& g = dynamic_cast<const protocol::GraphNode&>(n);
            digest[id] = g.digest();
            if (id == protocol::kFormationRobotII) r.updates = g.updates_made();
          });
          for (const auto& [id, d] : digest) r.digests_equal = r.digests_equal && d == digest.begin()->second;
          for (const auto& [id, track] : result.robots) {
            double nees = 0.0;
            for (std::size_t k = 0; k < track.estimates.size(); ++k) {
              const auto& e = track.estimates[k];
              const graph::Vector15d err = graph::error_state(data::nav_state(e.x), data::nav_state(in.truth.at(id).at(k)));
              nees += err.head<3>().dot(e.P.topLeftCorner<3, 3>().ldlt().solve(err.head<3>()));
            }
            r.nees[id] = nees / static_cast<double>(track.estimates.size());
            const auto& last = track.estimates.back();
            r.final_error[id] =
                graph::error_state(data::nav_state(last.x), data::nav_state(in.truth.at(id).back())).head<3>().norm();
            r.final_filter[id] = std::sqrt(last.P.topLeftCorner<3, 3>().trace());
          }
          r.run = as_formation_run(in, result, every);
          return r;
        },
        [&](std::size_t, Outcome r) {
          runs.push_back(std::move(r.run));
          unequal += r.digests_equal ? 0 : 1;
          updates += r.updates;
          for (const auto& [id, v] : r.nees) {
            nees[id] += v / o.runs;
            final_ms[id] += r.final_error[id] * r.final_error[id] / o.runs;
            final_filter_ms[id] += r.final_filter[id] * r.final_filter[id] / o.runs;
          }
        },
        [&](std::size_t i) { return "run " + std::to_string(i); }, [&] { progress.tick(); });
    progress.finish();
    const auto rows = graph::summarize(runs);
    print_rows(algorithm.name(), rows, o.runs);
    std::printf("%s: %ld updates of robot II over %d runs; graph copies unequal at the end in %ld runs; %.2f s\n",
                algorithm.name().c_str(), updates, o.runs, unequal,
                std::chrono::duration<double>(Clock::now() - t0).count());
    nlohmann::json per_robot;
    for (const auto& [id, v] : nees) {
      std::printf("%s: robot %d: position NEES averaged over steps and runs %.2f; at the end RMS error %.1f m, filter %.1f m\n",
                  algorithm.name().c_str(), id, v, std::sqrt(final_ms[id]), std::sqrt(final_filter_ms[id]));
      per_robot[std::to_string(id)] = {{"position_nees_time_average", v}, {"final_rms_error_m", std::sqrt(final_ms[id])},
                                       {"final_filter_sigma_m", std::sqrt(final_filter_ms[id])}};
    }
    summary["algorithms"][algorithm.name()] = {{"rows", rows_json(rows)}, {"updates", updates},
                                               {"runs_with_unequal_graphs", unequal}, {"robots", per_robot}};
    if (unequal > 0) exit_status() = 1;
  }
  io::write_json_atomic(out / "summary.json", summary);
  std::printf("results in %s\n", out.string().c_str());
}

void run_graph_processes(const VioRunOptions& o) {
  const auto algorithms = graph_algorithms(o.algorithms, "graph");
  if (algorithms.size() != 1) throw std::invalid_argument("--algorithms: a graph scenario runs one algorithm at a time as processes");
  const auto algorithm = algorithms.front();
  const io::GraphScenario s = io::load_graph_scenario(o.scenario);
  const fs::path out = o.out.empty() ? fs::path("runs") / ("run_" + s.name + "_" + utc_stamp("%Y%m%d-%H%M%S")) : fs::path(o.out);
  fs::remove_all(out);
  fs::create_directories(out);
  const data::RunInput in = protocol::formation_run_input(process::formation_config(s), s.seed + o.run, s.step, s.horizon_s);
  const long steps = static_cast<long>(in.num_steps());
  process::LaunchSpec spec = scenario_launch_spec(o, algorithm.name(), out);
  for (const auto& r : in.inertial_robots) spec.robots.push_back(r.first);
  if (o.dds_loss > 0) spec.extra_agent_args = {"--dds-loss", std::to_string(o.dds_loss)};
  spdlog::info("run: graph scenario '{}', {} agent processes ({}), {} steps", s.name, spec.robots.size(), algorithm.name(), steps);
  Progress progress(static_cast<std::size_t>(std::max(1L, steps)));
  long shown = 0;
  const auto result = process::launch_team(spec, steps, [&](long k, long) {
    for (; shown < k; ++shown) progress.tick();
  });
  for (; shown < steps; ++shown) progress.tick();
  progress.finish();

  // The same run in this process, node for node on the in-process Bus.
  std::map<int, std::uint64_t> digest_in_process;
  const auto reference = protocol::run_team_in_process(in, algorithm, {}, [&](int id, const protocol::AgentNode& n) {
    digest_in_process[id] = dynamic_cast<const protocol::GraphNode&>(n).digest();
  });
  nlohmann::json summary;
  summary["type"] = "graph";
  summary["algorithm"] = algorithm.name();
  summary["scenario"] = io::to_json(s);
  summary["run"] = o.run;
  summary["wall_time_s"] = result.wall_s;
  bool ok = result.ok();
  for (const auto& p : result.processes) {
    summary["processes"][p.name] = {{"exit_code", p.exit_code}, {"wall_time_s", p.wall_s}};
    if (p.exit_code != 0) spdlog::error("{} exited with {} (see {})", p.name, p.exit_code, (out / p.name / "stderr.log").string());
  }
  std::set<std::string> digests;
  for (int id : spec.robots) {
    nlohmann::json a;
    try {
      // state.csv: t, step, 15 numbers of the solution, 225 of the covariance, each printed to 17 digits.
      std::ifstream f(io::agent_dir(out, id) / "state.csv");
      std::string line;
      std::getline(f, line);  // header
      long lines = 0, differing = 0;
      double max_diff = 0.0;
      for (; std::getline(f, line); ++lines) {
        std::stringstream ls(line);
        std::string cell;
        std::vector<double> v;
        while (std::getline(ls, cell, ',')) v.push_back(std::stod(cell));
        if (v.size() != 2 + 15 + 225) throw std::runtime_error("state.csv line " + std::to_string(lines + 2) + " has " + std::to_string(v.size()) + " fields");
        const auto& e = reference.robots.at(id).estimates.at(static_cast<std::size_t>(v[1]));
        bool same = true;
        for (int k = 0; k < 15; ++k) {
          max_diff = std::max(max_diff, std::abs(v[2 + static_cast<std::size_t>(k)] - e.x(k)));
          same = same && v[2 + static_cast<std::size_t>(k)] == e.x(k);
        }
        for (int k = 0; k < 225; ++k) same = same && v[17 + static_cast<std::size_t>(k)] == e.P(k / 15, k % 15);
        differing += same ? 0 : 1;
      }
      std::ifstream g(io::agent_dir(out, id) / "graph.json");
      const nlohmann::json gj = nlohmann::json::parse(g);
      digests.insert(gj.at("digest").get<std::string>());
      a = {{"steps", lines}, {"steps_differing_from_in_process", differing}, {"max_abs_difference", max_diff},
           {"graph", gj}, {"digest_equals_in_process", gj.at("digest").get<std::string>() == std::to_string(digest_in_process.at(id))}};
      std::printf("agent %d: %ld steps, %ld differ from the in-process run (max |dx| %.3g); graph digest %s (%s the in-process "
                  "run's); %ld updates made, %ld partners left out\n",
                  id, lines, differing, max_diff, gj.at("digest").get<std::string>().c_str(),
                  a["digest_equals_in_process"].get<bool>() ? "=" : "!=", gj.at("updates_made").get<long>(),
                  gj.at("partners_left_out").get<long>());
      ok = ok && differing == 0 && lines == steps + 1;
    } catch (const std::exception& e) {
      spdlog::error("agent {}: {}", id, e.what());
      ok = false;
    }
    summary["agents"][std::to_string(id)] = a;
  }
  summary["graph_copies_equal"] = digests.size() == 1;
  std::printf("graph copies of the %zu robots: %s\n", spec.robots.size(), digests.size() == 1 ? "equal" : "DIFFERENT");
  ok = ok && digests.size() == 1;
  summary["ok"] = ok;
  io::write_json_atomic(out / "summary.json", summary);
  std::printf("results in %s\n", out.string().c_str());
  if (!ok) exit_status() = 1;
}

}  // namespace coopnav::cli
