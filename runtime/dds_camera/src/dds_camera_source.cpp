// realsense-ros style camera over DDS: aligned depth (16UC1/mono16), color (rgb8/bgr8) and the color
// CameraInfo, taken on this source's own thread. ROS's Image type has unbounded strings and sequences:
// the sequence buffers point at our own storage (_release = false) and the strings are Cyclone-allocated
// once, so steady-state takes reuse them (dds.md §2).
#include "pointact/dds_camera/dds_camera_source.h"

#include <dds/dds.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <thread>
#include <vector>

#include "pointact/core/clock.h"
#include "pointact/dds/endpoint.h"
#include "pointact/dds/waitset.h"
#include "pointact/msgs/msgs.h"

namespace pointact::dds_camera {

using sensors::SensorSink;
using sensors::SensorSource;

namespace {

// -1 for a stamp that is not a plausible time (core/clock.h): the frame is then rejected.
std::int64_t stamp_of(const builtin_interfaces_msg_dds__Time_& t) {
  const std::int64_t ns = core::ros_time_ns(t.sec, t.nanosec);
  return core::plausible_stamp(ns) ? ns : -1;
}

struct ImageSample {
  msgs::RosImage msg{};
  std::vector<std::uint8_t> storage;
  explicit ImageSample(std::size_t capacity) : storage(capacity) {
    msg.data._buffer = storage.data();
    msg.data._maximum = static_cast<std::uint32_t>(capacity);
    msg.data._length = 0;
    msg.data._release = false;
    msg.encoding = static_cast<char*>(dds_alloc(32));
    msg.header.frame_id = static_cast<char*>(dds_alloc(64));
    msg.encoding[0] = msg.header.frame_id[0] = '\0';
  }
  ~ImageSample() {
    dds_free(msg.encoding);
    dds_free(msg.header.frame_id);
  }
};

class DdsCameraSource final : public SensorSource {
 public:
  DdsCameraSource(DdsCameraSettings s, dds_entity_t pp, geometry::Intrinsics k)
      : settings_(std::move(s)),
        participant_(pp),
        k_(k),
        depth_(static_cast<std::size_t>(k.width) * k.height * 2),
        color_(static_cast<std::size_t>(k.width) * k.height * 3) {
    info_.header.frame_id = static_cast<char*>(dds_alloc(64));
    info_.distortion_model = static_cast<char*>(dds_alloc(32));
    info_.header.frame_id[0] = info_.distortion_model[0] = '\0';
    info_.d._buffer = d_storage_;
    info_.d._maximum = 16;
    info_.d._release = false;
  }
  ~DdsCameraSource() override {
    stop();
    dds_free(info_.header.frame_id);
    dds_free(info_.distortion_model);
  }

  Status start(const SensorSink& sink) override {
    if (sink.depth == nullptr || sink.depth->width() != k_.width || sink.depth->height() != k_.height) {
      return Status::error(StatusCode::kInvalidArgument, "dds camera: depth history size differs from the calibration");
    }
    sink_ = sink;
    Status st = depth_reader_.create(participant_, settings_.depth_topic.c_str());
    if (st.is_ok()) st = color_reader_.create(participant_, settings_.color_topic.c_str());
    if (st.is_ok()) st = info_reader_.create(participant_, settings_.info_topic.c_str());
    if (st.is_ok()) st = waitset_.create(participant_);
    if (st.is_ok()) st = waitset_.attach(depth_reader_);
    if (st.is_ok()) st = waitset_.attach(color_reader_);
    if (st.is_ok()) st = waitset_.attach(info_reader_);
    if (!st.is_ok()) return st.prefix("dds camera: ");
    stop_ = false;
    thread_ = std::thread([this] { run(); });
    return Status::ok();
  }
  void stop() override {
    stop_ = true;
    if (thread_.joinable()) {
      waitset_.wake();
      thread_.join();
    }
  }
  std::string describe() const override {
    return "DDS camera (" + settings_.depth_topic + ", " + settings_.color_topic + ", " + settings_.info_topic + ")";
  }

 private:
  // The frame's header stamp, or false (counted and reported) when it is not a time.
  bool stamp_or_refuse(const char* what, const msgs::RosImage& m, std::int64_t* stamp_ns) {
    *stamp_ns = stamp_of(m.header.stamp);
    if (*stamp_ns >= 0) return true;
    set_problem(std::string(what) + " image stamp (" + std::to_string(m.header.stamp.sec) + " s, " +
                std::to_string(m.header.stamp.nanosec) + " ns) is not a time");
    counters_.rejected.fetch_add(1);
    return false;
  }
  bool check_image(const msgs::RosImage& m, const char* what, int bytes_per_px) {
    if (static_cast<int>(m.width) != k_.width || static_cast<int>(m.height) != k_.height) {
      set_problem(std::string(what) + " image is " + std::to_string(m.width) + "x" + std::to_string(m.height) +
                  ", the calibration's " + std::to_string(k_.width) + "x" + std::to_string(k_.height));
      return false;
    }
    const std::size_t need = static_cast<std::size_t>(m.step) * m.height;
    if (m.step < m.width * static_cast<std::uint32_t>(bytes_per_px) || m.data._length < need) {
      set_problem(std::string(what) + " image data is shorter than step x height (truncated or bad step)");
      return false;
    }
    return true;
  }
  void on_depth() {
    while (depth_reader_.take(&depth_.msg)) {
      const msgs::RosImage& m = depth_.msg;
      if (std::strcmp(m.encoding, "16UC1") != 0 && std::strcmp(m.encoding, "mono16") != 0) {
        set_problem(std::string("depth encoding '") + m.encoding + "', expected 16UC1 (aligned depth, z16)");
        counters_.rejected.fetch_add(1);
        continue;
      }
      if (!check_image(m, "depth", 2) || m.is_bigendian != 0) {
        if (m.is_bigendian != 0) set_problem("big-endian depth images are not supported");
        counters_.rejected.fetch_add(1);
        continue;
      }
      if (info_mismatch_ && settings_.block_on_info_mismatch) {
        counters_.rejected.fetch_add(1);  // the problem already says why
        continue;
      }
      std::int64_t stamp_ns = 0;
      if (!stamp_or_refuse("depth", m, &stamp_ns)) continue;
      std::uint16_t* dst = sink_.depth->begin_write();
      for (int y = 0; y < k_.height; ++y) {
        std::memcpy(dst + static_cast<std::size_t>(y) * k_.width, m.data._buffer + static_cast<std::size_t>(y) * m.step,
                    static_cast<std::size_t>(k_.width) * 2);
      }
      sink_.depth->end_write(stamp_ns);
      counters_.frames.fetch_add(1);
    }
  }
  void on_color() {
    while (color_reader_.take(&color_.msg)) {
      const msgs::RosImage& m = color_.msg;
      const bool rgb = std::strcmp(m.encoding, "rgb8") == 0, bgr = std::strcmp(m.encoding, "bgr8") == 0;
      if ((!rgb && !bgr) || !check_image(m, "color", 3)) {
        if (!rgb && !bgr) set_problem(std::string("color encoding '") + m.encoding + "', expected rgb8 or bgr8");
        counters_.rejected.fetch_add(1);
        continue;
      }
      if (sink_.color == nullptr) continue;
      std::int64_t stamp_ns = 0;
      if (!stamp_or_refuse("color", m, &stamp_ns)) continue;
      sensors::ColorFrame& c = sink_.color->back();
      c.stamp_ns = stamp_ns;
      c.width = k_.width;
      c.height = k_.height;
      c.rgb.resize(static_cast<std::size_t>(k_.width) * k_.height * 3);
      for (int y = 0; y < k_.height; ++y) {
        const std::uint8_t* src = m.data._buffer + static_cast<std::size_t>(y) * m.step;
        std::uint8_t* dst = c.rgb.data() + static_cast<std::size_t>(y) * k_.width * 3;
        if (rgb) {
          std::memcpy(dst, src, static_cast<std::size_t>(k_.width) * 3);
        } else {
          for (int x = 0; x < k_.width; ++x)
            dst[3 * x] = src[3 * x + 2], dst[3 * x + 1] = src[3 * x + 1], dst[3 * x + 2] = src[3 * x];
        }
      }
      sink_.color->publish();
    }
  }
  void on_info() {
    while (info_reader_.take(&info_)) {
      const double fx = info_.k[0], fy = info_.k[4], cx = info_.k[2], cy = info_.k[5];
      const bool mismatch = static_cast<int>(info_.width) != k_.width || static_cast<int>(info_.height) != k_.height ||
                            !(std::fabs(fx - k_.fx) < 0.5 && std::fabs(fy - k_.fy) < 0.5 &&
                              std::fabs(cx - k_.ppx) < 0.5 && std::fabs(cy - k_.ppy) < 0.5);
      if (mismatch) {
        char buf[320];
        std::snprintf(buf, sizeof buf,
                      "camera_info %ux%u fx %.1f fy %.1f cx %.1f cy %.1f disagrees with the calibration file (%dx%d fx "
                      "%.1f fy %.1f cx %.1f cy %.1f; size, or by >= 0.5 px): is the calibration for this camera and "
                      "resolution?%s",
                      info_.width, info_.height, fx, fy, cx, cy, k_.width, k_.height, k_.fx, k_.fy, k_.ppx, k_.ppy,
                      settings_.block_on_info_mismatch ? " Depth frames are refused until it agrees." : "");
        set_problem(buf);
        if (!info_mismatch_) std::fprintf(stderr, "pointactd: WARNING: %s\n", buf);  // once per episode of it
      } else if (info_mismatch_) {
        set_problem("camera_info agrees with the calibration file again");
      }
      info_mismatch_ = mismatch;
    }
  }
  void run() {
    constexpr std::int64_t kWaitNs = 200'000'000;
    while (!stop_) {
      if (waitset_.wait(kWaitNs) == dds::WaitSet::Woke::kError) {
        set_problem("dds camera: the wait-set failed; no more frames are taken");
        break;
      }
      if (stop_) break;
      on_depth();
      on_color();
      on_info();
    }
  }

  DdsCameraSettings settings_;
  dds_entity_t participant_;
  geometry::Intrinsics k_;
  ImageSample depth_, color_;
  msgs::RosCameraInfo info_{};
  double d_storage_[16]{};
  dds::Reader<msgs::RosImage> depth_reader_, color_reader_;
  dds::Reader<msgs::RosCameraInfo> info_reader_;
  dds::WaitSet waitset_;
  SensorSink sink_;
  bool info_mismatch_ = false;  // the source's thread only
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace

Status make_dds_camera_source(const DdsCameraSettings& settings, int participant, const geometry::Intrinsics& color,
                              std::unique_ptr<sensors::SensorSource>* out) {
  if (participant <= 0) return Status::error(StatusCode::kInvalidArgument, "dds camera: no DDS participant");
  *out = std::make_unique<DdsCameraSource>(settings, static_cast<dds_entity_t>(participant), color);
  return Status::ok();
}

}  // namespace pointact::dds_camera
