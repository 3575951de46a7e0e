// Shared helpers for the kernel tests: the ISA levels this machine runs, random data, error norms.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "pointact/kernels/isa.h"

namespace pointact::kernels::testing {

inline std::vector<Isa> runnable_isas() {
  const IsaSupport s = detect_isa_support();
  return std::vector<Isa>(s.levels, s.levels + s.count);
}

/// 64-byte aligned, zero-initialised byte buffer (packed weights and workspaces need the alignment).
struct AlignedBuffer {
  explicit AlignedBuffer(std::size_t bytes) : size(bytes) {
    // No slack beyond the 64-byte rounding aligned_alloc needs, so ASan sees any overrun.
    ptr = std::aligned_alloc(64, (bytes + 63) / 64 * 64 + (bytes == 0 ? 64 : 0));
    std::fill_n(static_cast<unsigned char*>(ptr), (bytes + 63) / 64 * 64, 0);
  }
  ~AlignedBuffer() { std::free(ptr); }
  AlignedBuffer(const AlignedBuffer&) = delete;
  AlignedBuffer& operator=(const AlignedBuffer&) = delete;
  void* ptr;
  std::size_t size;
};

inline std::vector<float> random_floats(std::size_t n, unsigned seed, float stddev = 1.0f) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> d(0.0f, stddev);
  std::vector<float> v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

inline std::vector<std::int8_t> random_s8(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> d(-127, 127);
  std::vector<std::int8_t> v(n);
  for (auto& x : v) x = static_cast<std::int8_t>(d(rng));
  return v;
}

/// ‖a − b‖_F / ‖b‖_F.
template <class A, class B>
double rel_frobenius(const A& a, const B& b) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    num += (static_cast<double>(a[i]) - static_cast<double>(b[i])) *
           (static_cast<double>(a[i]) - static_cast<double>(b[i]));
    den += static_cast<double>(b[i]) * static_cast<double>(b[i]);
  }
  return den > 0 ? std::sqrt(num / den) : std::sqrt(num);
}

inline std::string name(Isa isa) { return isa_name(isa); }

/// fp32 accumulation vs fp64, relative Frobenius: rounding errors of K sequential additions grow like
/// √K · 2⁻²⁴ on random-sign data; the bound leaves a factor ~7 of margin.
inline double fp32_tolerance(int k) { return 1e-6 + 4e-7 * std::sqrt(static_cast<double>(k)); }

}  // namespace pointact::kernels::testing
