// coopnav-dds-probe: one participant of a many-process DDS check (tests/transport and `make demo`
// before the agents existed). Publishes --samples reliable Heartbeats, receives everyone else's,
// reports discovery time, then announces "done" and waits until every peer is done too, so that
// no process leaves before its samples were delivered. With --idle S it only holds its participant for S
// seconds without ever polling (a busy process: tests/transport's liveliness test kills it meanwhile).
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <map>
#include <set>
#include <thread>

#include "coopnav/transport/dds_bus.hpp"
#include "coopnav/transport/validation.hpp"

using namespace coopnav;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  CLI::App app{"coopnav-dds-probe: many-process DDS discovery and reliable-delivery check"};
  std::string qos = transport::default_profiles_file() + ":default";
  int id = 1, team = 2, samples = 20, domain = 0;
  std::string team_name;
  double timeout_s = 60, idle_s = 0;
  app.add_option("--qos", qos, "QoS profiles FILE[:PROFILE]");
  app.add_option("--id", id, "this participant's id (1..team)")->required()->check(CLI::Range(1, 119));
  app.add_option("--team", team, "number of participants")->required()->check(CLI::Range(1, 119));
  app.add_option("--samples", samples, "reliable samples each participant publishes")->check(CLI::Range(1, 100000));
  app.add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--team-name", team_name, "DDS partition of the participants (DdsConfig::team; default: none)");
  app.add_option("--timeout", timeout_s, "give up after this many seconds");
  app.add_option("--idle", idle_s,
                 "only create the participant and sleep this many seconds without polling, then exit "
                 "(liveliness test: a busy process stays alive)");
  CLI11_PARSE(app, argc, argv);
  if (std::getenv("COOPNAV_DEBUG")) spdlog::set_level(spdlog::level::debug);

  try {
    auto config = transport::parse_qos_argument(qos);
    config.domain_id = domain;
    config.team = team_name;
    config.participant_id = id;
    config.participant_name = "coopnav-dds-probe-" + std::to_string(id);
    transport::DdsBus bus(config);
    if (idle_s > 0) {
      std::printf("probe %d: idle for %.1f s\n", id, idle_s);
      std::fflush(stdout);
      std::this_thread::sleep_for(std::chrono::duration<double>(idle_s));
      return 0;
    }

    transport::TeamDescription desc;
    for (int i = 1; i <= team; ++i) desc.state_dims[i] = 3;
    transport::MessageValidator validator(desc);

    const auto start = Clock::now();
    std::map<std::uint32_t, std::set<std::uint64_t>> got;  // sender -> seqs received
    std::set<std::uint32_t> done_peers;
    double discovery_s = -1;
    validator.subscribe<msg::Heartbeat>(bus, [&](const msg::Heartbeat& h) {
      if (static_cast<int>(h.sender()) == id) return;
      if (h.done()) {
        done_peers.insert(h.sender());
      } else {
        got[h.sender()].insert(h.seq());
      }
    });

    auto complete = [&] {
      if (static_cast<int>(got.size()) < team - 1) return false;
      for (const auto& [_, s] : got) {
        if (static_cast<int>(s.size()) < samples) return false;
      }
      return true;
    };

    std::uint64_t seq = 0;
    auto heartbeat = [&](bool done) {
      msg::Heartbeat h;
      h.sender(id);
      h.seq(++seq);
      h.step(static_cast<long long>(seq));
      h.stamp(std::chrono::duration<double>(Clock::now() - start).count());
      h.role(msg::TOOL);
      h.done(done);
      bus.publish(h);
    };
    bool sent_done = false;
    while (true) {
      const double t = std::chrono::duration<double>(Clock::now() - start).count();
      if (t > timeout_s) {
        std::string missing;
        for (int j = 1; j <= team; ++j) {
          if (j != id && !got.count(j)) missing += " " + std::to_string(j);
        }
        spdlog::error("probe {}: timeout after {:.1f} s: heard from {} of {} peers (missing:{}), done peers {}",
                      id, t, got.size(), team - 1, missing, done_peers.size());
        spdlog::error("probe {}: discovered {} participants, rejected {}", id, bus.peer_count(),
                      validator.rejected_total());
        return 2;
      }
      if (static_cast<int>(seq) < samples) heartbeat(false);
      bus.poll(std::chrono::milliseconds(20));
      if (discovery_s < 0 && static_cast<int>(got.size()) == team - 1) discovery_s = t;
      if (!sent_done && static_cast<int>(seq) >= samples && complete()) {
        heartbeat(true);
        sent_done = true;
      }
      if (sent_done && static_cast<int>(done_peers.size()) == team - 1) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let the last acks go out
    const auto& s = bus.statistics();
    std::printf("probe %d: %zu participants discovered; heard all %d peers after %.3f s; received %zu samples (%zu bytes), rejected %zu\n",
                id, bus.peer_count(), team - 1, discovery_s, s.total_received().messages, s.total_received().bytes,
                validator.rejected_total());
    // Rejections are reported, not fatal: they can only come from a participant outside this team that
    // shares the domain (the team's own samples are all well formed).
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("probe {}: {}", id, e.what());
    return 1;
  }
}
