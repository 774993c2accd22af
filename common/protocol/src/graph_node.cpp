// "graph", "graph_neglect", "ins": the robot node of the graph method (graph_node.hpp).
#include "coopnav/protocol/graph_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <type_traits>

#include "coopnav/protocol/algorithm.hpp"
#include "coopnav/protocol/convert.hpp"

namespace coopnav::protocol {

using Eigen::MatrixXd;

namespace {
// NavigationBroadcast::request_id: an announcement as first sent, one sent again by a robot that waits (a repair
// request: peers answer with what they sent in that step), or one sent again as such an answer.
constexpr std::uint64_t kFirstSent = 0, kRepairRequest = 1, kRepairAnswer = 2;
}  // namespace

graph::ThreeViewFeatures match_by_id(const std::vector<data::ImagePoint>& view1, const std::vector<data::ImagePoint>& view2,
                                     const std::vector<data::ImagePoint>& view3) {
  std::map<long, Eigen::Vector2d> in1, in3;
  for (const auto& p : view1) in1.emplace(p.id, p.uv);
  for (const auto& p : view3) in3.emplace(p.id, p.uv);
  graph::ThreeViewFeatures f;
  std::set<long> seen;
  for (const auto& p : view2) {
    if (!seen.insert(p.id).second) continue;  // an id twice in one image: its first pixel
    const auto a = in1.find(p.id);
    const auto c = in3.find(p.id);
    if (a != in1.end() && c != in3.end()) f.in_all.push_back({a->second, p.uv, c->second});
    else if (c != in3.end()) f.in_23.push_back({p.uv, c->second});
    else if (a != in1.end()) f.in_12.push_back({a->second, p.uv});
  }
  return f;
}

GraphNode::GraphNode(const TeamConfig& team, int id, const data::InertialRobot& start, transport::Bus& bus,
                     transport::MessageValidator& validator, graph::CrossCovarianceUse use)
    : team_(team),
      id_(id),
      out_(bus, static_cast<std::uint32_t>(id), team.incarnation),
      validator_(validator),
      use_(use),
      ins_(start.initial, start.P0),
      graph_(graph::ErrorIndex::kDim) {
  if (use == graph::CrossCovarianceUse::kFixedLagSmoother)
    throw std::invalid_argument("the fixed-lag smoother is one centralized filter, not a robot node");
  for (const auto& m : team.members) {
    live_.insert(m.id);
    const auto p0 = team.thread_covariance.find(m.id);
    if (p0 == team.thread_covariance.end())
      throw std::invalid_argument("graph: the team gives no initial covariance for robot " + std::to_string(m.id));
    graph_.add_thread(m.id, 0.0, p0->second);  // every copy starts with every robot's thread at tick 0
  }
  if (!live_.count(id)) throw std::invalid_argument("graph: robot " + std::to_string(id) + " is not in the team");
  ins_.mark(0);
  validator.subscribe<msg::NavigationBroadcast>(bus, [this](const msg::NavigationBroadcast& m) { on_announcement(m); });
  validator.subscribe<msg::InformationSet>(bus, [this](const msg::InformationSet& m) { on_reply(m); });
  validator.subscribe<msg::GraphUpdate>(bus, [this](const msg::GraphUpdate& m) { on_update(m); });
  validator.subscribe<msg::Heartbeat>(bus, [this](const msg::Heartbeat& h) {
    if (h.role() == msg::AGENT && h.done() && static_cast<int>(h.sender()) != id_) peer_lost(static_cast<int>(h.sender()));
  });
  out_.prepare<msg::NavigationBroadcast>();
  out_.prepare<msg::InformationSet>();
  out_.prepare<msg::GraphUpdate>();
  out_.prepare<msg::Heartbeat>();
  slots_known_ = true;  // step 0 is done
}

void GraphNode::start_frame(SensorFrame frame) {
  auto* s = std::get_if<data::InertialStep>(&frame);
  const std::string who = "robot " + std::to_string(id_) + ": ";
  if (!s) throw std::invalid_argument(who + "runs an inertial algorithm; its sensors gave a " + data::frame_kind(frame));
  if (!step_done()) throw std::logic_error(who + "a step started before the previous is done");
  if (s->tick != tick_ + static_cast<long>(s->imu.size()) || !(s->dt > 0.0) || !std::isfinite(s->dt))
    throw std::invalid_argument(who + "inertial step to tick " + std::to_string(s->tick) + " with " +
                                std::to_string(s->imu.size()) + " readings does not follow tick " + std::to_string(tick_));
  for (const auto& r : s->requests) {
    if (!s->image) throw std::invalid_argument(who + "a three-view request without an image of its own at this step");
    if (r.robot == id_ || !team_.thread_covariance.count(r.robot) || !(r.t1 < r.t2 && r.t2 < s->tick))
      throw std::invalid_argument(who + "a three-view request of robot " + std::to_string(r.robot) +
                                  " needs another robot of the team and ticks t1 < t2 < now");
  }
  ++step_;
  validator_.set_current_step(step_);
  for (const auto& r : s->imu) ins_.propagate(r, s->dt);
  tick_ = s->tick;
  dt_ = s->dt;
  if (team_.graph_horizon_ticks > 0 && tick_ - team_.graph_horizon_ticks > graph_.cut()) {
    // Every copy holds the same graph here (every slot of the last step applied) and cuts at the same tick.
    const long cut = tick_ - team_.graph_horizon_ticks;
    graph_.evict_before(static_cast<double>(cut));
    images_.erase(images_.begin(), images_.lower_bound(cut));
  }
  if (s->image) {
    ins_.mark(tick_);
    images_[tick_] = *s->image;
  }
  my_requests_ = use_ == graph::CrossCovarianceUse::kInertialOnly ? std::vector<data::ViewRequest>{} : s->requests;
  slots_.clear();
  slots_known_ = false;
  slot_ = 0;
  replied_ = false;
  replies_.clear();
  waited_ = 0;
  announced_.erase(announced_.begin(), announced_.lower_bound(step_));
  sent_.erase(sent_.begin(), sent_.lower_bound(step_ - 3));  // a peer is at most a step behind; kept for a few
  updates_seen_.erase(updates_seen_.begin(), updates_seen_.lower_bound({step_ - 3, 0, 0, false}));
  announced_[step_][id_] = my_requests_;
  publish_announcement();
  advance();
}

template <class T>
void GraphNode::publish(const T& m, double stamp) {
  T copy = m;  // kept with its header (publish stamps sender, seq, step and time on its own copy)
  copy.sender(static_cast<std::uint32_t>(id_));
  copy.step(step_);
  copy.stamp(stamp);
  out_.publish(copy, step_, stamp);
  Sent& sent = sent_[step_];
  if constexpr (std::is_same_v<T, msg::NavigationBroadcast>) sent.announcement = copy;
  if constexpr (std::is_same_v<T, msg::InformationSet>) sent.replies.push_back(copy);
  if constexpr (std::is_same_v<T, msg::GraphUpdate>) sent.updates.push_back(copy);
}

void GraphNode::send_again(long step) {
  const auto it = sent_.find(step);
  if (it == sent_.end()) return;
  // As they were (their step and stamp), with new sequence numbers.
  msg::NavigationBroadcast a = it->second.announcement;
  a.request_id(kRepairAnswer);
  out_.publish(a, a.step(), a.stamp());
  for (msg::InformationSet r : it->second.replies) out_.publish(r, r.step(), r.stamp());
  for (msg::GraphUpdate u : it->second.updates) out_.publish(u, u.step(), u.stamp());
  ++repair_.answered;
}

void GraphNode::publish_announcement() {
  msg::NavigationBroadcast m;
  const Eigen::VectorXd zeta = data::nav_vector(ins_.est);
  m.zeta(std::vector<double>(zeta.data(), zeta.data() + zeta.size()));
  m.P(to_msg(MatrixXd(ins_.P)));
  m.request_id(kFirstSent);
  for (const auto& r : my_requests_) {
    msg::ViewRequest v;
    v.robot(static_cast<std::uint32_t>(r.robot));
    v.t1(r.t1);
    v.t2(r.t2);
    m.requests().push_back(v);
  }
  publish(m, static_cast<double>(tick_) * dt_);
}

void GraphNode::refuse(const std::string& why) {
  spdlog::warn("robot {}: refused {}", id_, why);
  refused_.push_back(why);
}

void GraphNode::on_announcement(const msg::NavigationBroadcast& m) {
  const int sender = static_cast<int>(m.sender());
  if (sender == id_) return;
  const auto known = announced_.find(m.step());
  if (m.request_id() == kRepairRequest) send_again(m.step());  // the sender waits for something: what we sent then
  if (m.step() < step_ || (known != announced_.end() && known->second.count(sender))) return;
  std::vector<data::ViewRequest> requests;
  for (const auto& v : m.requests()) {
    const int robot = static_cast<int>(v.robot());
    if (robot == sender || !team_.thread_covariance.count(robot) || !(v.t1() < v.t2()) || v.t1() < 0) {
      // Every robot refuses the same requests, so all agree on the slots of the step.
      refuse("a three-view request of robot " + std::to_string(sender) + " at step " + std::to_string(m.step()) +
             " (robot " + std::to_string(robot) + ", ticks " + std::to_string(v.t1()) + ", " + std::to_string(v.t2()) + ")");
      continue;
    }
    requests.push_back({robot, static_cast<long>(v.t1()), static_cast<long>(v.t2())});
  }
  announced_[m.step()][sender] = std::move(requests);
  advance();
}

void GraphNode::on_reply(const msg::InformationSet& m) {
  if (static_cast<int>(m.requester()) != id_) return;
  try {
    InformationSetReply r = from_msg(m);
    // Kept for this step's slot even if it comes early (a replier may have applied the slots before ours sooner).
    if (r.slot_step != step_ || step_done()) return;  // a late answer to a slot that is over
    const long tick = std::lround(r.set.t);
    replies_.insert_or_assign({r.set.robot, tick}, std::move(r));
  } catch (const std::exception& e) {
    refuse(std::string("an information set from robot ") + std::to_string(m.sender()) + ": " + e.what());
    return;
  }
  advance();
}

void GraphNode::on_update(const msg::GraphUpdate& m) {
  const int sender = static_cast<int>(m.sender());
  if (sender == id_) return;
  if (!updates_seen_.insert({static_cast<long>(m.step()), sender, m.update_index(), m.last_of_slot()}).second) return;  // again
  if (m.step() < step_ || (m.step() == step_ && slots_known_ && slot_ >= slots_.size())) {
    refuse("a graph update of robot " + std::to_string(sender) + " for step " + std::to_string(m.step()) + ", which is over here");
    return;
  }
  updates_in_[{static_cast<long>(m.step()), sender}].push_back(m);
  advance();
}

void GraphNode::advance() {
  if (!slots_known_) {
    const auto& a = announced_[step_];
    for (int r : live_)
      if (!a.count(r)) return;
    for (const auto& [robot, requests] : a)
      if (live_.count(robot) && !requests.empty()) slots_.push_back({robot, requests});
    slots_known_ = true;
  }
  const auto next_slot = [this] {
    updates_in_.erase({step_, slots_[slot_].updater});
    if (slots_[slot_].updater == id_) replies_.clear();
    ++slot_;
    replied_ = false;
    waited_ = 0;
  };
  while (slot_ < slots_.size()) {
    const Slot& s = slots_[slot_];
    if (!live_.count(s.updater)) {  // lost before it closed its slot: nothing of it is applied
      next_slot();
      continue;
    }
    if (s.updater == id_) {
      if (!try_update(s)) return;
      next_slot();
      continue;
    }
    if (!replied_) {
      reply_to(s);
      replied_ = true;
    }
    auto& in = updates_in_[{step_, s.updater}];
    bool closed = false;
    while (!in.empty() && !closed) {
      const msg::GraphUpdate m = in.front();
      in.erase(in.begin());
      apply(m);
      closed = m.last_of_slot();
    }
    if (!closed) return;
    next_slot();
  }
}

void GraphNode::reply_to(const Slot& slot) {
  // Each set is placed where the updater will insert it: after the ones before it (its insertion order), so in a
  // scratch copy that holds them.
  graph::CooperativeGraph placed = graph_;
  for (const auto& r : slot.requests) {
    if (r.robot != id_) continue;
    for (long t : {r.t1, r.t2}) {
      InformationSetReply reply;
      reply.requester = slot.updater;
      reply.slot_step = step_;
      reply.pixel_variance = team_.three_view.pixel_sigma * team_.three_view.pixel_sigma;
      const auto image = images_.find(t);
      try {
        if (image == images_.end() || !ins_.has(t)) throw std::invalid_argument("no image at tick " + std::to_string(t));
        reply.set = graph::information_set_message(placed, id_, ins_, t);
        graph::insert_information_set(placed, reply.set);
        reply.nav = ins_.at(t).nav;
        reply.image = image->second;
      } catch (const std::exception& e) {
        // An answer all the same (no image: it is left out at once rather than waited for).
        spdlog::warn("robot {}: robot {} asked for tick {}: {}", id_, slot.updater, t, e.what());
        reply.set.robot = id_;
        reply.set.t = static_cast<double>(t);
        reply.set.P = MatrixXd::Identity(15, 15);
        reply.set.from_alpha = {MatrixXd::Identity(15, 15), MatrixXd::Zero(15, 15)};
        reply.image.clear();
      }
      publish(to_msg(reply), static_cast<double>(t));
    }
  }
}

bool GraphNode::try_update(const Slot& slot) {
  bool missing = false;
  for (const auto& r : slot.requests) {
    if (!live_.count(r.robot)) continue;
    if (!replies_.count({r.robot, r.t1}) || !replies_.count({r.robot, r.t2})) missing = true;
  }
  if (missing && waited_ < kReplyPatience) return false;

  std::vector<msg::GraphUpdate> out;
  std::set<long> used;  // a feature of this robot's image enters one measurement only: the noise of each is independent
  for (const auto& r : slot.requests) {
    const auto a = replies_.find({r.robot, r.t1});
    const auto b = replies_.find({r.robot, r.t2});
    if (!live_.count(r.robot) || a == replies_.end() || b == replies_.end() || a->second.image.empty() ||
        b->second.image.empty()) {
      ++left_out_;
      spdlog::warn("robot {}: robot {} left out of the measurement of step {} (no information set in time)", id_, r.robot, step_);
      continue;
    }
    std::vector<data::ImagePoint> mine;
    for (const auto& p : images_.at(tick_))
      if (!used.count(p.id)) mine.push_back(p);
    const graph::ThreeViewFeatures features = match_by_id(a->second.image, b->second.image, mine);
    if (features.rows() == 0) continue;
    for (const auto& p : mine) used.insert(p.id);
    try {
      const std::vector<graph::InformationSetMsg> sets{graph::information_set_message(graph_, id_, ins_, tick_),
                                                       a->second.set, b->second.set};
      const graph::PreparedUpdate prep = graph::prepare_update(graph_, sets, use_ == graph::CrossCovarianceUse::kGraph);
      const graph::ThreeViewUpdate u =
          graph::three_view_update({prep.nodes[0], prep.nodes[1], prep.nodes[2]}, prep.P, prep.cross,
                                   {a->second.nav, b->second.nav}, ins_.est, features, team_.three_view);
      graph::GraphUpdateMsg gm;
      gm.index = graph_.updates();
      for (std::size_t i = 0; i < 3; ++i) gm.participants.push_back({sets[i], u.inputs[i].H, u.inputs[i].D, u.inputs[i].R});
      gm.K = u.K;
      gm.cross = prep.cross;
      gm = graph::compact(gm);  // what is broadcast, and what this copy applies too
      const graph::NodeId post = graph::apply_update(graph_, gm);  // as everyone applies the broadcast
      ins_.est = graph::corrected_solution(ins_.est, u.correction);
      ins_.P = graph_.covariance(post);
      msg::GraphUpdate w = to_msg(gm, static_cast<std::uint32_t>(id_));
      w.last_of_slot(false);
      out.push_back(std::move(w));
      ++updates_made_;
    } catch (const std::exception& e) {
      refuse("the information sets of robot " + std::to_string(r.robot) + " for step " + std::to_string(step_) + ": " + e.what());
      ++left_out_;
    }
  }
  if (out.empty()) {
    msg::GraphUpdate none;  // the slot closes with no update
    none.update_index(graph_.updates());
    out.push_back(none);
  }
  out.back().last_of_slot(true);
  for (auto& w : out) publish(w, static_cast<double>(tick_));
  return true;
}

void GraphNode::apply(const msg::GraphUpdate& m) {
  if (m.participants().empty()) return;
  try {
    const graph::GraphUpdateMsg gm = from_msg(m);
    if (gm.participants.front().set.robot != static_cast<int>(m.sender()))
      throw std::invalid_argument("the updated robot is not its sender");
    graph::apply_update(graph_, gm);
  } catch (const std::exception& e) {
    refuse(std::string("a graph update of robot ") + std::to_string(m.sender()) + ": " + e.what());
  }
}

void GraphNode::leave(long step, double t) {
  msg::Heartbeat h;
  h.role(msg::AGENT);
  h.done(true);
  out_.publish(h, step, t);
}

bool GraphNode::step_done() const { return slots_known_ && slot_ >= slots_.size(); }

StepEstimate GraphNode::estimate() const {
  return {step_, static_cast<double>(tick_) * dt_, data::nav_vector(ins_.est), MatrixXd(ins_.P)};
}

void GraphNode::peer_lost(int j) {
  if (j == id_ || !live_.erase(j)) return;
  spdlog::warn("robot {}: graph peer {} lost at step {}", id_, j, step_);
  advance();
}

void GraphNode::request_repair() {
  if (step_done()) return;
  // Our announcement again: whoever lacks it gets it, whoever has it sends again what we may lack of theirs.
  msg::NavigationBroadcast a = sent_.at(step_).announcement;
  a.request_id(kRepairRequest);
  out_.publish(a, a.step(), a.stamp());
  ++repair_.requested;
  if (slots_known_ && slot_ < slots_.size() && slots_[slot_].updater == id_) {
    ++waited_;  // after kReplyPatience periods, who has not answered is left out
    advance();
  }
}

std::string GraphNode::status() const {
  std::ostringstream s;
  s << "robot " << id_ << " (graph) step " << step_;
  if (!slots_known_) {
    s << ": waiting for the navigation broadcasts of";
    const auto it = announced_.find(step_);
    for (int r : live_)
      if (it == announced_.end() || !it->second.count(r)) s << ' ' << r;
  } else if (slot_ < slots_.size()) {
    const Slot& sl = slots_[slot_];
    if (sl.updater == id_) s << ": own measurement, " << replies_.size() << " information sets in, waited " << waited_;
    else s << ": waiting for the graph update of robot " << sl.updater;
  } else {
    s << ": done";
  }
  return s.str();
}

namespace {
const data::InertialRobot& inertial_start(const NodeSetup& s) {
  if (!s.inertial) throw std::invalid_argument("robot " + std::to_string(s.self.id) + ": an inertial algorithm needs an inertial start");
  return *s.inertial;
}
}  // namespace

std::unique_ptr<AgentNode> make_graph_node(NodeSetup s) {
  return std::make_unique<GraphNode>(s.team, s.self.id, inertial_start(s), s.bus, s.validator, graph::CrossCovarianceUse::kGraph);
}
std::unique_ptr<AgentNode> make_graph_neglect_node(NodeSetup s) {
  return std::make_unique<GraphNode>(s.team, s.self.id, inertial_start(s), s.bus, s.validator, graph::CrossCovarianceUse::kNeglect);
}
std::unique_ptr<AgentNode> make_ins_node(NodeSetup s) {
  return std::make_unique<GraphNode>(s.team, s.self.id, inertial_start(s), s.bus, s.validator, graph::CrossCovarianceUse::kInertialOnly);
}

}  // namespace coopnav::protocol
