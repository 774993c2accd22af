#include "coopnav/process/fault_injector.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace coopnav::process {

namespace {
constexpr const char* kTable = "coopnav_fault";

std::string ns_exec(const std::string& ns, const std::string& cmd) { return "ip netns exec " + ns + " " + cmd; }
}  // namespace

std::pair<int, std::string> run_shell(const std::string& command) {
  std::string out;
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (!p) return {-1, "cannot run " + command};
  char buf[256];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int rc = ::pclose(p);
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return {rc, out};
}

FaultInjector::FaultInjector(io::FaultPlan plan, NetworkLayout network, const std::filesystem::path& log_file,
                             std::vector<std::string> restart_args)
    : plan_(std::move(plan)),
      network_(std::move(network)),
      file_(log_file),
      restart_args_(std::move(restart_args)),
      fired_(plan_.events.size(), false) {
  if (plan_.needs_network() && network_.ns.empty()) {
    throw std::invalid_argument("fault plan '" + plan_.name +
                                "' has network faults (loss, partition, bandwidth): they need the agents in network "
                                "namespaces (root, --netns)");
  }
  file_.write_line("# fault plan " + plan_.name + " (" + plan_.source_file + "): " + plan_.description);
  file_.write_line("# t_s (since the team formed)  step (slowest agent)  event  what  [commands]");
}

FaultInjector::~FaultInjector() { undo_all(); }

std::vector<int> FaultInjector::targets(const io::FaultEvent& e) const {
  if (!e.agents.empty()) return e.agents;
  std::vector<int> all;
  for (const auto& [id, ns] : network_.ns) all.push_back(id);  // includes the fusion center (0), if any
  return all;
}

void FaultInjector::record(std::size_t i, const std::string& what, TeamControl& team,
                           const std::vector<std::string>& commands, bool ok, const std::string& error, long step) {
  const double t = formed_ ? std::chrono::duration<double>(std::chrono::steady_clock::now() - t_formed_).count() : 0.0;
  if (step == -2) step = team.lowest_step();
  nlohmann::json j = io::to_json(plan_.events[i]);
  j["event"] = i;
  j["what"] = what;
  j["t_s"] = t;
  j["wall_since_start_s"] = team.elapsed_s();
  j["slowest_step"] = step;
  j["ok"] = ok;
  if (!commands.empty()) j["commands"] = commands;
  if (!error.empty()) j["error"] = error;
  log_.push_back(j);
  char head[96];
  std::snprintf(head, sizeof head, "%9.3f  %6ld  event %zu  ", t, step, i);
  std::string line = head + what + (ok ? "" : "  FAILED: " + error);
  for (const auto& c : commands) line += "\n    $ " + c;
  file_.write_line(line);
  if (ok) {
    spdlog::info("fault plan: t = {:.3f} s, step {}: {}", t, step, what);
  } else {
    spdlog::error("fault plan: t = {:.3f} s, step {}: {} failed: {}", t, step, what, error);
  }
}

void FaultInjector::fire(std::size_t i, TeamControl& team) {
  const io::FaultEvent& e = plan_.events[i];
  const long step_before = team.lowest_step();  // before a restart adds a process
  std::vector<std::string> commands, undo;
  std::string what, error;
  bool ok = true;
  auto run = [&](const std::string& cmd) {
    commands.push_back(cmd);
    const auto [rc, out] = run_shell(cmd);
    if (rc != 0) {
      ok = false;
      error += (error.empty() ? "" : "; ") + cmd + ": " + out;
    }
  };
  auto ensure_table = [&](const std::string& ns) {  // one table per namespace, deleted by undo_all()
    for (const auto& t : tables_made_) {
      if (t == ns) return;
    }
    run(ns_exec(ns, std::string("nft add table inet ") + kTable));
    tables_made_.push_back(ns);
  };
  auto ids_text = [](const std::vector<int>& ids) {
    std::string s;
    for (int id : ids) s += (s.empty() ? "" : ",") + (id == 0 ? std::string("center") : std::to_string(id));
    return s;
  };
  switch (e.action) {
    case io::FaultAction::Loss:
    case io::FaultAction::Partition: {
      const bool loss = e.action == io::FaultAction::Loss;
      std::string daddr;
      if (loss && !e.to.empty()) {
        for (int id : e.to) daddr += (daddr.empty() ? "" : ", ") + network_.address.at(id);
        daddr = "ip daddr { " + daddr + " } ";
      }
      const auto ids = targets(e);
      const long threshold = std::lround(e.percent * 100.0);  // of 10000
      for (int id : ids) {
        const std::string& ns = network_.ns.at(id);
        ensure_table(ns);
        const std::string chain_out = "e" + std::to_string(i) + "_out";
        const std::string chain_in = "e" + std::to_string(i) + "_in";
        run(ns_exec(ns, std::string("nft 'add chain inet ") + kTable + " " + chain_out +
                            " { type filter hook output priority 0 ; }'"));
        if (loss) {
          run(ns_exec(ns, std::string("nft 'add rule inet ") + kTable + " " + chain_out + " oifname eth0 " + daddr +
                              "meta l4proto udp numgen random mod 10000 < " + std::to_string(threshold) + " drop'"));
        } else {
          run(ns_exec(ns, std::string("nft 'add chain inet ") + kTable + " " + chain_in +
                              " { type filter hook input priority 0 ; }'"));
          run(ns_exec(ns, std::string("nft add rule inet ") + kTable + " " + chain_out + " oifname eth0 drop"));
          run(ns_exec(ns, std::string("nft add rule inet ") + kTable + " " + chain_in + " iifname eth0 drop"));
          undo.push_back(ns_exec(ns, std::string("nft flush chain inet ") + kTable + " " + chain_in) + " && " +
                         ns_exec(ns, std::string("nft delete chain inet ") + kTable + " " + chain_in));
        }
        undo.push_back(ns_exec(ns, std::string("nft flush chain inet ") + kTable + " " + chain_out) + " && " +
                       ns_exec(ns, std::string("nft delete chain inet ") + kTable + " " + chain_out));
      }
      if (loss) {
        std::ostringstream os;
        os << "loss " << e.percent << " % of UDP out of " << (e.agents.empty() ? "every namespace" : "agents " + ids_text(ids));
        if (!e.to.empty()) os << " to agents " << ids_text(e.to);
        what = os.str();
      } else {
        what = "partition: agents " + ids_text(ids) + " cut off";
      }
      break;
    }
    case io::FaultAction::Bandwidth: {
      const auto ids = targets(e);
      // tbf needs a bucket of at least one MTU; 20 ms of traffic at the rate, at least 3000 bytes.
      const long burst = std::max(3000L, std::lround(e.rate_kbit * 1000.0 / 8.0 * 0.02));
      for (int id : ids) {
        const std::string& ns = network_.ns.at(id);
        run(ns_exec(ns, "tc qdisc replace dev eth0 root tbf rate " + std::to_string(std::lround(e.rate_kbit)) +
                            "kbit burst " + std::to_string(burst) + " latency 200ms"));
        undo.push_back(ns_exec(ns, "tc qdisc del dev eth0 root"));
      }
      what = "bandwidth cap " + std::to_string(std::lround(e.rate_kbit)) + " kbit/s on agents " + ids_text(ids);
      break;
    }
    case io::FaultAction::Kill: {
      const int id = e.center ? 0 : e.agent;
      what = e.center ? "SIGKILL of the fusion center" : "SIGKILL of agent " + std::to_string(id);
      if (!team.kill(id)) {
        ok = false;
        error = "it was not running";
      } else if (!e.center) {
        what += " after its step " + std::to_string(team.steps_of(id));
      }
      break;
    }
    case io::FaultAction::Restart: {
      what = "restart of agent " + std::to_string(e.agent);
      for (const auto& a : restart_args_) what += " " + a;
      if (!team.restart(e.agent, restart_args_)) {
        ok = false;
        error = "it is still running (restart needs a kill first)";
      }
      break;
    }
  }
  record(i, what, team, commands, ok, error, step_before);
  if (!undo.empty()) {
    Applied a;
    a.event = i;
    a.undo = undo;
    a.timed = e.duration_s.has_value();
    if (a.timed) {
      a.until = std::chrono::steady_clock::now() +
                std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(*e.duration_s));
    }
    applied_.push_back(a);
  }
}

void FaultInjector::tick(TeamControl& team) {
  const auto now = std::chrono::steady_clock::now();
  bool step_known = false;
  long slowest = -1;
  auto slowest_step = [&] {
    if (!step_known) slowest = team.lowest_step(), step_known = true;
    return slowest;
  };
  if (!formed_) {
    if (slowest_step() < 0) return;
    formed_ = true;
    t_formed_ = now;
  }
  const double t = std::chrono::duration<double>(now - t_formed_).count();
  // Undo what has run its time (heal, end of loss, end of cap).
  for (auto it = applied_.begin(); it != applied_.end();) {
    if (it->timed && now >= it->until) {
      std::vector<std::string> done;
      bool ok = true;
      std::string error;
      for (const auto& c : it->undo) {
        done.push_back(c);
        const auto [rc, out] = run_shell(c);
        if (rc != 0) ok = false, error += out;
      }
      const auto& e = plan_.events[it->event];
      record(it->event, e.action == io::FaultAction::Partition ? std::string("heal (partition over)")
                                                               : std::string("end of ") + io::to_string(e.action),
             team, done, ok, error);
      it = applied_.erase(it);
    } else {
      ++it;
    }
  }
  for (std::size_t i = 0; i < plan_.events.size(); ++i) {
    if (fired_[i]) continue;
    const auto& e = plan_.events[i];
    bool due = false;
    if (e.at_s) {
      due = t >= *e.at_s;
    } else if (e.at_step) {
      const bool own = e.action == io::FaultAction::Kill && e.agent > 0;  // kill agent i at its own step
      due = (own ? team.steps_of(e.agent) : slowest_step()) >= *e.at_step;
    }
    // A restart waits for the kill of that agent before it in the plan, and for its process to be gone: due by
    // its step, it may otherwise come before the kill (the kill waits for the agent's own step).
    if (due && e.action == io::FaultAction::Restart) {
      bool killed = false;
      for (std::size_t j = 0; j < i; ++j) {
        const auto& k = plan_.events[j];
        if (k.action == io::FaultAction::Kill && !k.center && k.agent == e.agent) killed = fired_[j];
      }
      due = killed && !team.running(e.agent);
    }
    if (!due) continue;
    fired_[i] = true;
    fire(i, team);
  }
}

void FaultInjector::undo_all() {
  for (const auto& a : applied_) {
    for (const auto& c : a.undo) (void)run_shell(c);
  }
  applied_.clear();
  for (const auto& ns : tables_made_) (void)run_shell(ns_exec(ns, std::string("nft delete table inet ") + kTable));
  tables_made_.clear();
}

std::vector<int> FaultInjector::pending() const {
  std::vector<int> p;
  for (std::size_t i = 0; i < fired_.size(); ++i) {
    if (!fired_[i]) p.push_back(static_cast<int>(i));
  }
  return p;
}

}  // namespace coopnav::process
