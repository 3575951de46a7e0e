// Plays a replay folder at its recorded pace on its own thread; stamps are rebased so the first frame
// is "now", which keeps the ages pointactd checks meaningful and lets a VLM refer back to them.
#include <algorithm>
#include <atomic>
#include <mutex>
#include <thread>
#include <vector>

#include "pointact/core/clock.h"
#include "pointact/sensors/png_io.h"
#include "pointact/sensors/replay_folder.h"
#include "pointact/sensors/sensor_source.h"

namespace pointact::sensors {

namespace {

class ReplaySource final : public SensorSource {
 public:
  ReplaySource(ReplaySettings s, std::vector<ReplayFrame> frames, int w, int h)
      : settings_(std::move(s)),
        frames_(std::move(frames)),
        width_(w),
        height_(h),
        depth_(static_cast<std::size_t>(w) * h),
        rgb_(static_cast<std::size_t>(w) * h * 3) {}
  ~ReplaySource() override { stop(); }

  Status start(const SensorSink& sink) override {
    if (sink.depth == nullptr || sink.depth->width() != width_ || sink.depth->height() != height_) {
      return Status::error(StatusCode::kInvalidArgument, "replay: depth history size differs from the recording");
    }
    sink_ = sink;
    stop_ = false;
    thread_ = std::thread([this] { run(); });
    return Status::ok();
  }
  void stop() override {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  std::string describe() const override {
    return "replay of " + settings_.folder + " (" + std::to_string(frames_.size()) + " frames, " +
           std::to_string(width_) + "x" + std::to_string(height_) + (settings_.loop ? ", looping)" : ")");
  }

 private:
  void run() {
    const std::int64_t mono0 = core::monotonic_ns(), wall0 = core::now_ns();
    const std::int64_t first = frames_.front().stamp_ns;
    const std::int64_t span = frames_.back().stamp_ns - first;
    const std::int64_t period = frames_.size() > 1 ? span / static_cast<std::int64_t>(frames_.size() - 1) : 33'333'333;
    std::int64_t offset = 0;  // recorded-time offset of the current loop
    for (std::size_t i = 0; !stop_;) {
      const ReplayFrame& f = frames_[i];
      const auto rel =
          static_cast<std::int64_t>(static_cast<double>(f.stamp_ns - first + offset) / settings_.rate_scale);
      // Sleep in short steps so stop() is prompt.
      for (std::int64_t due = mono0 + rel; !stop_ && core::monotonic_ns() < due;) {
        core::sleep_until_monotonic(std::min(due, core::monotonic_ns() + 20'000'000));
      }
      if (stop_) break;
      const std::int64_t stamp = wall0 + rel;
      Status st = read_png_z16(f.depth_path, width_, height_, depth_.data());
      if (st.is_ok() && sink_.color != nullptr) st = read_png_rgb8(f.color_path, width_, height_, rgb_.data());
      if (!st.is_ok()) {
        set_problem(st.message());
        counters_.rejected.fetch_add(1);
      } else {
        std::copy(depth_.begin(), depth_.end(), sink_.depth->begin_write());
        sink_.depth->end_write(stamp);
        if (sink_.color != nullptr) {
          ColorFrame& c = sink_.color->back();
          c.stamp_ns = stamp;
          c.width = width_;
          c.height = height_;
          c.rgb.assign(rgb_.begin(), rgb_.end());  // same size every frame: no reallocation after the first
          sink_.color->publish();
        }
        counters_.frames.fetch_add(1);
      }
      if (++i == frames_.size()) {
        if (!settings_.loop) break;
        i = 0;
        offset += span + period;
      }
    }
  }

  ReplaySettings settings_;
  std::vector<ReplayFrame> frames_;
  int width_, height_;
  std::vector<std::uint16_t> depth_;
  std::vector<std::uint8_t> rgb_;
  SensorSink sink_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace

Status make_replay_source(const ReplaySettings& settings, const geometry::Intrinsics& color,
                          std::unique_ptr<SensorSource>* out) {
  if (!(settings.rate_scale > 0)) {
    return Status::error(StatusCode::kInvalidArgument, "sensor.replay.rate_scale must be > 0");
  }
  std::vector<ReplayFrame> frames;
  POINTACT_RETURN_IF_ERROR(read_replay_index(settings.folder, &frames));
  PngInfo info;
  POINTACT_RETURN_IF_ERROR(read_png_info(frames.front().depth_path, &info));
  if (info.width != color.width || info.height != color.height || info.bit_depth != 16 || info.channels != 1) {
    return Status::error(StatusCode::kFormat,
                         "%s: depth is %dx%d %d-bit/%d channel(s); the calibration's color stream is %dx%d and "
                         "depth must be aligned 16-bit gray",
                         frames.front().depth_path.c_str(), info.width, info.height, info.bit_depth, info.channels,
                         color.width, color.height);
  }
  *out = std::make_unique<ReplaySource>(settings, std::move(frames), color.width, color.height);
  return Status::ok();
}

}  // namespace pointact::sensors
