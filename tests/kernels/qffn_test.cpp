#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <vector>

#include "kernel_test_util.h"
#include "pointact/kernels/qgemm.h"

namespace pointact::kernels {
namespace {

using testing::AlignedBuffer;

struct Ffn {
  int m, k, hidden, n, ldx, ldh;
  std::vector<float> x;
  std::unique_ptr<AlignedBuffer> p1, p2;
  PackedQWeights w1, w2;
};

// peak_last: the last hidden unit's bias dwarfs every other h, so every row's max |h| lies in the last
// thread's columns and the others quantise with a maximum they did not compute.
Ffn make_ffn(Isa isa, int m, int k, int hidden, int n, unsigned seed, bool peak_last = false) {
  Ffn f{m,
        k,
        hidden,
        n,
        k + 3,
        hidden + 5,
        testing::random_floats(static_cast<std::size_t>(m) * (k + 3), seed),
        std::make_unique<AlignedBuffer>(packed_qweights_bytes(isa, hidden, k)),
        std::make_unique<AlignedBuffer>(packed_qweights_bytes(isa, n, hidden)),
        {},
        {}};
  const std::vector<std::int8_t> w1 = testing::random_s8(static_cast<std::size_t>(hidden) * k, seed + 1);
  const std::vector<std::int8_t> w2 = testing::random_s8(static_cast<std::size_t>(n) * hidden, seed + 2);
  std::vector<float> s1 = testing::random_floats(static_cast<std::size_t>(hidden), seed + 3, 0.01f);
  std::vector<float> s2 = testing::random_floats(static_cast<std::size_t>(n), seed + 4, 0.01f);
  for (auto& s : s1) s = std::fabs(s) + 1e-3f;
  for (auto& s : s2) s = std::fabs(s) + 1e-3f;
  std::vector<float> b1 = testing::random_floats(static_cast<std::size_t>(hidden), seed + 5);
  if (peak_last) b1[static_cast<std::size_t>(hidden) - 1] = 500.0f;
  const std::vector<float> b2 = testing::random_floats(static_cast<std::size_t>(n), seed + 6);
  f.x[0] = 40.0f;  // one row whose scale a single value sets
  f.w1 = pack_qweights(isa, w1.data(), s1.data(), b1.data(), hidden, k, f.p1->ptr);
  f.w2 = pack_qweights(isa, w2.data(), s2.data(), b2.data(), n, hidden, f.p2->ptr);
  return f;
}

TEST(Qffn, GivesTheBytesOfTwoQlinearsOnEveryPathAndPool) {
  // The fused job splits w2 along k at w1's panel boundaries, so the shapes cover: hidden not a multiple of
  // the wide panels (515, 1031, 1100: the last thread's range ends in w2's zero padding of k), N of fewer
  // panels than threads on the wide paths (70 on 3 threads, 45: two qlinears there, fused on the narrow
  // ones), M = 1 (threads without rows), M = 17 and 49 (several row tiles), hidden = 1100 (each thread's k
  // range spans several k blocks and ends in a partial one), and every row's max |h| in the last thread's
  // columns. Inputs and h strided.
  struct Shape {
    int m, k, hidden, n;
    bool peak_last;
  };
  const Shape shapes[] = {{1, 67, 200, 130, false},  {17, 130, 515, 200, true},   {7, 50, 1031, 70, false},
                          {49, 64, 384, 200, false}, {17, 300, 1100, 130, false}, {3, 13, 128, 45, true}};
  for (int threads : {1, 2, 3}) {
    ThreadPool pool(threads);
    for (Isa isa : testing::runnable_isas()) {
      for (const Shape& s : shapes) {
        Ffn f = make_ffn(isa, s.m, s.k, s.hidden, s.n, 71u + static_cast<unsigned>(s.hidden), s.peak_last);
        // Any panel width is at most 64: above that, both GEMMs have a panel per thread on 2 threads.
        if (threads == 2 && s.hidden > 64 && s.n > 64) {
          EXPECT_TRUE(qffn_fuses(f.w1, f.w2, threads));
        }
        if (threads == 1) {
          EXPECT_FALSE(qffn_fuses(f.w1, f.w2, threads));
        }
        std::vector<float> h_got(static_cast<std::size_t>(s.m) * f.ldh, -1.0f), h_want(h_got.size(), -1.0f);
        std::vector<float> y_got(static_cast<std::size_t>(s.m) * s.n, -1.0f), y_want(y_got.size(), -2.0f);
        AlignedBuffer ws(qffn_workspace_bytes(isa, s.m, s.k, s.hidden, s.n, threads));
        ASSERT_TRUE(qffn(f.x.data(), s.m, f.ldx, f.w1, Activation::kGeluTanh, f.w2, h_got.data(), f.ldh, y_got.data(),
                         s.n, ws.ptr, &pool));
        AlignedBuffer ws2(qlinear_workspace_bytes(s.m, s.k > s.hidden ? s.k : s.hidden, threads));
        ASSERT_TRUE(qlinear(f.x.data(), s.m, f.ldx, f.w1, h_want.data(), f.ldh, Activation::kGeluTanh, ws2.ptr, &pool));
        ASSERT_TRUE(qlinear(h_want.data(), s.m, f.ldh, f.w2, y_want.data(), s.n, Activation::kNone, ws2.ptr, &pool));
        const std::string where = std::string(testing::name(isa)) + " threads=" + std::to_string(threads) +
                                  " m=" + std::to_string(s.m) + " hidden=" + std::to_string(s.hidden) +
                                  " n=" + std::to_string(s.n);
        EXPECT_EQ(std::memcmp(h_got.data(), h_want.data(), h_got.size() * sizeof(float)), 0) << where;
        EXPECT_EQ(std::memcmp(y_got.data(), y_want.data(), y_got.size() * sizeof(float)), 0) << where;
      }
    }
  }
}

TEST(Qffn, RefusesWeightsThatDoNotChain) {
  const Isa isa = detect_isa_support().best();
  Ffn a = make_ffn(isa, 4, 32, 64, 16, 3);
  Ffn b = make_ffn(isa, 4, 32, 48, 16, 4);  // b.w2 takes 48 inputs, a.w1 gives 64
  ThreadPool pool(2);
  std::vector<float> h(static_cast<std::size_t>(4) * a.ldh), y(static_cast<std::size_t>(4) * 16, 7.0f);
  AlignedBuffer ws(qffn_workspace_bytes(isa, 4, 32, 64, 16, 2));
  EXPECT_FALSE(qffn(a.x.data(), 4, a.ldx, a.w1, Activation::kNone, b.w2, h.data(), a.ldh, y.data(), 16, ws.ptr, &pool));
  for (float v : y) EXPECT_EQ(v, 7.0f);
}

}  // namespace
}  // namespace pointact::kernels
