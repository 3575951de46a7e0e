// Throughput loop for vpdpbusd zmm: 24 independent accumulators hide its latency.
#include <immintrin.h>

#include "peak_loops.h"
#include "unroll_util.h"

namespace pointact::bench {

void peak_vnni512_loop(std::int64_t iterations) {
  // Written in asm: the compiler keeps intrinsic accumulators of a loop like this in memory or merges
  // them, and either would measure the compiler rather than the core. 24 independent accumulators
  // (zmm8–zmm31) cover vpdpbusd's latency at its issue rate.
  __asm__ volatile(
      "vpbroadcastd %[x], %%zmm0\n\t"
      "vpbroadcastd %[y], %%zmm1\n\t"
      "1:\n\t"
      "vpdpbusd %%zmm1, %%zmm0, %%zmm8\n\tvpdpbusd %%zmm1, %%zmm0, %%zmm9\n\tvpdpbusd %%zmm1, %%zmm0, "
      "%%zmm10\n\tvpdpbusd %%zmm1, %%zmm0, %%zmm11\n\tvpdpbusd %%zmm1, %%zmm0, %%zmm12\n\tvpdpbusd %%zmm1, %%zmm0, "
      "%%zmm13\n\tvpdpbusd %%zmm1, %%zmm0, %%zmm14\n\tvpdpbusd %%zmm1, %%zmm0, %%zmm15\n\tvpdpbusd %%zmm1, %%zmm0, "
      "%%zmm16\n\tvpdpbusd %%zmm1, %%zmm0, %%zmm17\n\tvpdpbusd %%zmm1, %%zmm0, %%zmm18\n\tvpdpbusd %%zmm1, %%zmm0, "
      "%%zmm19\n\tvpdpbusd %%zmm1, %%zmm0, %%zmm20\n\tvpdpbusd %%zmm1, %%zmm0, %%zmm21\n\tvpdpbusd %%zmm1, %%zmm0, "
      "%%zmm22\n\tvpdpbusd %%zmm1, %%zmm0, %%zmm23\n\tvpdpbusd %%zmm1, %%zmm0, %%zmm24\n\tvpdpbusd %%zmm1, %%zmm0, "
      "%%zmm25\n\tvpdpbusd %%zmm1, %%zmm0, %%zmm26\n\tvpdpbusd %%zmm1, %%zmm0, %%zmm27\n\tvpdpbusd %%zmm1, %%zmm0, "
      "%%zmm28\n\tvpdpbusd %%zmm1, %%zmm0, %%zmm29\n\tvpdpbusd %%zmm1, %%zmm0, %%zmm30\n\tvpdpbusd %%zmm1, %%zmm0, "
      "%%zmm31\n\t"
      "dec %[n]\n\t"
      "jnz 1b\n\t"
      : [n] "+r"(iterations)
      : [x] "r"(0x01020304), [y] "r"(0x05060708)
      : "zmm0", "zmm1", "zmm8", "zmm9", "zmm10", "zmm11", "zmm12", "zmm13", "zmm14", "zmm15", "zmm16", "zmm17", "zmm18",
        "zmm19", "zmm20", "zmm21", "zmm22", "zmm23", "zmm24", "zmm25", "zmm26", "zmm27", "zmm28", "zmm29", "zmm30",
        "zmm31", "cc");
}

void fma512_loop(std::int64_t iterations) {
  // 24 independent fp32 FMA chains: two FMA pipes × 4-cycle latency needs at least 8; 24 leaves margin.
  const float x = 1.0f, y = 1e-7f;
  __asm__ volatile(
      "vbroadcastss %[x], %%zmm0\n\t"
      "vbroadcastss %[y], %%zmm1\n\t"
      "1:\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm8\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm9\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm10\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm11\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm12\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm13\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm14\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm15\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm16\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm17\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm18\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm19\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm20\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm21\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm22\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm23\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm24\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm25\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm26\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm27\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm28\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm29\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm30\n\t"
      "vfmadd231ps %%zmm1, %%zmm0, %%zmm31\n\t"
      "dec %[n]\n\t"
      "jnz 1b\n\t"
      : [n] "+r"(iterations)
      : [x] "m"(x), [y] "m"(y)
      : "zmm0", "zmm1", "zmm8", "zmm9", "zmm10", "zmm11", "zmm12", "zmm13", "zmm14", "zmm15", "zmm16", "zmm17", "zmm18",
        "zmm19", "zmm20", "zmm21", "zmm22", "zmm23", "zmm24", "zmm25", "zmm26", "zmm27", "zmm28", "zmm29", "zmm30",
        "zmm31", "cc");
}

}  // namespace pointact::bench
