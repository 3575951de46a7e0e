// apply_same_input (models/src/linear.h): a second W8A8 linear of the same input runs on the rows the first
// one quantised, and gives the bytes apply() gives; any other pair falls back to apply().
#include "linear.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <vector>

#include "pointact/kernels/isa.h"

namespace pointact::models {
namespace {

struct Packed {
  AlignedBytes buf;
  Linear l;
};

Packed w8a8(kernels::Isa isa, int out, int in, int seed) {
  std::vector<std::int8_t> w(static_cast<std::size_t>(out) * in);
  std::vector<float> scale(out), bias(out);
  for (std::size_t i = 0; i < w.size(); ++i)
    w[i] = static_cast<std::int8_t>(static_cast<int>((i * 37 + seed) % 255) - 127);
  for (int o = 0; o < out; ++o) scale[o] = 0.001f * static_cast<float>(1 + (o + seed) % 7), bias[o] = 0.01f * o;
  Packed p;
  p.buf = aligned_bytes(kernels::packed_qweights_bytes(isa, out, in));
  p.l.kind = Kind::kW8A8;
  p.l.in = in;
  p.l.out = out;
  p.l.qw = kernels::pack_qweights(isa, w.data(), scale.data(), bias.data(), out, in, p.buf.get());
  return p;
}

Packed fp32(kernels::Isa isa, int out, int in) {
  std::vector<float> w(static_cast<std::size_t>(out) * in), bias(out, 0.5f);
  for (std::size_t i = 0; i < w.size(); ++i) w[i] = 0.01f * static_cast<float>(static_cast<int>(i % 13) - 6);
  Packed p;
  p.buf = aligned_bytes(kernels::packed_sweights_bytes(isa, out, in));
  p.l.kind = Kind::kF32;
  p.l.in = in;
  p.l.out = out;
  p.l.w = kernels::pack_sweights(isa, w.data(), bias.data(), out, in, p.buf.get());
  return p;
}

TEST(Linear, ASecondW8A8LinearOfTheSameInputRunsOnTheFirstOnesQuantisedRows) {
  const kernels::Isa isa = kernels::detect_isa_support().best();
  constexpr int kM = 17, kIn = 96, kOut = 80;
  const Packed q = w8a8(isa, kOut, kIn, 1), k = w8a8(isa, kOut, kIn, 2);
  std::vector<float> x(static_cast<std::size_t>(kM) * kIn);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = 0.05f * static_cast<float>(static_cast<int>(i % 41) - 20);
  for (const int threads : {1, 2}) {
    kernels::ThreadPool pool(threads);
    AlignedBytes qws = aligned_bytes(kernels::qlinear_workspace_bytes(kM, kIn, threads));
    std::vector<float> yq(static_cast<std::size_t>(kM) * kOut), yk(yq.size()), expect(yq.size());
    ASSERT_TRUE(apply(k.l, x.data(), kM, kIn, expect.data(), kOut, kernels::Activation::kNone, qws.get(), &pool));
    ASSERT_TRUE(apply(q.l, x.data(), kM, kIn, yq.data(), kOut, kernels::Activation::kNone, qws.get(), &pool));
    // x changes after q ran: k still sees the rows q quantised, so it did not quantise again.
    std::vector<float> changed(x.size(), 3.0f);
    ASSERT_TRUE(apply_same_input(k.l, q.l, changed.data(), kM, kIn, yk.data(), kOut, kernels::Activation::kNone,
                                 qws.get(), &pool));
    EXPECT_EQ(std::memcmp(yk.data(), expect.data(), yk.size() * sizeof(float)), 0) << threads << " thread(s)";
  }
}

TEST(Linear, ApplySameInputFallsBackToApplyWhenThePairIsNotTwoW8A8LinearsOfOneWidth) {
  const kernels::Isa isa = kernels::detect_isa_support().best();
  constexpr int kM = 5, kIn = 64, kOut = 48;
  const Packed a = w8a8(isa, kOut, kIn, 3), f = fp32(isa, kOut, kIn), wide = w8a8(isa, kOut, 2 * kIn, 4);
  std::vector<float> x(static_cast<std::size_t>(kM) * kIn, 0.25f);
  AlignedBytes qws = aligned_bytes(kernels::qlinear_workspace_bytes(kM, 2 * kIn, 1));
  std::vector<float> y(static_cast<std::size_t>(kM) * kOut), expect(y.size());
  // After an fp32 linear (which quantised nothing): a plain apply() of the W8A8 one.
  ASSERT_TRUE(apply(a.l, x.data(), kM, kIn, expect.data(), kOut, kernels::Activation::kNone, qws.get(), nullptr));
  std::memset(qws.get(), 0x55, kernels::qlinear_workspace_bytes(kM, 2 * kIn, 1));
  ASSERT_TRUE(
      apply_same_input(a.l, f.l, x.data(), kM, kIn, y.data(), kOut, kernels::Activation::kNone, qws.get(), nullptr));
  EXPECT_EQ(std::memcmp(y.data(), expect.data(), y.size() * sizeof(float)), 0);
  // After a W8A8 linear of another input width: the same.
  std::memset(qws.get(), 0x55, kernels::qlinear_workspace_bytes(kM, 2 * kIn, 1));
  ASSERT_TRUE(
      apply_same_input(a.l, wide.l, x.data(), kM, kIn, y.data(), kOut, kernels::Activation::kNone, qws.get(), nullptr));
  EXPECT_EQ(std::memcmp(y.data(), expect.data(), y.size() * sizeof(float)), 0);
  // After a W8A8 linear packed for another ISA (its rows are in another activation format): the same.
  if (isa != kernels::Isa::kScalar) {
    const Packed other = w8a8(kernels::Isa::kScalar, kOut, kIn, 5);
    std::memset(qws.get(), 0x55, kernels::qlinear_workspace_bytes(kM, 2 * kIn, 1));
    ASSERT_TRUE(apply_same_input(a.l, other.l, x.data(), kM, kIn, y.data(), kOut, kernels::Activation::kNone, qws.get(),
                                 nullptr));
    EXPECT_EQ(std::memcmp(y.data(), expect.data(), y.size() * sizeof(float)), 0);
  }
  // An fp32 linear after a W8A8 one: apply() too.
  std::vector<float> yf(y.size()), expect_f(y.size());
  ASSERT_TRUE(apply(f.l, x.data(), kM, kIn, expect_f.data(), kOut, kernels::Activation::kNone, qws.get(), nullptr));
  ASSERT_TRUE(
      apply_same_input(f.l, a.l, x.data(), kM, kIn, yf.data(), kOut, kernels::Activation::kNone, qws.get(), nullptr));
  EXPECT_EQ(std::memcmp(yf.data(), expect_f.data(), yf.size() * sizeof(float)), 0);
}

}  // namespace
}  // namespace pointact::models
