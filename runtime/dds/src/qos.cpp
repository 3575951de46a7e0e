#include "pointact/dds/qos.h"

namespace pointact::dds {

dds_qos_t* make_qos(TopicKind kind, const LivenessQos& liveness, int history_depth) {
  dds_qos_t* q = dds_create_qos();
  // The prefix K/V arrive as one sample per layer: the history holds a whole observation.
  const int depth = kind == TopicKind::kPrefixKv && history_depth < kPrefixKvHistory ? kPrefixKvHistory : history_depth;
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  switch (kind) {
    case TopicKind::kInstruction:
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);  // a late joiner still learns the task
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      break;
    case TopicKind::kGrounding:
    case TopicKind::kActionChunk:
    case TopicKind::kSimTick:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      break;
    case TopicKind::kVlFeatures:
    case TopicKind::kPrefixKv:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(200));
      break;
    case TopicKind::kRobotState:
    case TopicKind::kVlmImage:
    case TopicKind::kHealth:
    case TopicKind::kCamera:
    case TopicKind::kSetpoint:
      dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
      break;
  }
  if (liveness.deadline_ns > 0) dds_qset_deadline(q, liveness.deadline_ns);
  if (liveness.liveliness_lease_ns > 0) dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, liveness.liveliness_lease_ns);
  return q;
}

}  // namespace pointact::dds
