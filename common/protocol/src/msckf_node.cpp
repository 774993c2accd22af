// "msckf": each robot its own MSCKF, no messages (msckf_node.hpp).
#include "coopnav/protocol/msckf_node.hpp"

#include <cmath>

#include "coopnav/protocol/algorithm.hpp"
#include "coopnav/vio/quat.hpp"

namespace coopnav::protocol {

VisualInertialFrame& visual_inertial_frame(SensorFrame& frame, int robot, const char* algorithm) {
  auto* f = std::get_if<VisualInertialFrame>(&frame);
  if (!f) {
    throw std::invalid_argument("robot " + std::to_string(robot) + " runs " + algorithm +
                                " (visual-inertial); its sensors gave a " + data::frame_kind(frame));
  }
  return *f;
}

StepEstimate imu_estimate(const vio::State& s, long step) {
  StepEstimate e;
  e.step = step;
  e.t = s.time;
  e.x.resize(vio::State::kImuSize);
  // R_G_I as a rotation vector (Hamilton, as in TUM files); the error state's order otherwise.
  const Eigen::AngleAxisd aa(Eigen::Quaterniond(vio::jpl_to_rot(s.imu.q_I_G).transpose()));
  e.x << aa.angle() * aa.axis(), s.imu.p_G_I, s.imu.v_G_I, s.imu.b_g, s.imu.b_a;
  e.P = s.P.topLeftCorner<vio::State::kImuSize, vio::State::kImuSize>();
  return e;
}

MsckfNode::MsckfNode(int id, const data::VioRobot& start, long step0)
    : id_(id), estimator_(start.options, start.initial), initial_time_(start.initial.time), step_(step0) {}

void MsckfNode::start_frame(SensorFrame frame) {
  auto* f = &visual_inertial_frame(frame, id_, "msckf");
  ++step_;
  last_.reset();
  for (auto& s : f->imu) imu_.push_back(s);
  const auto& image = f->image;
  const double t_need = image.t_cam + estimator_.state().cams.at(static_cast<std::size_t>(image.cam)).t_offset;
  if (t_need <= initial_time_) return;
  while (!imu_.empty() && imu_.front().t <= t_need + kImuLead) {
    estimator_.feed_imu(imu_.front());
    imu_.pop_front();
  }
  last_ = estimator_.feed_frame(image);
  rejected_chi2_ += last_->msckf.rejected_chi2;
}

std::string MsckfNode::status() const {
  return "agent " + std::to_string(id_) + " msckf at step " + std::to_string(step_) + " (t " +
         std::to_string(estimator_.state().time) + " s, " + std::to_string(imu_.size()) + " IMU samples buffered)";
}

std::unique_ptr<AgentNode> make_msckf_node(NodeSetup s) {
  return std::make_unique<MsckfNode>(s.self.id, *s.vio, s.step0);
}

}  // namespace coopnav::protocol
