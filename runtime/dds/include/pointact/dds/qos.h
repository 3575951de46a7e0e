// QoS of every pointact topic, as DESIGN.md §4's table fixes them; writers and readers of one topic
// get compatible policies by construction (dds.md §3: reliability and deadline must match).
#pragma once

#include <dds/dds.h>

#include <cstdint>

namespace pointact::dds {

enum class TopicKind {
  kGrounding,    ///< reliable, keep-last 1
  kInstruction,  ///< reliable, transient-local, keep-last 1
  kVlFeatures,   ///< reliable, keep-last 1 (best-effort loses whole large samples)
  kPrefixKv,     ///< reliable, keep-last kPrefixKvHistory: one sample per layer, an observation must fit
  kRobotState,   ///< best-effort, keep-last 1
  kVlmImage,     ///< best-effort, keep-last 1
  kActionChunk,  ///< reliable, keep-last 1
  kHealth,       ///< best-effort, keep-last 1
  kCamera,       ///< best-effort, keep-last 1 (realsense-ros sensor data QoS)
  kSetpoint,     ///< best-effort, keep-last 1 (a stream at the arm's rate: the newest wins)
  kSimTick,      ///< reliable, keep-last 1 (simulation: one tick per sample, none lost)
};

/// Deadline and automatic-liveliness lease for a command stream (action_chunk), 0 = not set. A writer
/// offers them, a reader requests them: they match when offered <= requested (dds.md §3), so the arm
/// asks for its watchdog period and pointactd offers something shorter.
struct LivenessQos {
  std::int64_t deadline_ns = 0;
  std::int64_t liveliness_lease_ns = 0;
};

/// KEEP_LAST depth of the prefix K/V topic: every layer of one observation (PrefixKv MAX_LAYERS).
inline constexpr int kPrefixKvHistory = 64;

/// A new QoS object for `kind` (caller deletes with dds_delete_qos). `history_depth` is KEEP_LAST's depth:
/// 1 for every pointact endpoint (the newest sample wins); more only for a monitor (see Reader::create_monitor).
dds_qos_t* make_qos(TopicKind kind, const LivenessQos& liveness = {}, int history_depth = 1);

}  // namespace pointact::dds
