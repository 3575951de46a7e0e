// Internal to the probe: compile-time unrolling, so accumulator arrays are indexed by constants and stay
// in registers (the same idea as kernels/src/common/unroll.h, which bench/ may not include).
#pragma once

#include <type_traits>
#include <utility>

namespace pointact::bench {

template <int N, class F>
inline __attribute__((always_inline)) void unroll(F&& f) {
  [&]<int... I>(std::integer_sequence<int, I...>) { (f(std::integral_constant<int, I>{}), ...); }
  (std::make_integer_sequence<int, N>{});
}

}  // namespace pointact::bench
