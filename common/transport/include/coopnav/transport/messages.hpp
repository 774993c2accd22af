// All coopnav message types (generated from idl/ by fastddsgen) and their topic names.
// A type's topic is fixed: "coopnav/<TypeName>". No type has a DDS key (idl/Common.idl says why).
// Only the plain generated types: their DDS type support (the *PubSubTypes.h headers) is the DDS bus's alone
// (dds_types.hpp).
#pragma once

#include <cstddef>
#include <string_view>

#include "Common.h"
#include "Graph.h"
#include "Localization.h"
#include "Runtime.h"
#include "Vio.h"

namespace coopnav::transport {

template <class T>
struct TopicTraits;  // topic and type name of each message type

#define COOPNAV_TOPIC(Type)                                             \
  template <>                                                           \
  struct TopicTraits<msg::Type> {                                       \
    static constexpr std::string_view name = "coopnav/" #Type;         \
    static constexpr std::string_view type_name = "coopnav::msg::" #Type; \
  };

COOPNAV_TOPIC(Odometry)
COOPNAV_TOPIC(Measurement)
COOPNAV_TOPIC(MeasurementSet)
COOPNAV_TOPIC(Estimate)
COOPNAV_TOPIC(JointEstimate)
COOPNAV_TOPIC(LandmarkRequest)
COOPNAV_TOPIC(LandmarkMessage)
COOPNAV_TOPIC(UpdateMessage)
COOPNAV_TOPIC(UpdateMessageAlt)
COOPNAV_TOPIC(CiMessage)
COOPNAV_TOPIC(Heartbeat)
COOPNAV_TOPIC(TeamSnapshot)
COOPNAV_TOPIC(RepairRequest)
COOPNAV_TOPIC(DropReport)
COOPNAV_TOPIC(FeatureFrame)
COOPNAV_TOPIC(FeatureRequest)
COOPNAV_TOPIC(CloneWindow)
COOPNAV_TOPIC(CecVioState)
COOPNAV_TOPIC(CecVioCorrection)
COOPNAV_TOPIC(NeighbourReply)
COOPNAV_TOPIC(NavigationBroadcast)
COOPNAV_TOPIC(InformationSet)
COOPNAV_TOPIC(GraphUpdate)
#undef COOPNAV_TOPIC

/// Size of the CDR payload of a sample in bytes (what goes on the wire, without RTPS headers).
template <class T>
std::size_t serialized_size(const T& sample) {
  return T::getCdrSerializedSize(sample);
}

/// Calls f.template operator()<T>() ... as f(T{}) for every message type (for tests and tools).
template <class F>
void for_each_message_type(F&& f) {
  f(msg::Odometry{});
  f(msg::Measurement{});
  f(msg::MeasurementSet{});
  f(msg::Estimate{});
  f(msg::JointEstimate{});
  f(msg::LandmarkRequest{});
  f(msg::LandmarkMessage{});
  f(msg::UpdateMessage{});
  f(msg::UpdateMessageAlt{});
  f(msg::CiMessage{});
  f(msg::Heartbeat{});
  f(msg::TeamSnapshot{});
  f(msg::RepairRequest{});
  f(msg::DropReport{});
  f(msg::FeatureFrame{});
  f(msg::FeatureRequest{});
  f(msg::CloneWindow{});
  f(msg::CecVioState{});
  f(msg::CecVioCorrection{});
  f(msg::NeighbourReply{});
  f(msg::NavigationBroadcast{});
  f(msg::InformationSet{});
  f(msg::GraphUpdate{});
}

}  // namespace coopnav::transport
