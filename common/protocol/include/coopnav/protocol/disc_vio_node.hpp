// DISC-VIO (Zhu, Yang, Ren, Huang, "Cooperative Visual-Inertial Odometry", ICRA 2021, Sec. IV) as a robot node on a
// Bus: every robot keeps only its own state (vio/disc_robot.hpp) and talks to its neighbours, no centre. One image
// step k at robot i (docs/disc_vio.md, "DISC-VIO as processes"):
//   1. propagation (12) and cloning (15); a snapshot of the state and its observations for the replies of step k;
//      FeatureFrame of step k (the image's feature ids and pixels, whether it was cloned, the oldest clone);
//   2. once every live neighbour's FeatureFrame of step k is in: hear them, take the tracks to use, classify
//      (common: a neighbour was heard to observe it), one FeatureRequest with what it asks of each neighbour;
//   3. every robot answers a request of step k from its snapshot of step k (NeighbourReply to the requester;
//      empty when it holds none of the features any more), whenever it arrives: a reply never waits for the
//      replier's own update;
//   4. once every asked live neighbour's reply is in: the update (EKF, then CI (26)-(29)), marginalization.
// The team's communication graph (TeamConfig::comm, vio/comm_graph.hpp: all-to-all, ring, range of the true
// positions, none; Zhu et al. Sec. IV-B's communication neighbours) decides at every step whom it hears and asks: an
// unlinked neighbour is skipped (out of range) and never waited for, its FeatureFrame ignored. A linked robot whose
// image was not cloned, that has left or whose liveliness is lost is not asked either. The links and every
// message's content are what vio_sim::run_disc_team uses (the same CommLinks::linked), so the nodes equal it to the
// last bit, for every graph.
// Best-effort QoS: request_repair asks again for what is missing (RepairRequest for a neighbour's FeatureFrame, the
// FeatureRequest again for a reply, answered from the snapshot); with every message repaired the run is the same
// run. A malformed message is refused with its reason and changes nothing: a bad reply counts as no reply.
#pragma once

#include <deque>
#include <map>
#include <optional>
#include <set>

#include "coopnav/protocol/msckf_node.hpp"
#include "coopnav/protocol/stamped_publisher.hpp"
#include "coopnav/vio/disc_robot.hpp"

namespace coopnav::protocol {

class DiscVioNode final : public VioNode {
public:
  DiscVioNode(const TeamConfig& team, int id, const data::VioRobot& start, long step0, transport::Bus& bus,
              transport::MessageValidator& validator, const vio::DiscOptions& disc);
  int id() const override { return robot_.id(); }
  void start_frame(SensorFrame frame) override;
  void leave(long step, double t) override;
  bool step_done() const override { return phase_ == Phase::kDone; }
  StepEstimate estimate() const override { return imu_estimate(state(), step_); }
  void peer_lost(int id) override;
  void request_repair() override;
  RepairStats repair_stats() const override { return repair_; }
  std::string status() const override;
  long gate_rejections() const override { return rejected_chi2_; }

  long step() const override { return step_; }
  const vio::State& state() const override { return robot_.state(); }
  const std::optional<vio::FrameResult>& last_frame() const override { return last_; }
  /// Replies and requests refused (malformed, asking what was not asked), with the reason logged.
  long rejected_messages() const { return rejected_; }
  /// This robot's DISC-VIO counts summed over its images (replies received, bytes, CI updates, ...).
  const vio::DiscStats& totals() const { return totals_; }
  long replies_sent() const { return replies_sent_; }
  /// Neighbours of a common feature skipped (as vio_sim::DiscRobotStats): linked but gone or without an image;
  /// without a link at that step.
  long skipped_absent() const { return skipped_absent_; }
  long skipped_out_of_range() const { return skipped_out_of_range_; }

private:
  enum class Phase { kDone, kFrames, kReplies };
  struct Snapshot {
    vio::State state;
    std::map<std::uint64_t, vio::FeatureTrack> seen;
  };
  void on_frame(const msg::FeatureFrame& m);
  void on_request(const msg::FeatureRequest& m);
  void on_reply(const msg::NeighbourReply& m);
  void on_repair(const msg::RepairRequest& r);
  void answer(int requester, long step, const std::vector<vio::FeatureRequest>& asked);
  /// Whether neighbour j is linked to this robot at step k (team.comm; null: all-to-all).
  bool linked(long k, int j) const;
  /// The neighbours that take part in step k (in the team, linked at k, not left, not lost).
  std::set<int> present(long k) const;
  void advance();
  /// Forgets what was received before the current step, and what was sent or snapshotted before step k unless
  /// a neighbour linked then may still ask for it (needed_by_a_neighbour).
  void forget_before(long k);
  /// Whether a neighbour linked at step s has not been heard past step s (any message of a step > s from it means
  /// it has finished s) and may still ask for this robot's snapshot, frame or reply of s.
  bool needed_by_a_neighbour(long s) const;
  void heard_from(int j, long step);

  TeamConfig team_;
  std::vector<int> ids_;
  data::VioRobot start_;
  StampedPublisher out_;
  transport::MessageValidator& validator_;
  vio::DiscVioRobot robot_;
  std::deque<vio::ImuSample> imu_;
  long step_;
  Phase phase_ = Phase::kDone;
  double t_cam_ = 0.0;
  double ms_propagation_ = 0.0, ms_replies_ = 0.0;
  std::optional<vio::FrameResult> last_;
  std::set<int> lost_;
  std::map<int, long> leaves_at_;  ///< neighbour -> the first step it is no longer in
  std::map<int, long> heard_step_;  ///< neighbour -> the latest step of any message heard from it
  // What this robot heard, by step: neighbours' frames, the replies to its requests (nullopt: empty or refused).
  std::map<long, std::map<int, msg::FeatureFrame>> frames_;
  std::map<long, std::map<int, std::optional<vio::NeighbourReply>>> replies_;
  // Step 2's result while its replies are awaited.
  vio::DiscVioRobot::Ready ready_;
  // What it sent, by step, for repairs; and its snapshots for the replies.
  std::map<long, Snapshot> snapshots_;
  std::map<long, msg::FeatureFrame> sent_frames_;
  std::map<long, msg::FeatureRequest> sent_requests_;
  std::map<long, std::map<int, msg::NeighbourReply>> sent_replies_;
  std::map<long, std::map<int, std::vector<vio::FeatureRequest>>> early_requests_;  ///< for steps not started yet
  vio::DiscStats totals_;
  long rejected_ = 0, rejected_chi2_ = 0, replies_sent_ = 0, skipped_absent_ = 0, skipped_out_of_range_ = 0;
  RepairStats repair_;
};

}  // namespace coopnav::protocol
