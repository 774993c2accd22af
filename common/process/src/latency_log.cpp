#include "coopnav/process/latency_log.hpp"

#include <time.h>

#include <cstdio>
#include <stdexcept>
#include <system_error>

namespace coopnav::process {

SlotLatencyLog::SlotLatencyLog(std::filesystem::path file, int agent_id, std::size_t expected_events)
    : file_(std::move(file)), agent_id_(agent_id) {
  events_.reserve(expected_events);
}

std::int64_t SlotLatencyLog::now_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

void SlotLatencyLog::attach(protocol::AgentNode& node) {
  protocol::AgentNode::SlotTrace trace;
  trace.published = [this](long step, long order) { events_.push_back({'P', step, order, now_ns()}); };
  trace.applied = [this](long step, long order) { events_.push_back({'A', step, order, now_ns()}); };
  node.set_slot_trace(std::move(trace));
}

void SlotLatencyLog::write() const {
  if (!file_.parent_path().empty()) {
    std::error_code ec;
    std::filesystem::create_directories(file_.parent_path(), ec);
  }
  const auto tmp = file_.string() + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f) throw std::runtime_error("--latency-log: cannot write " + tmp);
  std::fprintf(f, "event,step,order,agent,t_ns\n");
  for (const auto& e : events_) {
    std::fprintf(f, "%c,%ld,%ld,%d,%lld\n", e.kind, e.step, e.order, agent_id_, static_cast<long long>(e.t_ns));
  }
  const bool ok = std::fflush(f) == 0 && !std::ferror(f);
  std::fclose(f);
  std::error_code ec;
  if (ok) std::filesystem::rename(tmp, file_, ec);
  if (!ok || ec) throw std::runtime_error("--latency-log: cannot write " + file_.string());
}

}  // namespace coopnav::process
