#include "coopnav/protocol/gate_report.hpp"

#include <algorithm>

#include <spdlog/spdlog.h>

namespace coopnav::protocol {

void log_recovery_events(const estimation::Gate& gate, std::size_t& logged, const std::string& who) {
  const auto& events = gate.recovery_events();
  for (; logged < events.size(); ++logged) {
    const auto& e = events[logged];
    spdlog::warn("{}: gate recovery for robot {} at t = {:.2f} s (step {}): all its readings rejected for {:.2f} s "
                 "({} readings); its own covariance is inflated by {:.3f} m in position and {:.1f} deg in heading "
                 "(1 sigma, {:.3g} of the cap)",
                 who, e.robot, e.t, e.step, e.locked_s, e.rejected, e.position_sigma, e.heading_sigma * 180.0 / M_PI,
                 e.alpha);
  }
}

void merge_gate_stats(GateStatsByRobot& into, const GateStatsByRobot& from) {
  for (const auto& [id, s] : from) {
    auto& d = into[id];
    d.accepted += s.accepted;
    d.rejected += s.rejected;
    d.recovery_events += s.recovery_events;
    d.longest_lockout_s = std::max(d.longest_lockout_s, s.longest_lockout_s);
  }
}

nlohmann::json gate_stats_json(const GateStatsByRobot& stats) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [id, s] : stats) {
    j[std::to_string(id)] = {{"accepted", s.accepted},
                             {"rejected", s.rejected},
                             {"recovery_events", s.recovery_events},
                             {"longest_lockout_s", s.longest_lockout_s}};
  }
  return j;
}

GateStatsByRobot gate_stats_from_json(const nlohmann::json& j) {
  GateStatsByRobot out;
  if (!j.is_object()) return out;
  for (const auto& [key, v] : j.items()) {
    auto& s = out[std::stoi(key)];
    s.accepted = v.value("accepted", 0L);
    s.rejected = v.value("rejected", 0L);
    s.recovery_events = v.value("recovery_events", 0L);
    s.longest_lockout_s = v.value("longest_lockout_s", 0.0);
  }
  return out;
}

}  // namespace coopnav::protocol
