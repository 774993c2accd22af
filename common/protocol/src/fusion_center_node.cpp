#include <spdlog/spdlog.h>

#include <algorithm>
#include <sstream>

#include "coopnav/models/measurement_models.hpp"
#include "coopnav/protocol/gate_report.hpp"
#include "coopnav/protocol/algorithm.hpp"
#include "coopnav/protocol/fusion_center_node.hpp"
#include "coopnav/protocol/convert.hpp"

namespace coopnav::protocol {

FusionCenterNode::FusionCenterNode(const TeamConfig& team, std::vector<estimation::RobotInit> robots, long step0,
                                   double t0, transport::Bus& bus, transport::MessageValidator& validator,
                                   long joint_every)
    : team_(team),
      ekf_(std::move(robots), step0, t0, team.gate),
      out_(bus, team.fusion_center_id, team.incarnation),
      validator_(validator),
      step_(step0),
      joint_every_(joint_every) {
  for (const auto& m : team.members) live_.insert(m.id);
  validator.subscribe<msg::Odometry>(bus, [this](const msg::Odometry& o) {
    odometry_[o.step()][static_cast<int>(o.sender())] = protocol::from_msg(o);
    advance();
  });
  validator.subscribe<msg::MeasurementSet>(bus, [this](const msg::MeasurementSet& set) {
    auto& list = sets_[set.step()][static_cast<int>(set.sender())];
    list.clear();
    for (const auto& z : set.measurements()) list.push_back(protocol::from_msg(z));
    advance();
  });
  out_.prepare<msg::Estimate>();
  out_.prepare<msg::JointEstimate>();
  validator.subscribe<msg::Heartbeat>(bus, [this](const msg::Heartbeat& h) {
    if (h.role() == msg::AGENT && h.done()) {
      leaving_[h.step()].insert(static_cast<int>(h.sender()));
      advance();
    }
  });
}

std::unique_ptr<CenterNode> make_fusion_center_node(CenterSetup s) {
  return std::make_unique<FusionCenterNode>(s.input.team, s.input.robots, s.step0, s.t0, s.bus, s.validator,
                                            s.joint_every);
}

void FusionCenterNode::peer_lost(int id) {
  if (!live_.count(id)) return;
  spdlog::warn("fusion center: lost agent {} at step {}; it is dropped from the joint state", id, step_);
  leaving_[step_ + 1].insert(id);
  advance();
}

std::string FusionCenterNode::status() const {
  std::ostringstream os;
  os << "fusion center at step " << step_ << ", waiting for step " << step_ + 1 << " from";
  for (int id : live_) {
    const bool has_odometry = odometry_.count(step_ + 1) && odometry_.at(step_ + 1).count(id);
    const bool has_set = sets_.count(step_ + 1) && sets_.at(step_ + 1).count(id);
    if (!has_odometry || !has_set) os << " " << id;
  }
  return os.str();
}

void FusionCenterNode::advance() {
  while (true) {
    const long k = step_ + 1;
    for (auto it = leaving_.begin(); it != leaving_.end() && it->first <= k;) {
      for (int id : it->second) {
        if (live_.erase(id) && ekf_.has_robot(id)) ekf_.remove_robot(id);
      }
      it = leaving_.erase(it);
    }
    if (live_.empty()) return;
    for (int id : live_) {
      if (!odometry_[k].count(id) || !sets_[k].count(id)) return;
    }
    // Algorithm 1 at step k: propagate every robot (16), then all measurements in canonical order.
    std::vector<models::OdometrySample> u;
    std::vector<models::MeasurementSample> z;
    for (int id : live_) {
      u.push_back(odometry_[k][id]);
      for (const auto& m : sets_[k][id]) {
        if (!models::is_relative(m.kind) || live_.count(m.target)) z.push_back(m);
      }
    }
    ekf_.propagate(u);
    log_recovery_events(ekf_.gate(), recoveries_logged_, "fusion center");
    std::sort(z.begin(), z.end(), models::canonical_less);
    ekf_.update(std::move(z));
    step_ = k;
    validator_.set_current_step(step_);  // stale / future steps are judged against where the center is
    const double t = u.front().t;
    for (int id : live_) {
      msg::Estimate e;
      e.robot(static_cast<uint32_t>(id));
      e.x(protocol::to_std(ekf_.x(id)));
      e.P(protocol::to_msg(ekf_.P(id)));
      out_.publish(e, step_, t);
    }
    if (joint_every_ > 0 && step_ % joint_every_ == 0) {
      msg::JointEstimate j;
      for (int id : ekf_.robots()) {
        j.robots().push_back(static_cast<uint32_t>(id));
        j.state_sizes().push_back(static_cast<uint32_t>(ekf_.x(id).size()));
      }
      j.x(protocol::to_std(ekf_.joint_x()));
      j.P(protocol::to_msg(ekf_.joint_P()));
      out_.publish(j, step_, t);
    }
    odometry_.erase(odometry_.begin(), odometry_.upper_bound(k));
    sets_.erase(sets_.begin(), sets_.upper_bound(k));
  }
}

}  // namespace coopnav::protocol
