// "graph", "graph_neglect", "ins": the robot node of the graph method of Indelman, Gurfil, Rivlin, Rotstein (IJRR
// 2012), its variant with the cross-covariances neglected (the paper's Figs. 11-12), and pure inertial navigation.
// Each robot runs its strapdown INS (ins_track.hpp), keeps its images and its own copy of the graph (section 3.3),
// and follows the protocol of section 6.1 / Table 1 over the Bus:
//   1. at every step each robot broadcasts its navigation solution (NavigationBroadcast) with the three-view
//      measurements it asks for in that step (none, usually); so every robot learns who updates in that step, and
//      the updates are done one updater at a time, in ascending id (a slot each);
//   2. in robot q's slot, each robot asked replies with its information sets (InformationSet: its solution,
//      covariance and image at the asked times, placed in its copy of the graph, which then holds every earlier
//      update: all copies are equal);
//   3. q computes the cross-covariances on demand in its graph, the gain (76)-(78) and its correction
//      (three_view_update.hpp), and broadcasts each update (GraphUpdate); everyone, q included, applies the
//      broadcast to its copy with apply_update (nothing recomputed), so the copies stay identical (digest()).
// A partner that does not reply is waited for through kReplyPatience repair periods (request_repair; the request
// is sent again meanwhile), then left out of that measurement; a lost partner at once. Best-effort QoS: a robot that
// waits sends its announcement again (request_repair), and a robot that gets an announcement it already has, or
// one of a step it has finished, takes it as a repair request and sends again what it sent in that step; every
// message is idempotent at its receivers (updates are recognized by their index). Only q's estimate changes in an
// update (the method's choice of updated robots keeps the graph acyclic, 3.2.2); the others' INS run on.
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "coopnav/graph/formation.hpp"
#include "coopnav/graph/graph_protocol.hpp"
#include "coopnav/graph/ins_track.hpp"
#include "coopnav/protocol/agent_node.hpp"
#include "coopnav/protocol/graph_convert.hpp"
#include "coopnav/protocol/stamped_publisher.hpp"

namespace coopnav::protocol {

/// The features of three images matched by id, in the order of view 2 (the middle image holds every feature of
/// (87): N_123 when also in views 1 and 3, N_23 when in view 3 only, N_12 when in view 1 only).
graph::ThreeViewFeatures match_by_id(const std::vector<data::ImagePoint>& view1, const std::vector<data::ImagePoint>& view2,
                                     const std::vector<data::ImagePoint>& view3);

class GraphNode final : public AgentNode {
public:
  /// kGraph, kNeglect or kInertialOnly (which still broadcasts its solution and keeps the graph, but asks nothing).
  GraphNode(const TeamConfig& team, int id, const data::InertialRobot& start, transport::Bus& bus,
            transport::MessageValidator& validator, graph::CrossCovarianceUse use);

  int id() const override { return id_; }
  void start_frame(SensorFrame frame) override;
  void leave(long step, double t) override;
  bool step_done() const override;
  StepEstimate estimate() const override;
  void peer_lost(int id) override;
  void request_repair() override;
  RepairStats repair_stats() const override { return repair_; }
  std::string status() const override;
  long gate_rejections() const override { return 0; }

  const graph::CooperativeGraph& graph() const { return graph_; }
  std::uint64_t digest() const { return graph_.digest(); }
  /// Measurements made as updater, and partners left out of one (no reply in time, or lost).
  long updates_made() const { return updates_made_; }
  long partners_left_out() const { return left_out_; }
  /// Messages refused after validation (a GraphUpdate that does not fit this copy, a malformed reply), with why.
  const std::vector<std::string>& refused() const { return refused_; }

  static constexpr int kReplyPatience = 3;  ///< repair periods a partner is waited for

private:
  struct Slot {
    int updater = 0;
    std::vector<data::ViewRequest> requests;
  };
  void on_announcement(const msg::NavigationBroadcast& m);
  void on_reply(const msg::InformationSet& m);
  void on_update(const msg::GraphUpdate& m);
  void advance();
  void publish_announcement();
  void reply_to(const Slot& slot);
  /// This robot's slot: every partner that replied (or the patience is over); returns false while waiting.
  bool try_update(const Slot& slot);
  void apply(const msg::GraphUpdate& m);
  void refuse(const std::string& why);

  TeamConfig team_;
  int id_;
  StampedPublisher out_;
  transport::MessageValidator& validator_;
  graph::CrossCovarianceUse use_;
  graph::InsTrack ins_;
  graph::CooperativeGraph graph_;
  std::map<long, std::vector<data::ImagePoint>> images_;  ///< own images by tick
  std::set<int> live_;                                    ///< members still in the team (this robot included)
  long step_ = 0, tick_ = 0;
  double dt_ = 0.0;
  std::vector<data::ViewRequest> my_requests_;

  std::map<long, std::map<int, std::vector<data::ViewRequest>>> announced_;  ///< step -> robot -> its requests
  std::vector<Slot> slots_;  ///< updaters of this step, ascending id (once every live member announced)
  bool slots_known_ = false;
  std::size_t slot_ = 0;
  bool replied_ = false;  ///< to the current slot
  std::map<std::pair<long, int>, std::vector<msg::GraphUpdate>> updates_in_;  ///< (step, updater) -> received
  std::map<std::pair<int, long>, InformationSetReply> replies_;              ///< (partner, tick) -> its set, this slot
  int waited_ = 0;  ///< repair periods this robot's slot has waited
  /// What this robot sent in each of its last steps (sent again on a repair request).
  struct Sent {
    msg::NavigationBroadcast announcement;
    std::vector<msg::InformationSet> replies;
    std::vector<msg::GraphUpdate> updates;
  };
  std::map<long, Sent> sent_;
  void send_again(long step);
  template <class T>
  void publish(const T& m, double stamp);
  std::set<std::tuple<long, int, std::uint64_t, bool>> updates_seen_;  ///< (step, sender, index, last_of_slot)

  long updates_made_ = 0, left_out_ = 0;
  RepairStats repair_;
  std::vector<std::string> refused_;
};

}  // namespace coopnav::protocol
