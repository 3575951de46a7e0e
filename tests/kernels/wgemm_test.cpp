#include "pointact/kernels/wgemm.h"

#include <gtest/gtest.h>

#include "kernel_test_util.h"
#include "pointact/kernels/ops_ref.h"

namespace pointact::kernels {
namespace {

using testing::AlignedBuffer;

TEST(Wgemm, MatchesFp64ReferenceOnEveryPath) {
  ThreadPool pool(2);
  const std::pair<int, int> kns[] = {{1, 1}, {1, 37}, {3, 5}, {13, 29}, {67, 45}, {515, 70}, {1536, 33}, {6144, 21}};
  for (Isa isa : testing::runnable_isas()) {
    for (auto [k, n] : kns) {
      for (int m : {1, 2, 3, 6, 17, 49, 64}) {  // every row tile size, and several tiles
        const std::vector<float> x = testing::random_floats(static_cast<std::size_t>(m) * k, m + k);
        const std::vector<std::int8_t> wq = testing::random_s8(static_cast<std::size_t>(n) * k, n);
        std::vector<float> scale = testing::random_floats(n, 3, 0.01f), bias = testing::random_floats(n, 4);
        for (auto& s : scale) s = std::fabs(s) + 1e-3f;
        for (Activation act : {Activation::kNone, Activation::kSilu}) {
          AlignedBuffer packed(packed_wweights_bytes(isa, n, k));
          const PackedWWeights w = pack_wweights(isa, wq.data(), scale.data(), bias.data(), n, k, packed.ptr);
          std::vector<float> y(static_cast<std::size_t>(m) * n);
          wgemm(x.data(), m, k, w, y.data(), n, act, m % 2 ? &pool : nullptr);
          std::vector<double> xd(x.begin(), x.end()), wd(wq.size()), bd(bias.begin(), bias.end());
          for (int j = 0; j < n; ++j) {
            for (int t = 0; t < k; ++t) wd[j * k + t] = wq[j * k + t] * static_cast<double>(scale[j]);
          }
          std::vector<double> want(y.size());
          ref::linear(xd.data(), wd.data(), bd.data(), m, n, k, want.data());
          ref::activation(act, want.data(), want.size());
          EXPECT_LE(testing::rel_frobenius(y, want), testing::fp32_tolerance(k))
              << testing::name(isa) << " m=" << m << " k=" << k << " n=" << n;
        }
      }
    }
  }
}

TEST(Wgemm, NoBiasMeansZeroBias) {
  const Isa isa = detect_isa_support().best();
  const int m = 2, k = 9, n = 5;
  const std::vector<float> x = testing::random_floats(m * k, 1);
  const std::vector<std::int8_t> wq = testing::random_s8(n * k, 2);
  const std::vector<float> scale(n, 0.5f), zero(n, 0.0f);
  AlignedBuffer a(packed_wweights_bytes(isa, n, k)), b(packed_wweights_bytes(isa, n, k));
  std::vector<float> y1(m * n), y2(m * n);
  wgemm(x.data(), m, k, pack_wweights(isa, wq.data(), scale.data(), nullptr, n, k, a.ptr), y1.data(), n,
        Activation::kNone, nullptr);
  wgemm(x.data(), m, k, pack_wweights(isa, wq.data(), scale.data(), zero.data(), n, k, b.ptr), y2.data(), n,
        Activation::kNone, nullptr);
  EXPECT_EQ(y1, y2);
}

}  // namespace
}  // namespace pointact::kernels
