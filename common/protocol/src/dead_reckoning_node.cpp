// Dead reckoning: each robot alone by its odometry (16a), (16b); it sends and receives nothing.
#include "coopnav/estimation/dead_reckoning.hpp"
#include "coopnav/protocol/algorithm.hpp"

namespace coopnav::protocol {

namespace {


class DeadReckoningNode final : public AgentNode {
public:
  DeadReckoningNode(estimation::RobotInit self, long step0, double t0)
      : id_(self.id), dr_(std::move(self), step0, t0) {}
  int id() const override { return id_; }
  void start_frame(SensorFrame frame) override {
    dr_.propagate(planar(frame).odometry);  // (16a), (16b); measurements unused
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

}  // namespace

std::unique_ptr<AgentNode> make_dead_reckoning_node(NodeSetup s) {
  return std::make_unique<DeadReckoningNode>(std::move(s.self), s.step0, s.t0);
}

}  // namespace coopnav::protocol
