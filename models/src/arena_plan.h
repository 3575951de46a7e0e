// The head's activation memory: every buffer planned into one 64-byte aligned arena at load (plan →
// commit → run, as TensorFlow Lite Micro does), handed out as spans; nothing is allocated after load.
#pragma once

#include <cstddef>
#include <vector>

namespace pointact::models {

// A view of arena floats that reads like the std::vector it replaces.
struct FloatSpan {
  float* ptr = nullptr;
  std::size_t n = 0;
  float* data() const { return ptr; }
  std::size_t size() const { return n; }
  float* begin() const { return ptr; }
  float* end() const { return ptr + n; }
  float& operator[](std::size_t i) const { return ptr[i]; }
};

// Plans every activation buffer of the head into one 64-byte aligned arena: add() while sizing, then
// commit() hands out the addresses. Nothing is allocated after load (TFLM-style plan → commit → run).
struct ArenaPlan {
  struct Entry {
    FloatSpan* span;
    void** raw;
    std::size_t bytes, offset;
  };
  std::vector<Entry> entries;
  std::size_t bytes = 0;
  void reserve(std::size_t n, FloatSpan* span, void** raw) {
    entries.push_back({span, raw, n, bytes});
    bytes += (n + 63) / 64 * 64;
  }
  void add(FloatSpan* span, std::size_t floats) {
    span->n = floats;
    reserve(floats * sizeof(float), span, nullptr);
  }
  void add_bytes(void** raw, std::size_t n) { reserve(n, nullptr, raw); }
  void commit(unsigned char* base) const {
    for (const Entry& e : entries) {
      if (e.span != nullptr) e.span->ptr = reinterpret_cast<float*>(base + e.offset);
      if (e.raw != nullptr) *e.raw = base + e.offset;
    }
  }
};

}  // namespace pointact::models
