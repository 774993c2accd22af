#include <spdlog/spdlog.h>

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "coopnav/estimation/dead_reckoning.hpp"
#include "coopnav/estimation/imdcl_alt_agent.hpp"
#include "coopnav/models/measurement_models.hpp"
#include "coopnav/protocol/agent_node.hpp"
#include "coopnav/transport/convert.hpp"

namespace coopnav::protocol {

using models::MeasurementSample;
using models::OdometrySample;

const char* to_string(Algorithm a) {
  switch (a) {
    case Algorithm::DeadReckoning: return "dead_reckoning";
    case Algorithm::Centralized: return "centralized";
    case Algorithm::Imdcl: return "imdcl";
    case Algorithm::ImdclAlt: return "imdcl_alt";
    case Algorithm::Naive: return "naive";
    case Algorithm::Ci: return "ci";
  }
  return "?";
}

std::vector<Algorithm> all_algorithms() {
  return {Algorithm::DeadReckoning, Algorithm::Centralized, Algorithm::Imdcl,
          Algorithm::ImdclAlt,      Algorithm::Naive,       Algorithm::Ci};
}

Algorithm algorithm_from_string(const std::string& name) {
  std::string valid;
  for (auto a : all_algorithms()) {
    if (name == to_string(a)) return a;
    valid += std::string(valid.empty() ? "" : ", ") + to_string(a);
  }
  throw std::invalid_argument("unknown algorithm '" + name + "' (expected one of: " + valid + ")");
}

bool needs_fusion_center(Algorithm a) { return a == Algorithm::Centralized; }

namespace {

// ---------------------------------------------------------------------------------------------------
// Algorithm-specific parts of the ordered-update protocol.

struct ImdclTraits {
  using Estimator = estimation::ImdclAgent;
  using SlotMessage = msg::UpdateMessage;
  static Estimator make(const TeamConfig& t, estimation::RobotInit self, long step0, double t0) {
    return Estimator(std::move(self), t.members, step0, t0, t.gate);
  }
  static bool needs_landmark(models::MeasurementKind k) { return models::is_relative(k); }
  static std::optional<SlotMessage> master(Estimator& e, const MeasurementSample& z,
                                           const models::MeasurementModel& m, const msg::LandmarkMessage* l) {
    return e.make_update(z, m, l);
  }
  static SlotMessage skip(int landmark) {
    SlotMessage s;
    s.landmark_robot(static_cast<uint32_t>(landmark));
    return s;
  }
  static void apply(Estimator& e, const SlotMessage& s) {
    if (!s.r_bar().empty()) e.apply(s);  // every agent applies (26), (27)
  }
  static void remove(Estimator& e, int id) { e.remove_robot(id); }
};

struct ImdclAltTraits {
  using Estimator = estimation::ImdclAltAgent;
  using SlotMessage = msg::UpdateMessageAlt;
  static Estimator make(const TeamConfig& t, estimation::RobotInit self, long step0, double t0) {
    return Estimator(std::move(self), t.members, step0, t0, t.gate);
  }
  static bool needs_landmark(models::MeasurementKind k) { return models::is_relative(k); }
  static std::optional<SlotMessage> master(Estimator& e, const MeasurementSample& z,
                                           const models::MeasurementModel& m, const msg::LandmarkMessage* l) {
    return e.make_update(z, m, l);
  }
  static SlotMessage skip(int landmark) {
    SlotMessage s;
    s.landmark_robot(static_cast<uint32_t>(landmark));
    return s;
  }
  static void apply(Estimator& e, const SlotMessage& s) {
    if (!s.r_bar().empty()) e.apply(s);  // (33a)-(33c)
  }
  static void remove(Estimator& e, int id) { e.remove_robot(id); }
};

struct CiTraits {
  using Estimator = estimation::CiAgent;
  using SlotMessage = msg::CiMessage;
  static Estimator make(const TeamConfig& t, estimation::RobotInit self, long step0, double t0) {
    return Estimator(std::move(self), step0, t0, t.ci);
  }
  static bool needs_landmark(models::MeasurementKind k) { return Estimator::needs_landmark(k); }
  static std::optional<SlotMessage> master(Estimator& e, const MeasurementSample& z,
                                           const models::MeasurementModel& m, const msg::LandmarkMessage* l) {
    return e.process(z, m, l);
  }
  static SlotMessage skip(int target) {
    SlotMessage s;
    s.target(static_cast<uint32_t>(target));
    return s;
  }
  static void apply(Estimator& e, const SlotMessage& s) {
    // Only the landmark robot b is updated by the master's message ([25]).
    if (static_cast<int>(s.target()) == e.id() && !s.x().empty()) e.apply(s);
  }
  static void remove(Estimator&, int) {}
};

// ---------------------------------------------------------------------------------------------------

template <class Traits>
class OrderedUpdateNode final : public AgentNode {
public:
  using SlotMessage = typename Traits::SlotMessage;

  OrderedUpdateNode(const TeamConfig& team, estimation::RobotInit self, long step0, double t0,
                    transport::Bus& bus, transport::MessageValidator& validator)
      : id_(self.id),
        estimator_(Traits::make(team, std::move(self), step0, t0)),
        out_(bus, static_cast<uint32_t>(id_)),
        validator_(validator),
        step_(step0),
        t_(t0) {
    for (const auto& m : team.members) live_.insert(m.id);
    validator.subscribe<msg::Heartbeat>(bus, [this](const msg::Heartbeat& h) { on_heartbeat(h); });
    validator.subscribe<msg::LandmarkRequest>(bus, [this](const msg::LandmarkRequest& r) { on_request(r); });
    validator.subscribe<msg::LandmarkMessage>(bus, [this](const msg::LandmarkMessage& l) { on_landmark(l); });
    validator.subscribe<SlotMessage>(bus, [this](const SlotMessage& s) { on_slot(s); });
    out_.prepare<msg::Heartbeat>();
    out_.prepare<msg::LandmarkRequest>();
    out_.prepare<msg::LandmarkMessage>();
    out_.prepare<SlotMessage>();
    started_ = true;  // step0 itself needs no protocol: it is done
    slots_known_ = true;
  }

  int id() const override { return id_; }

  void start_step(const OdometrySample& odometry, std::vector<MeasurementSample> measurements) override {
    if (!step_done()) throw std::logic_error("start_step before the previous step is done");
    if (left_) throw std::logic_error("start_step after leave");
    std::sort(measurements.begin(), measurements.end(), models::canonical_less);
    estimator_.propagate(odometry);  // (21)/(29): no message
    step_ = odometry.step;
    t_ = odometry.t;
    validator_.set_current_step(step_);
    own_ = std::move(measurements);
    own_issued_ = 0;
    next_order_ = 0;
    slots_known_ = false;
    waiting_request_ = 0;
    msg::Heartbeat h;
    h.role(msg::AGENT);
    h.updates(static_cast<uint32_t>(own_.size()));
    out_.publish(h, step_, t_);
    advance();
  }

  void leave(long step, double t) override {
    msg::Heartbeat h;
    h.role(msg::AGENT);
    h.done(true);
    out_.publish(h, step, t);
    left_ = true;
  }

  bool step_done() const override { return slots_known_ && next_order_ == total_slots_; }

  StepEstimate estimate() const override { return {step_, t_, estimator_.x(), estimator_.P()}; }

  long gate_rejections() const override { return estimator_.gate_rejections(); }

  void peer_lost(int id) override {
    if (!live_.count(id) || id == id_) return;
    spdlog::warn("agent {}: lost peer {} at step {}; the team goes on without it", id_, id, step_);
    lost_.insert(id);
    if (!slots_known_) {
      live_.erase(id);
      Traits::remove(estimator_, id);
      compute_slots();
    } else {
      // Slots of the lost master that never arrived are skipped; so is my slot that needed it.
      for (long o = next_order_; o < total_slots_; ++o) {
        if (slot_master(o) == id && !slots_.count({step_, o})) slots_[{step_, o}] = Traits::skip(id);
      }
      live_.erase(id);
      pending_removal_.insert(id);
    }
    advance();
  }

  std::string status() const override {
    std::ostringstream os;
    os << "agent " << id_ << " step " << step_ << ": ";
    if (!slots_known_) {
      os << "waiting for Heartbeats of";
      const auto it = announced_.find(step_);
      for (int m : live_) {
        if (it == announced_.end() || !it->second.count(m)) os << " " << m;
      }
    } else {
      os << "applied " << next_order_ << " of " << total_slots_ << " updates";
      if (waiting_request_) os << ", waiting for a landmark-message";
    }
    return os.str();
  }

private:
  // --- events ---
  void on_heartbeat(const msg::Heartbeat& h) {
    const int from = static_cast<int>(h.sender());
    if (h.role() != msg::AGENT || !live_.count(from)) return;
    if (h.done()) {
      leaving_[h.step()].insert(from);
    } else {
      announced_[h.step()][from] = static_cast<long>(h.updates());
    }
    advance();
  }

  void on_request(const msg::LandmarkRequest& r) {
    if (static_cast<int>(r.landmark_robot()) != id_) return;
    requests_[{r.step(), static_cast<long>(r.order())}] = r;
    advance();
  }

  void on_landmark(const msg::LandmarkMessage& l) {
    if (static_cast<int>(l.master()) != id_ || l.request_id() != waiting_request_) return;
    landmark_ = l;
    have_landmark_ = true;
    advance();
  }

  void on_slot(const SlotMessage& s) {
    slots_[{s.step(), static_cast<long>(s.order())}] = s;
    advance();
  }

  // --- the state machine ---
  void compute_slots() {
    // Members leaving at this step (or announced late for an earlier one) are dropped before its slots
    // exist, as the centralized filter does.
    for (auto it = leaving_.begin(); it != leaving_.end() && it->first <= step_;) {
      for (int m : it->second) {
        if (live_.erase(m)) Traits::remove(estimator_, m);
      }
      it = leaving_.erase(it);
    }
    const auto& announced = announced_[step_];
    // Called on every Heartbeat: a count first, so that a team of N does not pay N lookups per
    // Heartbeat (N^2 per agent and step). announced may hold members since dropped, never fewer.
    if (announced.size() < live_.size()) return;
    for (int m : live_) {
      if (!announced.count(m)) return;
    }
    offsets_.clear();
    long total = 0;
    for (int m : live_) {  // ascending id: the global order of masters
      offsets_[m] = total;
      total += announced_[step_][m];
    }
    total_slots_ = total;
    slots_known_ = true;
  }

  int slot_master(long order) const {
    int master = -1;
    for (const auto& [m, off] : offsets_) {
      if (off <= order) master = m;
    }
    return master;
  }

  void advance() {
    if (!started_) return;
    if (!slots_known_) compute_slots();
    if (!slots_known_) return;
    while (next_order_ < total_slots_) {
      const auto key = std::make_pair(step_, next_order_);
      // b's side: answer a landmark request for this slot now that slots 0..o-1 are applied.
      if (auto it = requests_.find(key); it != requests_.end()) {
        auto lm = estimator_.landmark_message(static_cast<int>(it->second.sender()), it->second.request_id());
        out_.publish(lm, step_, t_);
        requests_.erase(it);
      }
      // a's side: my slot.
      const long my_first = offsets_.count(id_) ? offsets_.at(id_) : -1;
      if (my_first >= 0 && next_order_ >= my_first && next_order_ < my_first + static_cast<long>(own_.size()) &&
          own_issued_ == next_order_ - my_first) {
        issue_my_slot();
      }
      auto s = slots_.find(key);
      if (s == slots_.end()) return;  // wait for the slot's message
      try {
        Traits::apply(estimator_, s->second);
      } catch (const std::exception& e) {
        // Never die on what the network delivers: the estimator checks before it changes anything.
        spdlog::error("agent {}: update {} of step {} not applied: {}", id_, next_order_, step_, e.what());
        ++unusable_updates_;
      }
      slots_.erase(s);
      if (trace_.applied) trace_.applied(step_, next_order_);
      ++next_order_;
    }
    // Step complete: forget what belongs to it; removals of lost peers take effect now.
    for (int id : pending_removal_) Traits::remove(estimator_, id);
    pending_removal_.clear();
    announced_.erase(announced_.begin(), announced_.upper_bound(step_));
  }

  void issue_my_slot() {
    const MeasurementSample& z = own_[static_cast<std::size_t>(own_issued_)];
    const long order = next_order_;
    const bool relative = Traits::needs_landmark(z.kind);
    if (relative && !have_landmark_) {
      if (!live_.count(z.target)) {  // the landmark robot is gone: nothing to do with this measurement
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
      }
      return;  // wait for the landmark-message
    }
    auto model = models::make_measurement_model(z.kind, z.landmark_position);
    std::optional<SlotMessage> s;
    try {
      s = Traits::master(estimator_, z, *model, relative ? &landmark_ : nullptr);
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
  }

  int id_;
  typename Traits::Estimator estimator_;
  StampedPublisher out_;
  transport::MessageValidator& validator_;
  long step_;
  double t_;
  bool started_ = false;
  bool left_ = false;
  std::set<int> live_, lost_, pending_removal_;
  std::vector<MeasurementSample> own_;
  long own_issued_ = 0;
  std::map<long, std::map<int, long>> announced_;  // step -> member -> number of updates
  std::map<long, std::set<int>> leaving_;
  std::map<int, long> offsets_;
  long total_slots_ = 0;
  long next_order_ = 0;
  bool slots_known_ = false;
  std::map<std::pair<long, long>, msg::LandmarkRequest> requests_;
  std::map<std::pair<long, long>, SlotMessage> slots_;
  std::uint64_t request_counter_ = 0, waiting_request_ = 0;
  msg::LandmarkMessage landmark_;
  bool have_landmark_ = false;
  long unusable_updates_ = 0;
};

// ---------------------------------------------------------------------------------------------------

class DeadReckoningNode final : public AgentNode {
public:
  DeadReckoningNode(estimation::RobotInit self, long step0, double t0)
      : id_(self.id), dr_(std::move(self), step0, t0) {}
  int id() const override { return id_; }
  void start_step(const OdometrySample& odometry, std::vector<MeasurementSample>) override {
    dr_.propagate(odometry);  // (16a), (16b); measurements unused
  }
  void leave(long, double) override {}
  bool step_done() const override { return true; }
  StepEstimate estimate() const override { return {dr_.step(), dr_.time(), dr_.x(), dr_.P()}; }
  void peer_lost(int) override {}
  std::string status() const override { return "dead reckoning"; }
  long gate_rejections() const override { return 0; }

private:
  int id_;
  estimation::DeadReckoning dr_;
};

/// Agent side of the centralized mode: sends its data to the fusion center, records what it is told.
class CentralizedClientNode final : public AgentNode {
public:
  CentralizedClientNode(const TeamConfig& team, estimation::RobotInit self, long step0, double t0,
                        transport::Bus& bus, transport::MessageValidator& validator)
      : id_(self.id), motion_(self.motion), out_(bus, static_cast<uint32_t>(self.id)), validator_(validator),
        team_(team), dt_t_(t0) {
    current_ = {step0, t0, self.x0, self.P0};
    have_ = true;
    validator.subscribe<msg::Estimate>(bus, [this](const msg::Estimate& e) { on_estimate(e); });
    out_.prepare<msg::Odometry>();
    out_.prepare<msg::MeasurementSet>();
    out_.prepare<msg::Heartbeat>();
  }
  int id() const override { return id_; }
  void start_step(const OdometrySample& odometry, std::vector<MeasurementSample> measurements) override {
    if (!have_) throw std::logic_error("start_step before the previous step is done");
    if (fallback_) {  // the center is gone: dead reckoning from its last estimate (16a), (16b)
      fallback_->propagate(odometry);
      step_ = odometry.step;
      current_ = {fallback_->step(), fallback_->time(), fallback_->x(), fallback_->P()};
      return;
    }
    step_ = odometry.step;
    validator_.set_current_step(step_);
    have_ = false;
    pending_odometry_ = odometry;
    out_.publish(transport::to_msg(odometry, odometry.t - dt_t_), step_, odometry.t);
    dt_t_ = odometry.t;
    msg::MeasurementSet set;
    std::sort(measurements.begin(), measurements.end(), models::canonical_less);
    for (const auto& z : measurements) set.measurements().push_back(transport::to_msg(z));
    for (auto& z : set.measurements()) {
      z.sender(static_cast<uint32_t>(id_));
      z.seq(0);
    }
    out_.publish(set, step_, odometry.t);
    if (auto it = pending_.find(step_); it != pending_.end()) take(it->second);
  }
  void leave(long step, double t) override {
    msg::Heartbeat h;
    h.role(msg::AGENT);
    h.done(true);
    out_.publish(h, step, t);
  }
  bool step_done() const override { return have_; }
  StepEstimate estimate() const override { return current_; }
  void peer_lost(int id) override {
    if (id != static_cast<int>(team_.fusion_center_id) || fallback_) return;
    // Fusion center lost: keep estimating by dead reckoning from the last estimate and covariance it
    // sent (the step in flight is redone locally from that estimate).
    estimation::RobotInit init{id_, motion_, current_.x, current_.P};
    fallback_ = std::make_unique<estimation::DeadReckoning>(init, current_.step, current_.t);
    spdlog::warn("agent {}: fusion center lost at step {}; continuing by dead reckoning from its last estimate "
                 "(step {})", id_, step_, current_.step);
    if (!have_ && pending_odometry_) {
      fallback_->propagate(*pending_odometry_);
      current_ = {fallback_->step(), fallback_->time(), fallback_->x(), fallback_->P()};
    }
    have_ = true;
  }
  std::string status() const override {
    return "agent " + std::to_string(id_) + " step " + std::to_string(step_) +
           (have_ ? ": done" : ": waiting for the fusion center's estimate");
  }
  long gate_rejections() const override { return 0; }

private:
  void on_estimate(const msg::Estimate& e) {
    if (static_cast<int>(e.robot()) != id_ || e.sender() != team_.fusion_center_id) return;
    if (e.step() == step_ && !have_) {
      take(e);
    } else if (e.step() > step_) {
      pending_[e.step()] = e;
    }
  }
  void take(const msg::Estimate& e) {
    current_ = {static_cast<long>(e.step()), e.stamp(), transport::to_eigen(e.x()), transport::to_eigen(e.P())};
    have_ = true;
    pending_.erase(pending_.begin(), pending_.upper_bound(e.step()));
  }

  int id_;
  std::shared_ptr<const models::MotionModel> motion_;
  StampedPublisher out_;
  transport::MessageValidator& validator_;
  TeamConfig team_;
  double dt_t_;
  std::optional<OdometrySample> pending_odometry_;
  std::unique_ptr<estimation::DeadReckoning> fallback_;
  long step_ = 0;
  bool have_ = false;
  StepEstimate current_;
  std::map<long, msg::Estimate> pending_;
};

}  // namespace

std::unique_ptr<AgentNode> make_agent_node(Algorithm algorithm, const TeamConfig& team, estimation::RobotInit self,
                                           long step0, double t0, transport::Bus& bus,
                                           transport::MessageValidator& validator) {
  switch (algorithm) {
    case Algorithm::DeadReckoning: return std::make_unique<DeadReckoningNode>(std::move(self), step0, t0);
    case Algorithm::Centralized:
      return std::make_unique<CentralizedClientNode>(team, std::move(self), step0, t0, bus, validator);
    case Algorithm::Imdcl:
      return std::make_unique<OrderedUpdateNode<ImdclTraits>>(team, std::move(self), step0, t0, bus, validator);
    case Algorithm::ImdclAlt:
      return std::make_unique<OrderedUpdateNode<ImdclAltTraits>>(team, std::move(self), step0, t0, bus, validator);
    case Algorithm::Ci:
      return std::make_unique<OrderedUpdateNode<CiTraits>>(team, std::move(self), step0, t0, bus, validator);
    case Algorithm::Naive: break;
  }
  throw std::invalid_argument(std::string("no distributed node for algorithm ") + to_string(algorithm));
}

}  // namespace coopnav::protocol
