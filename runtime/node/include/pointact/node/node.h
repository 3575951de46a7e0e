// pointactd's process body: one DDS participant, the sensor source, and four threads around the
// pipeline — control (takes small inputs, ticks, never blocks or allocates), ingest (takes VL features
// off DDS into a triple buffer), publisher (writes chunks and health: Cyclone allocates per large
// write, dds.md §2, so that stays off the control thread) and VLM images (JPEG at a fixed rate).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "pointact/core/status.h"
#include "pointact/node/node_config.h"

namespace pointact::node {

/// Called once on each of the node's threads as it starts ("control", "kernel", "ingest", "publisher",
/// "vlm_image"): lets a test count allocations per thread role, or a deployment set names/priorities.
using ThreadHook = void (*)(const char* role, void* ctx);

struct NodeStats {
  std::atomic<std::uint64_t> ticks{0};
  std::atomic<std::uint64_t> chunks{0};  ///< chunks handed to the publisher (motion + hold)
  /// Chunks the publisher wrote to DDS (health's chunks_published): fewer than `chunks` when the
  /// publisher thread ran late and a newer chunk replaced one not yet written (newest wins).
  std::atomic<std::uint64_t> chunks_written{0};
  std::atomic<std::uint64_t> motion_chunks{0};
  std::atomic<std::uint64_t> subgoal_switches{0};
  std::atomic<std::uint64_t> groundings_accepted{0};
  std::atomic<std::uint64_t> groundings_rejected{0};
  std::atomic<std::uint64_t> vlm_images{0};
  std::atomic<std::uint64_t> features_received{0};
  std::atomic<std::uint32_t> last_reasons{0};
};

class Node {
 public:
  /// Loads model, calibration and sensor source and creates DDS entities; nothing runs yet. An error
  /// names the problem. *summary (optional) gets a few lines for --check.
  static Status create(const NodeConfig& config, std::unique_ptr<Node>* out, std::string* summary = nullptr,
                       ThreadHook hook = nullptr, void* hook_ctx = nullptr);
  ~Node();

  /// Starts the helper threads and runs the control loop on the calling thread until *stop is true
  /// (set it from a signal handler or another thread). Returns 0, or 1 if start-up failed.
  int run(const std::atomic<bool>* stop);
  const NodeStats& stats() const;
  /// Latency percentiles (µs) over the last ticks, read after run() returns: all ticks, ticks that ran
  /// the head, the head alone, and those ticks without the head (inputs, checks, lift, output).
  void latency_us(double p, double* tick_us, double* motion_tick_us, double* head_us, double* non_head_us) const;

  struct Impl;

 private:
  Node() = default;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pointact::node
