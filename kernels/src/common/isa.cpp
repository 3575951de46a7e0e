#include "pointact/kernels/isa.h"

#include <cstdlib>
#include <cstring>

#if defined(__x86_64__)
#include <cpuid.h>
#elif defined(__aarch64__)
#include <sys/auxv.h>
#endif

namespace pointact::kernels {
namespace {

struct Named {
  Isa isa;
  const char* name;
};
constexpr Named kNames[] = {
    {Isa::kScalar, "scalar"},         {Isa::kAvx2, "avx2"}, {Isa::kAvxVnni, "avxvnni"},
    {Isa::kAvx512Vnni, "avx512vnni"}, {Isa::kNeon, "neon"}, {Isa::kNeonDot, "neondot"},
    {Isa::kNeonI8mm, "neoni8mm"},
};

#if defined(__x86_64__)
std::uint64_t xgetbv0() {
  std::uint32_t eax = 0, edx = 0;
  __asm__ volatile("xgetbv" : "=a"(eax), "=d"(edx) : "c"(0));
  return (static_cast<std::uint64_t>(edx) << 32) | eax;
}
#endif

// Whether `isa` belongs to the architecture this binary was built for (scalar belongs to all).
bool of_this_architecture(Isa isa) {
  if (isa == Isa::kScalar) return true;
  const bool arm = static_cast<int>(isa) >= 10;
#if defined(__aarch64__)
  return arm;
#elif defined(__x86_64__)
  return !arm;
#else
  return false;
#endif
}

}  // namespace

const char* isa_name(Isa isa) {
  for (const auto& n : kNames) {
    if (n.isa == isa) return n.name;
  }
  return "unknown";
}

bool isa_from_name(const char* name, Isa* out) {
  if (name == nullptr) return false;
  for (const auto& n : kNames) {
    if (std::strcmp(name, n.name) == 0) {
      *out = n.isa;
      return true;
    }
  }
  return false;
}

bool IsaSupport::has(Isa isa) const {
  for (int i = 0; i < count; ++i) {
    if (levels[i] == isa) return true;
  }
  return false;
}

IsaSupport detect_isa_support() {
  IsaSupport s;
  s.levels[s.count++] = Isa::kScalar;
#if defined(__x86_64__)
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  if (!__get_cpuid(1, &eax, &ebx, &ecx, &edx)) return s;
  const bool osxsave = (ecx >> 27) & 1;
  const bool fma = (ecx >> 12) & 1;
  if (!osxsave) return s;
  const std::uint64_t xcr0 = xgetbv0();
  const bool os_ymm = (xcr0 & 0x6) == 0x6;    // SSE + AVX state
  const bool os_zmm = (xcr0 & 0xE6) == 0xE6;  // + opmask, ZMM_Hi256, Hi16_ZMM
  unsigned eax7 = 0, ebx7 = 0, ecx7 = 0, edx7 = 0;
  if (__get_cpuid_max(0, nullptr) < 7) return s;
  __cpuid_count(7, 0, eax7, ebx7, ecx7, edx7);
  unsigned eax71 = 0, ebx71 = 0, ecx71 = 0, edx71 = 0;
  if (eax7 >= 1) __cpuid_count(7, 1, eax71, ebx71, ecx71, edx71);
  const bool avx2 = (ebx7 >> 5) & 1;
  const bool avx512f = (ebx7 >> 16) & 1, avx512bw = (ebx7 >> 30) & 1, avx512vl = (ebx7 >> 31) & 1;
  const bool avx512vnni = (ecx7 >> 11) & 1;
  const bool avxvnni = (eax71 >> 4) & 1;
  if (os_ymm && avx2 && fma) {
    s.levels[s.count++] = Isa::kAvx2;
    if (avxvnni) s.levels[s.count++] = Isa::kAvxVnni;
    if (os_zmm && avx512f && avx512bw && avx512vl && avx512vnni) s.levels[s.count++] = Isa::kAvx512Vnni;
  }
#elif defined(__aarch64__)
  const unsigned long hwcap = getauxval(AT_HWCAP);
  const unsigned long hwcap2 = getauxval(AT_HWCAP2);
  const bool asimd = (hwcap >> 1) & 1;     // HWCAP_ASIMD
  const bool dotprod = (hwcap >> 20) & 1;  // HWCAP_ASIMDDP
  const bool i8mm = (hwcap2 >> 13) & 1;    // HWCAP2_I8MM
  if (asimd) {
    s.levels[s.count++] = Isa::kNeon;
    if (dotprod) s.levels[s.count++] = Isa::kNeonDot;
    if (dotprod && i8mm) s.levels[s.count++] = Isa::kNeonI8mm;
  }
#endif
  return s;
}

IsaChoice choose_isa(const char* max_isa_name) {
  IsaChoice c;
  const IsaSupport support = detect_isa_support();
  c.detected = support.best();
  c.isa = c.detected;
  if (max_isa_name == nullptr || max_isa_name[0] == '\0') return c;
  Isa cap;
  if (!isa_from_name(max_isa_name, &cap)) {
    c.error = "POINTACT_MAX_ISA is not one of scalar, avx2, avxvnni, avx512vnni, neon, neondot, neoni8mm";
    return c;
  }
  if (!of_this_architecture(cap)) {
    c.error = "POINTACT_MAX_ISA names an instruction set of another architecture";
    return c;
  }
  // Highest supported level not above the cap. AVX-VNNI and AVX-512 VNNI are distinct features, so a cap
  // of avxvnni on a CPU without it lands on avx2.
  for (int i = support.count - 1; i >= 0; --i) {
    if (static_cast<int>(support.levels[i]) <= static_cast<int>(cap)) {
      c.isa = support.levels[i];
      break;
    }
  }
  c.capped = c.isa != c.detected;
  return c;
}

IsaChoice choose_isa_from_env() { return choose_isa(std::getenv("POINTACT_MAX_ISA")); }

CpuVendor detect_cpu_vendor() {
#if defined(__x86_64__)
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  if (!__get_cpuid(0, &eax, &ebx, &ecx, &edx)) return CpuVendor::kOther;
  char vendor[13];
  std::memcpy(vendor, &ebx, 4);
  std::memcpy(vendor + 4, &edx, 4);
  std::memcpy(vendor + 8, &ecx, 4);
  vendor[12] = '\0';
  if (std::strcmp(vendor, "GenuineIntel") == 0) return CpuVendor::kIntel;
  // Hygon's Dhyana is AMD's Zen core.
  if (std::strcmp(vendor, "AuthenticAMD") == 0 || std::strcmp(vendor, "HygonGenuine") == 0) return CpuVendor::kAmd;
#endif
  return CpuVendor::kOther;
}

}  // namespace pointact::kernels
