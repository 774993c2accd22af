// "disc_vio": DISC-VIO's robot node (disc_vio_node.hpp).
#include "coopnav/protocol/disc_vio_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <iterator>
#include <sstream>

#include "coopnav/protocol/algorithm.hpp"
#include "coopnav/protocol/vio_convert.hpp"

namespace coopnav::protocol {

namespace {
double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
constexpr uint32_t kRepairFrame = 0, kRepairRequest = 1;  ///< RepairRequest::order of a DISC-VIO repair
/// Snapshots and sent messages kept at least: a neighbour linked at every step is at most one step behind. One
/// that was not linked for a while can be further behind (nothing held it back); what it may still ask of its
/// steps with a link is kept for it as well (needed_by_a_neighbour).
constexpr long kKeepSteps = 3;
}  // namespace

DiscVioNode::DiscVioNode(const TeamConfig& team, int id, const data::VioRobot& start, long step0, transport::Bus& bus,
                         transport::MessageValidator& validator, const vio::DiscOptions& disc)
    : team_(team),
      ids_([&] {
        std::vector<int> ids;
        for (const auto& m : team.members) ids.push_back(m.id);
        return ids;
      }()),
      start_(start),
      out_(bus, static_cast<uint32_t>(id), team.incarnation),
      validator_(validator),
      robot_(id, start.initial, ids_, start.options, disc),
      step_(step0) {
  validator.subscribe<msg::FeatureFrame>(bus, [this](const msg::FeatureFrame& m) { on_frame(m); });
  validator.subscribe<msg::FeatureRequest>(bus, [this](const msg::FeatureRequest& m) { on_request(m); });
  validator.subscribe<msg::NeighbourReply>(bus, [this](const msg::NeighbourReply& m) { on_reply(m); });
  validator.subscribe<msg::RepairRequest>(bus, [this](const msg::RepairRequest& r) { on_repair(r); });
  validator.subscribe<msg::Heartbeat>(bus, [this](const msg::Heartbeat& h) {
    if (h.role() == msg::AGENT && h.done() && static_cast<int>(h.sender()) != this->id()) {
      leaves_at_[static_cast<int>(h.sender())] = h.step();
      advance();
    }
  });
  out_.prepare<msg::FeatureFrame>();
  out_.prepare<msg::FeatureRequest>();
  out_.prepare<msg::NeighbourReply>();
  out_.prepare<msg::RepairRequest>();
  out_.prepare<msg::Heartbeat>();
}

void DiscVioNode::start_frame(SensorFrame frame) {
  auto* f = &visual_inertial_frame(frame, id(), "disc_vio");
  if (phase_ != Phase::kDone) throw std::logic_error("robot " + std::to_string(id()) + ": a step started before the previous is done");
  ++step_;
  last_.reset();
  ms_replies_ = 0.0;
  validator_.set_current_step(step_);
  for (auto& s : f->imu) imu_.push_back(s);
  const auto& image = f->image;
  const double t_need = image.t_cam + state().cams.at(static_cast<std::size_t>(image.cam)).t_offset;  // (7)
  const bool imaged = t_need > start_.initial.time && t_need > state().time;
  if (imaged) {  // 1.
    const auto t0 = std::chrono::steady_clock::now();
    while (!imu_.empty() && imu_.front().t <= t_need + MsckfNode::kImuLead) {
      robot_.propagator().feed(imu_.front());
      imu_.pop_front();
    }
    robot_.propagate_and_clone(image, t_need);
    snapshots_.insert_or_assign(step_, Snapshot{robot_.state(), robot_.seen()});
    ms_propagation_ = ms_since(t0);
  }
  t_cam_ = image.t_cam;
  msg::FeatureFrame ff = to_msg(image);  // with its stamp: a repair sends it again as it was
  ff.imaged(imaged);
  ff.oldest_clone(state().clones.empty() ? 0.0 : state().clones.front().t_cam);
  sent_frames_[step_] = ff;
  phase_ = imaged ? Phase::kFrames : Phase::kDone;  // an image not cloned: this robot sits the step out
  out_.publish(ff, step_, image.t_cam);
  if (auto it = early_requests_.find(step_); it != early_requests_.end()) {
    const auto asked = std::move(it->second);
    early_requests_.erase(it);
    for (const auto& [requester, list] : asked) answer(requester, step_, list);
  }
  if (phase_ == Phase::kDone) forget_before(step_ - kKeepSteps);
  advance();
}

bool DiscVioNode::linked(long k, int j) const {
  return j != id() && (!team_.comm || team_.comm->linked(k, id(), j));  // the one decision of run_disc_team
}

std::set<int> DiscVioNode::present(long k) const {
  std::set<int> out;
  for (int j : ids_) {
    if (!linked(k, j) || lost_.count(j)) continue;  // an unlinked neighbour is never waited for
    const auto l = leaves_at_.find(j);
    if (l != leaves_at_.end() && k >= l->second) continue;
    out.insert(j);
  }
  return out;
}

void DiscVioNode::advance() {
  if (phase_ == Phase::kFrames) {
    const auto in = present(step_);
    auto& frames = frames_[step_];
    for (int j : in) {
      if (!frames.count(j)) return;
    }
    // 2. Hear the neighbours whose image was cloned; take and classify the tracks; ask.
    std::set<int> imaged;
    for (int j : in) {
      const auto& m = frames.at(j);
      if (!m.imaged()) continue;
      imaged.insert(j);
      std::vector<std::uint64_t> seen;
      seen.reserve(m.features().size());
      for (const auto& o : m.features()) seen.push_back(o.feature_id());
      robot_.hear(j, seen, m.stamp(), m.oldest_clone());
    }
    ready_ = robot_.take_ready(t_cam_, [&](int j) {  // no link first, as run_disc_team
      return !linked(step_, j)   ? vio::DiscVioRobot::Reach::kOutOfRange
             : imaged.count(j) ? vio::DiscVioRobot::Reach::kYes
                               : vio::DiscVioRobot::Reach::kAbsent;
    });
    skipped_absent_ += ready_.skipped_absent;
    skipped_out_of_range_ += ready_.skipped_out_of_range;
    phase_ = Phase::kReplies;
    if (!ready_.requests.empty()) {
      auto req = to_msg(ready_.requests);
      req.stamp(t_cam_);
      sent_requests_[step_] = req;
      out_.publish(req, step_, t_cam_);
    }
  }
  if (phase_ != Phase::kReplies) return;
  const auto in = present(step_);
  auto& got = replies_[step_];
  for (const auto& [j, _] : ready_.requests) {
    if (in.count(j) && !got.count(j)) return;
  }
  // 4. The update with the replies in ascending id (a neighbour gone or refused: none of its tracks).
  std::vector<vio::NeighbourReply> replies;
  for (const auto& [j, _] : ready_.requests) {
    auto it = got.find(j);
    if (it != got.end() && it->second) replies.push_back(std::move(*it->second));
  }
  auto t0 = std::chrono::steady_clock::now();
  vio::DiscStats ds;
  try {
    ds = robot_.update(ready_.independent, ready_.common, replies);
  } catch (const std::exception& e) {  // a reply that passed validation but made the update fail: go on without it
    spdlog::warn("robot {}: DISC-VIO update of step {} failed, image used without an update: {}", id(), step_, e.what());
  }
  const double ms_update = ms_since(t0) + ms_replies_;
  vio::add_disc_stats(totals_, ds);
  rejected_chi2_ += ds.independent.rejected_chi2 + ds.common_rejected_chi2 + ds.bottom_rejected_chi2;
  t0 = std::chrono::steady_clock::now();
  robot_.finish_image();
  last_ = vio::disc_frame_result(ds, ms_propagation_, ms_update, ms_since(t0));
  ready_ = {};
  phase_ = Phase::kDone;
  forget_before(step_ - kKeepSteps);
}

bool DiscVioNode::needed_by_a_neighbour(long s) const {
  for (int j : ids_) {
    if (!linked(s, j) || lost_.count(j)) continue;
    if (const auto l = leaves_at_.find(j); l != leaves_at_.end() && s >= l->second) continue;
    const auto h = heard_step_.find(j);
    if (h == heard_step_.end() || h->second <= s) return true;  // j may not have finished step s yet
  }
  return false;
}

void DiscVioNode::forget_before(long k) {
  const long current = phase_ == Phase::kDone ? step_ + 1 : step_;  // what this robot still listens for
  frames_.erase(frames_.begin(), frames_.lower_bound(current));
  replies_.erase(replies_.begin(), replies_.lower_bound(current));
  const auto forget = [&](auto& by_step) {
    for (auto it = by_step.begin(); it != by_step.end() && it->first < k;) {
      it = needed_by_a_neighbour(it->first) ? std::next(it) : by_step.erase(it);
    }
  };
  forget(snapshots_);
  forget(sent_frames_);
  forget(sent_requests_);
  forget(sent_replies_);
}

void DiscVioNode::heard_from(int j, long step) {
  auto& h = heard_step_[j];
  h = std::max(h, step);
}

void DiscVioNode::on_frame(const msg::FeatureFrame& m) {
  const int j = static_cast<int>(m.sender());
  heard_from(j, m.step());
  if (!linked(m.step(), j) || m.step() < step_ || (m.step() == step_ && phase_ != Phase::kFrames)) return;
  frames_[m.step()].emplace(j, m);  // the first copy; a repaired one is the same
  advance();
}

void DiscVioNode::on_request(const msg::FeatureRequest& m) {
  const int j = static_cast<int>(m.sender());
  if (j == id()) return;
  heard_from(j, m.step());
  std::vector<vio::FeatureRequest> asked;
  try {
    auto all = requests_from_msg(m);
    if (auto it = all.find(id()); it != all.end()) asked = std::move(it->second);
  } catch (const std::invalid_argument& e) {
    ++rejected_;
    spdlog::warn("robot {}: refused robot {}'s feature request of step {}: {}", id(), j, m.step(), e.what());
    return;
  }
  if (asked.empty()) return;
  const long k = m.step();
  if (auto s = sent_replies_.find(k); s != sent_replies_.end() && s->second.count(j)) {  // asked again: a repair
    ++repair_.answered;
    out_.publish(s->second.at(j), k, s->second.at(j).stamp());
    return;
  }
  if (k > step_) {
    early_requests_[k][j] = std::move(asked);  // answered from the snapshot once this step starts
    return;
  }
  answer(j, k, asked);
}

void DiscVioNode::answer(int requester, long k, const std::vector<vio::FeatureRequest>& asked) {
  const auto t0 = std::chrono::steady_clock::now();
  msg::NeighbourReply m;
  double stamp = 0.0;
  if (auto s = snapshots_.find(k); s != snapshots_.end()) {  // 3. from the state after step k's cloning
    if (auto r = vio::make_neighbour_reply(id(), s->second.state, s->second.seen, asked)) {
      m = to_msg(*r);
      ++replies_sent_;
    }
    stamp = s->second.state.time;
  }  // no snapshot (the image was not cloned, or the step is long past): an empty reply, nothing to wait for
  m.requester(static_cast<uint32_t>(requester));
  m.stamp(stamp);
  out_.publish(m, k, stamp);
  sent_replies_[k][requester] = m;
  if (k == step_) ms_replies_ += ms_since(t0);
}

void DiscVioNode::on_reply(const msg::NeighbourReply& m) {
  const int j = static_cast<int>(m.sender());
  heard_from(j, m.step());
  if (static_cast<int>(m.requester()) != id() || m.step() != step_ || phase_ != Phase::kReplies) return;
  const auto asked = ready_.requests.find(j);
  if (asked == ready_.requests.end() || replies_[step_].count(j)) return;
  std::optional<vio::NeighbourReply> reply;
  try {
    auto r = reply_from_msg(m);
    if (!r.tracks.empty()) {
      std::vector<std::uint64_t> features;
      for (const auto& a : asked->second) features.push_back(a.feature);
      vio::validate_reply(r, features, id(), ids_);
      reply = std::move(r);
    }
  } catch (const std::invalid_argument& e) {
    ++rejected_;
    spdlog::warn("robot {}: refused robot {}'s reply of step {} (its features are used without it): {}", id(), j,
                 m.step(), e.what());
  }
  replies_[step_][j] = std::move(reply);
  advance();
}

void DiscVioNode::on_repair(const msg::RepairRequest& r) {
  if (static_cast<int>(r.sender()) != id()) heard_from(static_cast<int>(r.sender()), r.step());
  if (static_cast<int>(r.robot()) != id() || static_cast<int>(r.sender()) == id()) return;
  const long k = r.step();
  if (r.order() == kRepairFrame) {
    if (auto it = sent_frames_.find(k); it != sent_frames_.end()) {
      ++repair_.answered;
      out_.publish(it->second, k, it->second.stamp());
    }
  } else if (r.order() == kRepairRequest) {
    if (auto it = sent_requests_.find(k); it != sent_requests_.end()) {
      ++repair_.answered;
      out_.publish(it->second, k, it->second.stamp());
    }
  }
}

void DiscVioNode::request_repair() {
  if (phase_ == Phase::kFrames) {
    const auto& frames = frames_[step_];
    for (int j : present(step_)) {
      if (frames.count(j)) continue;
      msg::RepairRequest r;
      r.robot(static_cast<uint32_t>(j));
      r.order(kRepairFrame);
      ++repair_.requested;
      out_.publish(r, step_, t_cam_);
    }
  } else if (phase_ == Phase::kReplies) {
    if (auto it = sent_requests_.find(step_); it != sent_requests_.end()) {  // the repliers answer it again
      ++repair_.requested;
      out_.publish(it->second, step_, t_cam_);
    }
  }
}

void DiscVioNode::leave(long step, double t) {
  msg::Heartbeat h;
  h.role(msg::AGENT);
  h.done(true);
  out_.publish(h, step, t);
}

void DiscVioNode::peer_lost(int j) {
  if (j == id() || lost_.count(j)) return;
  lost_.insert(j);
  spdlog::warn("robot {}: DISC-VIO neighbour {} lost at step {}; it is no longer asked", id(), j, step_);
  advance();
}

std::string DiscVioNode::status() const {
  std::ostringstream os;
  os << "robot " << id() << " disc_vio at step " << step_;
  if (phase_ == Phase::kDone) return os.str() + ": done";
  const auto in = present(step_);
  if (phase_ == Phase::kFrames) {
    os << ": waiting for the FeatureFrame of";
    const auto f = frames_.find(step_);
    for (int j : in) {
      if (f == frames_.end() || !f->second.count(j)) os << " " << j;
    }
  } else {
    os << ": waiting for the NeighbourReply of";
    const auto r = replies_.find(step_);
    for (const auto& [j, _] : ready_.requests) {
      if (in.count(j) && (r == replies_.end() || !r->second.count(j))) os << " " << j;
    }
  }
  return os.str();
}

std::unique_ptr<AgentNode> make_disc_vio_node(NodeSetup s) {
  return std::make_unique<DiscVioNode>(s.team, s.self.id, *s.vio, s.step0, s.bus, s.validator,
                                       vio::DiscOptions{s.vio->options.msckf, s.team.disc_ci, s.team.disc_schedule});
}

}  // namespace coopnav::protocol
