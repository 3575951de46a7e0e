#include "pointact/kernels/ops.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "kernel_test_util.h"
#include "pointact/kernels/ops_ref.h"

namespace pointact::kernels {
namespace {

template <class F>
std::vector<double> to_double(const std::vector<F>& v) {
  return std::vector<double>(v.begin(), v.end());
}

TEST(Ops, LayerNormWithAndWithoutAffine) {
  for (int n : {1, 7, 1536, 2048}) {
    const int m = 3;
    std::vector<float> x = testing::random_floats(m * n, n, 3.0f);
    for (auto& v : x) v += 5.0f;  // a large mean stresses the variance computation
    const std::vector<float> g = testing::random_floats(n, 1), b = testing::random_floats(n, 2);
    for (bool affine : {false, true}) {
      for (float eps : {1e-6f, 1e-5f}) {
        std::vector<float> y(m * n);
        layer_norm(x.data(), m, n, n, affine ? g.data() : nullptr, affine ? b.data() : nullptr, eps, y.data(), n);
        std::vector<double> want(y.size());
        const auto gd = to_double(g), bd = to_double(b);
        ref::layer_norm(to_double(x).data(), m, n, affine ? gd.data() : nullptr, affine ? bd.data() : nullptr, eps,
                        want.data());
        if (n == 1) {
          for (std::size_t i = 0; i < y.size(); ++i) EXPECT_NEAR(y[i], want[i], 1e-5);
        } else {
          EXPECT_LE(testing::rel_frobenius(y, want), 1e-5) << n << " affine " << affine;
        }
      }
    }
  }
}

TEST(Ops, RmsNormMatchesFp64Reference) {
  for (int n : {1, 7, 64, 1024}) {
    const int m = 3;
    std::vector<float> x = testing::random_floats(m * n, n, 3.0f);
    for (auto& v : x) v += 2.0f;  // RMS, not variance: a mean must not be removed
    for (float eps : {1e-6f, 1e-2f}) {
      std::vector<float> y(static_cast<std::size_t>(m) * n);
      rms_norm(x.data(), m, n, n, eps, y.data(), n);
      std::vector<double> want(y.size());
      ref::rms_norm(to_double(x).data(), m, n, eps, want.data());
      EXPECT_LE(testing::rel_frobenius(y, want), 1e-6) << n << " eps " << eps;
    }
  }
}

TEST(Ops, NormsAreBitIdenticalOnEveryIsaAndOverStridedRows) {
  // Each ISA's compilation of layer_norm / rms_norm gives the portable one's bits: lengths below, at
  // and past the 16 lanes, a tail, strided rows, a constant row (zero variance), with and without affine.
  for (int n : {1, 7, 16, 17, 1536, 2053}) {
    const int m = 4, ld = n + 3;
    std::vector<float> x = testing::random_floats(static_cast<std::size_t>(m) * ld, n + 7, 3.0f);
    for (int c = 0; c < n; ++c) x[static_cast<std::size_t>(2) * ld + c] = -0.0f;  // a constant row
    const std::vector<float> g = testing::random_floats(n, 1), b = testing::random_floats(n, 2);
    for (int affine = 0; affine < 4; ++affine) {  // none, gamma alone, gamma and beta, beta alone
      const float* gp = affine == 1 || affine == 2 ? g.data() : nullptr;
      const float* bp = affine >= 2 ? b.data() : nullptr;
      std::vector<float> want_ln(static_cast<std::size_t>(m) * ld, 7.0f), want_rms(want_ln);
      layer_norm(x.data(), m, n, ld, gp, bp, 1e-5f, want_ln.data(), ld, Isa::kScalar);
      rms_norm(x.data(), m, n, ld, 1e-6f, want_rms.data(), ld, Isa::kScalar);
      for (Isa isa : testing::runnable_isas()) {
        std::vector<float> ln(want_ln.size(), 7.0f), rms(ln);
        layer_norm(x.data(), m, n, ld, gp, bp, 1e-5f, ln.data(), ld, isa);
        rms_norm(x.data(), m, n, ld, 1e-6f, rms.data(), ld, isa);
        EXPECT_EQ(std::memcmp(ln.data(), want_ln.data(), sizeof(float) * ln.size()), 0)
            << "layer_norm " << testing::name(isa) << " n=" << n << " affine " << affine;
        EXPECT_EQ(std::memcmp(rms.data(), want_rms.data(), sizeof(float) * rms.size()), 0)
            << "rms_norm " << testing::name(isa) << " n=" << n;
      }
      for (int c = n; c < ld; ++c) EXPECT_EQ(want_ln[c], 7.0f) << "wrote past the row";
    }
  }
}

TEST(Ops, AdaLnModulate) {
  const int m = 4, n = 33;
  std::vector<float> x = testing::random_floats(m * n, 1);
  const std::vector<float> x0 = x, scale = testing::random_floats(n, 2), shift = testing::random_floats(n, 3);
  adaln_modulate(x.data(), m, n, n, scale.data(), shift.data());
  for (int r = 0; r < m; ++r) {
    for (int c = 0; c < n; ++c) {
      EXPECT_NEAR(x[r * n + c], static_cast<double>(x0[r * n + c]) * (1.0 + scale[c]) + shift[c], 1e-5);
    }
  }
}

TEST(Ops, ActivationsMatchFp64) {
  std::vector<float> x;
  for (float v = -20.0f; v <= 20.0f; v += 0.001953125f) x.push_back(v);
  x.push_back(-90.0f);
  x.push_back(90.0f);
  for (Activation act : {Activation::kRelu, Activation::kGeluTanh, Activation::kSilu}) {
    std::vector<float> y = x;
    apply_activation(act, y.data(), y.size());
    std::vector<double> want = to_double(x);
    ref::activation(act, want.data(), want.size());
    double worst = 0;
    for (std::size_t i = 0; i < y.size(); ++i) {
      worst = std::max(worst, std::fabs(y[i] - want[i]) / std::max(1.0, std::fabs(want[i])));
    }
    EXPECT_LE(worst, 1e-6) << "activation " << static_cast<int>(act);
  }
}

TEST(Ops, SoftmaxMatchesFp64AndSumsToOne) {
  for (int n : {1, 5, 122, 1024}) {
    std::vector<float> x = testing::random_floats(3 * n, n, 8.0f);
    std::vector<double> want = to_double(x);
    softmax(x.data(), 3, n, n);
    ref::softmax(want.data(), 3, n);
    EXPECT_LE(testing::rel_frobenius(x, want), 2e-6) << n;
    double sum = 0;
    for (int c = 0; c < n; ++c) sum += x[c];
    EXPECT_NEAR(sum, 1.0, 1e-5);
  }
}

TEST(Ops, ResidualAdds) {
  std::vector<float> y = {1, 2, 3, 4}, x = {10, 20, 30, 40};
  add_inplace(y.data(), x.data(), 4);
  EXPECT_EQ(y, (std::vector<float>{11, 22, 33, 44}));
  const std::vector<float> gate = {0.5f, -1.0f};
  add_gated_inplace(y.data(), 2, 2, 2, x.data(), 2, gate.data());
  EXPECT_EQ(y, (std::vector<float>{16, 2, 48, 4}));
}

TEST(Ops, Bf16ConversionRoundsToNearestEven) {
  const float in[] = {1.0f,
                      -2.5f,
                      1.00390625f /* halfway, rounds down to even */,
                      1.01171875f /* halfway up */,
                      3.4e38f,
                      std::numeric_limits<float>::infinity(),
                      std::nanf("")};
  std::uint16_t b[7];
  f32_to_bf16(in, b, 7);
  float out[7];
  bf16_to_f32(b, out, 7);
  EXPECT_EQ(out[0], 1.0f);
  EXPECT_EQ(out[1], -2.5f);
  EXPECT_EQ(out[2], 1.0f);
  EXPECT_EQ(out[3], 1.015625f);
  EXPECT_TRUE(std::isinf(out[4]) || out[4] > 3.3e38f);
  EXPECT_TRUE(std::isinf(out[5]));
  EXPECT_TRUE(std::isnan(out[6]));
}

TEST(Ops, F16RoundTripsEveryHalfValue) {
  std::vector<std::uint16_t> all(65536);
  for (int i = 0; i < 65536; ++i) all[i] = static_cast<std::uint16_t>(i);
  std::vector<float> f(65536);
  f16_to_f32(all.data(), f.data(), all.size());
  std::vector<std::uint16_t> back(65536);
  f32_to_f16(f.data(), back.data(), f.size());
  for (int i = 0; i < 65536; ++i) {
    const bool nan = (i & 0x7C00) == 0x7C00 && (i & 0x3FF) != 0;
    if (nan) {
      EXPECT_TRUE(std::isnan(f[i]));
      EXPECT_EQ(back[i] & 0x7C00, 0x7C00);
      continue;
    }
    ASSERT_EQ(back[i], all[i]) << std::hex << i;
  }
  // Known values and rounding.
  EXPECT_EQ(f[0x3C00], 1.0f);
  EXPECT_EQ(f[0x0001], std::ldexp(1.0f, -24));
  const float r[] = {65519.0f, 65520.0f, 1.0f + std::ldexp(1.0f, -11) /* halfway → even */};
  std::uint16_t h[3];
  f32_to_f16(r, h, 3);
  EXPECT_EQ(h[0], 0x7BFF);
  EXPECT_EQ(h[1], 0x7C00);
  EXPECT_EQ(h[2], 0x3C00);
}

}  // namespace
}  // namespace pointact::kernels
