// "cec_vio": CEC-VIO's robot and centre nodes (cec_vio_node.hpp).
#include "coopnav/protocol/cec_vio_node.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <limits>
#include <sstream>

#include "coopnav/protocol/algorithm.hpp"
#include "coopnav/protocol/vio_convert.hpp"
#include "coopnav/vio/cec_vio.hpp"

namespace coopnav::protocol {

namespace {
double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

CecVioNode::CecVioNode(const TeamConfig& team, int id, const data::VioRobot& start, long step0, transport::Bus& bus,
                       transport::MessageValidator& validator)
    : id_(id),
      team_(team),
      start_(start),
      out_(bus, static_cast<uint32_t>(id), team.incarnation),
      validator_(validator),
      state_(start.initial),
      factors_(start.initial.size()),
      propagator_(start.options.noise, start.options.msckf.use_fej),
      step_(step0) {
  validator.subscribe<msg::CecVioCorrection>(bus, [this](const msg::CecVioCorrection& c) { on_correction(c); });
  out_.prepare<msg::FeatureFrame>();
  out_.prepare<msg::CecVioState>();
  out_.prepare<msg::Heartbeat>();
}

void CecVioNode::start_frame(SensorFrame frame) {
  auto* f = &visual_inertial_frame(frame, id_, "cec_vio");
  if (waiting_) throw std::logic_error("robot " + std::to_string(id_) + ": a step started before the previous is done");
  ++step_;
  last_.reset();
  for (auto& s : f->imu) imu_.push_back(s);
  const auto& image = f->image;
  const double t_need = image.t_cam + state().cams.at(static_cast<std::size_t>(image.cam)).t_offset;  // (7)
  if (fallback_) {  // alone since the centre was lost: as the msckf node
    if (t_need <= start_.initial.time) return;
    while (!imu_.empty() && imu_.front().t <= t_need + MsckfNode::kImuLead) {
      fallback_->feed_imu(imu_.front());
      imu_.pop_front();
    }
    last_ = fallback_->feed_frame(image);
    return;
  }
  validator_.set_current_step(step_);
  imaged_ = t_need > start_.initial.time && t_need > state_.time;
  if (imaged_) {
    const auto t0 = std::chrono::steady_clock::now();
    while (!imu_.empty() && imu_.front().t <= t_need + MsckfNode::kImuLead) {
      propagator_.feed(imu_.front());
      imu_.pop_front();
    }
    const Eigen::Vector3d w_hat = vio::cec_propagate(propagator_, state_, factors_, t_need);  // (12), (14)
    vio::cec_augment_clone(state_, factors_, image.cam, image.t_cam, w_hat);                   // (15)
    ms_propagation_ = ms_since(t0);
  }
  msg::FeatureFrame features = to_msg(image);
  features.imaged(imaged_);
  features.oldest_clone(state_.clones.empty() ? 0.0 : state_.clones.front().t_cam);
  sent_features_ = features;
  out_.publish(features, step_, image.t_cam);
  msg::CecVioState st;
  st.window(to_msg(state_));
  to_msg(factors_, st.factor_ids(), st.sigma());
  st.stamp(state_.time);
  sent_state_ = st;
  waiting_ = true;
  out_.publish(st, step_, state_.time);
  early_.erase(early_.begin(), early_.lower_bound(step_));
  if (auto it = early_.find(step_); it != early_.end()) {
    const msg::CecVioCorrection c = it->second;
    early_.erase(it);
    on_correction(c);
  }
}

void CecVioNode::on_correction(const msg::CecVioCorrection& c) {
  if (static_cast<int>(c.target()) != id_ || c.sender() != team_.fusion_center_id || fallback_) return;
  if (c.step() > step_ || (c.step() == step_ && !waiting_)) {
    early_[c.step()] = c;  // for a step this robot has not started yet
  } else if (c.step() == step_) {
    apply(c);
  }
}

bool CecVioNode::apply(const msg::CecVioCorrection& c) {
  vio::State s = state_;
  vio::CrossFactors f;
  try {
    s = from_msg(c.window(), state_);
    bool same = s.clones.size() == state_.clones.size();
    for (std::size_t k = 0; same && k < s.clones.size(); ++k) same = s.clones[k].t_cam == state_.clones[k].t_cam;
    if (!same) throw std::invalid_argument("it is for other clones than robot " + std::to_string(id_) + " holds");
    f = factors_from_msg(c.factor_ids(), c.sigma(), s.size());
  } catch (const std::invalid_argument& e) {
    ++rejected_;
    spdlog::warn("robot {}: refused the CEC-VIO correction of step {}: {}", id_, c.step(), e.what());
    return false;
  }
  state_ = std::move(s);
  factors_ = std::move(f);
  if (imaged_) {
    const auto t0 = std::chrono::steady_clock::now();
    while (static_cast<int>(state_.clones.size()) > start_.options.max_clones) {
      vio::cec_marginalize_oldest_clone(state_, factors_);
    }
    vio::FrameResult r;
    r.msckf.features_used = static_cast<int>(c.features_used());
    r.msckf.rejected_chi2 = static_cast<int>(c.features_rejected_chi2());
    r.msckf.rejected_triangulation = static_cast<int>(c.features_rejected() - c.features_rejected_chi2());
    r.t_propagation_ms = ms_propagation_;
    r.t_update_ms = c.update_ms();  // the centre's
    r.t_marginalization_ms = ms_since(t0);
    last_ = r;
  }
  waiting_ = false;
  return true;
}

void CecVioNode::leave(long step, double t) {
  msg::Heartbeat h;
  h.role(msg::AGENT);
  h.done(true);
  out_.publish(h, step, t);
}

void CecVioNode::peer_lost(int id) {
  if (id != static_cast<int>(team_.fusion_center_id) || fallback_) return;
  spdlog::warn("robot {}: CEC-VIO centre lost at step {}; continuing as an independent MSCKF from its last state", id_,
               step_);
  if (waiting_) {  // this step's image was cloned but no update came: keep its clone, finish the step alone
    while (static_cast<int>(state_.clones.size()) > start_.options.max_clones) {
      vio::cec_marginalize_oldest_clone(state_, factors_);
    }
    if (imaged_) {
      vio::FrameResult r;
      r.t_propagation_ms = ms_propagation_;
      last_ = r;
    }
    waiting_ = false;
  }
  fallback_ = std::make_unique<vio::VioEstimator>(start_.options, state_);
  for (const auto& s : propagator_.samples(state_.time - 1.0, std::numeric_limits<double>::infinity())) {
    fallback_->feed_imu(s);
  }
}

void CecVioNode::request_repair() {
  if (!waiting_ || fallback_) return;
  ++repair_.requested;
  out_.publish(sent_features_, step_, sent_features_.stamp());
  out_.publish(sent_state_, step_, sent_state_.stamp());
}

std::string CecVioNode::status() const {
  return "robot " + std::to_string(id_) + " cec_vio at step " + std::to_string(step_) +
         (fallback_ ? " (alone: centre lost)" : waiting_ ? ": waiting for the centre's correction" : ": done");
}

std::unique_ptr<AgentNode> make_cec_vio_node(NodeSetup s) {
  return std::make_unique<CecVioNode>(s.team, s.self.id, *s.vio, s.step0, s.bus, s.validator);
}

// --- the centre --------------------------------------------------------------------------------------------

CecVioCentreNode::CecVioCentreNode(const data::RunInput& input, long step0, transport::Bus& bus,
                                   transport::MessageValidator& validator)
    : team_(input.team),
      out_(bus, input.team.fusion_center_id, input.team.incarnation),
      validator_(validator),
      step_(step0),
      features_(input.vio_robots.empty() ? 0 : input.vio_robots.begin()->second.options.max_clones) {
  if (input.vio_robots.empty()) throw std::invalid_argument("CEC-VIO centre: the team has no visual-inertial robot");
  options_ = input.vio_robots.begin()->second.options;
  for (const auto& [id, r] : input.vio_robots) {
    layout_.emplace(id, r.initial);
    live_.insert(id);
  }
  // A robot's message of the step just done is a repair (its correction was lost): send the correction again.
  const auto repair = [this](int id, long step) {
    auto it = sent_.find(id);
    if (step == step_ && it != sent_.end() && it->second.step() == step) out_.publish(it->second, step, it->second.stamp());
  };
  validator.subscribe<msg::FeatureFrame>(bus, [this, repair](const msg::FeatureFrame& m) {
    const int id = static_cast<int>(m.sender());
    if (!live_.count(id)) return;
    if (m.step() <= step_) return repair(id, m.step());
    pending_[m.step()][id].features = m;
    advance();
  });
  validator.subscribe<msg::CecVioState>(bus, [this](const msg::CecVioState& m) {
    const int id = static_cast<int>(m.sender());
    if (!live_.count(id) || m.step() <= step_) return;  // (the FeatureFrame of a repair asks for the correction)
    pending_[m.step()][id].state = m;
    advance();
  });
  validator.subscribe<msg::Heartbeat>(bus, [this](const msg::Heartbeat& h) {
    if (h.role() == msg::AGENT && h.done()) {
      leaving_[h.step()].insert(static_cast<int>(h.sender()));
      advance();
    }
  });
  out_.prepare<msg::CecVioCorrection>();
}

void CecVioCentreNode::peer_lost(int id) {
  if (!live_.count(id)) return;
  spdlog::warn("CEC-VIO centre: lost robot {} at step {}; it is dropped from the joint state", id, step_);
  leaving_[step_ + 1].insert(id);
  advance();
}

std::string CecVioCentreNode::status() const {
  std::ostringstream os;
  os << "CEC-VIO centre at step " << step_ << ", waiting for step " << step_ + 1 << " from";
  for (int id : live_) {
    const auto s = pending_.find(step_ + 1);
    const auto p = s == pending_.end() ? nullptr : (s->second.count(id) ? &s->second.at(id) : nullptr);
    if (!p || !p->features || !p->state) os << " " << id;
  }
  return os.str();
}

void CecVioCentreNode::advance() {
  for (;;) {
    const long k = step_ + 1;
    for (auto it = leaving_.begin(); it != leaving_.end() && it->first <= k; it = leaving_.erase(it)) {
      for (int id : it->second) live_.erase(id);
    }
    if (live_.empty()) return;
    auto& in = pending_[k];
    // Every live robot's state of step k, rebuilt on its layout; a state that does not fit is refused (the robot
    // is waited for, as if it had not arrived).
    for (int id : live_) {  // every pair in first: a message arrival does not decode the states again
      auto it = in.find(id);
      if (it == in.end() || !it->second.features || !it->second.state) return;
    }
    std::map<int, vio::State> states;
    std::map<int, vio::CrossFactors> factors;
    for (int id : live_) {
      auto it = in.find(id);
      try {
        const auto& st = *it->second.state;
        vio::State s = from_msg(st.window(), layout_.at(id));
        vio::CrossFactors f = factors_from_msg(st.factor_ids(), st.sigma(), s.size());
        states.emplace(id, std::move(s));
        factors.emplace(id, std::move(f));
      } catch (const std::invalid_argument& e) {
        ++rejected_states_;
        spdlog::warn("CEC-VIO centre: refused robot {}'s state of step {}: {}", id, k, e.what());
        it->second.state.reset();
        return;
      }
    }
    // The trigger rules over the robots that cloned this step's image (cec_centre.hpp), then (16)-(19), (13).
    std::map<int, vio::RobotWindow> windows;
    std::vector<vio::CecMember> members;
    for (int id : live_) {
      const auto& s = states.at(id);
      const auto& ff = *in.at(id).features;
      const bool imaged = !s.clones.empty() && s.clones.back().t_cam == ff.stamp();
      members.push_back({id, &states.at(id), &factors.at(id)});
      if (!imaged) continue;
      vio::CameraFrame frame;
      frame.t_cam = ff.stamp();
      frame.cam = ff.features().empty() ? 0 : static_cast<int>(ff.features().front().camera());
      for (const auto& o : ff.features()) frame.observations.push_back({o.feature_id(), Eigen::Vector2d(o.u(), o.v())});
      features_.add(id, frame);
      windows[id] = {frame.t_cam, static_cast<int>(s.clones.size()) > options_.max_clones, s.clones.front().t_cam};
    }
    vio::MsckfStats stats;
    const auto t0 = std::chrono::steady_clock::now();
    if (!windows.empty()) {
      try {
        stats = vio::joint_msckf_update(members, features_.take_ready(windows), options_.msckf);
        rejected_chi2_ += stats.rejected_chi2;
      } catch (const std::exception& e) {  // nothing changed (cec_vio.hpp): the robots go on with their states
        spdlog::warn("CEC-VIO centre: the update of step {} failed: {}", k, e.what());
      }
    }
    const double update_ms = windows.empty() ? 0.0 : ms_since(t0) / static_cast<double>(windows.size());
    for (int id : live_) {
      const auto& s = states.at(id);
      msg::CecVioCorrection c;
      c.update_ms(update_ms);
      c.target(static_cast<uint32_t>(id));
      c.window(to_msg(s));
      to_msg(factors.at(id), c.factor_ids(), c.sigma());
      c.features_used(static_cast<uint32_t>(stats.features_used));
      c.features_rejected(static_cast<uint32_t>(stats.rejected_chi2 + stats.rejected_triangulation));
      c.features_rejected_chi2(static_cast<uint32_t>(stats.rejected_chi2));
      c.stamp(s.time);
      c.step(k);
      sent_[id] = c;
      out_.publish(c, k, s.time);
      // The robot marginalizes down to its window next; observations older than its oldest clone are no use.
      if (windows.count(id)) {
        const std::size_t extra = s.clones.size() > static_cast<std::size_t>(options_.max_clones)
                                      ? s.clones.size() - static_cast<std::size_t>(options_.max_clones)
                                      : 0;
        features_.drop_older_than(id, s.clones[extra].t_cam);
      }
    }
    pending_.erase(pending_.begin(), pending_.upper_bound(k));
    step_ = k;
    validator_.set_current_step(step_ + 1);
  }
}

std::unique_ptr<CenterNode> make_cec_vio_centre_node(CenterSetup s) {
  return std::make_unique<CecVioCentreNode>(s.input, s.step0, s.bus, s.validator);
}

}  // namespace coopnav::protocol
