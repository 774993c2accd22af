// `coopnav run SCENARIO`: one agent process per robot over Fast DDS (+ the fusion center when the algorithm
// needs it), a progress bar, result files, summary.json, plots and a table. Several algorithms run one
// after the other on the same scenario and seed, each in RUN/<algorithm>/.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <map>
#include <memory>
#include <optional>
#include <set>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>

#include "commands.hpp"
#include "coopnav/asl/asl_run.hpp"
#include "coopnav/datasets/openvins_stream.hpp"
#include "coopnav/eval_run/run_dir.hpp"
#include "coopnav/io/results.hpp"
#include "coopnav/io/scenario.hpp"
#include "coopnav/io/graph_scenario.hpp"
#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/io/fault_plan.hpp"
#include "coopnav/process/fault_injector.hpp"
#include "coopnav/process/launcher.hpp"
#include "coopnav/process/process.hpp"
#include "coopnav/process/team_source.hpp"
#include "coopnav/protocol/gate_report.hpp"
#include "coopnav/protocol/algorithm.hpp"
#include "coopnav/sim/simulator.hpp"
#include "coopnav/transport/dds_bus.hpp"

namespace coopnav::cli {

namespace {

struct RunOptions {
  process::SourceOptions source;
  std::vector<std::string> algorithms;
  std::string qos;
  std::string out;
  int domain = -1;
  std::string team;  ///< --team: the DDS partition of every process; empty: a fresh one per algorithm's run
  double pace = 0.0;
  bool plots = true;
  int timeout_s = 1800;
  std::string log_level = "warn";
  std::string netns;  ///< run every agent in its own network namespace PREFIX-a<id> (root)
  std::string security;  ///< DDS Security material (deploy/make_security.sh DIR) for every process
  bool latency_log = false;  ///< every agent writes RUN/agent_<id>/latency.csv (--latency-log)
  std::string fault_plan;  ///< a fault plan (configs/faults/README.md)
  std::string compare_to;  ///< a reference run directory (--compare-to): deviations written to summary.json
  int centre_on = 0;       ///< VIO: the centre in agent R's process (--centre-on)
  double dds_loss = 0.0;   ///< every process drops this % of its outgoing RTPS messages (--dds-loss)
};

std::string netns_script() { return std::string(COOPNAV_SOURCE_DIR) + "/deploy/netns.sh"; }

std::string shell_output(const std::string& cmd) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) throw std::runtime_error("cannot run " + cmd);
  char buf[256];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  if (pclose(p) != 0) throw std::runtime_error("failed: " + cmd + "\n" + out);
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

/// The namespaces of one run: made on construction, deleted on destruction (also after a failure).
class Namespaces {
public:
  Namespaces(std::string prefix, int max_id) : prefix_(std::move(prefix)) {
    if (::geteuid() != 0) throw std::runtime_error("--netns needs root (ip netns)");
    shell_output("bash " + netns_script() + " up " + prefix_ + " " + std::to_string(max_id) + " 2>&1");
  }
  ~Namespaces() { std::system(("bash " + netns_script() + " down " + prefix_ + " >/dev/null 2>&1").c_str()); }
  std::string address(int id) const {
    return shell_output("bash " + netns_script() + " addr " + prefix_ + " " + std::to_string(id));
  }
  std::string name(int id) const { return prefix_ + (id == 0 ? "-fc" : "-a" + std::to_string(id)); }

private:
  std::string prefix_;
};

std::string timestamp() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d_%H%M%S", std::localtime(&t));
  return buf;
}

void progress_bar(const std::string& label, long k, long total) {
  static auto last = std::chrono::steady_clock::now() - std::chrono::seconds(10);
  static std::string last_label;
  static long last_k = -1;
  const bool tty = ::isatty(2);
  const auto now = std::chrono::steady_clock::now();
  if (label == last_label && k == last_k) return;
  if (!tty && now - last < std::chrono::seconds(5) && k < total) return;
  last = now;
  last_label = label;
  last_k = k;
  const int width = 40;
  const int filled = total > 0 ? static_cast<int>(width * k / total) : width;
  std::fprintf(stderr, "%s%-14s [%s%s] step %ld / %ld%s", tty ? "\r" : "", label.c_str(),
               std::string(filled, '#').c_str(), std::string(width - filled, ' ').c_str(), k, total,
               tty ? "" : "\n");
  std::fflush(stderr);
}

nlohmann::json read_json(const std::filesystem::path& p) {
  std::ifstream f(p);
  if (!f) return nullptr;
  try {
    return nlohmann::json::parse(f);
  } catch (const std::exception&) {
    return nullptr;
  }
}

/// Peer-to-peer delivery over the agents' traffic.json: for every topic that some agent published and every
/// agent received except Heartbeat (IMDCL/IMDCL-row update-messages, CI messages, team snapshots), samples published
/// by the team and, per receiving agent, how many of them it did not receive. Received counts include an
/// agent's own samples (DDS delivers them to its own reader), so agent a missed (sum_s sent_s - received_a).
/// A killed, restarted or cut-off agent misses what was published while it was away: the figure counts
/// every sample some agent never got, whatever the cause. Rejected samples count as received.
nlohmann::json delivery_of(const nlohmann::json& traffic, const std::vector<int>& ids) {
  nlohmann::json out = nlohmann::json::object();
  std::vector<const nlohmann::json*> agents;
  for (int id : ids) {
    const auto key = "agent_" + std::to_string(id);
    if (!traffic.is_object() || !traffic.contains(key)) return out;  // an agent without traffic.json: no figure
    agents.push_back(&traffic[key]);
  }
  if (agents.empty()) return out;
  std::set<std::string> topics;  // published by some agent
  for (const auto* a : agents) {
    if (!a->contains("sent")) continue;
    for (const auto& item : (*a)["sent"].items()) topics.insert(item.key());
  }
  for (const auto& topic : topics) {
    if (topic.find("Heartbeat") != std::string::npos) continue;
    bool everywhere = true;  // received by every agent (a topic all of them subscribe to)
    for (const auto* a : agents) everywhere = everywhere && a->contains("received") && (*a)["received"].contains(topic);
    if (!everywhere) continue;
    double published = 0;
    for (const auto* a : agents) {
      if (a->contains("sent") && (*a)["sent"].contains(topic)) published += (*a)["sent"][topic]["messages"].get<double>();
    }
    double missed = 0;
    nlohmann::json per_agent;
    for (std::size_t i = 0; i < agents.size(); ++i) {
      const double m = std::max(0.0, published - (*agents[i])["received"][topic]["messages"].get<double>());
      per_agent[std::to_string(ids[i])] = m;
      missed += m;
    }
    out[topic] = {{"published", published}, {"missed", missed}, {"missed_by_agent", per_agent},
                  {"expected_deliveries", published * static_cast<double>(agents.size())}};
  }
  return out;
}

/// This run against a reference run directory (--compare-to), robot by robot over the steps both have in
/// state.csv: largest position difference (m), largest relative difference of x and of P
/// (max|a-b| / max(1, max|b|)), how many steps agree to 1e-12, and the metrics of both runs side by side.
nlohmann::json compare_runs(const std::filesystem::path& dir, const nlohmann::json& summary,
                            const std::filesystem::path& ref_dir, const std::vector<int>& ids) {
  nlohmann::json out;
  out["reference"] = ref_dir.string();
  const auto ref_summary = read_json(ref_dir / "summary.json");
  if (ref_summary.is_null()) throw std::runtime_error("--compare-to " + ref_dir.string() + ": no readable summary.json");
  out["reference_algorithm"] = ref_summary.value("algorithm", "");
  if (ref_summary.contains("wall_time_s")) {
    out["wall_time_s"] = {{"this", summary.value("wall_time_s", 0.0)}, {"reference", ref_summary["wall_time_s"]}};
  }
  const auto rel = [](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
    return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
  };
  double worst_pos = 0, worst_rel = 0;
  for (int id : ids) {
    const auto key = std::to_string(id);
    const auto mine = eval_run::read_state_csv(io::agent_dir(dir, id) / "state.csv");
    const auto ref_path = io::agent_dir(ref_dir, id) / "state.csv";
    if (!std::filesystem::exists(ref_path)) throw std::runtime_error("--compare-to: no " + ref_path.string());
    const auto ref = eval_run::read_state_csv(ref_path);
    std::map<long, const eval_run::StateRow*> by_step;
    for (const auto& r : ref) by_step[r.step] = &r;
    double pos = 0, rx = 0, rp = 0;
    long compared = 0, equal = 0, first_diff = -1;
    for (const auto& r : mine) {
      const auto it = by_step.find(r.step);
      if (it == by_step.end() || it->second->x.size() != r.x.size()) continue;
      const auto& q = *it->second;
      const double dp = (r.x.head<2>() - q.x.head<2>()).norm();
      const double dx = rel(r.x, q.x), dP = rel(r.P, q.P);
      pos = std::max(pos, dp), rx = std::max(rx, dx), rp = std::max(rp, dP);
      ++compared;
      if (std::max(dx, dP) <= 1e-12) {
        ++equal;
      } else if (first_diff < 0) {
        first_diff = r.step;
      }
    }
    nlohmann::json m = {{"steps_compared", compared}, {"steps_equal_1e-12", equal}, {"first_step_differing", first_diff},
                        {"max_position_difference_m", pos}, {"max_rel_difference_x", rx}, {"max_rel_difference_P", rp}};
    for (const char* f : {"position_rmse_m", "heading_rmse_deg", "anees"}) {
      if (summary.contains("metrics") && summary["metrics"]["robots"].contains(key)) {
        m[f] = {{"this", summary["metrics"]["robots"][key][f]}};
        if (ref_summary.contains("metrics") && ref_summary["metrics"]["robots"].contains(key)) {
          m[f]["reference"] = ref_summary["metrics"]["robots"][key][f];
        }
      }
    }
    out["robots"][key] = m;
    worst_pos = std::max(worst_pos, pos), worst_rel = std::max({worst_rel, rx, rp});
  }
  out["max_position_difference_m"] = worst_pos;
  out["max_rel_difference"] = worst_rel;
  return out;
}

/// How many readings each rule rejected, by reason: the replay's (datasets::MrclamReplayStats: the reader's
/// unknown barcodes, subjects outside the run, a disabled kind, outside the window, a duplicate in a step) and the
/// chi-square gate's per robot.
nlohmann::json rejected_readings_json(const datasets::MrclamReplayStats& s, const protocol::GateStatsByRobot& gate) {
  nlohmann::json j;
  j["unknown_barcode"] = s.ignored_barcodes;
  j["subject_outside_run"] = s.unknown_target;
  j["landmarks_disabled"] = s.landmarks_disabled;
  j["robot_readings_disabled"] = s.robots_disabled;
  j["outside_window"] = s.outside_window;
  j["duplicate_in_step"] = s.duplicates;
  long gated = 0;
  nlohmann::json by_robot = nlohmann::json::object();
  for (const auto& [id, g] : gate) {
    by_robot[std::to_string(id)] = g.rejected;
    gated += g.rejected;
  }
  j["chi_square_gate"] = {{"total", gated}, {"by_robot", by_robot}};
  j["used"] = {{"landmark_readings", s.landmark_measurements}, {"robot_readings", s.robot_measurements}};
  return j;
}

/// Runs one algorithm (by name or alias); returns its summary (also written to DIR/summary.json), which, like
/// the processes, names it by its canonical name.
nlohmann::json run_one(const RunOptions& o, const std::string& requested, const std::filesystem::path& dir) {
  const auto algorithm = protocol::algorithm_from_string(requested);
  const std::string& algorithm_name = algorithm.name();
  if (!algorithm.distributed()) {
    throw std::invalid_argument(algorithm.name() + " has no distributed form; run it with `coopnav mc`");
  }
  const auto source = process::load_team_source(o.source);
  process::LaunchSpec spec;
  spec.bin_dir = process::executable_dir();
  spec.source_args = process::source_arguments(o.source);
  spec.algorithm = algorithm_name;
  spec.robots = source.robot_ids();
  spec.fusion_center = protocol::needs_fusion_center(algorithm);
  spec.out_dir = dir;
  spec.qos = o.qos;
  spec.domain = o.domain >= 0 ? o.domain : 100 + static_cast<int>(::getpid() % 100);
  spec.team = o.team;
  spec.pace = o.pace;
  spec.log_level = o.log_level;
  spec.timeout = std::chrono::seconds(o.timeout_s);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::optional<io::FaultPlan> plan;
  std::string netns = o.netns;
  if (!o.fault_plan.empty()) {
    plan = io::load_fault_plan(o.fault_plan);
    io::check_fault_plan(*plan, spec.robots, spec.fusion_center);
    if (plan->needs_network() && netns.empty()) {
      if (::geteuid() != 0) {
        throw std::runtime_error("fault plan " + o.fault_plan +
                                 " has network faults (loss, partition, bandwidth): they need root and network "
                                 "namespaces (ip netns, nftables); run as root, or use a plan with only kill/restart");
      }
      netns = "cnf" + std::to_string(::getpid() % 100000);  // namespaces of this run only
    }
    std::filesystem::copy_file(o.fault_plan, dir / "fault_plan.yaml");
  }
  std::unique_ptr<Namespaces> namespaces;
  process::NetworkLayout layout;
  if (!netns.empty()) {
    // A rehearsal of a team on several hosts: UDP on one interface each, unicast peers, no SHM.
    namespaces = std::make_unique<Namespaces>(netns, *std::max_element(spec.robots.begin(), spec.robots.end()));
    if (spec.qos.empty()) spec.qos = std::string(COOPNAV_SOURCE_DIR) + "/configs/qos/profiles.xml:namespace";
    std::string peers = namespaces->address(0);
    for (int id : spec.robots) peers += "," + namespaces->address(id);
    for (int id : spec.robots) {
      spec.prefix[id] = {"ip", "netns", "exec", namespaces->name(id)};
      spec.agent_args[id] = {"--dds-interface", namespaces->address(id), "--dds-peers", peers};
    }
    spec.center_prefix = {"ip", "netns", "exec", namespaces->name(0)};
    spec.center_args = {"--dds-interface", namespaces->address(0), "--dds-peers", peers};
    for (int id : spec.robots) layout.ns[id] = namespaces->name(id), layout.address[id] = namespaces->address(id);
    if (spec.fusion_center) layout.ns[0] = namespaces->name(0), layout.address[0] = namespaces->address(0);
  }
  std::unique_ptr<process::FaultInjector> injector;
  if (plan) {
    injector = std::make_unique<process::FaultInjector>(*plan, layout, dir / "faults.log");
    spec.on_tick = [&injector](process::TeamControl& team) { injector->tick(team); };
  }
  if (o.dds_loss > 0) {
    spec.extra_agent_args.insert(spec.extra_agent_args.end(), {"--dds-loss", std::to_string(o.dds_loss)});
    spec.center_args.insert(spec.center_args.end(), {"--dds-loss", std::to_string(o.dds_loss)});
  }
  if (!o.security.empty()) {
    const std::string abs = std::filesystem::absolute(o.security).string();
    spec.extra_agent_args.insert(spec.extra_agent_args.end(), {"--dds-security", abs});
    spec.center_args.insert(spec.center_args.end(), {"--dds-security", abs});
  }
  if (o.latency_log) {
    for (int id : spec.robots) {
      auto& args = spec.agent_args[id];
      args.push_back("--latency-log");
      args.push_back((io::agent_dir(dir, id) / "latency.csv").string());
    }
  }
  const long steps = source.num_steps();
  const auto result = process::launch_team(spec, steps, [&](long k, long total) {
    progress_bar(algorithm_name, k, total);
  });
  progress_bar(algorithm_name, steps, steps);
  if (::isatty(2)) std::fprintf(stderr, "\n");
  if (injector) injector->undo_all();

  nlohmann::json summary;
  summary["scenario"] = source.name;
  summary["source"] = spec.source_args;
  summary["algorithm"] = algorithm_name;
  summary["qos"] = spec.qos.empty() ? "default" : spec.qos;
  summary["domain"] = spec.domain;
  summary["team"] = result.team;
  if (!netns.empty()) summary["network_namespaces"] = netns;
  if (!o.security.empty()) summary["dds_security"] = std::filesystem::absolute(o.security).string();
  if (injector) {
    summary["fault_plan"] = {{"name", plan->name},
                             {"file", o.fault_plan},
                             {"description", plan->description},
                             {"log", injector->log()},
                             {"never_fired", injector->pending()}};
  }
  summary["run"] = o.source.run;
  summary["steps"] = steps;
  summary["wall_time_s"] = result.wall_s;
  summary["ok"] = result.ok();
  for (const auto& p : result.processes) {
    summary["processes"][p.name] = {{"exit_code", p.exit_code}, {"wall_time_s", p.wall_s},
                                    {"killed_by_plan", p.killed_by_plan}, {"incarnation", p.incarnation}};
  }
  double msgs = 0, bytes = 0;
  int agents = 0;
  for (int id : source.robot_ids()) {
    const auto t = read_json(io::agent_dir(dir, id) / "traffic.json");
    if (t.is_null()) continue;
    summary["traffic"]["agent_" + std::to_string(id)] = t;
    msgs += t["sent_total"]["messages"].get<double>();
    bytes += t["sent_total"]["bytes"].get<double>();
    ++agents;
  }
  nlohmann::json center_traffic;
  if (spec.fusion_center) {
    center_traffic = read_json(dir / "fusion_center" / "traffic.json");
    if (!center_traffic.is_null()) summary["traffic"]["fusion_center"] = center_traffic;
  }
  // Chi-square gate rejections per measuring robot: counted by the fusion center in the centralized mode, by
  // each agent (as interim master, or as CI pose-estimate fuser) otherwise.
  for (int id : source.robot_ids()) {
    const auto key = std::to_string(id);
    long gated = -1;
    if (center_traffic.is_object() && center_traffic.contains("gate_rejections_by_observer")) {
      gated = center_traffic["gate_rejections_by_observer"].value(key, 0L);
    } else if (summary["traffic"].contains("agent_" + key)) {
      gated = summary["traffic"]["agent_" + key].value("gate_rejections", 0L);
    }
    if (gated >= 0) summary["gate_rejections_by_robot"][key] = gated;
  }
  // The gate per robot as observer, with the lockout stretches and recovery events (protocol/gate_report.hpp):
  // from the fusion center (centralized), else from each agent's own gate.
  protocol::GateStatsByRobot gate;
  if (center_traffic.is_object() && center_traffic.contains("gate_by_observer")) {
    protocol::merge_gate_stats(gate, protocol::gate_stats_from_json(center_traffic["gate_by_observer"]));
  }
  for (int id : source.robot_ids()) {
    const auto key = "agent_" + std::to_string(id);
    if (summary["traffic"].contains(key) && summary["traffic"][key].contains("gate_by_observer")) {
      protocol::merge_gate_stats(gate, protocol::gate_stats_from_json(summary["traffic"][key]["gate_by_observer"]));
    }
  }
  summary["gate_by_robot"] = protocol::gate_stats_json(gate);
  if (source.mrclam_stats) summary["rejected_readings"] = rejected_readings_json(*source.mrclam_stats, gate);
  if (agents > 0) {
    summary["traffic_per_agent"] = {{"messages", msgs / agents},
                                    {"bytes", bytes / agents},
                                    {"messages_per_step", msgs / agents / steps},
                                    {"bytes_per_step", bytes / agents / steps}};
  }
  io::write_json_atomic(dir / "summary.json", summary);  // before eval adds "metrics" to it
  try {
    eval_run::EvalOptions eo;
    eo.plots = o.plots;
    summary["metrics"] = eval_run::evaluate_run_dir(dir, eo);
  } catch (const std::exception& e) {
    spdlog::error("{}: evaluation failed: {}", algorithm_name, e.what());
    summary["ok"] = false;
  }
  summary["delivery"] = delivery_of(summary.value("traffic", nlohmann::json::object()), source.robot_ids());
  if (!o.compare_to.empty()) {
    // With several algorithms the reference is REF/<algorithm> when that exists (a multi-algorithm run); a
    // reference written under a name the algorithm had before (one of its aliases) counts too.
    std::filesystem::path ref = o.compare_to;
    std::vector<std::string> names{algorithm_name};
    names.insert(names.end(), algorithm.spec().aliases.begin(), algorithm.spec().aliases.end());
    for (const auto& name : names) {
      if (std::filesystem::exists(ref / name / "summary.json")) {
        ref = ref / name;
        break;
      }
    }
    try {
      summary["compare_to"] = compare_runs(dir, summary, ref, source.robot_ids());
    } catch (const std::exception& e) {
      spdlog::error("{}: comparison with {} failed: {}", algorithm_name, ref.string(), e.what());
      summary["compare_to"] = {{"reference", ref.string()}, {"error", e.what()}};
    }
  }
  io::write_json_atomic(dir / "summary.json", summary);
  if (!result.ok()) {
    for (const auto& p : result.processes) {
      if (p.exit_code != 0 && !p.killed_by_plan) {
        spdlog::error("{}: {} exited with {} (see {})", algorithm_name, p.name, p.exit_code,
                      (dir / p.name.substr(0, p.name.find('#')) / "stderr.log").string());
      }
    }
  }
  return summary;
}

void print_comparison(const std::vector<nlohmann::json>& summaries) {
  // NEES per step inside the chi-square(3) 95 % interval: the single-run consistency figure (the
  // time-averaged NEES of one run has bounds too tight to mean much, its steps being correlated).
  // recov: gate recovery events; lock s: longest stretch with all of the robot's readings rejected.
  std::printf("\n%-13s %5s %11s %14s %8s %13s %6s %5s %7s %11s %12s %8s\n", "algorithm", "robot", "pos RMSE m",
              "head RMSE deg", "ANEES", "NEES in 95%", "gated", "recov", "lock s", "msgs/agent", "bytes/agent", "wall s");
  std::printf("%s\n", std::string(125, '-').c_str());
  for (const auto& s : summaries) {
    if (!s.contains("metrics")) {
      std::printf("%-13s (failed)\n", s.value("algorithm", "?").c_str());
      continue;
    }
    for (const auto& [id, m] : s["metrics"]["robots"].items()) {
      double msgs = 0, bytes = 0;
      const auto key = "agent_" + id;
      if (s.contains("traffic") && s["traffic"].contains(key)) {
        msgs = s["traffic"][key]["sent_total"]["messages"].get<double>();
        bytes = s["traffic"][key]["sent_total"]["bytes"].get<double>();
      }
      const long gated = s.contains("gate_rejections_by_robot") ? s["gate_rejections_by_robot"].value(id, 0L) : 0L;
      long recoveries = 0;
      double locked = 0.0;
      if (s.contains("gate_by_robot") && s["gate_by_robot"].contains(id)) {
        recoveries = s["gate_by_robot"][id].value("recovery_events", 0L);
        locked = s["gate_by_robot"][id].value("longest_lockout_s", 0.0);
      }
      std::printf("%-13s %5s %11.3f %14.3f %8.2f %12.1f%% %6ld %5ld %7.2f %11.0f %12.0f %8.2f\n",
                  s["algorithm"].get<std::string>().c_str(), id.c_str(), m["position_rmse_m"].get<double>(),
                  m["heading_rmse_deg"].get<double>(), m["anees"].get<double>(),
                  100.0 * m["nees_inside_fraction"].get<double>(), gated, recoveries, locked, msgs, bytes,
                  s["wall_time_s"].get<double>());
    }
  }
  // A dataset replay: the readings each rule rejected before the filters saw them (the same for every algorithm).
  for (const auto& s : summaries) {
    if (!s.contains("rejected_readings")) continue;
    const auto& r = s["rejected_readings"];
    std::printf("\nreadings rejected: unknown barcode %ld, subject outside the run %ld, landmarks disabled %ld, robot "
                "readings disabled %ld, outside the window %ld, duplicate in a step %ld (used: %ld landmark + %ld robot)\n",
                r.value("unknown_barcode", 0L), r.value("subject_outside_run", 0L), r.value("landmarks_disabled", 0L),
                r.value("robot_readings_disabled", 0L), r.value("outside_window", 0L), r.value("duplicate_in_step", 0L),
                r["used"].value("landmark_readings", 0L), r["used"].value("robot_readings", 0L));
    break;
  }
  std::printf("\n");
  std::fflush(stdout);
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  auto* cmd = app.add_subcommand("run", "run a scenario with one agent process per robot over Fast DDS");
  cmd->add_option("scenario", o->source.scenario, "scenario YAML (or give --dataset DIR)")->check(CLI::ExistingFile);
  cmd->add_option("--dataset", o->source.dataset,
                  "replay a dataset directory instead: UTIAS MRCLAM format, a recorded OpenVINS stream (imu.csv, "
                  "features.csv, camera.yaml, ...: coopnav's MSCKF in process, compared with the recorded OpenVINS "
                  "estimate), or a EuRoC / TUM VI directory (mav0/cam0, imu0: the front end on its images and the "
                  "MSCKF in process from the ground truth at the first image; cec_vio, disc_vio: cam0 and cam1 as two "
                  "robots)")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--dataset-config", o->source.dataset_config, "replay/noise config (default configs/mrclam/dataset6.yaml)");
  cmd->add_option("--window", o->source.window, "START,DURATION of the dataset to replay (s)")->delimiter(',')->expected(2);
  cmd->add_flag("--no-landmarks", o->source.no_landmarks, "dataset: robot-to-robot measurements only");
  auto ground_truth = std::make_shared<std::string>();
  cmd->add_option("--ground-truth", *ground_truth,
                  "EuRoC / TUM VI dataset: its ground-truth CSV (EuRoC 17 or TUM VI 8 columns) when the directory has "
                  "none")
      ->check(CLI::ExistingFile);
  auto zupt = std::make_shared<bool>(false);
  cmd->add_flag("--zupt", *zupt, "EuRoC / TUM VI dataset: zero-velocity updates while standing (not in the C-VIO paper)");
  cmd->add_option("--algorithm,--algorithms", o->algorithms,
                  "dead_reckoning, centralized, imdcl, imdcl_row (alias imdcl_alt), ci; several run one after the "
                  "other (default: the scenario's, else imdcl)")
      ->delimiter(',');
  cmd->add_option("--qos", o->qos, "DDS QoS profiles FILE[:PROFILE] for every process");
  cmd->add_option("--out", o->out, "run directory (default runs/run_<scenario>_<time>)");
  cmd->add_option("--domain", o->domain, "DDS domain id (default: from the process id)");
  cmd->add_option("--team", o->team,
                  "team name: the DDS partition of every process (default: a fresh run-<hex> per run, so runs "
                  "sharing a domain never hear each other)")
      ->check(process::team_option_error);
  cmd->add_option("--run", o->source.run, "Monte Carlo run index (noise streams)");
  cmd->add_option("--pace", o->pace, "0: lockstep as fast as possible; f > 0: real time x f");
  cmd->add_option("--centre-on", o->centre_on,
                  "VIO scenarios (cec_vio): the centre runs in agent R's process instead of coopnav-fusion-center");
  cmd->add_option("--dds-loss", o->dds_loss,
                  "every process drops this % of its outgoing RTPS messages (Fast DDS test transport; a UDP profile, "
                  "e.g. --qos configs/qos/profiles.xml:best_effort_udp)")
      ->check(CLI::Range(0.0, 100.0));
  cmd->add_option("--timeout", o->timeout_s, "kill everything after this many seconds");
  cmd->add_option("--agent-log-level", o->log_level, "log level of the processes");
  cmd->add_flag("!--no-plots", o->plots, "skip the plots");
  cmd->add_option("--dds-security", o->security,
                  "DDS Security material made by deploy/make_security.sh DIR: every process authenticates "
                  "(PKI-DH), encrypts (AES-GCM) and is access-controlled; use a UDP profile, e.g. --qos "
                  "configs/qos/profiles.xml:udp_loopback");
  cmd->add_flag("--latency-log", o->latency_log,
                "benchmark: every agent logs when updates are published and applied (RUN/agent_<id>/latency.csv)");
  cmd->add_option("--netns", o->netns,
                  "run every process in its own network namespace PREFIX-a<id>, joined by a bridge in "
                  "PREFIX-br (root; profile 'namespace' unless --qos says otherwise); deleted afterwards");
  cmd->add_option("--fault-plan", o->fault_plan,
                  "run under a fault plan (configs/faults/*.yaml): loss, partition, bandwidth caps (root, network "
                  "namespaces), SIGKILL and restart; writes RUN/faults.log")
      ->check(CLI::ExistingFile);
  cmd->add_option("--compare-to", o->compare_to,
                  "a reference run directory (e.g. the clean run): summary.json gets \"compare_to\" with, per robot, "
                  "the largest position / relative state and covariance difference, equal steps, and both runs' "
                  "RMSE and ANEES")
      ->check(CLI::ExistingDirectory);
  cmd->callback([o, ground_truth, zupt] {
    if (!o->fault_plan.empty()) (void)io::load_fault_plan(o->fault_plan);  // a bad plan fails before anything runs
    if (!o->source.dataset.empty() && asl::is_asl_dataset(o->source.dataset)) {
      // Images in, poses out: the front end and the filters in this process (asl.cpp); no team, no DDS.
      if (!o->fault_plan.empty() || !o->netns.empty() || !o->compare_to.empty() || o->dds_loss > 0 || !o->security.empty())
        throw std::invalid_argument("a EuRoC / TUM VI dataset runs in process: --fault-plan, --netns, --compare-to, "
                                    "--dds-loss and --dds-security do not apply");
      run_asl_dataset(AslRunCliOptions{o->source.dataset, o->out, *ground_truth, o->algorithms, o->source.window, *zupt});
      return;
    }
    if (!ground_truth->empty() || *zupt)
      throw std::invalid_argument("--ground-truth and --zupt apply to a EuRoC / TUM VI dataset (--dataset DIR) only");
    if (!o->source.dataset.empty() && datasets::is_openvins_stream(o->source.dataset)) {
      // One robot on recorded measurements: no team, no DDS; the options of a team run do not apply.
      if (!o->algorithms.empty() && (o->algorithms.size() != 1 || protocol::algorithm_from_string(o->algorithms[0]).name() != "msckf"))
        throw std::invalid_argument("--algorithms: an OpenVINS stream runs msckf only");
      if (!o->fault_plan.empty() || !o->netns.empty() || !o->compare_to.empty() || o->dds_loss > 0 || !o->security.empty())
        throw std::invalid_argument("an OpenVINS stream runs in process: --fault-plan, --netns, --compare-to, "
                                    "--dds-loss and --dds-security do not apply");
      run_openvins_stream(o->source.dataset, o->out, o->plots);
      return;
    }
    if (!o->source.scenario.empty() && io::is_graph_scenario(o->source.scenario)) {
      std::string algs;
      for (const auto& a : o->algorithms) algs += (algs.empty() ? "" : ",") + a;
      run_graph_processes(VioRunOptions{o->source.scenario, algs, o->qos, o->out, o->source.run, o->pace, o->plots,
                                        o->timeout_s, o->log_level, 0, o->dds_loss});
      return;
    }
    if (!o->source.scenario.empty() && io::is_vio_scenario(o->source.scenario)) {
      std::string algs;
      for (const auto& a : o->algorithms) algs += (algs.empty() ? "" : ",") + a;
      run_vio_processes(VioRunOptions{o->source.scenario, algs, o->qos, o->out, o->source.run, o->pace, o->plots,
                                      o->timeout_s, o->log_level, o->centre_on, o->dds_loss});
      return;
    }
    const auto source = process::load_team_source(o->source);  // fails early, with the file's error
    auto algorithms = o->algorithms;
    if (algorithms.empty()) algorithms = {source.default_algorithm.empty() ? "imdcl" : source.default_algorithm};
    // Canonical names (an alias names the same algorithm): run directories and summaries use them.
    for (auto& a : algorithms) a = protocol::algorithm_from_string(a).name();
    for (std::size_t i = 0; i < algorithms.size(); ++i) {
      if (std::find(algorithms.begin(), algorithms.begin() + i, algorithms[i]) != algorithms.begin() + i) {
        throw std::invalid_argument("--algorithms: " + algorithms[i] + " given twice");
      }
    }
    const std::filesystem::path out = o->out.empty() ? "runs/run_" + source.name + "_" + timestamp() : o->out;
    std::vector<nlohmann::json> summaries;
    bool ok = true;
    for (const auto& a : algorithms) {
      const auto dir = algorithms.size() == 1 ? out : out / a;
      auto s = run_one(*o, a, dir);
      ok = ok && s.value("ok", false);
      summaries.push_back(std::move(s));
    }
    print_comparison(summaries);
    for (const auto& s : summaries) {
      if (!s.contains("compare_to") || !s["compare_to"].contains("max_position_difference_m")) continue;
      const auto& c = s["compare_to"];
      std::printf("%s vs %s: max position difference %.3g m, max relative difference (x, P) %.3g\n",
                  s.value("algorithm", "?").c_str(), c["reference"].get<std::string>().c_str(),
                  c["max_position_difference_m"].get<double>(), c["max_rel_difference"].get<double>());
    }
    std::cout << "results in " << out.string() << "\n";
    if (!ok) exit_status() = 1;
  });
}

}  // namespace coopnav::cli
