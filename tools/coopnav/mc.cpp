// `coopnav mc SCENARIO --runs M`: Monte Carlo of every algorithm in this process, through the in-process Bus and
// the same protocol nodes the agent processes use (protocol/team_runner.hpp).
//
// Run r of every algorithm uses the noise streams of run (seed_offset + r) (sim::StreamOptions::run), on the
// world fixed by the scenario seed, as Kia et al. average 50 runs for Fig. 7. Runs execute on --jobs threads;
// results are reduced strictly in (run, algorithm) order, so every number is independent of the thread count.
//
// Outputs in DIR: summary.json, timeseries_<alg>.csv, plots (tools/plot/plot_mc.py), and a table on stdout.
//   ANEES_k = 1/M sum_r e_r,k^T P_r,k^-1 e_r,k (pose, dof 3), bounds chi2_{3M}(0.025)/M, chi2_{3M}(0.975)/M
//   (eval::anees_bounds); the whole-run ANEES is the mean of ANEES_k over the steps.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "commands.hpp"
#include "mc_output.hpp"
#include "ordered_parallel.hpp"
#include "progress.hpp"
#include "coopnav/eval/metrics.hpp"
#include "coopnav/eval_run/run_dir.hpp"
#include "coopnav/io/results.hpp"
#include "coopnav/io/scenario.hpp"
#include "coopnav/io/graph_scenario.hpp"
#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/models/measurement_model.hpp"
#include "coopnav/protocol/team_runner.hpp"
#include "coopnav/sim/simulator.hpp"

namespace coopnav::cli {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr double kRad2Deg = 180.0 / 3.14159265358979323846;

// ---- one run, reduced to what the statistics need --------------------------------------------------------------

struct RobotRun {
  std::vector<long> step;
  std::vector<double> t;
  std::vector<Eigen::Vector3d> error;   // truth - estimate (x, y, heading rad)
  std::vector<Eigen::Vector3d> p_diag;  // diag of the pose block of P
  std::vector<double> nees;
};

struct RunOutcome {
  std::map<int, RobotRun> robots;
  std::map<int, transport::TrafficCounter> sent, received;
  transport::TrafficCounter center_sent;
  long gate_rejections = 0;
  std::size_t rejected_messages = 0;
  double seconds = 0.0;
};

/// The result files of one run, as an agent process writes them (io/results.hpp), for `coopnav eval`.
void write_run_dir(const fs::path& dir, const protocol::RunInput& input, const protocol::TeamRunResult& result) {
  for (const auto& [id, track] : result.robots) {
    if (track.estimates.empty()) continue;
    const int n = static_cast<int>(track.estimates.front().x.size());
    io::AgentFiles files(dir, id, n, true);
    const auto& truth = input.truth.at(id);
    for (const auto& e : track.estimates) {
      files.truth->write_pose2(e.t, truth.at(static_cast<std::size_t>(e.step)).head<3>());  // first: as the agents
      files.estimate.write_pose2(e.t, e.x.head<3>());
      files.state.write(e.t, e.step, e.x, e.P);
    }
  }
}

RunOutcome run_one(const sim::Simulator& sim, protocol::Algorithm alg, std::uint64_t run, const fs::path& save_dir) {
  const auto t0 = Clock::now();
  const auto input = protocol::simulated_run(sim, run);
  const auto result = protocol::run_team_in_process(input, alg);
  if (!save_dir.empty()) write_run_dir(save_dir, input, result);
  RunOutcome out;
  for (const auto& [id, track] : result.robots) {
    const auto& truth = input.truth.at(id);
    RobotRun& rr = out.robots[id];
    for (const auto& e : track.estimates) {
      const auto& xt = truth.at(static_cast<std::size_t>(e.step));
      const Eigen::Vector3d err = eval::planar_pose_error(xt, e.x);
      const Eigen::Matrix3d P = e.P.topLeftCorner<3, 3>();
      rr.step.push_back(e.step);
      rr.t.push_back(e.t);
      rr.error.push_back(err);
      rr.p_diag.push_back(P.diagonal());
      rr.nees.push_back(eval::nees(err, P));
    }
  }
  out.sent = result.sent;
  out.received = result.received;
  out.center_sent = result.center_sent;
  out.gate_rejections = result.gate_rejections;
  out.rejected_messages = result.rejected_messages;
  out.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return out;
}

// ---- accumulation over runs (in run order) ---------------------------------------------------------------------

struct RobotAccumulator {
  explicit RobotAccumulator(std::size_t steps)
      : n(steps, 0), t(steps, 0.0), sum_error(steps, Eigen::Vector3d::Zero()), sum_p(steps, Eigen::Vector3d::Zero()),
        sum_pos2(steps, 0.0), sum_head2(steps, 0.0), sum_nees(steps, 0.0),
        first_error(steps, Eigen::Vector3d::Constant(NAN)), first_p(steps, Eigen::Vector3d::Constant(NAN)) {}
  std::vector<std::size_t> n;
  std::vector<double> t;
  std::vector<Eigen::Vector3d> sum_error, sum_p;
  std::vector<double> sum_pos2, sum_head2, sum_nees;
  std::vector<Eigen::Vector3d> first_error, first_p;  // the first run: one realization, as in Kia Fig. 3
  double messages = 0, bytes = 0, messages_received = 0, bytes_received = 0, steps_taken = 0;
};

struct AlgorithmAccumulator {
  std::map<int, RobotAccumulator> robots;
  int runs = 0;
  double gate_rejections = 0, rejected_messages = 0, center_messages = 0, center_bytes = 0, seconds = 0;
};

void accumulate(AlgorithmAccumulator& acc, const RunOutcome& r, std::size_t steps) {
  const bool first = acc.runs == 0;
  ++acc.runs;
  for (const auto& [id, rr] : r.robots) {
    auto it = acc.robots.try_emplace(id, steps).first;
    RobotAccumulator& a = it->second;
    for (std::size_t i = 0; i < rr.step.size(); ++i) {
      const auto k = static_cast<std::size_t>(rr.step[i]);
      const Eigen::Vector3d& e = rr.error[i];
      a.n[k] += 1;
      a.t[k] = rr.t[i];
      a.sum_error[k] += e;
      a.sum_p[k] += rr.p_diag[i];
      a.sum_pos2[k] += e.head<2>().squaredNorm();
      a.sum_head2[k] += e(2) * e(2);
      a.sum_nees[k] += rr.nees[i];
      if (first) {
        a.first_error[k] = e;
        a.first_p[k] = rr.p_diag[i];
      }
    }
    a.steps_taken += rr.step.empty() ? 0.0 : static_cast<double>(rr.step.size() - 1);  // steps after step 0
    if (auto s = r.sent.find(id); s != r.sent.end()) {
      a.messages += static_cast<double>(s->second.messages);
      a.bytes += static_cast<double>(s->second.bytes);
    }
    if (auto s = r.received.find(id); s != r.received.end()) {
      a.messages_received += static_cast<double>(s->second.messages);
      a.bytes_received += static_cast<double>(s->second.bytes);
    }
  }
  acc.gate_rejections += static_cast<double>(r.gate_rejections);
  acc.rejected_messages += static_cast<double>(r.rejected_messages);
  acc.center_messages += static_cast<double>(r.center_sent.messages);
  acc.center_bytes += static_cast<double>(r.center_sent.bytes);
  acc.seconds += r.seconds;
}

// ---- helpers ----------------------------------------------------------------------------------------------------

std::vector<protocol::Algorithm> parse_algorithms(const std::string& list) {
  if (list.empty()) return protocol::all_algorithms();
  std::vector<protocol::Algorithm> out;
  std::stringstream ss(list);
  for (std::string name; std::getline(ss, name, ',');) {
    if (name.empty()) continue;
    const auto a = protocol::algorithm_from_string(name);  // throws, naming the valid names
    for (auto b : out)
      if (b == a) throw std::invalid_argument("--algorithms: '" + name + "' given twice");
    out.push_back(a);
  }
  if (out.empty()) throw std::invalid_argument("--algorithms: empty list");
  return out;
}

double ratio(double a, double b) { return b > 0 ? a / b : 0.0; }

void write_timeseries(const fs::path& path, const AlgorithmAccumulator& acc) {
  io::LineFile f(path);
  f.write_line(
      "step,t,robot,runs,mean_err_x,mean_err_y,mean_err_heading_deg,sigma3_x,sigma3_y,sigma3_heading_deg,pos_rmse,"
      "heading_rmse_deg,anees,first_err_x,first_err_y,first_err_heading_deg,first_sigma3_x,first_sigma3_y,"
      "first_sigma3_heading_deg");
  const std::size_t steps = acc.robots.empty() ? 0 : acc.robots.begin()->second.n.size();
  const auto g = [](double v) { return io::format17(v); };
  for (std::size_t k = 0; k < steps; ++k) {
    for (const auto& [id, a] : acc.robots) {
      if (!a.n[k]) continue;
      const double n = static_cast<double>(a.n[k]);
      const Eigen::Vector3d me = a.sum_error[k] / n;
      const Eigen::Vector3d s3 = 3.0 * (a.sum_p[k] / n).cwiseSqrt();
      const Eigen::Vector3d fe = a.first_error[k];
      const Eigen::Vector3d f3 = 3.0 * a.first_p[k].cwiseSqrt();
      f.write_line(std::to_string(k) + "," + g(a.t[k]) + "," + std::to_string(id) + "," + std::to_string(a.n[k]) + "," +
                   g(me(0)) + "," + g(me(1)) + "," + g(me(2) * kRad2Deg) + "," + g(s3(0)) + "," + g(s3(1)) + "," +
                   g(s3(2) * kRad2Deg) + "," + g(std::sqrt(a.sum_pos2[k] / n)) + "," +
                   g(std::sqrt(a.sum_head2[k] / n) * kRad2Deg) + "," + g(a.sum_nees[k] / n) + "," + g(fe(0)) + "," +
                   g(fe(1)) + "," + g(fe(2) * kRad2Deg) + "," + g(f3(0)) + "," + g(f3(1)) + "," + g(f3(2) * kRad2Deg));
    }
  }
}

nlohmann::json robot_summary(const RobotAccumulator& a, int runs, const eval::ChiSquareBounds& bounds) {
  double pos2 = 0, head2 = 0, nees_steps = 0;
  std::size_t samples = 0, steps = 0, inside = 0;
  for (std::size_t k = 0; k < a.n.size(); ++k) {
    if (!a.n[k]) continue;
    pos2 += a.sum_pos2[k];
    head2 += a.sum_head2[k];
    samples += a.n[k];
    const double anees = a.sum_nees[k] / static_cast<double>(a.n[k]);
    nees_steps += anees;
    ++steps;
    if (bounds.contains(anees)) ++inside;
  }
  nlohmann::json j;
  j["steps"] = steps;
  j["position_rmse_m"] = samples ? std::sqrt(pos2 / static_cast<double>(samples)) : 0.0;
  j["heading_rmse_deg"] = samples ? std::sqrt(head2 / static_cast<double>(samples)) * kRad2Deg : 0.0;
  j["anees"] = steps ? nees_steps / static_cast<double>(steps) : 0.0;
  j["anees_bounds"] = {bounds.lower, bounds.upper};
  j["anees_inside"] = bounds.contains(j["anees"].get<double>());
  j["anees_inside_fraction"] = steps ? static_cast<double>(inside) / static_cast<double>(steps) : 0.0;
  j["messages_sent_per_run"] = a.messages / runs;
  j["bytes_sent_per_run"] = a.bytes / runs;
  j["messages_sent_per_step"] = ratio(a.messages, a.steps_taken);
  j["bytes_sent_per_step"] = ratio(a.bytes, a.steps_taken);
  j["messages_received_per_run"] = a.messages_received / runs;
  j["bytes_received_per_run"] = a.bytes_received / runs;
  return j;
}

nlohmann::json scenario_json(const sim::Simulator& sim, const std::string& path) {
  const auto& s = sim.scenario();
  nlohmann::json j;
  j["name"] = s.name;
  j["file"] = fs::absolute(path).lexically_normal().string();
  j["seed"] = s.seed;
  j["dt"] = s.dt;
  j["duration"] = s.duration;
  j["steps"] = s.num_steps;
  j["initial_estimate"] = s.initial_estimate;
  j["robots"] = sim.robot_ids();
  j["schedule"] = nlohmann::json::array();
  for (const auto& e : s.schedule) {
    nlohmann::json w{{"observer", e.observer}, {"kind", models::to_string(e.kind)}, {"targets", e.targets},
                     {"from", e.from}, {"to", std::isfinite(e.to) ? nlohmann::json(e.to) : nlohmann::json(nullptr)}};
    if (e.alternate_every) w["alternate_every"] = *e.alternate_every;
    j["schedule"].push_back(w);
  }
  return j;
}

void print_mc_table(const nlohmann::json& summary) {
  std::printf("%-15s %-5s %13s %16s %9s %19s %8s %14s %15s\n", "algorithm", "robot", "pos RMSE [m]",
              "head RMSE [deg]", "ANEES", "95% bounds", "in [%]", "msgs/agent/step", "bytes/agent/step");
  for (const auto& name : summary.at("algorithms")) {
    const auto& a = summary.at("results").at(name.get<std::string>());
    for (const auto& [id, r] : a.at("robots").items()) {
      std::printf("%-15s %-5s %13.4f %16.3f %9.3f %s[%6.3f, %6.3f] %8.1f %14.2f %15.1f\n",
                  name.get<std::string>().c_str(), id.c_str(), r.at("position_rmse_m").get<double>(),
                  r.at("heading_rmse_deg").get<double>(), r.at("anees").get<double>(),
                  r.at("anees_inside").get<bool>() ? " " : "!", r.at("anees_bounds")[0].get<double>(),
                  r.at("anees_bounds")[1].get<double>(), 100.0 * r.at("anees_inside_fraction").get<double>(),
                  r.at("messages_sent_per_step").get<double>(), r.at("bytes_sent_per_step").get<double>());
    }
  }
  std::printf("%d runs x %zu algorithms on %d threads: wall time %.2f s\n", summary.at("runs").get<int>(),
              summary.at("algorithms").size(), summary.at("jobs").get<int>(), summary.at("wall_time_s").get<double>());
  std::fflush(stdout);
}

void run_mc(const McOptions& o) {
  if (io::is_vio_scenario(o.scenario)) {
    run_vio_mc(o);
    return;
  }
  if (io::is_graph_scenario(o.scenario)) {
    run_graph_mc(o);
    return;
  }
  const auto algorithms = parse_algorithms(o.algorithms);
  if (o.runs < 1) throw std::invalid_argument("--runs must be >= 1");
  if (o.save_run >= o.runs) throw std::invalid_argument("--save-run must be < --runs");
  const sim::Simulator sim(io::load_scenario(o.scenario));
  const int jobs = o.jobs > 0 ? o.jobs : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const fs::path out = o.out.empty() ? fs::path("runs") / ("mc_" + sim.scenario().name + "_" + utc_stamp("%Y%m%d-%H%M%S"))
                                     : fs::path(o.out);
  fs::create_directories(out);
  const std::size_t steps = static_cast<std::size_t>(sim.num_steps()) + 1;
  const std::size_t nalg = algorithms.size();
  const std::size_t total = static_cast<std::size_t>(o.runs) * nalg;
  spdlog::info("mc: {} runs x {} algorithms of '{}' on {} threads -> {}", o.runs, nalg, sim.scenario().name, jobs,
               out.string());

  // Task i = (run i / nalg, algorithm i % nalg). Workers take tasks in order; finished outcomes are reduced in
  // task order (a small reorder buffer), so the sums never depend on which thread finished first.
  std::vector<AlgorithmAccumulator> acc(nalg);
  Progress progress(total);
  const auto start = Clock::now();
  ordered_parallel(
      total, jobs,
      [&](std::size_t i) {
        const auto alg = algorithms[i % nalg];
        const std::uint64_t run = o.seed_offset + i / nalg;
        const fs::path save_dir = static_cast<int>(i / nalg) == o.save_run
                                      ? out / ("run_" + std::to_string(run)) / protocol::to_string(alg)
                                      : fs::path();
        return run_one(sim, alg, run, save_dir);
      },
      [&](std::size_t i, const RunOutcome& r) { accumulate(acc[i % nalg], r, steps); },
      [&](std::size_t i) {
        return std::string(protocol::to_string(algorithms[i % nalg])) + ", run " + std::to_string(o.seed_offset + i / nalg);
      },
      [&] { progress.tick(); });
  progress.finish();
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();

  const auto bounds = eval::anees_bounds(3, o.runs);
  nlohmann::json summary;
  summary["scenario"] = scenario_json(sim, o.scenario);
  summary["runs"] = o.runs;
  summary["seed_offset"] = o.seed_offset;
  summary["jobs"] = jobs;
  summary["wall_time_s"] = wall;
  summary["algorithms"] = nlohmann::json::array();
  summary["nees"] = {{"dof", 3},
                     {"confidence", 0.95},
                     {"bounds", {bounds.lower, bounds.upper}},
                     {"definition", "ANEES_k = mean over runs of e^T P^-1 e (pose); bounds chi2_{3M}(0.025)/M, "
                                    "chi2_{3M}(0.975)/M; whole-run anees = mean of ANEES_k over steps"}};
  summary["metadata"] = {{"tool", "coopnav mc"},
                         {"created_utc", utc_stamp("%Y-%m-%dT%H:%M:%SZ")},
                         {"hardware_threads", std::thread::hardware_concurrency()},
                         {"optimized_build", kOptimizedBuild},
                         {"error_convention", "truth - estimate, heading wrapped"},
                         {"runs_used", "noise streams seed_offset .. seed_offset + runs - 1 on the scenario's world"}};
  for (std::size_t a = 0; a < nalg; ++a) {
    const std::string name = protocol::to_string(algorithms[a]);
    summary["algorithms"].push_back(name);
    const auto& A = acc[a];
    nlohmann::json j;
    j["robots"] = nlohmann::json::object();
    for (const auto& [id, r] : A.robots) j["robots"][std::to_string(id)] = robot_summary(r, A.runs, bounds);
    j["gate_rejections_per_run"] = A.gate_rejections / A.runs;
    j["gate_rejections_total"] = A.gate_rejections;
    j["rejected_messages_total"] = A.rejected_messages;
    j["center_messages_sent_per_run"] = A.center_messages / A.runs;
    j["center_bytes_sent_per_run"] = A.center_bytes / A.runs;
    j["compute_time_per_run_s"] = A.seconds / A.runs;
    j["timeseries"] = "timeseries_" + name + ".csv";
    summary["results"][name] = j;
    write_timeseries(out / ("timeseries_" + name + ".csv"), A);
  }
  io::write_json_atomic(out / "summary.json", summary);
  print_mc_table(summary);
  if (o.plots) plot_and_list(out, "plot_mc.py", summary);
  if (o.save_run >= 0) {
    for (auto alg : algorithms) {
      const auto dir = out / ("run_" + std::to_string(o.seed_offset + static_cast<std::uint64_t>(o.save_run))) /
                       protocol::to_string(alg);
      std::printf("\n%s, run %d (%s):\n", protocol::to_string(alg), o.save_run, dir.string().c_str());
      eval_run::print_table(eval_run::evaluate_run_dir(dir, o.plots));
    }
  }
  std::printf("results in %s\n", out.string().c_str());
}

}  // namespace

void add_mc_command(CLI::App& app) {
  auto o = std::make_shared<McOptions>();
  auto* cmd = app.add_subcommand(
      "mc", "Monte Carlo runs of every algorithm in-process (in-process Bus); VIO scenarios: one MSCKF per robot");
  auto* scenario = cmd->add_option("scenario", o->scenario, "scenario YAML (configs/scenarios/)")->check(CLI::ExistingFile);
  auto* runs = cmd->add_option("--runs,-n", o->runs, "Monte Carlo runs per algorithm (required with a scenario)")
                   ->check(CLI::PositiveNumber);
  auto* dataset = cmd->add_option("--dataset", o->datasets,
                  "instead of a scenario: recorded OpenVINS streams, each DIR a stream or a folder of streams "
                  "(../shared/data/openvins_streams); coopnav's MSCKF on each, one after the other, beside OpenVINS")
      ->check(CLI::ExistingDirectory)
      ->excludes(scenario);
  std::string valid;
  for (auto a : protocol::all_algorithms()) valid += std::string(valid.empty() ? "" : ",") + protocol::to_string(a);
  cmd->add_option("--algorithms,-a", o->algorithms, "comma-separated subset of " + valid + " (default: all)");
  cmd->add_option("--out,-o", o->out, "output directory (default runs/mc_<scenario>_<UTC time>)");
  cmd->add_option("--jobs,-j", o->jobs, "threads (default: hardware concurrency)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--seed-offset", o->seed_offset, "first Monte Carlo run index (noise streams)");
  cmd->add_flag("!--no-plots", o->plots, "do not run tools/plot/plot_mc.py");
  // A recorded stream is one run of the MSCKF: the scenario's options would be silently ignored, so they are refused.
  for (auto* opt : {runs, cmd->get_option("--algorithms"), cmd->get_option("--jobs"), cmd->get_option("--seed-offset")})
    opt->excludes(dataset);
  cmd->add_option("--save-run", o->save_run,
                  "also write run R (0-based) of every algorithm as a run directory DIR/run_<S+R>/<alg>/agent_<id>/ "
                  "(state.csv, estimate.tum, truth.tum) and evaluate it like `coopnav eval`")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--robots", o->robots, "VIO scenarios: run only these robot ids (the map is then made by them)")
      ->delimiter(',')
      ->excludes(dataset);
  cmd->get_option("--save-run")->excludes(dataset);
  cmd->add_flag("--online-calibration", o->online_calibration,
                "with --dataset: coopnav's online calibration of the extrinsics and intrinsics from camera.yaml's true "
                "values with its default prior (time offset fixed), instead of all held fixed as OpenVINS ran")
      ->needs(dataset);
  cmd->callback([o] {
    if (!o->datasets.empty()) {
      run_openvins_streams_mc(o->datasets, o->out, o->plots, o->online_calibration);
      return;
    }
    if (o->scenario.empty()) throw std::invalid_argument("mc: give a scenario YAML (or --dataset DIR)");
    if (o->runs < 1) throw std::invalid_argument("mc: --runs is required with a scenario");
    if (!o->robots.empty() && !io::is_vio_scenario(o->scenario))
      throw std::invalid_argument("--robots is for VIO scenarios");
    run_mc(*o);
  });
}

}  // namespace coopnav::cli
