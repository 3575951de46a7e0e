// A short stamped history of aligned depth frames (DESIGN.md §1): the VLM answers hundreds of ms after
// the image it saw, and its pixel must be lifted through the depth of that image, not the newest one.
// One producer (the sensor thread) overwrites the oldest slot; the control thread copies out the frame
// nearest a stamp. Slots are sequence-locked, so neither side waits; all memory is reserved up front.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

namespace pointact::sensors {

class DepthHistory {
 public:
  DepthHistory(int capacity, int width, int height);
  int width() const { return width_; }
  int height() const { return height_; }

  /// Producer: the buffer to fill with the next frame (width × height z16, row-major).
  std::uint16_t* begin_write();
  /// Producer: publishes the frame filled since begin_write() with its source stamp.
  void end_write(std::int64_t stamp_ns);

  /// Consumer: copies the frame whose stamp is nearest `stamp_ns` into `out` (width × height) if it
  /// lies within `tolerance_ns`. False when the history is empty or no frame is close enough;
  /// *found_stamp_ns gets the nearest stamp seen either way (0 if none).
  bool copy_nearest(std::int64_t stamp_ns, std::int64_t tolerance_ns, std::uint16_t* out,
                    std::int64_t* found_stamp_ns) const;
  /// Stamp of the newest frame, 0 if none yet.
  std::int64_t newest_stamp_ns() const { return newest_stamp_ns_.load(std::memory_order_acquire); }
  std::uint64_t frames_written() const { return written_.load(std::memory_order_acquire); }

 private:
  struct Slot {
    std::atomic<std::uint64_t> seq{0};  // odd while being written
    std::atomic<std::int64_t> stamp_ns{0};
    std::unique_ptr<std::uint16_t[]> depth;
  };
  int width_, height_;
  std::size_t pixels_;
  std::vector<Slot> slots_;
  int next_ = 0;  // producer only
  std::atomic<std::int64_t> newest_stamp_ns_{0};
  std::atomic<std::uint64_t> written_{0};
};

/// The newest color frame (RGB8), handed from the sensor thread to the VLM image thread.
struct ColorFrame {
  std::int64_t stamp_ns = 0;
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  ///< sized once at start-up
};

}  // namespace pointact::sensors
