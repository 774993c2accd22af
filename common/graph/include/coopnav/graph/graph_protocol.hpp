// The communication protocol of Indelman et al. (IJRR 2012), section 6.1 and Table 1, as plain messages and the
// two operations on a robot's copy of the graph (the DDS types of idl/Graph.idl carry the same fields):
//   step 1: robot q broadcasts its navigation solution and asks for information sets;
//   step 2: the others reply with information sets: (zeta_i, y_i) at t_i, their covariance, R_i, and the transition
//           and noise matrices to the adjacent nodes of their thread (InformationSetMsg);
//   step 3: q places them in its graph, computes the cross-covariances, the gain and the update (perform_update),
//           and broadcasts the update information (GraphUpdateMsg); every other robot applies it to its own copy
//           (apply_update) with the broadcast numbers, nothing recomputed, so that all copies stay identical
//           ("all the robots remain with the same graph"; CooperativeGraph::digest compares them).
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <optional>
#include <vector>

#include "coopnav/graph/cooperative_graph.hpp"
#include "coopnav/graph/ins_track.hpp"

namespace coopnav::graph {

/// Step 2: where an information set goes in its robot's thread and with which relations (section 6.1).
struct InformationSetMsg {
  int robot = -1;
  double t = 0.0;
  Eigen::MatrixXd P;                   ///< E[X_i(t_i) X_i(t_i)^T]
  double t_alpha = 0.0;                ///< where the sender placed it: after its node at t_alpha ...
  std::optional<double> t_gamma;       ///< ... and before its node at t_gamma (a copy that disagrees refuses it)
  Transition from_alpha;               ///< alpha -> beta (alpha: the thread's last node before t)
  std::optional<Transition> to_gamma;  ///< beta -> gamma, when the thread goes on past t
};

/// One of the r information sets of a multi-robot measurement with its linearization (10).
struct ParticipantMsg {
  InformationSetMsg set;
  Eigen::MatrixXd H, D, R;
};

/// Step 3: what every robot needs to add the same update to its graph.
struct GraphUpdateMsg {
  std::uint64_t index = 0;                        ///< updates in the graph before this one (replays and gaps are refused)
  std::vector<ParticipantMsg> participants;       ///< [0]: the updated robot's own current information set
  Eigen::MatrixXd K;                              ///< the gain (76)-(78)
  std::vector<std::vector<Eigen::MatrixXd>> cross;  ///< E[X_i X_j^T] among the participants, i != j
};

/// Robot i's step 2: its information set at its image `tick`, placed in its own copy of the graph (alpha, gamma and
/// the transitions to them from its INS track; Q = 0, see ins_track.hpp). Graph times are IMU ticks.
InformationSetMsg information_set_message(const CooperativeGraph& graph, int robot, const InsTrack& track, long tick);

/// Inserts an information set into a copy of the graph (an existing node at the same time is reused) and returns
/// its node; std::invalid_argument when it does not fit this copy (placed after another node by its sender).
NodeId insert_information_set(CooperativeGraph& graph, const InformationSetMsg& set);

/// The first half of step 3, for an updater that computes its gain itself (three_view_update.hpp): the information
/// sets inserted into a copy of the graph, their covariances and (when `cross_covariances`; zeros otherwise) the
/// cross-covariances among them on demand. Then the broadcast is built with that gain and applied with
/// apply_update, by the updater as by everyone else.
struct PreparedUpdate {
  CooperativeGraph graph;
  std::vector<NodeId> nodes;
  std::vector<Eigen::MatrixXd> P;
  std::vector<std::vector<Eigen::MatrixXd>> cross;
};
PreparedUpdate prepare_update(const CooperativeGraph& graph, const std::vector<InformationSetMsg>& sets,
                              bool cross_covariances);

/// Robot q's step 3 on its own copy: inserts the participants' information sets (in order; an existing node at the
/// same time is reused), computes their cross-covariances on demand, the gain (76)-(78) for updating
/// participants[0]'s robot, adds the update relation (23), and returns the broadcast. All or nothing: on an error
/// the graph is untouched.
GraphUpdateMsg perform_update(CooperativeGraph& graph, const std::vector<ParticipantMsg>& participants);

/// The same update relation in its smallest form, for the wire: per participant the arc weight and the noise of
/// (24)/(38) are all the graph keeps, so K becomes I (n x n), H_i becomes K H_i, D_i a square factor F_i of the arc's
/// noise K D_i R_i (K D_i)^T (F_i F_i^T, from its eigen-decomposition) and R_i = I. An update with a long measurement
/// (a three-view one: 50 rows, 80 pixel coordinates per view) shrinks from ~300 kB to ~40 kB. Applying it gives the
/// graph the same relation up to rounding (every copy applies the same compact message, so they stay identical).
GraphUpdateMsg compact(const GraphUpdateMsg& message);

/// Every other robot's step 3: the same insertions and update relation with the broadcast gain and
/// cross-covariances. Refuses (std::invalid_argument naming what is wrong, graph untouched) a message out of order,
/// of the wrong sizes, with a NaN, of an unknown robot, or that does not fit this copy of the graph.
NodeId apply_update(CooperativeGraph& graph, const GraphUpdateMsg& message);

}  // namespace coopnav::graph
