// The interim-master protocol shared by IMDCL (Algorithm 2), Algorithm 3 and CI (docs/protocol.md): one step's
// Heartbeats, the slot schedule, landmark requests, update slots applied in the global order by every agent,
// membership agreement (suspicion, leader, drops decided from DropReports, rejoin), best-effort repair. The
// algorithm enters only through Traits (its estimator and slot message; see imdcl_node.cpp): an algorithm that
// follows this protocol is a Traits struct and a registration line.
// Private to coopnav_protocol: included by the node files of the algorithms that use it.
#pragma once

#include <spdlog/spdlog.h>

#include <algorithm>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "coopnav/estimation/messages.hpp"
#include "coopnav/models/measurement_models.hpp"
#include "coopnav/protocol/gate_report.hpp"
#include "coopnav/protocol/agent_node.hpp"
#include "coopnav/protocol/convert.hpp"
#include "coopnav/protocol/membership.hpp"
#include "coopnav/protocol/repair_cache.hpp"
#include "coopnav/protocol/slot_schedule.hpp"
#include "coopnav/protocol/stamped_publisher.hpp"

namespace coopnav::protocol::detail {

using models::MeasurementSample;
using models::OdometrySample;

/// A master's slot on the wire: the estimator's plain message converted (convert.hpp), nullopt if it made none.
template <class SlotMessage, class Plain>
std::optional<SlotMessage> to_wire(const std::optional<Plain>& plain) {
  return plain ? std::optional<SlotMessage>(to_msg(*plain)) : std::nullopt;
}

/// What IMDCL (Algorithm 2) and Algorithm 3 share as Traits of the node: an estimator made from the team, a landmark
/// request for every relative measurement, make_update / apply, an empty update-message for a skipped slot (every
/// agent still counts it), robots removed and added. Each adds its snapshot and rejoin.
template <class EstimatorType, class SlotMessageType>
struct InterimMasterTraits {
  using Estimator = EstimatorType;
  using SlotMessage = SlotMessageType;
  static Estimator make(const TeamConfig& t, estimation::RobotInit self, long step0, double t0) {
    return Estimator(std::move(self), t.members, step0, t0, t.gate);
  }
  static bool needs_landmark(models::MeasurementKind k) { return models::is_relative(k); }
  static std::optional<SlotMessage> master(Estimator& e, const MeasurementSample& z,
                                           const models::MeasurementModel& m, const estimation::LandmarkMessage* l) {
    return to_wire<SlotMessage>(e.make_update(z, m, l));  // (24)/(25), (31)/(32)
  }
  static SlotMessage skip(int landmark) {
    SlotMessage s;
    s.landmark_robot(static_cast<uint32_t>(landmark));
    return s;
  }
  static void apply(Estimator& e, const SlotMessage& s) {
    if (!s.r_bar().empty()) e.apply(from_msg(s));  // every agent applies (26), (27) / (33)
  }
  static void remove(Estimator& e, int id) { e.remove_robot(id); }
  static void add(Estimator& e, const estimation::TeamMember& m) { e.add_robot(m); }
};

template <class Traits>
class OrderedUpdateNode final : public AgentNode {
public:
  using SlotMessage = typename Traits::SlotMessage;

  OrderedUpdateNode(const TeamConfig& team, estimation::RobotInit self, long step0, double t0,
                    transport::Bus& bus, transport::MessageValidator& validator)
      : id_(self.id),
        motion_(self.motion),
        team_(team),
        estimator_(Traits::make(team, std::move(self), step0, t0)),
        out_(bus, static_cast<uint32_t>(id_), team.incarnation),
        validator_(validator),
        step_(step0),
        t_(t0),
        members_(team.members) {
    validator.subscribe<msg::TeamSnapshot>(bus, [this](const msg::TeamSnapshot& m) { on_snapshot(m); });
    out_.prepare<msg::TeamSnapshot>();
    validator.subscribe<msg::Heartbeat>(bus, [this](const msg::Heartbeat& h) { on_heartbeat(h); });
    validator.subscribe<msg::LandmarkRequest>(bus, [this](const msg::LandmarkRequest& r) { on_request(r); });
    validator.subscribe<msg::LandmarkMessage>(bus, [this](const msg::LandmarkMessage& l) { on_landmark(l); });
    validator.subscribe<SlotMessage>(bus, [this](const SlotMessage& s) { on_slot(s); });
    validator.subscribe<msg::RepairRequest>(bus, [this](const msg::RepairRequest& r) { on_repair(r); });
    validator.subscribe<msg::DropReport>(bus, [this](const msg::DropReport& r) { on_drop_report(r); });
    out_.prepare<msg::RepairRequest>();
    out_.prepare<msg::DropReport>();
    out_.prepare<msg::Heartbeat>();
    out_.prepare<msg::LandmarkRequest>();
    out_.prepare<msg::LandmarkMessage>();
    out_.prepare<SlotMessage>();
    started_ = true;  // step0 itself needs no protocol: it is done
    schedule_.set_empty();
  }

  int id() const override { return id_; }

  void start_frame(SensorFrame frame) override {
    PlanarStep& p = planar(frame);
    start_planar(p.odometry, std::move(p.measurements));
  }
  void start_planar(const OdometrySample& odometry, std::vector<MeasurementSample> measurements) {
    if (!joining_ && !step_done()) throw std::logic_error("a step started before the previous step is done");
    if (left_) throw std::logic_error("a step started after leave");
    if (joining_ && !gave_up_ && admitted_from_ && odometry.step >= *admitted_from_) {
      if (snapshot_ && odometry.step == *admitted_from_) {
        finish_join();
      } else {
        spdlog::error("agent {}: step {} but admitted from step {} {}", id_, odometry.step, *admitted_from_,
                      snapshot_ ? "(late)" : "without the team snapshot");
      }
    }
    if (joining_) {  // dead reckoning while cut off; every Heartbeat is a request to be admitted
      estimator_.propagate(odometry);
      step_ = odometry.step;
      t_ = odometry.t;
      own_.clear();
      publish_join_request();
      return;
    }
    std::sort(measurements.begin(), measurements.end(), models::canonical_less);
    estimator_.propagate(odometry);  // (21)/(29): no message
    log_recovery_events(estimator_.gate(), recoveries_logged_, "agent " + std::to_string(id_));
    step_ = odometry.step;
    t_ = odometry.t;
    validator_.set_current_step(step_);
    // Admissions decided for this step take effect before its slots exist.
    admit_due();
    own_ = std::move(measurements);
    own_issued_ = 0;
    schedule_.begin_step();
    waiting_request_ = 0;
    prune_caches();
    msg::Heartbeat h;
    h.role(msg::AGENT);
    h.updates(static_cast<uint32_t>(own_.size()));
    // The leader admits one waiting robot per step, from the next step on.
    if (leads() && !snapshot_for_) {
      for (const auto& [robot, asked_at] : join_requests_) {
        if (members_.is_live(robot) || asked_at > step_) continue;
        h.admit(static_cast<uint32_t>(robot));
        snapshot_for_ = robot;
        admit_at_[step_ + 1].insert(robot);
        spdlog::warn("agent {}: admits robot {} (asked at step {}) into the team from step {}", id_, robot, asked_at,
                     step_ + 1);
        break;
      }
    }
    publish_heartbeat(h);
    advance();
  }

  bool joining() const override { return joining_ && !gave_up_; }

  void rejoin() override {
    spdlog::warn("agent {}: restarted at step {}: dead reckoning until the team admits it", id_, step_);
    // Already a joiner when the team's Heartbeats (the leader dropped this robot) arrived first: keep an
    // admission that may be on its way.
    if (!joining_) become_joiner();
  }

  void give_up_joining() override {
    if (!joining_ || gave_up_) return;
    gave_up_ = true;
    admitted_from_.reset();
    membership_.push_back({step_, id_, "gave_up"});
    spdlog::warn("agent {}: no admission; going on alone by dead reckoning from step {}", id_, step_);
  }

  void idle() override {
    if (joining() && !admitted_from_) publish_join_request();
    if (left_) {  // best effort may have lost it: the peers wait for it before they finish
      for (const auto& [k, h] : sent_.heartbeats()) {
        if (h.done()) resend(h, k);
      }
      return;
    }
    if (last_snapshot_) {
      const int r = static_cast<int>(last_snapshot_->admitted());
      const long first = static_cast<long>(last_snapshot_->step()) + 1;
      // Done once it announced its first step, or we are past it, or it was lost again after its admission
      // (before step `first` it is not live yet).
      const bool announced = schedule_.announced(first, r).has_value() || step_ > first ||
                             (step_ == first && !members_.is_live(r));
      if (announced) {
        spdlog::info("agent {}: robot {} announced step {} (we are at {}): snapshot delivered", id_, r, first, step_);
        last_snapshot_.reset();
      } else {
        spdlog::info("agent {}: team snapshot of step {} for robot {} sent again", id_, last_snapshot_->step(), r);
        out_.publish(*last_snapshot_, last_snapshot_->step(), t_);
      }
    }
  }

  std::vector<int> take_readmitted() override { return std::exchange(readmitted_, {}); }
  std::vector<MembershipEvent> membership() const override { return membership_; }

  void leave(long step, double t) override {
    msg::Heartbeat h;
    h.role(msg::AGENT);
    h.done(true);
    out_.publish(h, step, t);
    h.step(step);
    h.stamp(t);
    sent_.keep_heartbeat(step, h);  // peers that missed it ask again
    left_ = true;
  }

  bool step_done() const override {
    if (joining_) {
      if (gave_up_) return true;
      // Admitted from step s + 1: dead reckoning up to s, then wait for the leader's snapshot of s.
      if (admitted_from_) return step_ < *admitted_from_ - 1 || (step_ == *admitted_from_ - 1 && snapshot_);
      // Never ahead of the leader: it admits us from its step s + 1 while we are at s at most. Members are
      // at most one step ahead of the leader, so we never start a step a member has announced.
      return step_ + 1 < max_seen_step_;
    }
    // A drop of this step not decided yet may still count a slot this node skipped, or skip one it applied.
    if (!schedule_.complete()) return false;
    for (const auto& call : frozen_) {
      if (call.step <= step_) return false;
    }
    return true;
  }

  StepEstimate estimate() const override { return {step_, t_, estimator_.x(), estimator_.P()}; }

  long gate_rejections() const override { return estimator_.gate_rejections(); }
  GateStatsByRobot gate_stats() const override { return estimator_.gate().by_observer(); }

  void peer_lost(int id) override {
    if (!members_.is_live(id) || id == id_ || members_.suspected(id)) return;
    members_.suspect(id);
    if (joining_) return;
    if (minority()) {
      spdlog::warn("agent {}: cut off from the majority of the team at step {}; waiting to be admitted again", id_, step_);
      become_joiner();
      return;
    }
    if (leads()) {
      spdlog::warn("agent {}: lost peer {} at step {}; as the team's leader it drops it for everyone", id_, id, step_);
      announce_removals();
    } else {
      spdlog::warn("agent {}: lost peer {} at step {} (liveliness); waiting for the team's leader to confirm", id_, id,
                   step_);
    }
    advance();
  }

  std::string status() const override {
    std::ostringstream os;
    os << "agent " << id_ << " step " << step_ << ": ";
    if (!schedule_.known()) {
      os << "waiting for Heartbeats of";
      for (int m : members_.live()) {
        if (!schedule_.announced(step_, m)) os << " " << m;
      }
    } else {
      os << "applied " << schedule_.next() << " of " << schedule_.total() << " updates";
      if (waiting_request_) os << ", waiting for a landmark-message";
    }
    if (!members_.suspects().empty()) {
      os << "; suspected lost:";
      for (int m : members_.suspects()) os << " " << m;
    }
    return os.str();
  }

private:
  // --- events ---
  void on_heartbeat(const msg::Heartbeat& h) {
    const int from = static_cast<int>(h.sender());
    if (h.role() != msg::AGENT || !members_.is_member(from)) return;  // (the bus delivers our own Heartbeats too)
    const bool request = static_cast<int>(h.admit()) == from;  // "admit me"
    if (request && from == id_) return;
    if (joining_) {
      if (request || from == id_) return;
      max_seen_step_ = std::max(max_seen_step_, static_cast<long>(h.step()));
      if (static_cast<int>(h.admit()) == id_ && !admitted_from_) {
        if (h.step() >= step_) {
          admitted_from_ = static_cast<long>(h.step()) + 1;
          spdlog::warn("agent {}: admitted by {} from step {}", id_, from, *admitted_from_);
        } else {
          spdlog::error("agent {}: admitted by {} from step {} but already at step {}; asking again", id_, from,
                        h.step() + 1, step_);
        }
      }
    } else if (of_an_earlier_membership(from, static_cast<long>(h.step()))) {
      // Sent for a step before the sender's admission or before ours: a copy delayed by a partition, or sent
      // again by a repair, of a membership that no longer exists. Its removals, admissions or request would
      // change today's team (a partition's stale "removed" once dropped the leader after the heal).
      return;
    } else if (request) {
      // A healed partition or a restart. A sender we still count as live has lost its place (a new
      // incarnation, or it found itself cut off): drop it first.
      if (h.done()) return;
      if (members_.is_live(from)) {
        peer_lost(from);
        if (joining_) return;
      }
      join_requests_[from] = h.step();
      return;
    } else if (h.admit() != 0 && members_.is_live(from)) {
      admit_at_[h.step() + 1].insert(static_cast<int>(h.admit()));
    }
    if (request) return;
    // A robot this node has reported on in a drop takes part in none of the drop's steps but as decided.
    if (from != id_ && dropping(from, static_cast<long>(h.step()))) return;
    // Recorded for every member, live or not: a robot admitted from step k may announce k before this
    // node has started k (the schedule only reads live members).
    if (h.done()) {
      schedule_.announce_leaving(static_cast<long>(h.step()), from);
    } else {
      schedule_.announce(static_cast<long>(h.step()), from, static_cast<long>(h.updates()));
    }
    if (joining_) return;
    if (members_.suspected(from) && members_.is_live(from) && static_cast<long>(h.step()) >= step_) {
      members_.clear_suspicion(from);  // a sign of life: the liveliness loss was false (the monitor may report it again)
      readmitted_.push_back(from);
      spdlog::info("agent {}: peer {} is alive after all (Heartbeat of step {})", id_, from, h.step());
    }
    if (!h.removed().empty() && members_.is_live(from)) on_call(from, static_cast<long>(h.step()), h.removed());
    if (!joining_) advance();
  }

  /// A message of `from` for step k belongs to a membership before the current one: k is before the step
  /// `from` was admitted from (as this node saw it), or before the step this node itself was admitted from.
  bool of_an_earlier_membership(int from, long k) const {
    if (k < member_from_) return true;
    const auto it = member_since_.find(from);
    return it != member_since_.end() && k < it->second;
  }

  // --- dropping robots (RELIABILITY.md, "A robot dropped in the middle of a step"; idl/Runtime.idl) ---

  /// True if `robot`'s messages of step k are no longer taken first-hand: this node reported on it in a drop
  /// of a step <= k that is not decided yet, or the team dropped it at a step <= k.
  bool dropping(int robot, long k) const {
    for (const auto& call : frozen_) {
      if (call.robots.count(robot) && k >= call.step) return true;
    }
    const auto it = dropped_at_.find(robot);
    return it != dropped_at_.end() && k >= it->second;
  }

  /// The leader (in `from`'s view) drops `removed` from step k on: report what this node holds of them.
  void on_call(int from, long k, const std::vector<uint32_t>& removed) {
    if (std::find(removed.begin(), removed.end(), static_cast<uint32_t>(id_)) != removed.end()) {
      if (k >= member_from_ && !joining_) {
        spdlog::warn("agent {}: robot {} dropped it from the team at step {}", id_, from, k);
        become_joiner();
      }
      return;
    }
    std::set<int> robots;
    for (uint32_t r : removed) robots.insert(static_cast<int>(r));
    bool open = false;  // a robot still in the team: the call is not decided for this node yet
    for (int r : robots) open = open || members_.is_live(r);
    if (!open) {
      // Decided already (a copy of the call, or one that crossed the decision): nothing to freeze, but the
      // leader may wait for this node's report if it missed the decision's reports.
      if (from != id_) publish_report(k, robots);
      return;
    }
    // Every undecided call stays frozen (two robots that each lead in their own view may both call).
    const bool known = std::any_of(frozen_.begin(), frozen_.end(),
                                   [&](const Drop& c) { return c.step == k && c.robots == robots; });
    if (!known) {
      frozen_.push_back({k, robots});
      spdlog::info("agent {}: robot {} drops {} robot(s) at step {}; reporting what it holds of them", id_, from,
                   robots.size(), k);
    }
    publish_report(k, robots);
  }

  /// What this node holds of `robots` for steps >= k: Heartbeats and update slots, received or applied; for
  /// a robot the team has dropped already, what the team counted of it.
  void publish_report(long k, const std::set<int>& robots) {
    msg::DropReport r;
    r.decision(false);
    for (int robot : robots) r.robots().push_back(static_cast<uint32_t>(robot));
    std::set<std::pair<int, long>> hb;                    // (robot, step)
    std::set<std::tuple<long, long, int>> slots;          // (step, order, robot)
    auto add_hb = [&](int robot, long step, long n) {
      if (hb.insert({robot, step}).second) {
        r.hb_robot().push_back(static_cast<uint32_t>(robot));
        r.hb_step().push_back(step);
        r.hb_updates().push_back(static_cast<uint32_t>(n));
      }
    };
    for (int robot : robots) {
      for (long step = k; step <= k + 2; ++step) {
        if (const auto n = schedule_.announced(step, robot)) {
          add_hb(robot, step, *n);
        } else if (const auto* p = schedule_.counted(step); p && p->count(robot)) {
          add_hb(robot, step, p->at(robot));
        }
      }
    }
    for (const auto& [key, held] : applied_slots_) {
      if (key.first >= k && robots.count(held.first)) slots.insert({key.first, key.second, held.first});
    }
    for (const auto& [key, slot] : slots_) {
      int master = static_cast<int>(slot.sender());
      if (key.first == step_ && schedule_.known()) master = schedule_.master(key.second);
      if (key.first >= k && robots.count(master)) slots.insert({key.first, key.second, master});
    }
    for (const auto& [key, master] : counted_slots_) {
      if (key.first >= k && robots.count(master)) slots.insert({key.first, key.second, master});
    }
    for (const auto& [step, order, robot] : slots) {
      r.slot_robot().push_back(static_cast<uint32_t>(robot));
      r.slot_step().push_back(step);
      r.slot_order().push_back(static_cast<uint32_t>(order));
    }
    out_.publish(r, k, t_);
  }

  void on_drop_report(const msg::DropReport& m) {
    if (joining_) return;
    const int from = static_cast<int>(m.sender());
    const long k = static_cast<long>(m.step());
    std::set<int> robots;
    for (uint32_t r : m.robots()) robots.insert(static_cast<int>(r));
    if (m.decision()) {
      if (members_.is_live(from) && !robots.count(id_)) apply_decision(m, robots);
      return;
    }
    // Leader: collect the reports of the drop it called; a report for a drop it has decided means the
    // member missed the decision.
    if (flush_ && flush_->step == k && flush_->robots == robots) {
      flush_->reports[from] = m;
      try_decide();
    } else if (last_decision_ && static_cast<long>(last_decision_->step()) == k && from != id_) {
      std::set<int> decided(last_decision_->robots().begin(), last_decision_->robots().end());
      if (decided == robots) resend(*last_decision_, k);
    }
  }

  /// Leader: once every member but the dropped robots has reported, the union is the decision.
  void try_decide() {
    for (int m : members_.live()) {
      if (!flush_->robots.count(m) && !flush_->reports.count(m)) return;
    }
    msg::DropReport d;
    d.decision(true);
    for (int r : flush_->robots) d.robots().push_back(static_cast<uint32_t>(r));
    std::map<std::pair<int, long>, uint32_t> hb;
    std::set<std::tuple<long, uint32_t, uint32_t>> slots;  // (step, order, robot)
    for (const auto& [_, rep] : flush_->reports) {
      for (std::size_t i = 0; i < rep.hb_robot().size(); ++i) {
        hb[{static_cast<int>(rep.hb_robot()[i]), static_cast<long>(rep.hb_step()[i])}] = rep.hb_updates()[i];
      }
      for (std::size_t i = 0; i < rep.slot_robot().size(); ++i) {
        slots.insert({static_cast<long>(rep.slot_step()[i]), rep.slot_order()[i], rep.slot_robot()[i]});
      }
    }
    for (const auto& [key, n] : hb) {
      d.hb_robot().push_back(static_cast<uint32_t>(key.first));
      d.hb_step().push_back(key.second);
      d.hb_updates().push_back(n);
    }
    for (const auto& [step, order, robot] : slots) {
      d.slot_robot().push_back(robot);
      d.slot_step().push_back(step);
      d.slot_order().push_back(order);
    }
    const long k = flush_->step;
    spdlog::warn("agent {}: drop of step {} decided from {} reports: {} Heartbeat(s) and {} update slot(s) of the "
                 "dropped robots count", id_, k, flush_->reports.size(), d.hb_robot().size(), d.slot_robot().size());
    flush_.reset();
    d.step(k);
    d.stamp(t_);
    last_decision_ = d;
    out_.publish(d, k, t_);  // applied when it comes back, as every member applies it
  }

  /// Every member: the team counts exactly what the decision lists of the dropped robots.
  void apply_decision(const msg::DropReport& d, const std::set<int>& robots) {
    const long k = static_cast<long>(d.step());
    for (std::size_t i = 0; i < d.hb_robot().size(); ++i) {
      counted_hb_[static_cast<long>(d.hb_step()[i])][static_cast<int>(d.hb_robot()[i])] = d.hb_updates()[i];
    }
    for (std::size_t i = 0; i < d.slot_robot().size(); ++i) {
      counted_slots_[{static_cast<long>(d.slot_step()[i]), static_cast<long>(d.slot_order()[i])}] =
          static_cast<int>(d.slot_robot()[i]);
    }
    for (int r : robots) {
      if (!members_.is_live(r) || r == id_) continue;
      long last = k - 1;  // the last step the robot is in: up to its last counted Heartbeat
      while (counted_hb_.count(last + 1) && counted_hb_.at(last + 1).count(r)) ++last;
      dropped_at_[r] = k;
      mark_lost(r);
      remove_after_[std::max(last, step_)].insert(r);
    }
    // Calls about robots that are all out now are decided (for this node).
    frozen_.erase(std::remove_if(frozen_.begin(), frozen_.end(),
                                 [&](const Drop& c) {
                                   return std::none_of(c.robots.begin(), c.robots.end(),
                                                       [&](int r) { return members_.is_live(r) > 0; });
                                 }),
                  frozen_.end());
    ask_for_counted_slots();
    advance();
  }

  /// Slots the team counts that this node lacks: anyone who holds one sends it (on_repair).
  void ask_for_counted_slots() {
    for (const auto& [key, master] : counted_slots_) {
      if (key.first < step_ || (key.first == step_ && schedule_.known() && key.second < schedule_.next())) continue;
      if (slots_.count(key) || applied_slots_.count(key)) continue;
      msg::RepairRequest q;
      q.robot(static_cast<uint32_t>(master));
      q.wants_heartbeat(false);
      q.order(static_cast<uint32_t>(key.second));
      out_.publish(q, key.first, t_);
      ++repairs_requested_;
    }
  }

  void mark_lost(int id) {
    members_.mark_lost(id);
    join_requests_.erase(id);
    membership_.push_back({step_, id, "lost"});
    spdlog::warn("agent {}: robot {} is out of the team from step {}", id_, id, step_);
  }

  void on_request(const msg::LandmarkRequest& r) {
    if (static_cast<int>(r.landmark_robot()) != id_) return;
    const std::pair<long, long> key{static_cast<long>(r.step()), static_cast<long>(r.order())};
    // Answered already (the answer or this request was lost and the master asks again): the same answer,
    // since this robot's state has moved on since.
    if (const auto* sent = sent_.landmark(key.first, key.second)) {
      if (sent->master() == r.sender() && sent->request_id() == r.request_id()) resend(*sent, key.first);
      return;
    }
    requests_[key] = r;
    advance();
  }

  void on_landmark(const msg::LandmarkMessage& l) {
    if (static_cast<int>(l.master()) != id_ || l.request_id() != waiting_request_) return;
    landmark_ = l;
    have_landmark_ = true;
    advance();
  }

  void on_snapshot(const msg::TeamSnapshot& m) {
    if (!joining_ || static_cast<int>(m.admitted()) != id_ || !admitted_from_) return;
    if (static_cast<long>(m.step()) != *admitted_from_ - 1) {
      spdlog::warn("agent {}: snapshot of step {} ignored (admitted from {})", id_, m.step(), *admitted_from_);
      return;
    }
    if (!snapshot_) spdlog::info("agent {}: team snapshot of step {} received from {}", id_, m.step(), m.sender());
    snapshot_ = m;
  }

  void on_slot(const SlotMessage& s) {
    const long k = static_cast<long>(s.step()), o = static_cast<long>(s.order());
    // A copy sent again (repair) of a slot already applied is dropped.
    if (!joining_ && (k < step_ || (k == step_ && schedule_.known() && o < schedule_.next()))) return;
    // First-hand from a robot being dropped: only what the team counts (a relayed copy comes from a member).
    if (dropping(static_cast<int>(s.sender()), k) && !counted_slots_.count({k, o})) return;
    slots_.emplace(std::make_pair(k, o), s);
    advance();
  }

  // --- repair (best-effort QoS) ---
  void on_repair(const msg::RepairRequest& r) {
    // A joiner answers nothing: what it sent belongs to the membership it lost (a Heartbeat of its cut-off
    // step may name the robots it suspected as removed). The team asked before the cut; it has moved on.
    if (joining_) return;
    const long k = static_cast<long>(r.step());
    const int robot = static_cast<int>(r.robot());
    if (robot != id_) {
      // A robot this node dropped at k: its Heartbeat of k says so (the asker may have missed it).
      const auto* h = sent_.heartbeat(k);
      if (r.wants_heartbeat() && h &&
          std::count(h->removed().begin(), h->removed().end(), static_cast<uint32_t>(robot))) {
        resend(*h, k);
      }
      // A slot of a robot being dropped that the team counts: whoever holds it sends it.
      const std::pair<long, long> key{k, static_cast<long>(r.order())};
      if (!r.wants_heartbeat() && (dropping(robot, k) || members_.suspected(robot))) {
        if (auto a = applied_slots_.find(key); a != applied_slots_.end()) {
          resend(a->second.second, k);
        } else if (auto h = slots_.find(key); h != slots_.end()) {
          resend(h->second, k);
        }
      }
      return;
    }
    if (r.wants_heartbeat()) {
      if (const auto* h = sent_.heartbeat(k)) resend(*h, k);
    } else if (const auto* slot = sent_.slot(k, static_cast<long>(r.order()))) {
      resend(*slot, k);
    }
  }

  template <class M>
  void resend(const M& m, long k) {
    out_.publish(m, k, m.stamp());
    ++repairs_answered_;
  }

  void request_repair() override {
    if (joining_ || left_) return;
    // A drop in progress: the leader calls again (members report again), a member reports again (the leader
    // sends its decision again if it has made it), and counted slots still missing are asked for.
    if (flush_) {
      if (const auto* h = sent_.heartbeat(flush_->step)) resend(*h, flush_->step);
    }
    for (const auto& call : frozen_) publish_report(call.step, call.robots);
    ask_for_counted_slots();
    auto ask = [&](int robot, bool heartbeat, long order) {
      msg::RepairRequest q;
      q.robot(static_cast<uint32_t>(robot));
      q.wants_heartbeat(heartbeat);
      q.order(static_cast<uint32_t>(order));
      out_.publish(q, step_, t_);
      ++repairs_requested_;
    };
    if (!schedule_.known()) {
      for (int m : members_.live()) {
        if (m != id_ && !schedule_.announced(step_, m)) ask(m, true, 0);
      }
    } else if (schedule_.next() < schedule_.total()) {
      const long next = schedule_.next();
      const int master = schedule_.master(next);
      if (master != id_) {
        if (!slots_.count({step_, next})) ask(master, false, next);
      } else if (waiting_request_ != 0) {
        out_.publish(pending_request_, step_, t_);  // the request or the landmark-message was lost
        ++repairs_requested_;
      }
    }
  }

  RepairStats repair_stats() const override { return {repairs_requested_, repairs_answered_}; }

  void publish_heartbeat(msg::Heartbeat h) {
    if (leads()) {
      h.removed().clear();
      std::set<int> robots;
      for (int m : members_.suspects()) {
        if (members_.is_live(m)) {
          h.removed().push_back(static_cast<uint32_t>(m));
          robots.insert(m);
        }
      }
      // A call: the drop is decided once every member has reported (try_decide).
      if (!robots.empty() && !(flush_ && flush_->step == step_ && flush_->robots == robots)) {
        flush_ = Flush{step_, robots, {}};
      }
    }
    h.stamp(t_);
    sent_.keep_heartbeat(step_, h);
    out_.publish(h, step_, t_);
  }

  /// Leader: drops the suspected robots now, with its Heartbeat of this step sent again.
  void announce_removals() {
    const auto* h = sent_.heartbeat(step_);
    if (!h) return;  // not started the step yet: its Heartbeat will carry them
    publish_heartbeat(*h);
  }

  bool leads() const { return members_.leads(id_); }

  void prune_caches() {
    const long keep = step_ - 2;  // no member is more than one step behind this one
    sent_.prune(keep);
    applied_slots_.erase(applied_slots_.begin(), applied_slots_.lower_bound({keep, 0}));
    schedule_.prune_counted(keep);
    counted_hb_.erase(counted_hb_.begin(), counted_hb_.lower_bound(keep));
    counted_slots_.erase(counted_slots_.begin(), counted_slots_.lower_bound({keep, 0}));
  }

  // --- the state machine ---
  /// Members leaving at this step (or announced late for an earlier one) are dropped before its slots exist, as
  /// the centralized filter does; then the order, once every live member's Heartbeat is in.
  void compute_slots() {
    for (int m : schedule_.take_leaving(step_)) {
      if (members_.remove(m)) Traits::remove(estimator_, m);
    }
    const auto c = counted_hb_.find(step_);
    schedule_.form(step_, members_.live(), c == counted_hb_.end() ? nullptr : &c->second);
  }

  void advance() {
    // A joiner dead-reckons: it applies no slot and answers no landmark request of a team it is not in.
    if (!started_ || joining_) return;
    if (flush_) try_decide();  // a member it waited for may have left or been dropped meanwhile
    if (!schedule_.known()) compute_slots();
    if (!schedule_.known()) return;
    while (schedule_.next() < schedule_.total()) {
      const long next = schedule_.next();
      const auto key = std::make_pair(step_, next);
      // b's side: answer a landmark request for this slot now that slots 0..o-1 are applied.
      if (auto it = requests_.find(key); it != requests_.end()) {
        auto lm = to_msg(estimator_.landmark_message(static_cast<int>(it->second.sender())), it->second.request_id());
        out_.publish(lm, step_, t_);
        lm.step(step_);
        lm.stamp(t_);
        sent_.keep_landmark(key.first, key.second, lm);
        requests_.erase(it);
      }
      // a's side: my slot.
      const long my_first = schedule_.first_slot(id_);
      if (my_first >= 0 && next >= my_first && next < my_first + static_cast<long>(own_.size()) &&
          own_issued_ == next - my_first) {
        issue_my_slot();
      }
      const int master = schedule_.master(next);
      if (master != id_ && !members_.is_live(master) && !counted_slots_.count(key)) {
        // A robot dropped in this step: its slots the team does not count are skipped by everyone.
        slots_.erase(key);
        if (trace_.applied) trace_.applied(step_, next);
        schedule_.count_applied();
        continue;
      }
      auto s = slots_.find(key);
      if (s == slots_.end()) return;  // wait for the slot's message
      // The slot's master is the one its order names: a copy relayed by another member carries the relay's
      // stamp, and the estimators read the master from the sender.
      s->second.sender(static_cast<uint32_t>(master));
      try {
        Traits::apply(estimator_, s->second);
      } catch (const std::exception& e) {
        // Never die on what the network delivers: the estimator checks before it changes anything.
        spdlog::error("agent {}: update {} of step {} not applied: {}", id_, next, step_, e.what());
        ++unusable_updates_;
      }
      applied_slots_[key] = {master, std::move(s->second)};
      slots_.erase(s);
      if (trace_.applied) trace_.applied(step_, next);
      schedule_.count_applied();
    }
    // Step complete: forget what belongs to it; robots dropped after their last step leave the estimator now.
    for (auto it = remove_after_.begin(); it != remove_after_.end() && it->first <= step_; it = remove_after_.erase(it)) {
      for (int r : it->second) Traits::remove(estimator_, r);
    }
    if (snapshot_for_) {  // leader: what the robot admitted from step_ + 1 needs
      msg::TeamSnapshot snap;
      snap.admitted(static_cast<uint32_t>(*snapshot_for_));
      std::set<int> members = members_.live();
      members.insert(*snapshot_for_);
      for (int m : members) snap.members().push_back(static_cast<uint32_t>(m));
      Traits::fill_snapshot(estimator_, snap);
      snap.step(step_);  // (publish stamps a copy; the kept one must know its step too)
      spdlog::info("agent {}: team snapshot of step {} for robot {} sent", id_, step_, *snapshot_for_);
      out_.publish(snap, step_, t_);
      snapshot_for_.reset();
      // Repeated from idle() until the robot announces its first step: a reader that matched late (the
      // robot has just restarted) misses a volatile sample.
      last_snapshot_ = snap;
    }
    schedule_.forget_announced_through(step_);
  }

  /// This node holds less than half of the team (Membership::minority): it is the one cut off, and asks the
  /// others to admit it again rather than going on as a team of its own.
  bool minority() const { return members_.minority(); }

  void become_joiner() {
    joining_ = true;
    gave_up_ = false;
    admitted_from_.reset();
    snapshot_.reset();
    max_seen_step_ = -1;
    membership_.push_back({step_, id_, "cut_off"});
    // What it sent as a member is no longer anyone's to ask for (see on_repair).
    sent_.clear();
    slots_.clear();
    requests_.clear();
    join_requests_.clear();
    members_.clear_suspicions();
    clear_drops();
    validator_.clear_current_step();  // the team may be far ahead
    publish_join_request();
  }

  void clear_drops() {
    frozen_.clear();
    flush_.reset();
    last_decision_.reset();
    counted_hb_.clear();
    counted_slots_.clear();
    dropped_at_.clear();
    remove_after_.clear();
    applied_slots_.clear();
    schedule_.clear_counted();
  }

  void publish_join_request() {
    msg::Heartbeat h;
    h.role(msg::AGENT);
    h.updates(0);
    h.admit(static_cast<uint32_t>(id_));  // admit = oneself: "admit me"
    out_.publish(h, step_, t_);
  }

  /// Joiner, at the first step it is a member again: a new estimator from its own estimate.
  void finish_join() {
    std::vector<estimation::TeamMember> members;
    std::set<int> live;
    for (auto m : snapshot_->members()) {
      members.push_back({static_cast<int>(m), members_.dim_of(static_cast<int>(m))});
      live.insert(static_cast<int>(m));
      if (static_cast<int>(m) != id_) readmitted_.push_back(static_cast<int>(m));
    }
    members_.reset(live);
    estimation::RobotInit self{id_, motion_, estimator_.x(), estimator_.P()};
    estimator_ = Traits::rejoin(team_, std::move(self), members, step_, t_, *snapshot_);
    recoveries_logged_ = 0;  // a fresh gate (its counts start again: summary.json counts since the rejoin)
    membership_.push_back({*admitted_from_, id_, "admitted"});
    spdlog::warn("agent {}: member of the team again from step {} ({} members)", id_, *admitted_from_, members.size());
    joining_ = false;
    clear_drops();
    schedule_.forget_before(*admitted_from_);
    for (auto it = slots_.begin(); it != slots_.end();) it = it->first.first < *admitted_from_ ? slots_.erase(it) : std::next(it);
    for (auto it = requests_.begin(); it != requests_.end();) it = it->first.first < *admitted_from_ ? requests_.erase(it) : std::next(it);
    member_from_ = *admitted_from_;
    admitted_from_.reset();
    snapshot_.reset();
    schedule_.set_empty();
  }

  /// Member: robots admitted from this step become members (zero cross-covariance with everyone).
  void admit_due() {
    for (auto it = admit_at_.begin(); it != admit_at_.end() && it->first <= step_;) {
      for (int r : it->second) {
        if (members_.is_live(r) || !members_.is_member(r)) continue;
        for (auto& [_, robots] : remove_after_) {
          if (robots.erase(r)) Traits::remove(estimator_, r);
        }
        dropped_at_.erase(r);
        try {
          Traits::add(estimator_, {r, members_.dim_of(r)});
        } catch (const std::exception& e) {
          spdlog::error("agent {}: cannot admit {}: {}", id_, r, e.what());
          continue;
        }
        members_.admit(r);
        join_requests_.erase(r);
        member_since_[r] = step_;
        readmitted_.push_back(r);
        membership_.push_back({step_, r, "admitted"});
        spdlog::warn("agent {}: robot {} is a member again from step {}", id_, r, step_);
      }
      it = admit_at_.erase(it);
    }
  }

  void issue_my_slot() {
    const MeasurementSample& z = own_[static_cast<std::size_t>(own_issued_)];
    const long order = schedule_.next();
    const bool relative = Traits::needs_landmark(z.kind);
    if (relative && !have_landmark_) {
      if (!members_.is_live(z.target)) {  // the landmark robot is gone: nothing to do with this measurement
        waiting_request_ = 0;
        publish_slot(Traits::skip(z.target), order);
        ++own_issued_;
        return;
      }
      if (waiting_request_ == 0) {
        waiting_request_ = ++request_counter_;
        msg::LandmarkRequest r;
        r.landmark_robot(static_cast<uint32_t>(z.target));
        r.request_id(waiting_request_);
        r.order(static_cast<uint32_t>(order));
        out_.publish(r, step_, t_);
        pending_request_ = r;
      }
      return;  // wait for the landmark-message
    }
    auto model = models::make_measurement_model(z.kind, z.landmark_position);
    std::optional<SlotMessage> s;
    try {
      std::optional<estimation::LandmarkMessage> landmark;
      if (relative) landmark = from_msg(landmark_);  // throws on a malformed message, before any change
      s = Traits::master(estimator_, z, *model, landmark ? &*landmark : nullptr);
    } catch (const std::exception& e) {
      spdlog::error("agent {}: measurement of {} at step {} not used: {}", id_, z.target, step_, e.what());
    }
    have_landmark_ = false;
    waiting_request_ = 0;
    publish_slot(s ? *s : Traits::skip(models::is_relative(z.kind) ? z.target : id_), order);
    ++own_issued_;
  }

  void publish_slot(SlotMessage s, long order) {
    s.order(static_cast<uint32_t>(order));
    if (trace_.published) trace_.published(step_, order);
    out_.publish(s, step_, t_);
    s.step(step_);
    s.stamp(t_);
    sent_.keep_slot(step_, order, s);
  }

  int id_;
  std::shared_ptr<const models::MotionModel> motion_;
  TeamConfig team_;
  typename Traits::Estimator estimator_;
  std::size_t recoveries_logged_ = 0;  ///< gate recovery events of estimator_ already logged
  StampedPublisher out_;
  transport::MessageValidator& validator_;
  long step_;
  double t_;
  bool started_ = false;
  bool left_ = false;
  Membership members_;
  std::vector<MeasurementSample> own_;
  long own_issued_ = 0;
  SlotSchedule schedule_;
  std::map<std::pair<long, long>, msg::LandmarkRequest> requests_;
  std::map<std::pair<long, long>, SlotMessage> slots_;
  std::uint64_t request_counter_ = 0, waiting_request_ = 0;
  msg::LandmarkMessage landmark_;
  bool have_landmark_ = false;
  long unusable_updates_ = 0;
  // Rejoin (member side): who asks to be admitted (robot -> step it is at), admissions by step, robots done.
  std::map<int, long> join_requests_;
  std::map<long, std::set<int>> admit_at_;
  std::map<int, long> member_since_;
  std::optional<int> snapshot_for_;  // leader: admitted robot whose TeamSnapshot is due at the end of step_
  // Rejoin (joiner side).
  bool joining_ = false, gave_up_ = false;
  long max_seen_step_ = -1;
  std::optional<long> admitted_from_;
  std::optional<msg::TeamSnapshot> snapshot_;
  std::optional<msg::TeamSnapshot> last_snapshot_;  // leader: repeated until the admitted robot announces
  std::vector<int> readmitted_;
  std::vector<MembershipEvent> membership_;
  // Membership agreement: the step this node is a member from (who is live and suspected: members_).
  long member_from_ = 0;
  // Dropping robots (on_call .. apply_decision). A drop: its step and robots.
  struct Drop {
    long step;
    std::set<int> robots;
  };
  std::vector<Drop> frozen_;  // the drops this node reported on that are not decided yet
  struct Flush {                // leader: the drop it called, and the reports in so far
    long step;
    std::set<int> robots;
    std::map<int, msg::DropReport> reports;
  };
  std::optional<Flush> flush_;
  std::optional<msg::DropReport> last_decision_;           // leader: sent again to a member that missed it
  std::map<long, std::map<int, long>> counted_hb_;         // step -> dropped robot -> its updates the team counts
  std::map<std::pair<long, long>, int> counted_slots_;     // (step, order) -> dropped master, slots the team counts
  std::map<int, long> dropped_at_;                         // dropped robot -> step of the drop
  std::map<long, std::set<int>> remove_after_;             // step -> robots that leave the estimator at its end
  std::map<std::pair<long, long>, std::pair<int, SlotMessage>> applied_slots_;  // (step, order) -> master, slot
  // Repair: what this node sent recently, to send it again when asked.
  RepairCache<SlotMessage> sent_;
  msg::LandmarkRequest pending_request_;
  long repairs_requested_ = 0, repairs_answered_ = 0;
};

}  // namespace coopnav::protocol::detail
