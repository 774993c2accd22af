// The DDS type support (fastddsgen's *PubSubTypes.h) of every coopnav message type: what the DDS bus registers
// for a topic, and what the wire tests use to serialize a sample. Nothing else includes it (a test checks:
// BuildHygiene.OnlyTheDdsBusSeesTheTypeSupport), so a change of the generated type support rebuilds the DDS bus
// and those tests only; the rest of the tree sees the plain types (messages.hpp).
#pragma once

#include <fastdds/dds/topic/TopicDataType.hpp>
#include <memory>
#include <string_view>

#include "CommonPubSubTypes.h"
#include "GraphPubSubTypes.h"
#include "LocalizationPubSubTypes.h"
#include "RuntimePubSubTypes.h"
#include "VioPubSubTypes.h"
#include "coopnav/transport/messages.hpp"

namespace coopnav::transport {

template <class T>
struct DdsType;  // the generated PubSubType of each message type

#define COOPNAV_DDS_TYPE(Type)          \
  template <>                           \
  struct DdsType<msg::Type> {           \
    using PubSubType = msg::Type##PubSubType; \
  };

COOPNAV_DDS_TYPE(Odometry)
COOPNAV_DDS_TYPE(Measurement)
COOPNAV_DDS_TYPE(MeasurementSet)
COOPNAV_DDS_TYPE(Estimate)
COOPNAV_DDS_TYPE(JointEstimate)
COOPNAV_DDS_TYPE(LandmarkRequest)
COOPNAV_DDS_TYPE(LandmarkMessage)
COOPNAV_DDS_TYPE(UpdateMessage)
COOPNAV_DDS_TYPE(UpdateMessageAlt)
COOPNAV_DDS_TYPE(CiMessage)
COOPNAV_DDS_TYPE(Heartbeat)
COOPNAV_DDS_TYPE(TeamSnapshot)
COOPNAV_DDS_TYPE(RepairRequest)
COOPNAV_DDS_TYPE(DropReport)
COOPNAV_DDS_TYPE(FeatureFrame)
COOPNAV_DDS_TYPE(FeatureRequest)
COOPNAV_DDS_TYPE(CloneWindow)
COOPNAV_DDS_TYPE(CecVioState)
COOPNAV_DDS_TYPE(CecVioCorrection)
COOPNAV_DDS_TYPE(NeighbourReply)
COOPNAV_DDS_TYPE(NavigationBroadcast)
COOPNAV_DDS_TYPE(InformationSet)
COOPNAV_DDS_TYPE(GraphUpdate)
#undef COOPNAV_DDS_TYPE

/// A new type support for the message type named `type_name` (TopicTraits<T>::type_name); null if none is.
inline eprosima::fastdds::dds::TopicDataType* make_type_support(std::string_view type_name) {
  eprosima::fastdds::dds::TopicDataType* out = nullptr;
  for_each_message_type([&](const auto& sample) {
    using T = std::decay_t<decltype(sample)>;
    if (!out && TopicTraits<T>::type_name == type_name) out = new typename DdsType<T>::PubSubType();
  });
  return out;
}

}  // namespace coopnav::transport
