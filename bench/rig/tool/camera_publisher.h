// The rig's camera on DDS as realsense-ros publishes it: aligned depth (16UC1), colour (rgb8) and the
// colour CameraInfo of the true intrinsics, all with the frame's stamp. Used by the demo and by serve.
#pragma once

#include <cstdint>

#include "pointact/dds/pointactd_peer.h"
#include "pointact/geometry/intrinsics.h"
#include "pointact/rig/renderer.h"

namespace pointact::rig {

struct CameraPublisher {
  dds::CameraPublisher pub;  ///< create() it on a participant first
  char depth_enc[8] = "16UC1", color_enc[8] = "rgb8", frame_id[32] = "camera_color_optical_frame",
       plumb[16] = "plumb_bob";
  double d[5] = {0, 0, 0, 0, 0};
  void publish(const RgbdFrame& f, const geometry::Intrinsics& k, std::int64_t stamp_ns) {
    msgs::RosImage img{};
    img.header.stamp.sec = static_cast<std::int32_t>(stamp_ns / 1'000'000'000);
    img.header.stamp.nanosec = static_cast<std::uint32_t>(stamp_ns % 1'000'000'000);
    img.header.frame_id = frame_id;
    img.height = static_cast<std::uint32_t>(f.height);
    img.width = static_cast<std::uint32_t>(f.width);
    img.encoding = depth_enc;
    img.step = img.width * 2;
    img.data._buffer = reinterpret_cast<std::uint8_t*>(const_cast<std::uint16_t*>(f.depth_mm.data()));
    img.data._length = img.data._maximum = img.step * img.height;
    img.data._release = false;
    (void)pub.depth.write(img);  // best effort, as realsense-ros
    img.encoding = color_enc;
    img.step = img.width * 3;
    img.data._buffer = const_cast<std::uint8_t*>(f.rgb.data());
    img.data._length = img.data._maximum = img.step * img.height;
    (void)pub.color.write(img);
    msgs::RosCameraInfo ci{};
    ci.header = img.header;
    ci.height = img.height;
    ci.width = img.width;
    ci.distortion_model = plumb;
    ci.d._buffer = d;
    ci.d._length = ci.d._maximum = 5;
    ci.d._release = false;
    ci.k[0] = k.fx, ci.k[2] = k.ppx, ci.k[4] = k.fy, ci.k[5] = k.ppy, ci.k[8] = 1;
    ci.r[0] = ci.r[4] = ci.r[8] = 1;
    ci.p[0] = k.fx, ci.p[2] = k.ppx, ci.p[5] = k.fy, ci.p[6] = k.ppy, ci.p[10] = 1;
    (void)pub.info.write(ci);
  }
};

}  // namespace pointact::rig
