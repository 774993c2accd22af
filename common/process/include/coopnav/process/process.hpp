// What every coopnav process shares: DDS options on the command line, logging to console and file,
// and watching peers' liveliness. Processes stay thin: sensors -> protocol node <-> bus -> files.
#pragma once

#include <CLI/CLI.hpp>
#include <chrono>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "coopnav/transport/dds_bus.hpp"

namespace coopnav::process {

struct DdsCliOptions {
  std::string qos;                 ///< FILE[:PROFILE]; empty: configs/qos/profiles.xml:default
  int domain = 0;
  std::string team;                ///< --team: the team's DDS partition (DdsConfig::team); empty: no team
  std::string interface_address;   ///< --dds-interface (namespace profile)
  std::vector<std::string> peers;  ///< --dds-peers
  double loss_percent = 0.0;       ///< --dds-loss (Fast DDS test transport, deterministic)
  std::uint64_t loss_seed = 0;     ///< --dds-loss-seed (default: the participant id)
  std::string security_dir;        ///< --dds-security (deploy/make_security.sh): authentication, encryption, access control
};

/// --qos, --domain, --team, --dds-interface, --dds-peers, --dds-loss, --dds-loss-seed, --dds-security.
void add_dds_options(CLI::App& app, DdsCliOptions& options);
/// CLI11 check of a --team value: "" when valid, else why (transport::check_team_name).
std::string team_option_error(const std::string& team);

/// The DdsConfig of a participant named `name` with participant id `participant_id` (-1: automatic).
transport::DdsConfig dds_config(const DdsCliOptions& options, int participant_id, const std::string& name);

/// A fresh team name for one run, "run-" + 16 hex digits (random device, pid and clock mixed), so that teams
/// started at the same time on one DDS domain never hear each other.
std::string new_team_name();

/// Participant names: "coopnav-agent-<id>", "coopnav-fusion-center".
std::string agent_participant_name(int id);
inline const char* kFusionCenterName = "coopnav-fusion-center";

/// Logs to stderr and, if `file` is given, to that file (flushed on every line of level info and above).
/// `append`: keep what the file holds (a restarted process).
void setup_logging(const std::string& level, const std::filesystem::path& file = {}, bool append = false);

/// Called once a process has written everything it owes: if what comes after (the DDS entities' deletion, Fast
/// DDS's threads at exit) takes longer than `limit`, says so on stderr and ends the process with `exit_code`
/// (nothing is left to flush). A finished agent was once kept alive there for 90 s, until `coopnav run --timeout`
/// killed it, after peers had been SIGKILLed (Fast DDS 2.9.1; RELIABILITY.md).
void bound_teardown(std::chrono::seconds limit, int exit_code);

/// The process's peak resident memory so far (getrusage ru_maxrss), MB, for traffic.json.
double peak_rss_mb();

/// This process's incarnation (its start, Unix seconds), strictly greater than the one recorded in
/// DIR/incarnation by a previous run of the same robot (a restart within the same second gets +1); records it.
std::uint32_t next_incarnation(const std::filesystem::path& dir);

/// Watches the discovery state of the participants a process depends on. A peer is lost when DDS drops
/// or removes its participant (lease expired: SIGKILL, cable cut) or when it was never seen within the
/// start-up timeout.
class PeerMonitor {
public:
  PeerMonitor(const transport::DdsBus& bus, std::map<std::string, int> peers_by_name,
              std::chrono::milliseconds startup_timeout);
  /// Peers lost since the last call.
  std::vector<int> newly_lost();
  const std::set<int>& lost() const { return lost_; }
  /// A lost peer is back in the team (rejoined): it can be lost again, once it has been heard alive (its first
  /// liveliness beat can come after its first data: a restarted process) or when the start-up timeout passes
  /// without a beat.
  void readmit(int id) {
    if (lost_.erase(id)) readmitted_at_[id] = std::chrono::steady_clock::now();
  }

private:
  const transport::DdsBus& bus_;
  std::map<std::string, int> peers_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::milliseconds startup_timeout_;
  std::set<int> lost_;
  std::map<int, std::chrono::steady_clock::time_point> readmitted_at_;  // not heard alive since its readmission
};

}  // namespace coopnav::process
