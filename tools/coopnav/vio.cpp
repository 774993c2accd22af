// VIO scenarios (`type: vio`, io/vio_scenario.hpp) through the ordinary front end:
//   `coopnav mc S --runs M`: Monte Carlo in this process (threads over runs, reduced in run order, so the numbers do
//       not depend on --jobs): the team runner on the in-process Bus, one "msckf" node per robot (no cooperation:
//       the paper's "OpenVINS" baseline).
//       With `simulation: measurements: rendered` every run's frames are rendered and tracked first
//       (rendered_vio/rendered_measurements.hpp).
//   `coopnav run S`: one coopnav-agent process per robot, the same node on the DDS Bus, each agent building the
//       same world and keeping its own robot's frames; their vio.csv files are evaluated here with the same code.
// Outputs in DIR: summary.json, timeseries_msckf.csv, plots (tools/plot/plot_vio.py) and a table on stdout.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <thread>

#include "commands.hpp"
#include "mc_output.hpp"
#include "ordered_parallel.hpp"
#include "coopnav/io/results.hpp"
#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/process/launcher.hpp"
#include "coopnav/protocol/algorithm.hpp"
#include "coopnav/rendered_vio/rendered_measurements.hpp"
#include "coopnav/vio_sim/evaluation.hpp"
#include "coopnav/vio_sim/team.hpp"
#include "progress.hpp"

namespace coopnav::cli {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

/// The one visual-inertial algorithm of --algorithms (default msckf, the independent filter).
protocol::Algorithm vio_algorithm(const std::string& list) {
  if (list.empty()) return protocol::algorithm("msckf");
  std::string valid;
  for (const auto& a : protocol::all_algorithms(protocol::Sensors::VisualInertial)) valid += (valid.empty() ? "" : ", ") + a.name();
  if (list.find(',') != std::string::npos)
    throw std::invalid_argument("--algorithms: a VIO scenario runs one algorithm at a time (" + valid + "); got '" + list + "'");
  const auto a = protocol::algorithm_from_string(list);
  if (a.sensors() != protocol::Sensors::VisualInertial)
    throw std::invalid_argument("--algorithms: '" + list + "' is a planar algorithm; a VIO scenario runs one of: " + valid);
  return a;
}

struct RobotOutcome {
  vio_sim::RunResult result;
  double seconds = 0.0;
};
using RunOutcome = std::map<int, RobotOutcome>;

void write_robot_files(const fs::path& run_dir, int id, const vio_sim::RunResult& r) {
  const fs::path dir = io::agent_dir(run_dir, id);
  fs::create_directories(dir);
  io::TumWriter est(dir / "estimate.tum"), truth(dir / "truth.tum");
  for (const auto& q : r.records) {
    est.write_pose3(q.t, q.p_est, q.q_est);
    truth.write_pose3(q.t, q.p_true, q.q_true);
  }
  vio_sim::write_records_csv(dir / "vio.csv", r.records);
}

RunOutcome run_once(const io::VioScenario& s, std::uint64_t run, const fs::path& save_dir, protocol::Algorithm algorithm) {
  auto t0 = Clock::now();
  // `simulation: measurements: rendered`: the front end's tracks on rendered images replace the ideal observations.
  const vio_sim::VioTeam team = rendered_vio::make_scenario_team(s, run);
  const double sim_s = std::chrono::duration<double>(Clock::now() - t0).count() / static_cast<double>(team.sims.size());
  t0 = Clock::now();
  // The team runner, one node per robot (+ a centre), as the processes run them.
  auto results = vio_sim::run_team(team, algorithm.name());
  const double run_s = std::chrono::duration<double>(Clock::now() - t0).count() / static_cast<double>(team.sims.size());
  RunOutcome out;
  for (std::size_t i = 0; i < team.sims.size(); ++i) {
    RobotOutcome o{std::move(results[i]), sim_s + run_s};
    if (!save_dir.empty()) write_robot_files(save_dir, team.members[i].id, o.result);
    out.emplace(team.members[i].id, std::move(o));
  }
  return out;
}

void print_table(const nlohmann::json& summary) {
  std::printf("%-6s %5s %9s %9s %10s %10s %19s %9s %9s %9s %8s\n", "robot", "runs", "ori deg", "pos m", "NEES ori",
              "NEES pos", "95% bounds", "ms prop", "ms upd", "ms marg", "RT x");
  for (const auto& [id, r] : summary.at("robots").items()) {
    const auto& ms = r.at("ms_per_frame");
    std::printf("%-6s %5d %9.3f %9.3f %9.2f%s %9.2f%s [%6.3f, %6.3f] %9.3f %9.3f %9.3f %8.1f\n", id.c_str(),
                r.at("runs").get<int>(), r.at("ori_rmse_deg").get<double>(), r.at("pos_rmse_m").get<double>(),
                r.at("anees_ori").get<double>(), r.at("anees_ori_inside").get<bool>() ? " " : "!",
                r.at("anees_pos").get<double>(), r.at("anees_pos_inside").get<bool>() ? " " : "!",
                r.at("anees_bounds")[0].get<double>(), r.at("anees_bounds")[1].get<double>(),
                ms.at("propagation").get<double>(), ms.at("update").get<double>(),
                ms.at("marginalization").get<double>(), r.at("real_time_factor_estimator").get<double>());
    for (const auto& e : r.at("rpe")) {
      std::printf("         RPE %5.1f m: %6zu segments, translation median %.3f m, rotation median %.3f deg\n",
                  e.at("length_m").get<double>(), e.at("segments").get<std::size_t>(),
                  e.at("translation_m").at("median").get<double>(), e.at("rotation_deg").at("median").get<double>());
    }
  }
  std::fflush(stdout);
}

void finish(const fs::path& out, nlohmann::json& summary, const vio_sim::VioMonteCarlo& mc, bool plots) {
  for (int id : mc.robots()) summary["robots"][std::to_string(id)] = mc.summary(id);
  const std::string series = "timeseries_" + summary.at("algorithm").get<std::string>() + ".csv";
  summary["timeseries"] = series;
  mc.write_timeseries(out / series);
  io::write_json_atomic(out / "summary.json", summary);
  print_table(summary);
  if (plots) plot_and_list(out, "plot_vio.py", summary);
  std::printf("results in %s\n", out.string().c_str());
}

nlohmann::json summary_head(const io::VioScenario& s, const char* tool, protocol::Algorithm algorithm) {
  nlohmann::json j;
  j["type"] = "vio";
  j["algorithm"] = algorithm.name();
  j["scenario"] = io::to_json(s);
  j["metadata"] = {{"tool", tool},
                   {"created_utc", utc_stamp("%Y-%m-%dT%H:%M:%SZ")},
                   {"optimized_build", kOptimizedBuild},
                   {"definitions",
                    "ori/pos_rmse: time average of the RMSE over runs per frame (Table II); *_rms_all: RMS over all "
                    "runs and frames; anees_*: mean over frames of the average NEES over runs (3 dof), bounds "
                    "chi2_{3M}(0.025)/M, chi2_{3M}(0.975)/M; orientation error R_true = Exp(-dtheta) R_est (JPL, IMU "
                    "frame); RPE: E = dT_true^-1 dT_est over segments of the given length along the truth"}};
  return j;
}

}  // namespace

void run_vio_mc(const McOptions& o) {
  const auto algorithm = vio_algorithm(o.algorithms);
  if (o.runs < 1) throw std::invalid_argument("--runs must be >= 1");
  if (o.save_run >= o.runs) throw std::invalid_argument("--save-run must be < --runs");
  io::VioScenario s = io::load_vio_scenario(o.scenario);
  if (!o.robots.empty()) {
    std::vector<io::VioRobotConfig> kept;
    for (const auto& r : s.robots)
      if (std::find(o.robots.begin(), o.robots.end(), r.id) != o.robots.end()) kept.push_back(r);
    if (kept.size() != o.robots.size()) throw std::invalid_argument("--robots: an id is not in the scenario");
    s.robots = kept;
  }
  const int jobs = o.jobs > 0 ? o.jobs : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const fs::path out = o.out.empty() ? fs::path("runs") / ("mc_" + s.name + "_" + utc_stamp("%Y%m%d-%H%M%S")) : fs::path(o.out);
  fs::create_directories(out);
  spdlog::info("mc: {} runs of VIO scenario '{}' ({} robots) on {} threads -> {}", o.runs, s.name, s.robots.size(),
               jobs, out.string());
  vio_sim::VioMonteCarlo mc(s.rpe_segments);
  const std::size_t total = static_cast<std::size_t>(o.runs);
  Progress progress(total);
  const auto start = Clock::now();
  ordered_parallel(
      total, jobs,
      [&](std::size_t i) {
        const std::uint64_t run = o.seed_offset + i;
        const fs::path save = static_cast<int>(i) == o.save_run ? out / ("run_" + std::to_string(run)) : fs::path();
        return run_once(s, run, save, algorithm);
      },
      [&](std::size_t, const RunOutcome& r) {
        for (const auto& [id, ro] : r) mc.add(id, ro.result, ro.seconds);
      },
      [&](std::size_t i) { return "run " + std::to_string(o.seed_offset + i); },
      [&] { progress.tick(); });
  progress.finish();
  nlohmann::json summary = summary_head(s, "coopnav mc", algorithm);
  summary["runs"] = o.runs;
  summary["seed_offset"] = o.seed_offset;
  summary["jobs"] = jobs;
  summary["wall_time_s"] = std::chrono::duration<double>(Clock::now() - start).count();
  finish(out, summary, mc, o.plots);
}

process::LaunchSpec scenario_launch_spec(const VioRunOptions& o, const std::string& algorithm, const fs::path& out) {
  process::LaunchSpec spec;
  spec.bin_dir = process::executable_dir();
  spec.scenario = fs::absolute(o.scenario);
  spec.algorithm = algorithm;
  spec.out_dir = out;
  spec.qos = o.qos;
  spec.domain = 0;
  spec.run = o.run;
  spec.pace = o.pace;
  spec.log_level = o.log_level;
  spec.timeout = std::chrono::seconds(o.timeout_s);
  return spec;
}

void run_vio_processes(const VioRunOptions& o) {
  const auto algorithm = vio_algorithm(o.algorithms);
  const io::VioScenario s = io::load_vio_scenario(o.scenario);
  if (s.measurements != "ideal")
    throw std::invalid_argument(o.scenario + ": 'measurements: " + s.measurements +
                                "' runs in process only: use coopnav mc (the agents build ideal measurements)");
  const fs::path out = o.out.empty() ? fs::path("runs") / ("run_" + s.name + "_" + utc_stamp("%Y%m%d-%H%M%S")) : fs::path(o.out);
  fs::remove_all(out);
  fs::create_directories(out);
  // The number of frames, for the progress bar (the agents build the same world).
  const auto team = vio_sim::make_team(s, o.run);
  long frames = 0;
  for (const auto& sim : team.sims) frames = std::max(frames, static_cast<long>(sim.frames().size()));
  process::LaunchSpec spec = scenario_launch_spec(o, algorithm.name(), out);
  spec.fusion_center = protocol::needs_fusion_center(algorithm) && o.centre_on == 0;
  if (o.centre_on != 0) {
    const auto ids = s.robot_ids();
    if (std::find(ids.begin(), ids.end(), o.centre_on) == ids.end())
      throw std::invalid_argument("--centre-on " + std::to_string(o.centre_on) + ": no such robot in the scenario");
    spec.extra_agent_args = {"--centre-on", std::to_string(o.centre_on)};
  }
  if (o.dds_loss > 0) {
    for (auto* args : {&spec.extra_agent_args, &spec.center_args})
      args->insert(args->end(), {"--dds-loss", std::to_string(o.dds_loss)});
  }
  spec.robots = s.robot_ids();
  spdlog::info("run: VIO scenario '{}', {} agent processes ({}){}, {} frames", s.name, spec.robots.size(),
               algorithm.name(),
               spec.fusion_center ? " and the centre (fusion-center process)"
               : o.centre_on      ? " (the centre in agent " + std::to_string(o.centre_on) + "'s process)"
                                  : std::string(),
               frames);
  Progress progress(static_cast<std::size_t>(std::max(1L, frames)));
  long shown = 0;
  const auto result = process::launch_team(spec, frames, [&](long k, long) {
    for (; shown < k; ++shown) progress.tick();
  });
  for (; shown < frames; ++shown) progress.tick();
  progress.finish();
  vio_sim::VioMonteCarlo mc(s.rpe_segments);
  nlohmann::json summary = summary_head(s, "coopnav run", algorithm);
  summary["runs"] = 1;
  summary["run"] = o.run;
  summary["wall_time_s"] = result.wall_s;
  summary["ok"] = result.ok();
  bool ok = result.ok();
  for (const auto& p : result.processes) {
    summary["processes"][p.name] = {{"exit_code", p.exit_code}, {"wall_time_s", p.wall_s}};
    if (p.exit_code != 0) spdlog::error("{} exited with {} (see {})", p.name, p.exit_code, (out / p.name / "stderr.log").string());
  }
  for (int id : s.robot_ids()) {
    const fs::path csv = io::agent_dir(out, id) / "vio.csv";
    try {
      double wall = 0;
      if (auto it = summary["processes"].find("agent_" + std::to_string(id)); it != summary["processes"].end())
        wall = (*it)["wall_time_s"].get<double>();
      mc.add(id, vio_sim::RunResult{vio_sim::read_records_csv(csv), 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, team.members.front().initial}, wall);
    } catch (const std::exception& e) {
      spdlog::error("agent {}: {}", id, e.what());
      ok = false;
    }
  }
  summary["ok"] = ok;
  finish(out, summary, mc, o.plots);
  if (!ok) exit_status() = 1;
}

}  // namespace coopnav::cli
