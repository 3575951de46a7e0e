#include "pointact/kernels/sgemm.h"

#include <gtest/gtest.h>

#include "kernel_test_util.h"
#include "pointact/kernels/ops_ref.h"

namespace pointact::kernels {
namespace {

using testing::AlignedBuffer;

TEST(Sgemm, MatchesFp64ReferenceOnEveryPath) {
  ThreadPool pool(2);
  const std::pair<int, int> kns[] = {{1, 1}, {1, 37}, {3, 5}, {13, 29}, {67, 45}, {257, 70}, {1536, 33}, {6144, 21}};
  for (Isa isa : testing::runnable_isas()) {
    for (auto [k, n] : kns) {
      for (int m : {1, 3, 17, 49, 64, 70}) {
        const std::vector<float> x = testing::random_floats(static_cast<std::size_t>(m) * k, m * 3 + k);
        const std::vector<float> wf = testing::random_floats(static_cast<std::size_t>(n) * k, n + 1, 0.05f);
        const std::vector<float> bias = testing::random_floats(n, 9);
        for (Activation act : {Activation::kNone, Activation::kGeluTanh}) {
          AlignedBuffer packed(packed_sweights_bytes(isa, n, k));
          const PackedSWeights w = pack_sweights(isa, wf.data(), bias.data(), n, k, packed.ptr);
          std::vector<float> y(static_cast<std::size_t>(m) * n);
          sgemm(x.data(), m, k, w, y.data(), n, act, m % 2 ? nullptr : &pool);
          std::vector<double> xd(x.begin(), x.end()), wd(wf.begin(), wf.end()), bd(bias.begin(), bias.end());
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

TEST(Sgemm, StridedInputAndOutput) {
  const Isa isa = detect_isa_support().best();
  const int m = 5, k = 40, n = 19, ldx = 47, ldy = 23;
  const std::vector<float> x = testing::random_floats(m * ldx, 1);
  const std::vector<float> wf = testing::random_floats(n * k, 2);
  AlignedBuffer packed(packed_sweights_bytes(isa, n, k));
  const PackedSWeights w = pack_sweights(isa, wf.data(), nullptr, n, k, packed.ptr);
  std::vector<float> y(m * ldy, 123.0f);
  sgemm(x.data(), m, ldx, w, y.data(), ldy, Activation::kNone, nullptr);
  for (int r = 0; r < m; ++r) {
    for (int j = 0; j < n; ++j) {
      double s = 0;
      for (int t = 0; t < k; ++t) s += static_cast<double>(x[r * ldx + t]) * wf[j * k + t];
      EXPECT_NEAR(y[r * ldy + j], s, 1e-4);
    }
    for (int j = n; j < ldy; ++j) EXPECT_EQ(y[r * ldy + j], 123.0f) << "wrote outside its columns";
  }
}

}  // namespace
}  // namespace pointact::kernels
