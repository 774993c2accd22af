// What the chi-square gate and its recovery rule (estimation/common.hpp, GateRecoveryOptions) did, for the log and
// the result files: the estimators only count (no I/O in common/estimation); the nodes that hold a gate log each
// recovery event once, and processes and the team runner report the per-robot counts in one shape.
#pragma once

#include <cstddef>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "coopnav/estimation/common.hpp"

namespace coopnav::protocol {

using GateStatsByRobot = std::map<int, estimation::ObserverGateStats>;

/// Logs (spdlog, warn) the recovery events of `gate` from index `logged` on and advances `logged`. `who` names the
/// holder ("agent 3", "fusion center").
void log_recovery_events(const estimation::Gate& gate, std::size_t& logged, const std::string& who);

/// Adds `from` into `into`: counts summed, longest stretch the maximum (a robot's readings are gated in one place
/// per algorithm, so the sum is that place's count).
void merge_gate_stats(GateStatsByRobot& into, const GateStatsByRobot& from);

/// {"<robot>": {"accepted", "rejected", "recovery_events", "longest_lockout_s"}, ...}
nlohmann::json gate_stats_json(const GateStatsByRobot& stats);
/// The inverse of gate_stats_json (missing fields are 0); throws nlohmann::json errors on wrong types.
GateStatsByRobot gate_stats_from_json(const nlohmann::json& j);

}  // namespace coopnav::protocol
