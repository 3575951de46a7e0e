#include "pointact/sensors/depth_history.h"

#include <cstdint>
#include <cstdlib>
#include <cstring>

namespace pointact::sensors {

DepthHistory::DepthHistory(int capacity, int width, int height)
    : width_(width),
      height_(height),
      pixels_(static_cast<std::size_t>(width) * height),
      slots_(static_cast<std::size_t>(capacity < 2 ? 2 : capacity)) {
  for (Slot& s : slots_) s.depth = std::make_unique<std::uint16_t[]>(pixels_);
}

std::uint16_t* DepthHistory::begin_write() {
  Slot& s = slots_[static_cast<std::size_t>(next_)];
  s.seq.fetch_add(1, std::memory_order_acq_rel);  // odd: readers skip or retry
  std::atomic_thread_fence(std::memory_order_release);
  return s.depth.get();
}

void DepthHistory::end_write(std::int64_t stamp_ns) {
  Slot& s = slots_[static_cast<std::size_t>(next_)];
  s.stamp_ns.store(stamp_ns, std::memory_order_relaxed);
  s.seq.fetch_add(1, std::memory_order_release);  // even again
  next_ = (next_ + 1) % static_cast<int>(slots_.size());
  newest_stamp_ns_.store(stamp_ns, std::memory_order_release);
  written_.fetch_add(1, std::memory_order_acq_rel);
}

bool DepthHistory::copy_nearest(std::int64_t stamp_ns, std::int64_t tolerance_ns, std::uint16_t* out,
                                std::int64_t* found_stamp_ns) const {
  *found_stamp_ns = 0;
  for (int attempt = 0; attempt < 4; ++attempt) {
    int best = -1;
    std::int64_t best_dt = 0, best_stamp = 0;
    for (std::size_t i = 0; i < slots_.size(); ++i) {
      const Slot& s = slots_[i];
      if ((s.seq.load(std::memory_order_acquire) & 1) != 0) continue;  // being written
      const std::int64_t st = s.stamp_ns.load(std::memory_order_relaxed);
      if (st == 0) continue;
      // |st - stamp_ns| without overflow: a caller's hostile stamp (INT64_MIN) must lose, not wrap.
      std::int64_t diff = 0;
      const std::int64_t dt =
          __builtin_sub_overflow(st, stamp_ns, &diff) || diff == INT64_MIN ? INT64_MAX : std::llabs(diff);
      if (best < 0 || dt < best_dt) best = static_cast<int>(i), best_dt = dt, best_stamp = st;
    }
    if (best < 0) return false;
    *found_stamp_ns = best_stamp;
    if (best_dt > tolerance_ns) return false;
    const Slot& s = slots_[static_cast<std::size_t>(best)];
    const std::uint64_t seq0 = s.seq.load(std::memory_order_acquire);
    if ((seq0 & 1) != 0) continue;
    std::memcpy(out, s.depth.get(), pixels_ * sizeof(std::uint16_t));
    std::atomic_thread_fence(std::memory_order_acquire);
    if (s.seq.load(std::memory_order_relaxed) == seq0 && s.stamp_ns.load(std::memory_order_relaxed) == best_stamp) {
      return true;
    }
    // The producer overwrote the slot while we copied: look again (the frame is gone, a newer one is not
    // what the grounding saw, so the search is repeated from scratch).
  }
  return false;
}

}  // namespace pointact::sensors
