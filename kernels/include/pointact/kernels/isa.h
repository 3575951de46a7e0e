// Instruction-set levels the kernels are built for, detected once at start-up (cpuid + xgetbv on
// x86-64, getauxval on aarch64; never /proc/cpuinfo) and cappable with POINTACT_MAX_ISA so one machine
// can exercise every lower path.
#pragma once

#include <cstdint>

namespace pointact::kernels {

/// Ordered within each architecture: a higher value implies the lower ones are available too.
enum class Isa : std::uint8_t {
  kScalar = 0,
  // x86-64
  kAvx2 = 1,        ///< AVX2 + FMA (s8 activations, maddubs sign trick)
  kAvxVnni = 2,     ///< AVX-VNNI, ymm vpdpbusd
  kAvx512Vnni = 3,  ///< AVX-512 F/BW/VL/VNNI, zmm vpdpbusd
  // aarch64
  kNeon = 11,      ///< Armv8.0 Advanced SIMD (vmull + vpadal)
  kNeonDot = 12,   ///< Armv8.2 dotprod (sdot)
  kNeonI8mm = 13,  ///< Armv8.6 i8mm (smmla)
};

/// "scalar", "avx2", "avxvnni", "avx512vnni", "neon", "neondot", "neoni8mm".
const char* isa_name(Isa isa);
/// Parses a name as above; false if unknown.
bool isa_from_name(const char* name, Isa* out);

/// Every level this CPU and OS support, lowest first (scalar always).
struct IsaSupport {
  Isa levels[8];
  int count = 0;
  bool has(Isa isa) const;
  Isa best() const { return levels[count - 1]; }
};
IsaSupport detect_isa_support();

struct IsaChoice {
  Isa isa = Isa::kScalar;       ///< what the kernels will use
  Isa detected = Isa::kScalar;  ///< best the machine supports
  bool capped = false;          ///< POINTACT_MAX_ISA lowered it
  const char* error = nullptr;  ///< set when POINTACT_MAX_ISA is unknown or not of this architecture
};

/// The best supported level not above `max_isa_name` (nullptr or "" = no cap). An unknown name, or a
/// level of the other architecture, is an error: no silent fallback.
IsaChoice choose_isa(const char* max_isa_name);

/// choose_isa(getenv("POINTACT_MAX_ISA")).
IsaChoice choose_isa_from_env();

/// The CPU's maker (cpuid's vendor string; kOther on aarch64), for tuning that differs between them and
/// never for results: the int8 GEMM's weight prefetch hint (kernels/README.md).
enum class CpuVendor : std::uint8_t { kOther = 0, kIntel, kAmd };
CpuVendor detect_cpu_vendor();

}  // namespace pointact::kernels
