// The realsense-ros style camera over DDS as a sensor source: aligned depth, colour and the colour
// CameraInfo (the rig's synthetic camera publishes the same way). Kept out of runtime/sensors so that
// the sensor interfaces, and the pipeline built on them, link no DDS.
#pragma once

#include <memory>
#include <string>

#include "pointact/geometry/intrinsics.h"
#include "pointact/msgs/msgs.h"
#include "pointact/sensors/sensor_source.h"

namespace pointact::dds_camera {

struct DdsCameraSettings {
  std::string depth_topic = msgs::kCameraDepthTopic;
  std::string color_topic = msgs::kCameraColorTopic;
  std::string info_topic = msgs::kCameraInfoTopic;
  /// A CameraInfo that disagrees with the calibration file means the calibration is for another camera
  /// or resolution, and every lifted point would be wrong. true: refuse depth frames while it disagrees
  /// (no grounding lifts, so no motion); false: keep going and report it as the source's problem.
  bool block_on_info_mismatch = true;
};

/// sensor_msgs/Image (16UC1 aligned depth in mm, rgb8 color) + CameraInfo over DDS on `participant`.
/// Frames of another size than the calibration, or stamped with no plausible time, are refused; a
/// CameraInfo that disagrees with the calibration file blocks depth (or is only reported, per settings).
Status make_dds_camera_source(const DdsCameraSettings& settings, int participant, const geometry::Intrinsics& color,
                              std::unique_ptr<sensors::SensorSource>* out);

}  // namespace pointact::dds_camera
