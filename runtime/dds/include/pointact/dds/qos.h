// QoS of every pointact topic, as DESIGN.md §4's table fixes them; writers and readers of one topic
// get compatible policies by construction (dds.md §3: reliability and deadline must match).
#pragma once

#include <dds/dds.h>

namespace pointact::dds {

enum class TopicKind {
  kGrounding,    ///< reliable, keep-last 1
  kInstruction,  ///< reliable, transient-local, keep-last 1
  kVlFeatures,   ///< reliable, keep-last 1 (best-effort loses whole large samples)
  kRobotState,   ///< best-effort, keep-last 1
  kVlmImage,     ///< best-effort, keep-last 1
  kActionChunk,  ///< reliable, keep-last 1
  kHealth,       ///< best-effort, keep-last 1
  kCamera,       ///< best-effort, keep-last 1 (realsense-ros sensor data QoS)
};

/// A new QoS object for `kind` (caller deletes with dds_delete_qos).
dds_qos_t* make_qos(TopicKind kind);

}  // namespace pointact::dds
