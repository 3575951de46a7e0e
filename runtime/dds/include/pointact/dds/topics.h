// The one definition of pointact's topic set: for each message type its generated descriptor, its DDS
// topic name and its QoS kind (DESIGN.md §4). Reader<T> and Writer<T> read these; nothing else spells
// a descriptor or a topic name.
#pragma once

#include <dds/dds.h>

#include "pointact/dds/qos.h"
#include "pointact/msgs/msgs.h"

namespace pointact::dds {

template <class T>
struct TopicTraits;  // only the specialisations below exist

#define POINTACT_TOPIC(Type, desc, name, kind)                            \
  template <>                                                             \
  struct TopicTraits<msgs::Type> {                                        \
    static const dds_topic_descriptor_t* descriptor() { return &(desc); } \
    static constexpr const char* kName = name;                            \
    static constexpr TopicKind kKind = kind;                              \
  }

POINTACT_TOPIC(Grounding, pointact_msgs_msg_dds__Grounding__desc, msgs::kGroundingTopic, TopicKind::kGrounding);
POINTACT_TOPIC(Instruction, pointact_msgs_msg_dds__Instruction__desc, msgs::kInstructionTopic, TopicKind::kInstruction);
POINTACT_TOPIC(VlFeatures, pointact_msgs_msg_dds__VlFeatures__desc, msgs::kVlFeaturesTopic, TopicKind::kVlFeatures);
POINTACT_TOPIC(PrefixKv, pointact_msgs_msg_dds__PrefixKv__desc, msgs::kPrefixKvTopic, TopicKind::kPrefixKv);
POINTACT_TOPIC(RobotState, pointact_msgs_msg_dds__RobotState__desc, msgs::kRobotStateTopic, TopicKind::kRobotState);
POINTACT_TOPIC(CompressedImage, pointact_msgs_msg_dds__CompressedImage__desc, msgs::kVlmImageTopic,
               TopicKind::kVlmImage);
POINTACT_TOPIC(ActionChunk, pointact_msgs_msg_dds__ActionChunk__desc, msgs::kActionChunkTopic, TopicKind::kActionChunk);
POINTACT_TOPIC(Health, pointact_msgs_msg_dds__Health__desc, msgs::kHealthTopic, TopicKind::kHealth);
POINTACT_TOPIC(VlmHealth, pointact_msgs_msg_dds__VlmHealth__desc, msgs::kVlmHealthTopic, TopicKind::kHealth);
POINTACT_TOPIC(SimTick, pointact_msgs_msg_dds__SimTick__desc, msgs::kSimTickTopic, TopicKind::kSimTick);
// Camera types have no single topic (depth and colour are both Images): callers name it.
POINTACT_TOPIC(RosImage, sensor_msgs_msg_dds__Image__desc, nullptr, TopicKind::kCamera);
POINTACT_TOPIC(RosCameraInfo, sensor_msgs_msg_dds__CameraInfo__desc, msgs::kCameraInfoTopic, TopicKind::kCamera);

// pointact-arm's ROS 2 outputs (topic names configurable).
POINTACT_TOPIC(RosPoseStamped, geometry_msgs_msg_dds__PoseStamped__desc, msgs::kArmTargetPoseTopic,
               TopicKind::kSetpoint);
POINTACT_TOPIC(RosFloat64, std_msgs_msg_dds__Float64__desc, msgs::kArmGripperTopic, TopicKind::kSetpoint);

#undef POINTACT_TOPIC

static_assert(kPrefixKvHistory == static_cast<int>(msgs::kPrefixMaxLayers),
              "the prefix K/V history must hold every layer of one observation");

}  // namespace pointact::dds
