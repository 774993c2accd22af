// The wire form of the graph method's update broadcast (Indelman et al., IJRR 2012, Table 1 step 3):
// graph::GraphUpdateMsg <-> msg::GraphUpdate (idl/Graph.idl). CDR carries doubles exactly, so every robot applies
// the same numbers and the copies of the graph stay identical.
#pragma once

#include <cstdint>

#include "Graph.h"
#include "coopnav/graph/graph_protocol.hpp"

namespace coopnav::protocol {

/// Header: sender, stamp = the updated robot's time; seq left to the publisher.
msg::GraphUpdate to_msg(const graph::GraphUpdateMsg& m, std::uint32_t sender);
/// std::invalid_argument naming what is malformed: a matrix whose rows x cols is not its number of values, a
/// cross-covariance index outside the participants or given twice or missing, a participant without matrices.
/// Sizes and values are checked again by apply_update against the graph.
graph::GraphUpdateMsg from_msg(const msg::GraphUpdate& m);

}  // namespace coopnav::protocol
