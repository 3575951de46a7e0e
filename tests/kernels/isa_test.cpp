#include "pointact/kernels/isa.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

#include "kernel_test_util.h"

namespace pointact::kernels {
namespace {

TEST(Isa, DetectionListsScalarFirstAndLevelsInOrder) {
  const IsaSupport s = detect_isa_support();
  ASSERT_GE(s.count, 1);
  EXPECT_EQ(s.levels[0], Isa::kScalar);
  for (int i = 1; i < s.count; ++i) EXPECT_LT(static_cast<int>(s.levels[i - 1]), static_cast<int>(s.levels[i]));
#if defined(__x86_64__) || defined(__aarch64__)
  EXPECT_GE(s.count, 2) << "every x86-64 CPU we target has AVX2, every aarch64 CPU has NEON";
#endif
}

// The vendor picks the int8 GEMM's prefetch hint: it must agree with what the kernel reports to /proc
// (read here only, to cross-check cpuid), and be kOther off x86-64.
TEST(CpuVendor, MatchesTheKernelsVendorId) {
  const CpuVendor v = detect_cpu_vendor();
#if defined(__x86_64__)
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line, id;
  while (std::getline(cpuinfo, line)) {
    if (line.rfind("vendor_id", 0) == 0) {
      id = line.substr(line.find(':') + 2);
      break;
    }
  }
  ASSERT_FALSE(id.empty()) << "no vendor_id in /proc/cpuinfo";
  const CpuVendor want = id == "GenuineIntel"                           ? CpuVendor::kIntel
                         : id == "AuthenticAMD" || id == "HygonGenuine" ? CpuVendor::kAmd
                                                                        : CpuVendor::kOther;
  EXPECT_EQ(v, want) << id;
#else
  EXPECT_EQ(v, CpuVendor::kOther);
#endif
}

TEST(Isa, NamesRoundTrip) {
  for (Isa isa :
       {Isa::kScalar, Isa::kAvx2, Isa::kAvxVnni, Isa::kAvx512Vnni, Isa::kNeon, Isa::kNeonDot, Isa::kNeonI8mm}) {
    Isa back;
    ASSERT_TRUE(isa_from_name(isa_name(isa), &back));
    EXPECT_EQ(back, isa);
  }
  Isa unused;
  EXPECT_FALSE(isa_from_name("sse4", &unused));
  EXPECT_FALSE(isa_from_name(nullptr, &unused));
}

TEST(Isa, CapSelectsEachSupportedLevelExactly) {
  const IsaSupport s = detect_isa_support();
  for (int i = 0; i < s.count; ++i) {
    const IsaChoice c = choose_isa(isa_name(s.levels[i]));
    EXPECT_EQ(c.error, nullptr);
    EXPECT_EQ(c.isa, s.levels[i]) << isa_name(s.levels[i]);
    EXPECT_EQ(c.capped, s.levels[i] != s.best());
  }
  const IsaChoice none = choose_isa(nullptr);
  EXPECT_EQ(none.isa, s.best());
  EXPECT_FALSE(none.capped);
  EXPECT_EQ(choose_isa("").isa, s.best());
}

TEST(Isa, BadCapIsAnErrorNotAFallback) {
  EXPECT_NE(choose_isa("avx1024").error, nullptr);
#if defined(__x86_64__)
  EXPECT_NE(choose_isa("neondot").error, nullptr);
#elif defined(__aarch64__)
  EXPECT_NE(choose_isa("avx2").error, nullptr);
#endif
}

// Run by ctest once per level with POINTACT_MAX_ISA set (tests/kernels/CMakeLists.txt).
TEST(IsaFromEnvironment, HonoursPointactMaxIsa) {
  const char* cap = std::getenv("POINTACT_MAX_ISA");
  if (cap == nullptr) GTEST_SKIP() << "POINTACT_MAX_ISA not set";
  Isa want;
  ASSERT_TRUE(isa_from_name(cap, &want)) << cap;
  const IsaChoice c = choose_isa_from_env();
  ASSERT_EQ(c.error, nullptr);
  const IsaSupport s = detect_isa_support();
  if (s.has(want)) {
    EXPECT_EQ(c.isa, want) << "capped at " << cap << ", got " << isa_name(c.isa);
  } else {
    EXPECT_LT(static_cast<int>(c.isa), static_cast<int>(want)) << "CPU lacks " << cap;
    EXPECT_TRUE(s.has(c.isa));
  }
  std::printf("POINTACT_MAX_ISA=%s -> %s (detected %s)\n", cap, isa_name(c.isa), isa_name(c.detected));
}

}  // namespace
}  // namespace pointact::kernels
