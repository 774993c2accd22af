// Opt-in event log of the ordered updates for the update-latency benchmark (BENCHMARKS.md, "Update
// latency over DDS"; bench/dds_scale.py --latency). An agent started with `--latency-log FILE` records,
// for every slot (step, order) of the interim-master protocol, when it published the update-message (as
// interim master) and when it applied it, on CLOCK_MONOTONIC — one clock for every process of the host
// on Linux, so the records of all agents can be joined: latency of slot (step, order) = the last agent's
// "applied" minus the master's "published".
//
// Cheap: an event is a clock read and an append to a reserved vector; the file is written once, at the
// end (CSV: event,step,order,agent,t_ns with event P = published, A = applied). Off unless asked for.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "coopnav/protocol/agent_node.hpp"

namespace coopnav::process {

class SlotLatencyLog {
public:
  SlotLatencyLog(std::filesystem::path file, int agent_id, std::size_t expected_events = 1 << 16);
  /// Installs the node's slot trace; the log must outlive the node's use of it.
  void attach(protocol::AgentNode& node);
  /// Writes the file (atomically: FILE.tmp, then renamed). Throws std::runtime_error naming the file.
  void write() const;
  std::size_t size() const { return events_.size(); }

  /// CLOCK_MONOTONIC in ns.
  static std::int64_t now_ns();

private:
  struct Event {
    char kind;  // 'P' published, 'A' applied
    long step;
    long order;
    std::int64_t t_ns;
  };
  std::filesystem::path file_;
  int agent_id_;
  std::vector<Event> events_;
};

}  // namespace coopnav::process
