// Single-producer single-consumer hand-off of the newest value without locks: the producer fills a back
// slot and swaps it in, the consumer swaps out the newest when there is one. Neither side ever waits for
// the other, which is what lets a DDS thread feed the control thread (DESIGN.md §3). Slots are allocated
// once at construction.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

namespace pointact::core {

template <typename T>
class TripleBuffer {
 public:
  TripleBuffer() : slots_(std::make_unique<T[]>(3)) {}
  TripleBuffer(const TripleBuffer&) = delete;
  TripleBuffer& operator=(const TripleBuffer&) = delete;

  /// Start-up only (before the threads run): slot i of 3, to size buffers inside every slot.
  T& slot(int i) { return slots_[i]; }

  /// Producer: the slot to fill; it belongs to the producer until publish().
  T& back() { return slots_[back_]; }
  /// Producer: makes back() the newest value and hands the producer a free slot.
  void publish() {
    const std::uint32_t old = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel);
    back_ = old & kIndex;
  }

  /// Consumer: swaps in the newest value if one was published since the last call; true if it did.
  bool update() {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
    const std::uint32_t old = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = old & kIndex;
    return true;
  }
  /// Consumer: the value swapped in by the last successful update().
  const T& front() const { return slots_[front_]; }
  T& front_mut() { return slots_[front_]; }

 private:
  static constexpr std::uint32_t kIndex = 3, kFresh = 4;
  std::unique_ptr<T[]> slots_;
  std::uint32_t back_ = 0;                // producer only
  std::atomic<std::uint32_t> middle_{1};  // index | kFresh
  std::uint32_t front_ = 2;               // consumer only
};

}  // namespace pointact::core
