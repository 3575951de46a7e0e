#include "pointact/kernels/qgemm.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>

#include "kernel_test_util.h"
#include "pointact/kernels/ops_ref.h"

namespace pointact::kernels {
namespace {

using testing::AlignedBuffer;

// Awkward shapes: K and N not multiples of any tile (nr ∈ {8, 16, 32, 64}, kr ∈ {4, 8}, k-block 256),
// plus K = 1 and K = 6144; M = 2 and 7 give the 6-row AVX-512 tile its 2-, 3- and 4-row forms; K = 50 and
// 1556 leave 18 and 20 after the AVX-512 quantiser's 32-wide loop (its 16-wide step and its masked
// tail); N = 200 spans four 64-column panels.
const int kMs[] = {1, 2, 3, 7, 17, 49, 64};
const std::pair<int, int> kKNs[] = {{1, 1},    {1, 37},   {3, 5},     {13, 29},    {50, 200}, {67, 45},
                                    {130, 33}, {515, 70}, {1031, 19}, {1556, 130}, {6144, 21}};

struct Problem {
  int m, k, n;
  std::vector<float> x;
  std::vector<std::int8_t> w;
  std::vector<float> w_scale, bias;
};

Problem make_problem(int m, int k, int n, unsigned seed) {
  Problem p{m,
            k,
            n,
            testing::random_floats(static_cast<std::size_t>(m) * k, seed),
            testing::random_s8(static_cast<std::size_t>(n) * k, seed + 1),
            {},
            {}};
  p.w_scale = testing::random_floats(static_cast<std::size_t>(n), seed + 2, 0.01f);
  for (auto& s : p.w_scale) s = std::fabs(s) + 1e-3f;
  p.bias = testing::random_floats(static_cast<std::size_t>(n), seed + 3);
  // A few extreme activations so some values saturate at ±127 and others round to 0.
  if (m * k > 4) {
    p.x[0] = 50.0f;
    p.x[1] = -50.0f;
  }
  return p;
}

std::vector<std::int8_t> signed_q(const QActivations& a) {
  std::vector<std::int8_t> q(static_cast<std::size_t>(a.m) * a.k);
  for (int r = 0; r < a.m; ++r) {
    for (int c = 0; c < a.k; ++c) {
      const std::int8_t v = a.data[static_cast<std::size_t>(r) * a.k_padded + c];
      q[static_cast<std::size_t>(r) * a.k + c] =
          a.offset_u8 ? static_cast<std::int8_t>(static_cast<int>(static_cast<std::uint8_t>(v)) - 128) : v;
    }
  }
  return q;
}

// qgemm_s32 on `isa` against the scalar int64 reference: every accumulator equal.
void expect_exact_s32(Isa isa, int m, int k, int n, unsigned seed, ThreadPool* pool) {
  const Problem p = make_problem(m, k, n, seed);
  AlignedBuffer packed(packed_qweights_bytes(isa, n, k));
  const PackedQWeights w = pack_qweights(isa, p.w.data(), p.w_scale.data(), p.bias.data(), n, k, packed.ptr);
  AlignedBuffer act(qactivations_bytes(m, k));
  AlignedBuffer scratch(qgemm_scratch_bytes(m, 2));
  const QActivations a = quantize_rows(isa, p.x.data(), m, k, k, act.ptr);
  std::vector<std::int32_t> c(static_cast<std::size_t>(m) * n, -1);
  qgemm_s32(a, w, c.data(), n, scratch.ptr, pool);
  std::vector<std::int64_t> ref(static_cast<std::size_t>(m) * n);
  const std::vector<std::int8_t> q = signed_q(a);
  ref::gemm_s8s8s32(q.data(), p.w.data(), m, n, k, ref.data());
  for (std::size_t i = 0; i < ref.size(); ++i) {
    ASSERT_EQ(c[i], ref[i]) << testing::name(isa) << " m=" << m << " k=" << k << " n=" << n << " at " << i;
  }
}

TEST(Qgemm, Int32AccumulatorsEqualTheScalarReferenceExactlyOnEveryPath) {
  ThreadPool pool(2);
  for (Isa isa : testing::runnable_isas()) {
    for (auto [k, n] : kKNs) {
      for (int m : kMs) {
        expect_exact_s32(isa, m, k, n, static_cast<unsigned>(m * 7919 + k * 31 + n), (m + n) % 2 ? &pool : nullptr);
        if (::testing::Test::HasFatalFailure()) return;
      }
    }
  }
}

TEST(Qgemm, TwoThreadsWriteEveryPanelForEveryPanelCount) {
  // On two threads the middle quarter of the panels is claimed at run time (PanelPair): every output must
  // still be written, with the reference's value (outputs start at −1, so a panel no thread took fails),
  // for panel counts with no, one and several claimed panels. A panel computed twice would give the same
  // bytes; this test cannot see that.
  ThreadPool pool(2);
  for (Isa isa : testing::runnable_isas()) {
    const int nr = qgemm_layout(isa).nr;
    for (int panels = 2; panels <= 24; ++panels) {
      for (int m : {1, 17}) {
        expect_exact_s32(isa, m, 67, panels * nr - (panels % 3), 101u + static_cast<unsigned>(panels), &pool);
        if (::testing::Test::HasFatalFailure()) return;
      }
    }
  }
}

TEST(Qgemm, QuantisationIsIdenticalOnEveryPath) {
  for (auto [k, n] : kKNs) {
    (void)n;
    for (int m : kMs) {
      const std::vector<float> x = testing::random_floats(static_cast<std::size_t>(m) * k, m + k);
      AlignedBuffer ref_buf(qactivations_bytes(m, k));
      const QActivations ref = quantize_rows(Isa::kScalar, x.data(), m, k, k, ref_buf.ptr);
      const std::vector<std::int8_t> ref_q = signed_q(ref);
      for (Isa isa : testing::runnable_isas()) {
        AlignedBuffer buf(qactivations_bytes(m, k));
        const QActivations a = quantize_rows(isa, x.data(), m, k, k, buf.ptr);
        EXPECT_EQ(signed_q(a), ref_q) << testing::name(isa) << " m=" << m << " k=" << k;
        EXPECT_EQ(std::memcmp(a.scale, ref.scale, sizeof(float) * m), 0) << testing::name(isa);
        for (int r = 0; r < m; ++r) {  // padding must contribute nothing
          for (int c = k; c < a.k_padded; ++c) {
            const int v =
                a.offset_u8 ? static_cast<std::uint8_t>(a.data[r * a.k_padded + c]) - 128 : a.data[r * a.k_padded + c];
            ASSERT_EQ(v, 0);
          }
        }
      }
    }
  }
}

TEST(Qgemm, MismatchedOperandsAreRefusedNotComputed) {
  const int m = 2, k = 16, n = 8;
  const std::vector<std::int8_t> w = testing::random_s8(n * k, 1);
  const std::vector<float> s(n, 1.0f), x = testing::random_floats(m * 24, 2);
  const Isa isa = detect_isa_support().best();
  AlignedBuffer packed(packed_qweights_bytes(isa, n, k)), act(qactivations_bytes(m, 24)),
      scratch(qgemm_scratch_bytes(m, 1));
  const PackedQWeights pw = pack_qweights(isa, w.data(), s.data(), nullptr, n, k, packed.ptr);
  const QActivations wrong_k = quantize_rows(isa, x.data(), m, 24, 24, act.ptr);
  std::vector<float> y(m * n, 42.0f);
  EXPECT_FALSE(qgemm(wrong_k, pw, y.data(), n, Activation::kNone, scratch.ptr, nullptr));
  for (float v : y) EXPECT_EQ(v, 42.0f);
  for (Isa other : testing::runnable_isas()) {
    const QActivations a = quantize_rows(other, x.data(), m, k, 24, act.ptr);
    if (a.offset_u8 != (isa == Isa::kAvxVnni || isa == Isa::kAvx512Vnni)) {
      EXPECT_FALSE(qgemm(a, pw, y.data(), n, Activation::kNone, scratch.ptr, nullptr)) << testing::name(other);
    } else {
      EXPECT_TRUE(qgemm(a, pw, y.data(), n, Activation::kNone, scratch.ptr, nullptr)) << testing::name(other);
    }
  }
}

TEST(Qgemm, Minus128IsStoredAsMinus127OnEveryPath) {
  const int m = 1, k = 4, n = 1;
  const std::int8_t w[4] = {-128, -128, 3, 0};
  const float s[1] = {1.0f}, x[4] = {127.0f, -127.0f, 127.0f, 1.0f};
  for (Isa isa : testing::runnable_isas()) {
    AlignedBuffer packed(packed_qweights_bytes(isa, n, k)), ws(qgemm_scratch_bytes(m, 1) + qactivations_bytes(m, k));
    const PackedQWeights pw = pack_qweights(isa, w, s, nullptr, n, k, packed.ptr);
    const QActivations a = quantize_rows(isa, x, m, k, k, ws.ptr);
    std::int32_t c = 0;
    ASSERT_TRUE(qgemm_s32(a, pw, &c, 1, static_cast<char*>(ws.ptr) + qactivations_bytes(m, k), nullptr));
    EXPECT_EQ(c, 127 * -127 + -127 * -127 + 127 * 3) << testing::name(isa);
  }
}

TEST(Qgemm, NaNInputsQuantiseTheSameOnEveryPath) {
  // Callers reject non-finite inputs first; should one slip through, every path still agrees.
  std::vector<float> x = testing::random_floats(2 * 40, 3);
  // Row 0: NaNs after larger values in the same vector lanes (AVX2: 8 lanes, AVX-512: two accumulators
  // of 16, then a masked tail of 8), where a max that let a NaN through would drop that lane's maximum.
  x[0] = 9.0f;
  x[8] = 8.0f;
  x[5] = std::nanf("");
  x[16] = std::nanf("");
  x[24] = -std::nanf("");
  x[39] = std::nanf("");
  x[47] = -std::nanf("");
  AlignedBuffer ref_buf(qactivations_bytes(2, 40));
  const std::vector<std::int8_t> ref_q = signed_q(quantize_rows(Isa::kScalar, x.data(), 2, 40, 40, ref_buf.ptr));
  EXPECT_EQ(ref_q[5], 0);
  for (Isa isa : testing::runnable_isas()) {
    AlignedBuffer buf(qactivations_bytes(2, 40));
    EXPECT_EQ(signed_q(quantize_rows(isa, x.data(), 2, 40, 40, buf.ptr)), ref_q) << testing::name(isa);
  }
}

TEST(Qgemm, QuantiserSemantics) {
  const float x[4] = {1.0f, -0.5f, 0.25f / 127.0f * 2.0f, 0.0f};
  AlignedBuffer buf(qactivations_bytes(1, 4));
  const QActivations a = quantize_rows(Isa::kScalar, x, 1, 4, 4, buf.ptr);
  EXPECT_FLOAT_EQ(a.scale[0], 1.0f / 127.0f);
  EXPECT_EQ(a.data[0], 127);
  EXPECT_EQ(a.data[1], -64) << "-63.5 rounds half to even";
  EXPECT_EQ(a.data[2], 0) << "0.5 rounds half to even";
  EXPECT_EQ(a.data[3], 0);
  const float zeros[3] = {0, 0, 0};
  const QActivations z = quantize_rows(Isa::kScalar, zeros, 1, 3, 3, buf.ptr);
  EXPECT_EQ(z.scale[0], 0.0f);
}

TEST(Qgemm, Fp32OutputIsBitIdenticalAcrossPathsForEveryActivation) {
  ThreadPool pool(2);
  const std::vector<Isa> isas = testing::runnable_isas();
  for (Activation act : {Activation::kNone, Activation::kRelu, Activation::kGeluTanh, Activation::kSilu}) {
    for (auto [k, n] : {std::pair{67, 45}, std::pair{1536, 70}}) {
      for (int m : {1, 17, 51}) {
        for (const bool with_bias : {true, false}) {  // the epilogue's two branches
          const Problem p = make_problem(m, k, n, 11u + static_cast<unsigned>(act));
          std::vector<float> ref_y;
          for (Isa isa : isas) {
            AlignedBuffer packed(packed_qweights_bytes(isa, n, k));
            const PackedQWeights w =
                pack_qweights(isa, p.w.data(), p.w_scale.data(), with_bias ? p.bias.data() : nullptr, n, k, packed.ptr);
            AlignedBuffer ws(qlinear_workspace_bytes(m, k, 2));
            std::vector<float> y(static_cast<std::size_t>(m) * n);
            qlinear(p.x.data(), m, k, w, y.data(), n, act, ws.ptr, &pool);
            if (isa == Isa::kScalar) {
              ref_y = y;
              // And the scalar path equals the definition in fp64 up to fp32 rounding.
              AlignedBuffer abuf(qactivations_bytes(m, k));
              const QActivations a = quantize_rows(Isa::kScalar, p.x.data(), m, k, k, abuf.ptr);
              const std::vector<std::int8_t> q = signed_q(a);
              std::vector<std::int64_t> c(static_cast<std::size_t>(m) * n);
              ref::gemm_s8s8s32(q.data(), p.w.data(), m, n, k, c.data());
              std::vector<double> want(c.size());
              for (int r = 0; r < m; ++r) {
                for (int j = 0; j < n; ++j) {
                  want[r * n + j] =
                      static_cast<double>(c[r * n + j]) * a.scale[r] * p.w_scale[j] + (with_bias ? p.bias[j] : 0.0);
                }
              }
              ref::activation(act, want.data(), want.size());
              EXPECT_LE(testing::rel_frobenius(y, want), 2e-6) << "activation " << static_cast<int>(act);
            } else {
              ASSERT_EQ(std::memcmp(y.data(), ref_y.data(), sizeof(float) * y.size()), 0)
                  << testing::name(isa) << " act " << static_cast<int>(act) << " m=" << m << " k=" << k
                  << (with_bias ? "" : " without bias");
            }
          }
        }
      }
    }
  }
}

TEST(Qgemm, QlinearOnAPoolGivesTheBytesOfQuantizeRowsThenQgemm) {
  // qlinear on a pool quantises inside the GEMM's job, each thread its share of the rows, when every
  // thread has a chunk of panels (N = 200: several panels on every path; N = 45: one panel on the wide
  // paths, so the quantiser runs first on the calling thread). M from 1 (threads with no rows) to 49, on
  // 2 and 3 threads, with the input rows packed (ldx = k) and strided (ldx = k + 5).
  for (int threads : {2, 3}) {
    ThreadPool pool(threads);
    for (Isa isa : testing::runnable_isas()) {
      for (auto [k, n] : {std::pair{1556, 200}, std::pair{67, 45}}) {
        for (int m : {1, 2, 3, 17, 49}) {
          for (int ldx : {k, k + 5}) {
            const Problem p = make_problem(m, ldx, n, 29u + static_cast<unsigned>(m));  // x is m × ldx
            std::vector<std::int8_t> w8(static_cast<std::size_t>(n) * k);
            for (int j = 0; j < n; ++j) {
              std::memcpy(&w8[static_cast<std::size_t>(j) * k], &p.w[static_cast<std::size_t>(j) * ldx], k);
            }
            AlignedBuffer packed(packed_qweights_bytes(isa, n, k));
            const PackedQWeights w = pack_qweights(isa, w8.data(), p.w_scale.data(), p.bias.data(), n, k, packed.ptr);
            AlignedBuffer ws(qlinear_workspace_bytes(m, k, threads));
            std::vector<float> got(static_cast<std::size_t>(m) * n, -1.0f), want(got.size(), -2.0f);
            ASSERT_TRUE(qlinear(p.x.data(), m, ldx, w, got.data(), n, Activation::kGeluTanh, ws.ptr, &pool));
            AlignedBuffer abuf(qactivations_bytes(m, k));
            const QActivations a = quantize_rows(isa, p.x.data(), m, k, ldx, abuf.ptr);
            AlignedBuffer scratch(qgemm_scratch_bytes(m, threads));
            ASSERT_TRUE(qgemm(a, w, want.data(), n, Activation::kGeluTanh, scratch.ptr, &pool));
            EXPECT_EQ(std::memcmp(got.data(), want.data(), got.size() * sizeof(float)), 0)
                << testing::name(isa) << " threads=" << threads << " m=" << m << " k=" << k << " ldx=" << ldx
                << " n=" << n;
          }
        }
      }
    }
  }
}

TEST(Qgemm, W8A8ErrorAgainstFp64IsMeasured) {
  // The quantisation error the head pays: per-channel int8 weights (absmax / 127) and per-row dynamic
  // int8 activations, against the fp64 product of the unquantised operands. Gaussian data, head shapes.
  const int m = 17, k = 1536, n = 1536;
  const std::vector<float> x = testing::random_floats(static_cast<std::size_t>(m) * k, 5);
  const std::vector<float> wf = testing::random_floats(static_cast<std::size_t>(n) * k, 6, 0.02f);
  std::vector<std::int8_t> wq(wf.size());
  std::vector<float> scale(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    float amax = 0;
    for (int t = 0; t < k; ++t) amax = std::max(amax, std::fabs(wf[j * k + t]));
    scale[j] = amax / 127.0f;
    for (int t = 0; t < k; ++t) wq[j * k + t] = static_cast<std::int8_t>(std::nearbyint(wf[j * k + t] / scale[j]));
  }
  const Isa isa = detect_isa_support().best();
  AlignedBuffer packed(packed_qweights_bytes(isa, n, k));
  const PackedQWeights w = pack_qweights(isa, wq.data(), scale.data(), nullptr, n, k, packed.ptr);
  AlignedBuffer ws(qlinear_workspace_bytes(m, k, 1));
  std::vector<float> y(static_cast<std::size_t>(m) * n);
  qlinear(x.data(), m, k, w, y.data(), n, Activation::kNone, ws.ptr, nullptr);
  std::vector<double> xd(x.begin(), x.end()), wd(wf.begin(), wf.end()), want(y.size());
  ref::linear(xd.data(), wd.data(), nullptr, m, n, k, want.data());
  const double err = testing::rel_frobenius(y, want);
  ::testing::Test::RecordProperty("w8a8_rel_frobenius", std::to_string(err));
  std::printf("W8A8 relative Frobenius error vs fp64 (M=%d K=%d N=%d, Gaussian): %.4f %%\n", m, k, n, 100 * err);
  EXPECT_LT(err, 0.02);
  EXPECT_GT(err, 1e-4) << "an error this small means the test is not quantising";
}

// One test per ISA level this build compiles for its architecture: a level the CPU lacks is reported as
// skipped (ctest and gtest list it), not dropped from the loops above without a word.
class IsaCoverage : public ::testing::TestWithParam<Isa> {};

TEST_P(IsaCoverage, Int8GemmMatchesTheScalarReferenceExactly) {
  const Isa isa = GetParam();
  const std::vector<Isa> runnable = testing::runnable_isas();
  if (std::find(runnable.begin(), runnable.end(), isa) == runnable.end()) {
    GTEST_SKIP() << "this CPU lacks " << testing::name(isa) << ": its kernel paths are not exercised on this machine";
  }
  ThreadPool pool(2);
  expect_exact_s32(isa, 17, 300, 70, 4242, &pool);
}

#if defined(__x86_64__)
INSTANTIATE_TEST_SUITE_P(BuiltForThisArchitecture, IsaCoverage,
                         ::testing::Values(Isa::kScalar, Isa::kAvx2, Isa::kAvxVnni, Isa::kAvx512Vnni),
                         [](const ::testing::TestParamInfo<Isa>& i) { return testing::name(i.param); });
#elif defined(__aarch64__)
INSTANTIATE_TEST_SUITE_P(BuiltForThisArchitecture, IsaCoverage,
                         ::testing::Values(Isa::kScalar, Isa::kNeon, Isa::kNeonDot, Isa::kNeonI8mm),
                         [](const ::testing::TestParamInfo<Isa>& i) { return testing::name(i.param); });
#endif

}  // namespace
}  // namespace pointact::kernels
