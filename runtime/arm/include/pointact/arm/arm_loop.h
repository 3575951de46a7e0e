// The executor's real-time loop on the arm's computer: at the configured rate it takes the newest
// action chunk from DDS (requesting the watchdog as deadline and a liveliness lease, so a dead pointactd
// is noticed within the lease), feeds the executor the arm's measured pose, and hands each setpoint to a
// sink (pointact-arm publishes it; the rig moves its simulated arm). It measures its own period jitter
// and the latency from a chunk's publication to its first setpoint. No allocation inside run().
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include "pointact/arm/executor.h"
#include "pointact/core/latency_stats.h"
#include "pointact/dds/endpoint.h"

namespace pointact::arm {

struct MeasuredPose {
  double p_base_m[3] = {};
  double rotvec_rad[3] = {};
  double gripper_width_m = 0;
};

/// Where the loop gets the arm's measured pose (true: *out is fresh) and where its setpoints go.
struct ArmLoopIo {
  bool (*measure)(void* ctx, MeasuredPose* out) = nullptr;
  void (*sink)(void* ctx, const Setpoint& sp) = nullptr;
  void (*log)(void* ctx, const char* line) = nullptr;  ///< events only (refusals, stops), never per setpoint
  void* ctx = nullptr;
};

struct LoopStats {
  std::vector<std::int64_t> periods_ns;  ///< the most recent periods (ring of fixed capacity)
  std::size_t period_count = 0;          ///< periods measured in all
  core::LatencyStats chunk_to_setpoint;  ///< publish stamp → first setpoint of that chunk, ns
  std::uint64_t liveliness_lost = 0;
  std::int64_t held_since_mono_ns = 0;  ///< when the executor last came to a hold (0: never)
};

/// p50 / p99 / max of the periods in µs, and how many there were.
struct JitterSummary {
  double p50_us = 0, p99_us = 0, max_us = 0;
  std::size_t count = 0;
};
JitterSummary summarize_periods(const LoopStats& s);

class ArmLoop {
 public:
  /// `window_s`: how many seconds of periods to keep for the jitter figures.
  static Status create(const ExecutorConfig& config, dds_entity_t participant, double window_s,
                       std::unique_ptr<ArmLoop>* out);
  /// Runs until *stop; returns after the setpoint of the iteration that saw it.
  void run(const std::atomic<bool>* stop, const ArmLoopIo& io);

  const Executor& executor() const { return exec_; }
  const LoopStats& stats() const { return stats_; }
  int matched_writers() const { return chunk_rd_.matched_writers(); }

 private:
  ArmLoop() = default;
  void log(const ArmLoopIo& io, const char* fmt, ...) __attribute__((format(printf, 3, 4)));

  Executor exec_;
  dds::Reader<msgs::ActionChunk> chunk_rd_;
  std::unique_ptr<msgs::ActionChunk> chunk_ = std::make_unique<msgs::ActionChunk>();
  LoopStats stats_;
  std::uint32_t last_alive_ = 0;
  bool warned_pose_ = false;
  std::uint64_t await_seq_ = 0;  ///< accepted chunk whose first setpoint is still to come
  std::int64_t await_publish_ns_ = 0;
};

}  // namespace pointact::arm
