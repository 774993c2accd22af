#include "coopnav/protocol/team_runner.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "coopnav/estimation/naive_cl.hpp"
#include "coopnav/protocol/gate_report.hpp"
#include "coopnav/transport/inprocess_bus.hpp"

namespace coopnav::protocol {

namespace {

double json_number(const nlohmann::json& j, const char* key, double fallback) {
  return j.contains(key) && j.at(key).is_number() ? j.at(key).get<double>() : fallback;
}

}  // namespace

TeamConfig team_config(const sim::Simulator& sim) {
  TeamConfig t;
  for (int id : sim.robot_ids()) t.members.push_back({id, sim.motion_model(id).state_dim()});
  apply_algorithm_options(sim.scenario().algorithm_options, t);
  return t;
}

void apply_algorithm_options(const nlohmann::json& o, TeamConfig& t) {
  if (o.is_object()) {
    if (o.contains("gate") && o.at("gate").is_object()) {
      const auto& g = o.at("gate");
      t.gate.enabled = g.value("enabled", false);
      t.gate.probability = json_number(g, "probability", t.gate.probability);
      if (g.contains("recovery")) {
        // The rule that keeps the gate from locking a robot out (estimation/common.hpp, GateRecoveryOptions).
        const auto& r = g.at("recovery");
        if (!r.is_object()) throw std::invalid_argument("algorithm_options.gate.recovery: expected a mapping");
        auto& rec = t.gate.recovery;
        // A finite number >= min (> min if open); the error names the key as the scenario spells it.
        const auto number = [&](const char* key, double fallback, double min, bool open) {
          if (!r.contains(key)) return fallback;
          const double v = r.at(key).is_number() ? r.at(key).get<double>() : std::nan("");
          if (!std::isfinite(v) || v < min || (open && v == min)) {
            throw std::invalid_argument(std::string("algorithm_options.gate.recovery.") + key + ": expected a finite number " +
                                        (open ? "> " : ">= ") + std::to_string(min) + ", got " + r.at(key).dump());
          }
          return v;
        };
        for (const auto& [key, _] : r.items()) {
          if (key != "enabled" && key != "after_s" && key != "min_rejections" && key != "position_sigma_max" &&
              key != "heading_sigma_max_deg") {
            throw std::invalid_argument("algorithm_options.gate.recovery." + key +
                                        ": unknown key (valid: enabled, after_s, min_rejections, position_sigma_max, "
                                        "heading_sigma_max_deg)");
          }
        }
        if (r.contains("enabled")) {
          if (!r.at("enabled").is_boolean()) {
            throw std::invalid_argument("algorithm_options.gate.recovery.enabled: expected true or false");
          }
          rec.enabled = r.at("enabled").get<bool>();
        }
        rec.after_s = number("after_s", rec.after_s, 0.0, true);
        const double n = number("min_rejections", rec.min_rejections, 1.0, false);
        if (!(n <= 1e9 && n == std::floor(n))) {
          throw std::invalid_argument("algorithm_options.gate.recovery.min_rejections: expected an integer >= 1");
        }
        rec.min_rejections = static_cast<int>(n);
        rec.position_sigma_max = number("position_sigma_max", rec.position_sigma_max, 0.0, false);
        rec.heading_sigma_max = number("heading_sigma_max_deg", rec.heading_sigma_max * 180.0 / M_PI, 0.0, false) * M_PI / 180.0;
        estimation::validate(rec, "algorithm_options.gate.recovery.");
      }
    }
    if (o.contains("ci_weight")) {
      const auto& w = o.at("ci_weight");
      if (w.is_number()) t.ci.fixed_omega = w.get<double>();
      else if (!(w.is_string() && w.get<std::string>() == "optimize"))
        throw std::invalid_argument("algorithm_options.ci_weight: expected 'optimize' or a number in (0, 1)");
    }
    if (o.contains("ci_criterion")) {
      const auto c = o.at("ci_criterion").get<std::string>();
      if (c == "trace") t.ci.criterion = estimation::CiCriterion::Trace;
      else if (c == "determinant") t.ci.criterion = estimation::CiCriterion::Determinant;
      else throw std::invalid_argument("algorithm_options.ci_criterion: expected 'trace' or 'determinant'");
    }
    if (o.contains("ci_relative_update")) {
      const auto& v = o.at("ci_relative_update");
      const std::string s = v.is_string() ? v.get<std::string>() : "";
      if (s == "per_robot") t.ci.relative_scheme = estimation::CiRelativeScheme::PerRobot;
      else if (s == "joint_bound") t.ci.relative_scheme = estimation::CiRelativeScheme::JointBound;
      else throw std::invalid_argument("algorithm_options.ci_relative_update: expected 'per_robot' or 'joint_bound'");
    }
    t.ci.gate = t.gate;
  }
}

std::vector<estimation::RobotInit> initial_robots(const sim::Simulator& sim, std::uint64_t run) {
  std::vector<estimation::RobotInit> out;
  for (int id : sim.robot_ids()) {
    const auto ic = sim.initial_condition(id, run);
    estimation::RobotInit r;
    r.id = id;
    r.motion = std::make_shared<models::Unicycle>(sim.motion_model(id));
    r.x0 = ic.x_hat;
    r.P0 = ic.P;
    out.push_back(r);
  }
  return out;
}

transport::TeamDescription team_description(const sim::Simulator& sim) {
  transport::TeamDescription d;
  for (int id : sim.robot_ids()) {
    d.state_dims[static_cast<std::uint32_t>(id)] = sim.motion_model(id).state_dim();
    d.input_dims[static_cast<std::uint32_t>(id)] = sim.motion_model(id).input_dim();
  }
  for (const auto& l : sim.scenario().landmarks) d.landmarks[static_cast<std::uint32_t>(l.id)] = true;
  return d;
}

RunInput simulated_run(const sim::Simulator& sim, std::uint64_t run) {
  RunInput in;
  in.robots = initial_robots(sim, run);
  in.steps = sim.generate({std::nullopt, run});
  in.description = team_description(sim);
  in.team = team_config(sim);
  in.dt = sim.scenario().dt;
  for (int id : sim.robot_ids()) {
    in.truth[id] = sim.truth_trajectory(id);
    for (long k = 0; k <= sim.num_steps(); ++k) {
      if (!sim.in_team(id, k)) {
        in.leave_step[id] = k;
        break;
      }
    }
  }
  return in;
}

TeamRunResult run_naive_in_process(const RunInput& input) {
  TeamRunResult result;
  result.algorithm = algorithm("naive");
  const auto& inits = input.robots;
  estimation::NaiveCl naive(inits, 0, 0.0, input.team.gate);
  std::size_t logged = 0;  // recovery events already logged
  for (const auto& r : inits) result.robots[r.id].id = r.id;
  for (const auto& r : inits) result.robots[r.id].estimates.push_back({0, 0.0, r.x0, r.P0});
  for (const auto& step : input.steps) {
    for (int id : naive.robots()) {
      if (!input.in_team(id, step.step)) naive.remove_robot(id);
    }
    naive.propagate(step.odometry);
    naive.update(step.measurements);
    log_recovery_events(naive.gate(), logged, "naive CL");
    for (int id : naive.robots()) result.robots[id].estimates.push_back({step.step, step.t, naive.x(id), naive.P(id)});
  }
  result.gate_rejections = naive.gate_rejections();
  result.gate_by_robot = naive.gate().by_observer();
  return result;
}

TeamRunResult run_team_in_process(const sim::Simulator& sim, Algorithm algorithm, std::uint64_t run,
                                  const TeamConfig& team) {
  auto input = simulated_run(sim, run);
  input.team = team;
  return run_team_in_process(input, algorithm);
}

TeamRunResult run_team_in_process(const RunInput& input, Algorithm algorithm, const InProcessFaults& faults,
                                  const StepObserver& observe) {
  const Sensors kind = input.inertial() ? Sensors::Inertial : input.visual_inertial() ? Sensors::VisualInertial : Sensors::Planar;
  if (algorithm.sensors() != kind) {
    throw std::invalid_argument(algorithm.name() + " takes " + to_string(algorithm.sensors()) + " input; this run's is " +
                                to_string(kind));
  }
  if (!algorithm.distributed()) return algorithm.spec().run_joint(input);

  TeamRunResult result;
  result.algorithm = algorithm;
  const auto& desc = input.description;
  const auto& team = input.team;
  transport::InProcessNetwork network;
  // A death (faults.death): which sample of its last step the dying robot is at, and whether it is dead.
  const auto& death = faults.death;
  long current_step = 0;
  std::size_t dying_sample = 0;
  bool dead = false;
  std::set<int> everyone;
  for (const auto& r : input.robots) everyone.insert(r.id);
  auto reaches = [&](std::size_t i) -> std::set<int> {
    if (dead || current_step != death->step || i > death->whole) return {};
    if (i < death->whole) return everyone;
    return death->partial;
  };
  if (death) {
    network.set_send_hook([&](int from, const transport::TopicInfo& topic, const void* sample) {
      if (from != death->robot || dead || current_step != death->step) return;
      ++dying_sample;
      if (faults.on_dying_sample) faults.on_dying_sample(topic, sample, reaches(dying_sample - 1));
    });
  }
  network.set_drop_filter([&](int from, int to, std::string_view topic) {
    if (death && from == death->robot) {
      if (dead) return true;
      if (current_step == death->step && !reaches(dying_sample - 1).count(to)) return true;
    }
    return faults.drop && faults.drop(from, to, topic);
  });

  struct Member {
    std::unique_ptr<transport::InProcessBus> bus;
    std::unique_ptr<transport::MessageValidator> validator;
    std::unique_ptr<AgentNode> node;
  };
  std::map<int, Member> members;
  std::vector<Member> departed;
  const auto& inits = input.robots;
  for (const auto& init : inits) {
    Member m;
    m.bus = network.join(init.id);
    m.validator = std::make_unique<transport::MessageValidator>(desc);
    const data::VioRobot* vio = input.visual_inertial() ? &input.vio_robots.at(init.id) : nullptr;
    const data::InertialRobot* ins = input.inertial() ? &input.inertial_robots.at(init.id) : nullptr;
    m.node = make_agent_node(algorithm, team, init, 0, 0.0, *m.bus, *m.validator, vio, ins);
    result.robots[init.id] = {init.id, {input.visual_inertial() ? m.node->estimate() : StepEstimate{0, 0.0, init.x0, init.P0}}};
    members.emplace(init.id, std::move(m));
  }
  std::unique_ptr<transport::InProcessBus> center_bus;
  std::unique_ptr<transport::MessageValidator> center_validator;
  std::unique_ptr<CenterNode> center;
  if (needs_fusion_center(algorithm)) {
    center_bus = network.join();
    center_validator = std::make_unique<transport::MessageValidator>(desc);
    center = make_center_node(algorithm, {input, 0, 0.0, *center_bus, *center_validator});
  }

  auto retire = [&](int id, const Member& m) {
    result.sent[id] = m.bus->statistics().total_sent();
    result.received[id] = m.bus->statistics().total_received();
    result.gate_rejections += m.node->gate_rejections();
    merge_gate_stats(result.gate_by_robot, m.node->gate_stats());
    result.rejected_messages += m.validator->rejected_total();
    result.sequence_gaps += m.validator->sequence_gaps();
    const auto r = m.node->repair_stats();
    result.repairs_requested += r.requested;
    result.repairs_answered += r.answered;
    result.membership[id] = m.node->membership();
  };

  std::vector<Member> killed;
  for (std::size_t k = 0; k < input.num_steps(); ++k) {
    const long step = input.step_number(k);
    current_step = step;
    // Robots that leave the team for good at this step say so and go.
    for (auto it = members.begin(); it != members.end();) {
      if (!input.in_team(it->first, step)) {
        it->second.node->leave(step, input.step_time(k));
        retire(it->first, it->second);
        departed.push_back(std::move(it->second));  // still answers repair requests, as a process that stays
        it = members.erase(it);
      } else {
        ++it;
      }
    }
    for (auto& [id, m] : members) m.node->start_frame(input.frame(id, k));  // its own sensors only
    for (auto [it, end] = faults.false_losses.equal_range(step); it != end; ++it) {
      members.at(it->second.first).node->peer_lost(it->second.second);
    }
    network.run_until_idle();
    if (death && step == death->step && members.count(death->robot)) {
      dead = true;  // nothing it sends from now on gets out; its bus stays joined (a dead participant's proxy)
      retire(death->robot, members.at(death->robot));
      killed.push_back(std::move(members.at(death->robot)));
      members.erase(death->robot);
      std::vector<int> order = death->loss_order;
      for (const auto& [id, _] : members) {
        if (std::find(order.begin(), order.end(), id) == order.end()) order.push_back(id);
      }
      for (int id : order) {
        if (!members.count(id)) continue;
        members.at(id).node->peer_lost(death->robot);
        network.run_until_idle();
      }
    }
    for (int round = 0; round < faults.max_repair_rounds; ++round) {
      bool all_done = true;
      for (auto& [id, m] : members) {
        if (!m.node->step_done() && !m.node->joining()) {
          all_done = false;
          m.node->request_repair();
        }
      }
      if (all_done) break;
      ++result.repair_rounds;
      network.run_until_idle();
    }
    if (faults.after_delivery) {
      std::map<int, AgentNode*> nodes;
      for (auto& [id, m] : members) nodes[id] = m.node.get();
      faults.after_delivery(step, network, nodes);
      network.run_until_idle();
    }
    for (auto& [id, m] : members) {
      // A robot cut off from the team dead-reckons and waits to be admitted again, in step with the team.
      if (!m.node->step_done() && !m.node->joining()) {
        std::string why;
        for (auto& [_, n] : members) why += "\n  " + n.node->status();
        if (center) why += "\n  " + center->status();
        throw std::runtime_error("step " + std::to_string(step) + " did not complete:" + why);
      }
      result.robots[id].estimates.push_back(m.node->estimate());
      if (observe) observe(id, *m.node);
    }
  }
  for (auto& [id, m] : members) retire(id, m);
  if (center) {
    result.center_sent = center_bus->statistics().total_sent();
    result.gate_rejections += center->gate_rejections();
    merge_gate_stats(result.gate_by_robot, center->gate_stats());
    result.rejected_messages += center_validator->rejected_total();
  }
  result.dropped = network.dropped();
  return result;
}

}  // namespace coopnav::protocol
