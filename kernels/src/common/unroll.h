// Internal: compile-time unrolling for micro-kernels. unroll<N>(f) calls f(integral_constant<int, i>) for
// i = 0..N-1, so accumulator arrays are indexed by constants before GCC's scalar replacement runs and stay
// in registers (GCC 12 keeps a loop-indexed array of vector registers in memory).
#pragma once

#include <type_traits>
#include <utility>

namespace pointact::kernels::internal {

template <int N, class F>
inline __attribute__((always_inline)) void unroll(F&& f) {
  [&]<int... I>(std::integer_sequence<int, I...>) { (f(std::integral_constant<int, I>{}), ...); }
  (std::make_integer_sequence<int, N>{});
}

/// Calls f(integral_constant<int, M>) with M = m for m in [1, MaxM] (MaxM for anything larger): turns a
/// runtime row count into the template argument of a fully unrolled tile.
template <int MaxM, class F>
inline __attribute__((always_inline)) void with_rows(int m, F&& f) {
  [&]<int... I>(std::integer_sequence<int, I...>) {
    bool done = false;
    ((!done && (m == I + 1 || I + 1 == MaxM) ? (f(std::integral_constant<int, I + 1>{}), done = true) : false), ...);
  }
  (std::make_integer_sequence<int, MaxM>{});
}

}  // namespace pointact::kernels::internal
