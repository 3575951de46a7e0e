// One interface for every source of aligned RGB-D frames (selected in pointactd's config): a recorded
// replay folder, or a realsense-ros style camera over DDS (which is also how the rig's synthetic camera
// is seen). A source runs its own thread and feeds the depth history and the newest-color mailbox.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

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
  /// Starts the source's thread. False with *error if it cannot start.
  virtual bool start(const SensorSink& sink, std::string* error) = 0;
  virtual void stop() = 0;
  virtual std::string describe() const = 0;
  /// The last problem the source met (decode error, bad encoding…), "" if none. Thread-safe.
  virtual std::string last_problem() const = 0;
  const SourceCounters& counters() const { return counters_; }

 protected:
  SourceCounters counters_;
};

struct ReplaySettings {
  std::string folder;
  bool loop = true;
  double rate_scale = 1.0;  ///< 2 = twice as fast as recorded
};

/// A replay folder (format: replay_folder.h) played at its recorded rate, stamps rebased to now.
std::unique_ptr<SensorSource> make_replay_source(const ReplaySettings& settings, const geometry::Intrinsics& color,
                                                 std::string* error);

struct DdsCameraSettings {
  std::string depth_topic = "rt/camera/camera/aligned_depth_to_color/image_raw";
  std::string color_topic = "rt/camera/camera/color/image_raw";
  std::string info_topic = "rt/camera/camera/color/camera_info";
};

/// sensor_msgs/Image (16UC1 aligned depth in mm, rgb8 color) + CameraInfo over DDS on `participant`.
/// Frames of another size than the calibration are refused, and a CameraInfo that disagrees with the
/// calibration file is reported (last_problem).
std::unique_ptr<SensorSource> make_dds_camera_source(const DdsCameraSettings& settings, int participant,
                                                     const geometry::Intrinsics& color, std::string* error);

}  // namespace pointact::sensors
