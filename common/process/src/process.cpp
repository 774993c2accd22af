#include "coopnav/process/process.hpp"

#include <sys/resource.h>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <random>
#include <string>
#include <thread>

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace coopnav::process {

std::string team_option_error(const std::string& team) {
  try {
    transport::check_team_name(team);
    return {};
  } catch (const std::exception& e) {
    return e.what();
  }
}

void add_dds_options(CLI::App& app, DdsCliOptions& o) {
  app.add_option("--qos", o.qos, "DDS QoS profiles FILE[:PROFILE] (default: configs/qos/profiles.xml:default)");
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--team", o.team,
                 "team (run id): the DDS partition of every writer and reader; processes of other teams on the same "
                 "domain are ignored (coopnav run and the launcher give every run its own)")
      ->check(team_option_error);
  app.add_option("--dds-interface", o.interface_address,
                 "the only IPv4 address to use (profile 'namespace': agents in network namespaces)");
  app.add_option("--dds-peers", o.peers, "unicast discovery peers (IPv4 addresses)")->delimiter(',');
  app.add_option("--dds-loss", o.loss_percent,
                 "drop this % of outgoing RTPS messages (Fast DDS test transport, deterministic; UDP profiles)")
      ->check(CLI::Range(0.0, 100.0));
  app.add_option("--dds-loss-seed", o.loss_seed, "seed of the drop sequence (default: the participant id)");
  app.add_option("--dds-security", o.security_dir,
                 "DDS Security material (deploy/make_security.sh DIR): PKI-DH authentication, AES-GCM encryption, "
                 "access control; the identity is DIR/<participant name>/");
}

transport::DdsConfig dds_config(const DdsCliOptions& o, int participant_id, const std::string& name) {
  auto c = transport::parse_qos_argument(o.qos.empty() ? transport::default_profiles_file() : o.qos);
  c.domain_id = o.domain;
  c.team = o.team;
  c.participant_id = participant_id;
  c.participant_name = name;
  c.interface_address = o.interface_address;
  c.peers = o.peers;
  c.loss_percent = o.loss_percent;
  c.security_dir = o.security_dir;
  c.loss_seed = o.loss_seed != 0 ? o.loss_seed : static_cast<std::uint64_t>(participant_id + 1000);
  return c;
}

std::string new_team_name() {
  std::random_device rd;
  std::uint64_t z = (std::uint64_t(rd()) << 32) ^ rd();
  z ^= std::uint64_t(::getpid()) * 0x9E3779B97F4A7C15ull;
  z ^= static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;  // splitmix64 finalizer: every input bit moves every output bit
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  char buf[24];
  std::snprintf(buf, sizeof buf, "run-%016llx", static_cast<unsigned long long>(z));
  return buf;
}

std::string agent_participant_name(int id) { return "coopnav-agent-" + std::to_string(id); }

void setup_logging(const std::string& level, const std::filesystem::path& file, bool append) {
  std::vector<spdlog::sink_ptr> sinks;
  sinks.push_back(std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  if (!file.empty()) {
    if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
    sinks.push_back(std::make_shared<spdlog::sinks::basic_file_sink_mt>(file.string(), !append));
  }
  auto logger = std::make_shared<spdlog::logger>("coopnav", sinks.begin(), sinks.end());
  logger->set_level(spdlog::level::from_str(level));
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
}

double peak_rss_mb() {
  struct rusage u {};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // kB on Linux
}

void bound_teardown(std::chrono::seconds limit, int exit_code) {
  std::thread([limit, exit_code] {
    std::this_thread::sleep_for(limit);
    // Plain write(2): spdlog and stdio may be half torn down by now.
    const std::string m = "coopnav: teardown took more than " + std::to_string(limit.count()) +
                          " s (Fast DDS); exiting with " + std::to_string(exit_code) + ", everything was written\n";
    [[maybe_unused]] const auto n = ::write(2, m.data(), m.size());
    ::_exit(exit_code);
  }).detach();
}

std::uint32_t next_incarnation(const std::filesystem::path& dir) {
  std::uint64_t previous = 0;
  {
    std::ifstream f(dir / "incarnation");
    if (f) f >> previous;
  }
  const auto now = static_cast<std::uint64_t>(std::time(nullptr));
  const auto inc = static_cast<std::uint32_t>(std::max(now, previous + 1));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "incarnation") << inc << "\n";
  return inc;
}

PeerMonitor::PeerMonitor(const transport::DdsBus& bus, std::map<std::string, int> peers_by_name,
                         std::chrono::milliseconds startup_timeout)
    : bus_(bus), peers_(std::move(peers_by_name)), start_(std::chrono::steady_clock::now()),
      startup_timeout_(startup_timeout) {}

std::vector<int> PeerMonitor::newly_lost() {
  std::vector<int> out;
  const auto seen = bus_.participants_by_name();
  const auto now = std::chrono::steady_clock::now();
  const bool startup_over = now - start_ > startup_timeout_;
  for (const auto& [name, id] : peers_) {
    if (lost_.count(id)) continue;
    auto it = seen.find(name);
    const bool alive = it != seen.end() && it->second;
    if (auto r = readmitted_at_.find(id); r != readmitted_at_.end()) {
      if (alive || now - r->second > startup_timeout_) {
        readmitted_at_.erase(r);
      } else {
        continue;  // readmitted, its beats not heard yet
      }
    }
    const bool gone = it == seen.end() ? startup_over : !it->second;
    if (gone) {
      lost_.insert(id);
      out.push_back(id);
    }
  }
  return out;
}

}  // namespace coopnav::process
