// The wire form of the graph method's update broadcast (Indelman et al., IJRR 2012, Table 1 step 3):
// graph::GraphUpdateMsg <-> msg::GraphUpdate (idl/Graph.idl). CDR carries doubles exactly, so every robot applies
// the same numbers and the copies of the graph stay identical.
#pragma once

#include <cstdint>

#include <vector>

#include "Graph.h"
#include "coopnav/data/sensor_frame.hpp"
#include "coopnav/graph/graph_protocol.hpp"

namespace coopnav::protocol {

/// Header: sender, stamp = the updated robot's time; seq left to the publisher.
msg::GraphUpdate to_msg(const graph::GraphUpdateMsg& m, std::uint32_t sender);
/// std::invalid_argument naming what is malformed: a matrix whose rows x cols is not its number of values, a
/// cross-covariance index outside the participants or given twice or missing, a participant without matrices.
/// Sizes and values are checked again by apply_update against the graph.
graph::GraphUpdateMsg from_msg(const msg::GraphUpdate& m);

/// Step 2 as sent: the information set, with the navigation solution zeta_i and the image y_i it was taken with.
struct InformationSetReply {
  int requester = -1;
  long slot_step = 0;  ///< the step of the requester's measurement (request_id)
  graph::InformationSetMsg set;
  graph::NavState nav;
  std::vector<data::ImagePoint> image;  ///< empty: the sender has no image at that time
  double pixel_variance = 0.0;          ///< R = pixel_variance I
};
msg::InformationSet to_msg(const InformationSetReply& r);
/// std::invalid_argument naming what is malformed (zeta not 15 numbers, y not (id, u, v) triples or an id that is
/// not an integer, R not 1 x 1 and positive, a matrix whose size is not its number of values).
InformationSetReply from_msg(const msg::InformationSet& m);

}  // namespace coopnav::protocol
