// coopnav-fusion-center: the centre of a team. Centralized (Kia et al. Algorithm 1): agents send odometry and
// measurements every step; the center runs the joint EKF and publishes every robot's estimate. cec_vio (Zhu et al.
// Sec. III): robots send their image's features and their state; the centre updates the joint state.
#include <csignal>
#include <spdlog/spdlog.h>

#include <chrono>
#include <thread>

#include "coopnav/io/results.hpp"
#include "coopnav/process/team_source.hpp"
#include "coopnav/process/process.hpp"
#include "coopnav/protocol/gate_report.hpp"
#include "coopnav/protocol/algorithm.hpp"
#include "coopnav/protocol/fusion_center_node.hpp"
#include "coopnav/protocol/team_runner.hpp"

using namespace coopnav;
using Clock = std::chrono::steady_clock;

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }
nlohmann::json gate_by_observer(const estimation::CentralizedEkf& f) {
  nlohmann::json j = nlohmann::json::object();
  for (int id : f.robots()) j[std::to_string(id)] = 0;
  for (const auto& [id, n] : f.gate_rejections_by_observer()) j[std::to_string(id)] = n;
  return j;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"coopnav-fusion-center: the centralized cooperative-localization filter of a team"};
  std::string out_dir = "runs/center", log_level = "info";
  process::SourceOptions source_options;
  long joint_every = 10;
  std::string algorithm_name = "centralized";
  double stall_timeout = 60.0, startup_timeout = 30.0;
  process::DdsCliOptions dds;
  process::add_source_options(app, source_options);
  app.add_option("--out", out_dir, "run directory (the center writes RUN/fusion_center/)");
  app.add_option("--algorithm", algorithm_name, "the team's algorithm: centralized, or cec_vio (its centre)");
  app.add_option("--joint-every", joint_every, "publish the joint estimate every this many steps (0: never)");
  app.add_option("--stall-timeout", stall_timeout, "give up when no step completes for this many seconds");
  app.add_option("--startup-timeout", startup_timeout, "an agent never discovered within this many seconds is lost");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error");
  process::add_dds_options(app, dds);
  CLI11_PARSE(app, argc, argv);

  const std::filesystem::path dir = std::filesystem::path(out_dir) / "fusion_center";
  process::setup_logging(log_level, dir / "fusion_center.log");
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const auto wall_start = Clock::now();
  try {
    auto source = process::load_team_source(source_options);
    auto team = source.input.team;
    team.incarnation = process::next_incarnation(dir);
    transport::DdsBus bus(process::dds_config(dds, 0, process::kFusionCenterName));
    transport::MessageValidator validator(source.input.description);
    validator.set_current_step(0);  // from the start, a message far from our step is refused
    const auto algorithm = protocol::algorithm_from_string(algorithm_name);
    source.input.team = team;
    const auto node = protocol::make_center_node(algorithm, {source.input, 0, 0.0, bus, validator, joint_every});
    protocol::CenterNode& center = *node;
    const auto* planar = dynamic_cast<const protocol::FusionCenterNode*>(node.get());
    std::map<std::string, int> watched;
    for (int id : source.robot_ids()) watched[process::agent_participant_name(id)] = id;
    process::PeerMonitor monitor(bus, watched, std::chrono::milliseconds(long(startup_timeout * 1000)));
    spdlog::info("fusion center: {} robots, {}, {}", source.robot_ids().size(), source.name, algorithm.name());

    long last_step = center.step();
    auto progress = Clock::now();
    while (!center.finished()) {
      if (g_stop) throw std::runtime_error("interrupted");
      bus.poll(std::chrono::milliseconds(5));
      for (int lost : monitor.newly_lost()) center.peer_lost(lost);
      if (center.step() != last_step) {
        last_step = center.step();
        progress = Clock::now();
      } else if (Clock::now() - progress > std::chrono::duration<double>(stall_timeout)) {
        throw std::runtime_error("no progress for " + std::to_string(stall_timeout) + " s: " + center.status());
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // last estimates reach the agents
    const auto& s = bus.statistics();
    io::write_json_atomic(dir / "traffic.json",
                          {{"steps_completed", center.step()},
                           {"sent_total", {{"messages", s.total_sent().messages}, {"bytes", s.total_sent().bytes}}},
                           {"received_total",
                            {{"messages", s.total_received().messages}, {"bytes", s.total_received().bytes}}},
                           {"rejected_messages", validator.rejected_total()},
                           {"gate_rejections", center.gate_rejections()},
                           {"gate_by_observer", protocol::gate_stats_json(center.gate_stats())},
                           {"gate_rejections_by_observer",
                            planar ? gate_by_observer(planar->filter()) : nlohmann::json::object()},
                           {"peak_rss_mb", process::peak_rss_mb()},
                           {"wall_time_s", std::chrono::duration<double>(Clock::now() - wall_start).count()}});
    spdlog::info("fusion center: finished at step {}", center.step());
    process::bound_teardown(std::chrono::seconds(10), 0);
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("fusion center: {}", e.what());
    process::bound_teardown(std::chrono::seconds(10), 1);
    return 1;
  }
}
