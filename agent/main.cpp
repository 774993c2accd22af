// coopnav-agent: one robot. Its own sensor stream (the simulator run from the scenario and seed, planar or
// visual-inertial, or a dataset reader, keeping only this robot's sensors), one protocol node (common/protocol),
// the DDS Bus, and its result files (result_files.hpp). Everything the estimator does happens in the node; this
// file only wires sensors, bus and files, the same for every algorithm.
#include <csignal>
#include <spdlog/spdlog.h>

#include <chrono>
#include <optional>
#include <thread>

#include "coopnav/io/results.hpp"
#include "coopnav/process/latency_log.hpp"
#include "coopnav/process/process.hpp"
#include "coopnav/process/team_source.hpp"
#include "coopnav/protocol/gate_report.hpp"
#include "coopnav/protocol/algorithm.hpp"
#include "coopnav/protocol/team_runner.hpp"
#include "result_files.hpp"

using namespace coopnav;
using Clock = std::chrono::steady_clock;

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

nlohmann::json traffic_json(const transport::BusStatistics& s) {
  nlohmann::json j;
  for (const auto& [topic, c] : s.sent) j["sent"][topic] = {{"messages", c.messages}, {"bytes", c.bytes}};
  for (const auto& [topic, c] : s.received) j["received"][topic] = {{"messages", c.messages}, {"bytes", c.bytes}};
  j["sent_total"] = {{"messages", s.total_sent().messages}, {"bytes", s.total_sent().bytes}};
  j["received_total"] = {{"messages", s.total_received().messages}, {"bytes", s.total_received().bytes}};
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"coopnav-agent: one robot of a cooperative-localization team"};
  std::string algorithm_name, out_dir = "runs/agent", log_level = "info", latency_log;
  int id = 0;
  process::SourceOptions source_options;
  double pace = 0.0, stall_timeout = 60.0, startup_timeout = 30.0, finish_timeout = 10.0, join_timeout = 30.0;
  double repair_after = -1.0;  // auto: 0.2 s under best effort, 1 s under a reliable profile
  bool resume = false;
  process::DdsCliOptions dds;
  process::add_source_options(app, source_options);
  app.add_option("--id", id, "this robot's id")->required();
  int centre_on = 0;
  app.add_option("--centre-on", centre_on,
                 "the team's centre (centralized, cec_vio) runs in agent R's process instead of coopnav-fusion-center "
                 "(0, the default); every agent of the team is given the same R");
  app.add_option("--algorithm", algorithm_name, "planar: dead_reckoning, centralized, imdcl, imdcl_row (alias imdcl_alt), ci (default: the scenario's, else imdcl); visual-inertial: msckf");
  app.add_option("--out", out_dir, "run directory (this agent writes RUN/agent_<id>/)");
  app.add_option("--pace", pace, "0: lockstep as fast as the team allows; f > 0: real time x f");
  app.add_option("--stall-timeout", stall_timeout, "give up when a step makes no progress for this many seconds");
  app.add_option("--startup-timeout", startup_timeout, "a peer never discovered within this many seconds is lost");
  app.add_option("--finish-timeout", finish_timeout, "at the end, wait this long for peers to finish");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error");
  app.add_option("--latency-log", latency_log,
                 "benchmark: write when each update was published (as master) and applied, CLOCK_MONOTONIC, "
                 "to this CSV (bench/dds_scale.py --latency)");
  app.add_flag("--resume", resume,
               "restart after a crash: continue from the last line of RUN/agent_<id>/state.csv and ask the team "
               "to admit this robot again (RELIABILITY.md)");
  app.add_option("--repair-after", repair_after,
                 "when a step has received nothing for this many seconds, ask the peers again for what it misses "
                 "(best-effort QoS loses samples; RELIABILITY.md); 0: never; default 0.2 under a best-effort "
                 "profile, 1 under a reliable one (which repairs losses itself)");
  app.add_option("--join-timeout", join_timeout,
                 "a robot cut off from the team (or restarted) that is not admitted within this many seconds goes on "
                 "alone by dead reckoning");
  process::add_dds_options(app, dds);
  CLI11_PARSE(app, argc, argv);

  const auto files_dir = io::agent_dir(out_dir, id);
  process::setup_logging(log_level, files_dir / "agent.log", resume);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const auto wall_start = Clock::now();
  try {
    // This robot's own sensors only (bit-identical to its part of the full stream).
    const auto source = process::load_team_source(source_options, id);
    const auto& input = source.input;
    const auto algorithm = protocol::algorithm_from_string(
        !algorithm_name.empty() ? algorithm_name
                                : (source.default_algorithm.empty() ? "imdcl" : source.default_algorithm));
    const auto ids = source.robot_ids();
    auto team = input.team;
    team.incarnation = process::next_incarnation(files_dir);  // (incarnation << 32) | counter in every seq
    const auto kind = input.inertial()          ? protocol::Sensors::Inertial
                      : input.visual_inertial() ? protocol::Sensors::VisualInertial
                                                : protocol::Sensors::Planar;
    if (algorithm.sensors() != kind)
      throw std::invalid_argument("--algorithm " + algorithm.name() + " does not run on " + source.name + " (" +
                                  protocol::to_string(kind) + ")");
    std::optional<estimation::RobotInit> found;
    for (const auto& r : input.robots) {
      if (r.id == id) found = r;
    }
    if (!found) throw std::runtime_error("robot " + std::to_string(id) + " is not in the scenario");
    estimation::RobotInit self = *found;
    const int n = static_cast<int>(self.x0.size());
    if (resume && input.inertial())
      throw std::invalid_argument("--resume: not available for an inertial run (state.csv does not hold the graph)");
    if (resume && input.visual_inertial())
      throw std::invalid_argument("--resume: not available for a visual-inertial run (state.csv holds only the IMU "
                                  "block, not the MSCKF's clones)");
    std::optional<io::ResumePoint> resumed;
    if (resume) {
      resumed = io::prepare_resume(out_dir, id, n);
      self.x0 = resumed->x;
      self.P0 = resumed->P;
      spdlog::warn("agent {}: restarted (incarnation {}): resuming from step {} of state.csv", id, team.incarnation,
                   resumed->step);
    }
    const std::size_t num_steps = input.num_steps();

    transport::DdsBus bus(process::dds_config(dds, id, process::agent_participant_name(id)));
    if (repair_after < 0) repair_after = bus.reliable() ? 1.0 : 0.2;
    transport::MessageValidator validator(input.description);
    validator.set_current_step(0);  // from the start, a message far from our step is refused
    const data::VioRobot* vio = input.visual_inertial() ? &input.vio_robots.at(id) : nullptr;
    const data::InertialRobot* ins = input.inertial() ? &input.inertial_robots.at(id) : nullptr;
    auto node = protocol::make_agent_node(algorithm, team, self, resumed ? resumed->step : 0,
                                          resumed ? resumed->t : 0.0, bus, validator, vio, ins);
    // The team's centre in this process (--centre-on = this robot): its own validator, on the same participant.
    std::unique_ptr<transport::MessageValidator> centre_validator;
    std::unique_ptr<protocol::CenterNode> centre;
    if (centre_on == id && protocol::needs_fusion_center(algorithm)) {
      centre_validator = std::make_unique<transport::MessageValidator>(input.description);
      centre_validator->set_current_step(0);
      centre = protocol::make_center_node(algorithm, {input, 0, 0.0, bus, *centre_validator, 0});
      spdlog::info("agent {}: runs the team's centre ({})", id, algorithm.name());
    }
    std::optional<process::SlotLatencyLog> latency;
    if (!latency_log.empty()) {
      latency.emplace(latency_log, id, 8 * num_steps + 64);
      latency->attach(*node);
    }

    std::map<std::string, int> watched;
    for (int peer : ids) {
      if (peer != id) watched[process::agent_participant_name(peer)] = peer;
    }
    if (protocol::needs_fusion_center(algorithm) && centre_on == 0) watched[process::kFusionCenterName] = 0;
    process::PeerMonitor monitor(bus, watched, std::chrono::milliseconds(long(startup_timeout * 1000)));
    std::set<int> peers_done;
    validator.subscribe<msg::Heartbeat>(bus, [&](const msg::Heartbeat& h) {
      if (h.done() && h.role() == msg::AGENT) peers_done.insert(static_cast<int>(h.sender()));
    });

    // Start-up barrier: every peer's endpoints matched before the first sample goes out (best-effort
    // QoS loses what is written unmatched; reliable QoS would deliver it anyway).
    bus.prepare<msg::Heartbeat>();
    const int agent_peers = static_cast<int>(ids.size()) - 1;
    const bool centralized = protocol::needs_fusion_center(algorithm);
    auto matched = [&] {
      const auto hb = bus.matched("coopnav/Heartbeat");
      if (hb.writer_matched < agent_peers || hb.reader_matched < agent_peers) return false;
      if (centralized && input.visual_inertial()) {  // cec_vio: the centre reads features and states, sends corrections
        return bus.matched("coopnav/FeatureFrame").writer_matched >= 1 &&
               bus.matched("coopnav/CecVioState").writer_matched >= 1 &&
               bus.matched("coopnav/CecVioCorrection").reader_matched >= 1;
      }
      if (input.inertial()) {  // the graph method: announcements, information sets and updates, everyone to everyone
        for (const char* topic : {"coopnav/NavigationBroadcast", "coopnav/InformationSet", "coopnav/GraphUpdate"}) {
          const auto m = bus.matched(topic);
          if (m.writer_matched < agent_peers || m.reader_matched < agent_peers) return false;
        }
        return true;
      }
      if (input.visual_inertial()) {  // disc_vio: every peer reads and writes frames, requests and replies
        for (const char* topic : {"coopnav/FeatureFrame", "coopnav/FeatureRequest", "coopnav/NeighbourReply"}) {
          const auto m = bus.matched(topic);
          if (m.writer_matched < agent_peers || m.reader_matched < agent_peers) return false;
        }
        return true;
      }
      if (centralized) {
        return bus.matched("coopnav/Odometry").writer_matched >= 1 &&
               bus.matched("coopnav/MeasurementSet").writer_matched >= 1 &&
               bus.matched("coopnav/Estimate").reader_matched >= 1;
      }
      return true;
    };
    const bool alone = algorithm.standalone();  // needs no one, and no one needs it
    const auto barrier_start = Clock::now();
    while (!alone && !resumed && !matched() && Clock::now() - barrier_start < std::chrono::duration<double>(startup_timeout) && !g_stop) {
      bus.poll(std::chrono::milliseconds(10));
    }
    if (!alone && !resumed && !matched()) spdlog::warn("agent {}: not every peer matched after {} s; starting anyway", id, startup_timeout);
    const auto settle = Clock::now();
    while (Clock::now() - settle < std::chrono::milliseconds(300)) bus.poll(std::chrono::milliseconds(10));
    bus.enable_injected_loss(true);  // --dds-loss: the link degrades once the team has formed
    spdlog::debug("agent {}: team matched after {:.3f} s", id,
                  std::chrono::duration<double>(Clock::now() - barrier_start).count());

    const auto files = agent::make_result_files(source, out_dir, id, resumed.has_value());
    if (!resumed) files->start(*node);
    if (resumed) node->rejoin();
    spdlog::info("agent {}: {} on {}, {} steps, profile {}", id, protocol::to_string(algorithm), source.name,
                 num_steps, dds.qos.empty() ? "default" : dds.qos);

    auto last_idle = Clock::now();
    auto check_peers = [&] {
      for (int back : node->take_readmitted()) monitor.readmit(back);
      for (int lost : monitor.newly_lost()) {
        if (peers_done.count(lost)) continue;
        spdlog::warn("agent {}: peer {} lost (liveliness)", id, lost);
        node->peer_lost(lost);
        if (centre) centre->peer_lost(lost);
        if (lost == centre_on) node->peer_lost(static_cast<int>(team.fusion_center_id));  // the centre was in it
      }
      if (Clock::now() - last_idle > std::chrono::milliseconds(500)) {
        node->idle();
        last_idle = Clock::now();
      }
    };

    long completed = 0;
    auto last_status = Clock::now();
    const double t_start = input.start_time();
    for (std::size_t k = 0; k < num_steps; ++k) {
      const long step = input.step_number(k);
      if (g_stop) throw std::runtime_error("interrupted");
      if (resumed && step <= resumed->step) continue;
      if (!input.in_team(id, step)) {
        spdlog::info("agent {}: leaves the team at step {}", id, step);
        break;
      }
      if (pace > 0) {
        const auto due = wall_start + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>((input.step_time(k) - t_start) / pace));
        while (Clock::now() < due && !g_stop) bus.poll(std::chrono::milliseconds(1));
      }
      node->start_frame(input.frame(id, k));  // this robot's own sensors: a planar step or a visual-inertial frame
      // Progress is the node's (what it waits for changed), not the arrival of samples: in a stuck team the
      // peers' repair requests keep arriving, and counting them hid the stall from both timers.
      auto progress = Clock::now();
      auto last_repair = progress, last_report = progress;
      std::string waiting_for = node->status();
      const auto step_start = Clock::now();
      const auto repair_period = std::chrono::duration<double>(repair_after);
      while (!node->step_done()) {
        if (g_stop) throw std::runtime_error("interrupted");
        bus.poll(std::chrono::milliseconds(5));
        check_peers();
        if (auto now_waiting = node->status(); now_waiting != waiting_for) {
          waiting_for = std::move(now_waiting);
          progress = Clock::now();
        }
        if (repair_after > 0 && Clock::now() - std::max(progress, last_repair) > repair_period) {
          node->request_repair();
          last_repair = Clock::now();
        }
        if (Clock::now() - std::max(progress, last_report) > std::chrono::seconds(5)) {
          spdlog::warn("agent {}: no progress for {:.0f} s: {}", id,
                       std::chrono::duration<double>(Clock::now() - progress).count(), waiting_for);
          last_report = Clock::now();
        }
        if (node->joining() && Clock::now() - step_start > std::chrono::duration<double>(join_timeout)) {
          node->give_up_joining();
        }
        if (Clock::now() - progress > std::chrono::duration<double>(stall_timeout)) {
          throw std::runtime_error("no progress for " + std::to_string(stall_timeout) + " s: " + node->status());
        }
      }
      files->record(*node);
      completed = step;
      if (Clock::now() - last_status > std::chrono::seconds(5)) {
        spdlog::info("agent {}: step {} of {}", id, step, num_steps);
        last_status = Clock::now();
      }
    }
    // Say we are done, then stay until every peer is done too, so our last messages reach them.
    const long end_step = completed + 1;
    node->leave(end_step, num_steps == 0 ? 0.0 : input.step_time(num_steps - 1));
    files->finish();
    const auto finish_start = Clock::now();
    while (!alone && Clock::now() - finish_start < std::chrono::duration<double>(finish_timeout) && !g_stop) {
      bus.poll(std::chrono::milliseconds(10));
      check_peers();
      bool all = !centre || centre->finished();  // a centre here serves the team until every robot has left
      for (int peer : ids) {
        if (peer != id && !peers_done.count(peer) && !monitor.lost().count(peer)) all = false;
      }
      if (all) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // last acknowledgements
    if (latency) latency->write();
    nlohmann::json t = traffic_json(bus.statistics());
    t["robot"] = id;
    t["algorithm"] = protocol::to_string(algorithm);
    t["steps_completed"] = completed;
    t["rejected_messages"] = validator.rejected_total();
    t["rejections"] = validator.rejections();
    t["gate_rejections"] = node->gate_rejections();
    t["gate_by_observer"] = protocol::gate_stats_json(node->gate_stats());  // this robot's own readings
    t["lost_peers"] = std::vector<int>(monitor.lost().begin(), monitor.lost().end());
    t["incarnation"] = team.incarnation;
    t["resumed_from_step"] = resumed ? resumed->step : -1;
    t["peer_restarts_seen"] = validator.new_incarnations();
    t["sequence_gaps"] = validator.sequence_gaps();
    t["repair"] = {{"requested", node->repair_stats().requested}, {"answered", node->repair_stats().answered}};
    nlohmann::json membership = nlohmann::json::array();
    for (const auto& e : node->membership()) membership.push_back({{"step", e.step}, {"robot", e.robot}, {"event", e.event}});
    t["membership"] = membership;
    t["injected_loss"] = {{"percent", dds.loss_percent}, {"dropped", bus.injected_drops()},
                          {"passed", bus.injected_passes()}};
    t["runs_centre"] = centre != nullptr;
    if (centre) {
      t["centre"] = {{"steps_completed", centre->step()},
                     {"gate_rejections", centre->gate_rejections()},
                     {"rejected_messages", centre_validator->rejected_total()}};
    }
    t["wall_time_s"] = std::chrono::duration<double>(Clock::now() - wall_start).count();
    t["peak_rss_mb"] = process::peak_rss_mb();
    io::write_json_atomic(files_dir / "traffic.json", t);
    spdlog::info("agent {}: finished {} steps in {:.2f} s", id, completed, t["wall_time_s"].get<double>());
    process::bound_teardown(std::chrono::seconds(10), 0);
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("agent {}: {}", id, e.what());
    process::bound_teardown(std::chrono::seconds(10), 1);
    return 1;
  }
}
