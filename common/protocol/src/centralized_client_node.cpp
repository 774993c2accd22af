// The agent side of the centralized mode (Kia et al. Algorithm 1 in the fusion center, fusion_center_node.hpp):
// each step an agent sends its Odometry and MeasurementSet and takes the Estimate the center sends back.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <map>
#include <optional>

#include "coopnav/estimation/dead_reckoning.hpp"
#include "coopnav/protocol/algorithm.hpp"
#include "coopnav/protocol/convert.hpp"
#include "coopnav/protocol/stamped_publisher.hpp"

namespace coopnav::protocol {

namespace {

using models::MeasurementSample;
using models::OdometrySample;

/// Agent side of the centralized mode: sends its data to the fusion center, records what it is told.
class CentralizedClientNode final : public AgentNode {
public:
  CentralizedClientNode(const TeamConfig& team, estimation::RobotInit self, long step0, double t0,
                        transport::Bus& bus, transport::MessageValidator& validator)
      : id_(self.id), motion_(self.motion), out_(bus, static_cast<uint32_t>(self.id), team.incarnation), validator_(validator),
        team_(team), dt_t_(t0) {
    current_ = {step0, t0, self.x0, self.P0};
    have_ = true;
    validator.subscribe<msg::Estimate>(bus, [this](const msg::Estimate& e) { on_estimate(e); });
    out_.prepare<msg::Odometry>();
    out_.prepare<msg::MeasurementSet>();
    out_.prepare<msg::Heartbeat>();
  }
  int id() const override { return id_; }
  void start_frame(SensorFrame frame) override {
    PlanarStep& p = planar(frame);
    start_planar(p.odometry, std::move(p.measurements));
  }
  void start_planar(const OdometrySample& odometry, std::vector<MeasurementSample> measurements) {
    if (!have_) throw std::logic_error("a step started before the previous step is done");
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
    out_.publish(protocol::to_msg(odometry, odometry.t - dt_t_), step_, odometry.t);
    dt_t_ = odometry.t;
    msg::MeasurementSet set;
    std::sort(measurements.begin(), measurements.end(), models::canonical_less);
    for (const auto& z : measurements) set.measurements().push_back(protocol::to_msg(z));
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
    current_ = {static_cast<long>(e.step()), e.stamp(), protocol::to_eigen(e.x()), protocol::to_eigen(e.P())};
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

std::unique_ptr<AgentNode> make_centralized_client_node(NodeSetup s) {
  return std::make_unique<CentralizedClientNode>(s.team, std::move(s.self), s.step0, s.t0, s.bus, s.validator);
}

}  // namespace coopnav::protocol
