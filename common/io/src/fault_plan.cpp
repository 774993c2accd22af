// Fault-plan YAML loader (schema: configs/faults/README.md). Same error style as the scenario loader:
// every value goes through a Field, so every error names file, line, key path and what was expected.
#include "coopnav/io/fault_plan.hpp"

#include <yaml-cpp/yaml.h>

#include <set>

#include "yaml_field.hpp"

namespace coopnav::io {

using detail::Field;

const char* to_string(FaultAction a) {
  switch (a) {
    case FaultAction::Loss: return "loss";
    case FaultAction::Partition: return "partition";
    case FaultAction::Bandwidth: return "bandwidth";
    case FaultAction::Kill: return "kill";
    case FaultAction::Restart: return "restart";
  }
  return "?";
}

namespace {

FaultAction action_of(const Field& f) {
  const std::string s = f.str();
  for (auto a : {FaultAction::Loss, FaultAction::Partition, FaultAction::Bandwidth, FaultAction::Kill,
                 FaultAction::Restart}) {
    if (s == to_string(a)) return a;
  }
  f.fail("unknown action '" + s + "' (expected one of: loss, partition, bandwidth, kill, restart)");
}

std::vector<int> id_list(const Field& f, bool allow_all) {
  if (f.node().IsScalar() && allow_all && f.node().Scalar() == "all") return {};
  if (!f.node().IsSequence()) {
    f.fail(std::string("expected a list of robot ids like [1, 2]") + (allow_all ? " or 'all'" : ""));
  }
  std::vector<int> ids;
  std::set<int> seen;
  for (const auto& e : f.seq()) {
    const int id = e.robot_id();
    if (!seen.insert(id).second) e.fail("robot id " + std::to_string(id) + " listed twice");
    ids.push_back(id);
  }
  if (ids.empty()) f.fail("expected at least one robot id (or 'all')");
  return ids;
}

FaultEvent parse_event(const Field& f) {
  f.expect_map();
  FaultEvent e;
  e.line = f.line();
  e.action = action_of(f.req("action"));
  std::vector<std::string> allowed = {"action", "at", "at_step"};
  switch (e.action) {
    case FaultAction::Loss: allowed.insert(allowed.end(), {"percent", "agents", "to", "duration"}); break;
    case FaultAction::Partition: allowed.insert(allowed.end(), {"agents", "duration"}); break;
    case FaultAction::Bandwidth: allowed.insert(allowed.end(), {"rate_kbit", "agents", "duration"}); break;
    case FaultAction::Kill: allowed.insert(allowed.end(), {"agent", "target"}); break;
    case FaultAction::Restart: allowed.insert(allowed.end(), {"agent"}); break;
  }
  f.allow_keys(allowed);
  const auto at = f.opt("at");
  const auto at_step = f.opt("at_step");
  if (at && at_step) at_step->fail("give either 'at' (seconds) or 'at_step', not both");
  if (!at && !at_step) f.fail_at("at", "missing 'at' (seconds after the start) or 'at_step' (a step)");
  if (at) e.at_s = at->non_negative();
  if (at_step) {
    const long long k = at_step->integer();
    if (k < 0) at_step->fail("expected a step >= 0, got '" + at_step->node().Scalar() + "'");
    e.at_step = static_cast<long>(k);
  }
  if (const auto d = f.opt("duration")) e.duration_s = d->positive();
  if (const auto a = f.opt("agents")) e.agents = id_list(*a, true);
  switch (e.action) {
    case FaultAction::Loss: {
      const auto p = f.req("percent");
      e.percent = p.number();
      if (!(e.percent > 0.0 && e.percent <= 100.0)) p.fail("expected a percentage in (0, 100], got '" + p.node().Scalar() + "'");
      if (const auto t = f.opt("to")) e.to = id_list(*t, false);
      break;
    }
    case FaultAction::Partition:
      if (!f.opt("agents")) f.fail_at("agents", "missing required key 'agents' (whom to cut off)");
      break;
    case FaultAction::Bandwidth: e.rate_kbit = f.req("rate_kbit").positive(); break;
    case FaultAction::Kill: {
      const auto agent = f.opt("agent");
      const auto target = f.opt("target");
      if (agent && target) target->fail("give either 'agent: ID' or 'target: center', not both");
      if (target) {
        if (target->str() != "center") target->fail("expected 'center', got '" + target->str() + "'");
        e.center = true;
      } else if (agent) {
        e.agent = agent->robot_id();
      } else {
        f.fail_at("agent", "missing 'agent: ID' (or 'target: center')");
      }
      break;
    }
    case FaultAction::Restart: e.agent = f.req("agent").robot_id(); break;
  }
  return e;
}

FaultPlan parse_root(const std::string& text, const std::string& file) {
  const YAML::Node root = detail::load_yaml(text, file);
  const Field top(root, "", file, 1);
  if (!root.IsMap()) top.fail("expected a map with 'events' (a fault plan), got something else");
  top.allow_keys({"name", "description", "events"});
  FaultPlan plan;
  plan.source_file = file;
  if (const auto n = top.opt("name")) plan.name = n->str();
  if (const auto d = top.opt("description")) plan.description = d->str();
  const auto events = top.req("events");
  for (const auto& ev : events.seq()) plan.events.push_back(parse_event(ev));
  if (plan.events.empty()) events.fail("expected at least one event");
  // A restart needs the agent dead first: a kill of it earlier in the plan.
  std::set<int> killed;
  for (std::size_t i = 0; i < plan.events.size(); ++i) {
    const auto& e = plan.events[i];
    if (e.action == FaultAction::Kill && !e.center) killed.insert(e.agent);
    if (e.action == FaultAction::Restart && !killed.count(e.agent)) {
      throw ConfigError(file, "events[" + std::to_string(i) + "].agent", e.line,
                        "restart of agent " + std::to_string(e.agent) + " without a kill of it earlier in the plan");
    }
  }
  if (plan.name.empty()) {
    const auto slash = file.find_last_of('/');
    plan.name = file.substr(slash == std::string::npos ? 0 : slash + 1);
    if (const auto dot = plan.name.rfind('.'); dot != std::string::npos) plan.name.resize(dot);
  }
  return plan;
}

}  // namespace

bool FaultPlan::needs_network() const {
  for (const auto& e : events) {
    if (e.needs_network()) return true;
  }
  return false;
}

std::vector<int> FaultPlan::robots_named() const {
  std::set<int> ids;
  for (const auto& e : events) {
    ids.insert(e.agents.begin(), e.agents.end());
    ids.insert(e.to.begin(), e.to.end());
    if (e.agent > 0) ids.insert(e.agent);
  }
  return {ids.begin(), ids.end()};
}

FaultPlan load_fault_plan(const std::string& path) {
  return parse_root(detail::read_config_file(path, "fault-plan file"), path);
}

FaultPlan parse_fault_plan(const std::string& yaml_text, const std::string& file_name) {
  return parse_root(yaml_text, file_name);
}

void check_fault_plan(const FaultPlan& plan, const std::vector<int>& robots, bool has_fusion_center) {
  const std::set<int> known(robots.begin(), robots.end());
  std::string list;
  for (int id : robots) list += (list.empty() ? "" : ", ") + std::to_string(id);
  for (std::size_t i = 0; i < plan.events.size(); ++i) {
    const auto& e = plan.events[i];
    const std::string path = "events[" + std::to_string(i) + "]";
    auto check = [&](int id, const char* key) {
      if (!known.count(id)) {
        throw ConfigError(plan.source_file, path + "." + key, e.line,
                          "robot " + std::to_string(id) + " is not in the scenario (robots are " + list + ")");
      }
    };
    for (int id : e.agents) check(id, "agents");
    for (int id : e.to) check(id, "to");
    if (e.agent > 0) check(e.agent, "agent");
    if (e.center && !has_fusion_center) {
      throw ConfigError(plan.source_file, path + ".target", e.line,
                        "kill of the fusion center, but this algorithm runs without one (use centralized)");
    }
  }
}

nlohmann::json to_json(const FaultEvent& e) {
  nlohmann::json j;
  j["action"] = to_string(e.action);
  j["plan_line"] = e.line;
  if (e.at_s) j["at_s"] = *e.at_s;
  if (e.at_step) j["at_step"] = *e.at_step;
  if (e.duration_s) j["duration_s"] = *e.duration_s;
  if (e.needs_network()) {
    if (e.agents.empty()) {
      j["agents"] = "all";
    } else {
      j["agents"] = e.agents;
    }
  }
  if (!e.to.empty()) j["to"] = e.to;
  if (e.action == FaultAction::Loss) j["percent"] = e.percent;
  if (e.action == FaultAction::Bandwidth) j["rate_kbit"] = e.rate_kbit;
  if (e.center) j["target"] = "center";
  if (e.agent > 0) j["agent"] = e.agent;
  return j;
}

}  // namespace coopnav::io
