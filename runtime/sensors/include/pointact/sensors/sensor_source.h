// One interface for every source of aligned RGB-D frames (selected in pointactd's config): a recorded
// replay folder (here), or a realsense-ros style camera over DDS (runtime/dds_camera, which is also how
// the rig's synthetic camera is seen). A source runs its own thread and feeds the depth history and the
// newest-color mailbox.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "pointact/core/status.h"
#include "pointact/core/triple_buffer.h"
#include "pointact/geometry/intrinsics.h"
#include "pointact/sensors/depth_history.h"

namespace pointact::sensors {

struct SensorSink {
  DepthHistory* depth = nullptr;
  core::TripleBuffer<ColorFrame>* color = nullptr;  ///< may be null (no VLM images)
};

struct SourceCounters {
  std::atomic<std::uint64_t> frames{0};
  std::atomic<std::uint64_t> rejected{0};  ///< frames refused (size, encoding, decode error)
};

class SensorSource {
 public:
  virtual ~SensorSource() = default;
  /// Starts the source's thread.
  virtual Status start(const SensorSink& sink) = 0;
  virtual void stop() = 0;
  virtual std::string describe() const = 0;
  /// The last problem the source met (decode error, bad encoding…), "" if none. Thread-safe.
  std::string last_problem() const {
    std::lock_guard<std::mutex> lock(problem_mutex_);
    return problem_;
  }
  const SourceCounters& counters() const { return counters_; }

 protected:
  /// From the source's thread (off the control path: it may allocate).
  void set_problem(const std::string& p) {
    std::lock_guard<std::mutex> lock(problem_mutex_);
    if (problem_ != p) problem_ = p;
  }
  SourceCounters counters_;

 private:
  mutable std::mutex problem_mutex_;
  std::string problem_;
};

struct ReplaySettings {
  std::string folder;
  bool loop = true;
  double rate_scale = 1.0;  ///< 2 = twice as fast as recorded
};

/// A replay folder (format: replay_folder.h) played at its recorded rate, stamps rebased to now.
Status make_replay_source(const ReplaySettings& settings, const geometry::Intrinsics& color,
                          std::unique_ptr<SensorSource>* out);

}  // namespace pointact::sensors
