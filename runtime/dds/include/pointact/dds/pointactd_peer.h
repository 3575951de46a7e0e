// The other side of pointactd's DDS interface in one place: the endpoints a peer (the rig, the tests,
// a VLM bridge or an arm driver) opens to feed pointactd and hear from it. Open only the halves you need.
#pragma once

#include <dds/dds.h>

#include "pointact/core/status.h"
#include "pointact/dds/endpoint.h"

namespace pointact::dds {

struct PointactdPeer {
  // Inputs of pointactd.
  Writer<msgs::RobotState> state;
  Writer<msgs::Instruction> instruction;
  Writer<msgs::Grounding> grounding;
  Writer<msgs::VlFeatures> features;
  Writer<msgs::PrefixKv> prefix;  ///< π0.5 models: the backbone's KV cache, one sample per layer
  // Outputs of pointactd.
  Reader<msgs::ActionChunk> chunk;
  Reader<msgs::Health> health;
  Reader<msgs::CompressedImage> vlm_image;

  /// Opens the endpoints on `participant`; the backbone's writer for the model's architecture only
  /// (`pi05`: prefix K/V, else VL features).
  Status create(dds_entity_t participant, bool pi05 = false) {
    POINTACT_RETURN_IF_ERROR(state.create(participant));
    POINTACT_RETURN_IF_ERROR(instruction.create(participant));
    POINTACT_RETURN_IF_ERROR(grounding.create(participant));
    POINTACT_RETURN_IF_ERROR(pi05 ? prefix.create(participant) : features.create(participant));
    POINTACT_RETURN_IF_ERROR(chunk.create(participant));
    POINTACT_RETURN_IF_ERROR(health.create(participant));
    return vlm_image.create(participant);
  }
};

/// The camera side of the realsense-ros topics (what the rig's camera, or a recording, publishes).
struct CameraPublisher {
  Writer<msgs::RosImage> depth;
  Writer<msgs::RosImage> color;
  Writer<msgs::RosCameraInfo> info;

  Status create(dds_entity_t participant) {
    POINTACT_RETURN_IF_ERROR(depth.create(participant, msgs::kCameraDepthTopic));
    POINTACT_RETURN_IF_ERROR(color.create(participant, msgs::kCameraColorTopic));
    return info.create(participant, msgs::kCameraInfoTopic);
  }
};

}  // namespace pointact::dds
