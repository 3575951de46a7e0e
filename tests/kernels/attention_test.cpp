#include "pointact/kernels/attention.h"

#include <gtest/gtest.h>

#include <cstring>
#include <limits>

#include "kernel_test_util.h"
#include "pointact/kernels/ops_ref.h"

namespace pointact::kernels {
namespace {

// Outputs start as NaN, so a path that read an output before writing it (the first key block must
// start from zero) cannot pass.
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

TEST(Attention, MatchesFp64ReferenceWithAndWithoutMask) {
  ThreadPool pool(2);
  for (int head_dim : {48, 64, 17, 112}) {
    for (int nq : {1, 17, 51, 64}) {
      for (int nk : {1, 17, 122, 1024}) {
        const int heads = 3, width = heads * head_dim;
        const auto q = testing::random_floats(static_cast<std::size_t>(nq) * width, nq + head_dim);
        const auto k = testing::random_floats(static_cast<std::size_t>(nk) * width, nk + 1);
        const auto v = testing::random_floats(static_cast<std::size_t>(nk) * width, nk + 2);
        std::vector<std::uint8_t> mask(static_cast<std::size_t>(nk));
        for (int t = 0; t < nk; ++t) mask[t] = (t * 7 + 3) % 5 != 0;
        mask[0] = 1;
        for (const std::uint8_t* m :
             {static_cast<const std::uint8_t*>(nullptr), static_cast<const std::uint8_t*>(mask.data())}) {
          AttentionShape s{nq, nk, heads, head_dim, width, width, width, width};
          std::vector<float> out(static_cast<std::size_t>(nq) * width, kNaN), scratch(attention_scratch_floats(s) * 2);
          const float scale = 1.0f / std::sqrt(static_cast<float>(head_dim));
          ASSERT_TRUE(attention(s, q.data(), k.data(), v.data(), m, scale, out.data(), scratch.data(), &pool));
          std::vector<double> want(out.size());
          const std::vector<double> qd(q.begin(), q.end()), kd(k.begin(), k.end()), vd(v.begin(), v.end());
          ref::attention(qd.data(), kd.data(), vd.data(), m, nq, nk, heads, head_dim, scale, want.data());
          EXPECT_LE(testing::rel_frobenius(out, want), 2e-6)
              << "dh=" << head_dim << " nq=" << nq << " nk=" << nk << " mask=" << (m != nullptr);
        }
      }
    }
  }
}

TEST(Attention, OutputIsBitIdenticalOnEveryIsaBuild) {
  // The per-head routine is compiled once per ISA (wider vectors, same operations in the same order):
  // every build must give the same bits, including head_dim tails (112: 64 columns, then 48) and key
  // counts off the 64-key block.
  ThreadPool pool(2);
  for (int head_dim : {48, 64, 17, 112}) {
    for (int nk : {1, 17, 65, 122}) {
      const int nq = 17, heads = 2, width = heads * head_dim;
      const auto q = testing::random_floats(static_cast<std::size_t>(nq) * width, 3);
      const auto k = testing::random_floats(static_cast<std::size_t>(nk) * width, 4);
      const auto v = testing::random_floats(static_cast<std::size_t>(nk) * width, 5);
      std::vector<std::uint8_t> mask(static_cast<std::size_t>(nk));
      for (int t = 0; t < nk; ++t) mask[t] = t % 3 != 1;
      AttentionShape s{nq, nk, heads, head_dim, width, width, width, width};
      std::vector<float> ref_out;
      for (Isa isa : testing::runnable_isas()) {
        std::vector<float> out(static_cast<std::size_t>(nq) * width, kNaN), scratch(attention_scratch_floats(s) * 2);
        ASSERT_TRUE(
            attention(s, q.data(), k.data(), v.data(), mask.data(), 0.2f, out.data(), scratch.data(), &pool, isa));
        if (ref_out.empty()) {
          ref_out = out;
        } else {
          EXPECT_EQ(std::memcmp(out.data(), ref_out.data(), sizeof(float) * out.size()), 0)
              << testing::name(isa) << " dh=" << head_dim << " nk=" << nk;
        }
      }
    }
  }
}

// Grouped-query attention (π0.5: 8 query heads share 1 KV head): the same as multi-head attention over
// K and V with each KV head repeated for its group, and the same bits for every thread count and ISA
// (the group's rows are split over the pool).
TEST(Attention, GroupedQueryMatchesRepeatedKvAndIsSplitInvariant) {
  for (int kv : {1, 2}) {
    for (int nk : {1, 65, 300}) {
      const int heads = 8, dh = 32, nq = 10, width = heads * dh, kv_width = kv * dh;
      const auto q = testing::random_floats(static_cast<std::size_t>(nq) * width, 11);
      const auto k = testing::random_floats(static_cast<std::size_t>(nk) * kv_width, 12);
      const auto v = testing::random_floats(static_cast<std::size_t>(nk) * kv_width, 13);
      std::vector<std::uint8_t> mask(static_cast<std::size_t>(nk));
      for (int t = 0; t < nk; ++t) mask[t] = t % 4 != 2;
      AttentionShape s{nq, nk, heads, dh, width, kv_width, kv_width, width, kv};
      // The reference: K and V with KV head h / (heads / kv) copied into every query head's columns.
      std::vector<double> qd(q.begin(), q.end()), kd(static_cast<std::size_t>(nk) * width),
          vd(static_cast<std::size_t>(nk) * width), want(static_cast<std::size_t>(nq) * width);
      for (int t = 0; t < nk; ++t) {
        for (int h = 0; h < heads; ++h) {
          for (int d = 0; d < dh; ++d) {
            const std::size_t src = static_cast<std::size_t>(t) * kv_width + (h / (heads / kv)) * dh + d;
            kd[static_cast<std::size_t>(t) * width + h * dh + d] = k[src];
            vd[static_cast<std::size_t>(t) * width + h * dh + d] = v[src];
          }
        }
      }
      ref::attention(qd.data(), kd.data(), vd.data(), mask.data(), nq, nk, heads, dh, 0.25, want.data());
      std::vector<float> first;
      for (int threads : {1, 2, 3}) {
        ThreadPool pool(threads);
        for (Isa isa : testing::runnable_isas()) {
          std::vector<float> out(static_cast<std::size_t>(nq) * width, kNaN),
              scratch(attention_scratch_floats(s) * threads);
          ASSERT_TRUE(
              attention(s, q.data(), k.data(), v.data(), mask.data(), 0.25f, out.data(), scratch.data(), &pool, isa));
          EXPECT_LE(testing::rel_frobenius(out, want), 2e-6) << "kv=" << kv << " nk=" << nk;
          if (first.empty()) {
            first = out;
          } else {
            EXPECT_EQ(std::memcmp(out.data(), first.data(), sizeof(float) * out.size()), 0)
                << "threads=" << threads << " " << testing::name(isa) << " kv=" << kv << " nk=" << nk;
          }
        }
      }
    }
  }
}

// K given transposed (π0.5's cached prefix): the same bits as attention() for every shape, mask and ISA.
TEST(Attention, TransposedKeysGiveTheSameBits) {
  ThreadPool pool(2);
  // head_dim 24, 17 and 4: the attention's own transposition goes eight dimensions at a time with a tail,
  // and below eight dimensions by its tail alone; the caller's layout here is built element by element.
  for (int dh : {24, 17, 4}) {
    for (int kv : {1, 2, 4}) {
      for (int nk : {1, 31, 33, 130}) {
        const int heads = 4, nq = 7, width = heads * dh, kv_width = kv * dh;
        const auto q = testing::random_floats(static_cast<std::size_t>(nq) * width, 21);
        const auto k = testing::random_floats(static_cast<std::size_t>(nk) * kv_width, 22);
        const auto v = testing::random_floats(static_cast<std::size_t>(nk) * kv_width, 23);
        std::vector<std::uint8_t> mask(static_cast<std::size_t>(nk));
        for (int t = 0; t < nk; ++t) mask[t] = t % 5 != 3;
        const int blocks = attention_kt_blocks(nk) + 1;  // any capacity from the minimum up
        std::vector<float> kt(static_cast<std::size_t>(kv) * blocks * 32 * dh, 0.0f);
        for (int t = 0; t < nk; ++t) {
          for (int c = 0; c < kv_width; ++c) {
            kt[attention_kt_index(dh, blocks, c / dh, t, c % dh)] = k[static_cast<std::size_t>(t) * kv_width + c];
          }
        }
        AttentionShape s{nq, nk, heads, dh, width, kv_width, kv_width, width, kv};
        for (Isa isa : testing::runnable_isas()) {
          std::vector<float> a(static_cast<std::size_t>(nq) * width), b(a.size()),
              scratch(attention_scratch_floats(s) * 2);
          ASSERT_TRUE(
              attention(s, q.data(), k.data(), v.data(), mask.data(), 0.3f, a.data(), scratch.data(), &pool, isa));
          ASSERT_TRUE(attention_kt(s, q.data(), kt.data(), blocks, v.data(), mask.data(), 0.3f, b.data(),
                                   scratch.data(), &pool, isa));
          EXPECT_EQ(std::memcmp(a.data(), b.data(), sizeof(float) * a.size()), 0)
              << testing::name(isa) << " dh=" << dh << " kv=" << kv << " nk=" << nk;
        }
        std::vector<float> o(static_cast<std::size_t>(nq) * width), scratch(attention_scratch_floats(s));
        EXPECT_FALSE(attention_kt(s, q.data(), kt.data(), attention_kt_blocks(nk) - 1, v.data(), nullptr, 0.3f,
                                  o.data(), scratch.data(), nullptr));
      }
    }
  }
}

TEST(Attention, CompactedKeysWithoutAMaskGiveTheMaskedBits) {
  // The GR00T head's cross blocks: the attended keys alone, compacted in order, with no mask, give
  // attention()'s bits over all the keys with the mask, on every ISA.
  ThreadPool pool(2);
  for (int dh : {48, 17, 4}) {
    for (int kv : {1, 4}) {
      for (int nk : {1, 7, 8, 31, 33, 122}) {
        const int heads = 4, nq = 17, width = heads * dh, kv_width = kv * dh;
        const auto q = testing::random_floats(static_cast<std::size_t>(nq) * width, 31);
        const auto k = testing::random_floats(static_cast<std::size_t>(nk) * kv_width, 32);
        const auto v = testing::random_floats(static_cast<std::size_t>(nk) * kv_width, 33);
        std::vector<std::uint8_t> mask(static_cast<std::size_t>(nk));
        std::vector<float> kc, vc;
        for (int t = 0; t < nk; ++t) {
          mask[t] = nk == 1 || t % 3 != 1;
          if (mask[t] == 0) continue;
          kc.insert(kc.end(), k.begin() + static_cast<std::ptrdiff_t>(t) * kv_width,
                    k.begin() + static_cast<std::ptrdiff_t>(t + 1) * kv_width);
          vc.insert(vc.end(), v.begin() + static_cast<std::ptrdiff_t>(t) * kv_width,
                    v.begin() + static_cast<std::ptrdiff_t>(t + 1) * kv_width);
        }
        const int na = static_cast<int>(kc.size()) / kv_width;
        ASSERT_LT(na, nk > 1 ? nk : 2) << "the mask should drop keys";
        const AttentionShape s{nq, nk, heads, dh, width, kv_width, kv_width, width, kv};
        const AttentionShape sc{nq, na, heads, dh, width, kv_width, kv_width, width, kv};
        for (Isa isa : testing::runnable_isas()) {
          std::vector<float> a(static_cast<std::size_t>(nq) * width), b(a.size()),
              scratch(attention_scratch_floats(s) * 2);
          ASSERT_TRUE(
              attention(s, q.data(), k.data(), v.data(), mask.data(), 0.3f, a.data(), scratch.data(), &pool, isa));
          ASSERT_TRUE(
              attention(sc, q.data(), kc.data(), vc.data(), nullptr, 0.3f, b.data(), scratch.data(), &pool, isa));
          EXPECT_EQ(std::memcmp(a.data(), b.data(), sizeof(float) * a.size()), 0)
              << testing::name(isa) << " dh=" << dh << " kv=" << kv << " nk=" << nk << " attended=" << na;
        }
      }
    }
  }
}

TEST(Attention, MaskedKeysHaveNoInfluenceAndAllMaskedGivesZeros) {
  const int nq = 2, nk = 4, heads = 1, dh = 8;
  auto q = testing::random_floats(nq * dh, 1), k = testing::random_floats(nk * dh, 2),
       v = testing::random_floats(nk * dh, 3);
  const std::uint8_t mask[4] = {1, 0, 1, 0};
  AttentionShape s{nq, nk, heads, dh, dh, dh, dh, dh};
  std::vector<float> a(nq * dh), b(nq * dh), scratch(attention_scratch_floats(s));
  ASSERT_TRUE(attention(s, q.data(), k.data(), v.data(), mask, 0.3f, a.data(), scratch.data(), nullptr));
  for (int d = 0; d < dh; ++d) {  // change the masked keys and values: output must not move
    k[1 * dh + d] = 1e3f;
    v[3 * dh + d] = -1e3f;
  }
  ASSERT_TRUE(attention(s, q.data(), k.data(), v.data(), mask, 0.3f, b.data(), scratch.data(), nullptr));
  EXPECT_EQ(a, b);
  const std::uint8_t none[4] = {0, 0, 0, 0};
  ASSERT_TRUE(attention(s, q.data(), k.data(), v.data(), none, 0.3f, b.data(), scratch.data(), nullptr));
  for (float x : b) EXPECT_EQ(x, 0.0f);
}

TEST(Attention, RejectsShapesBeyondTheLimits) {
  std::vector<float> buf(16);
  AttentionShape s{kMaxAttentionQueries + 1, 4, 1, 4, 4, 4, 4, 4};
  EXPECT_FALSE(attention(s, buf.data(), buf.data(), buf.data(), nullptr, 1, buf.data(), buf.data(), nullptr));
  s = {4, kMaxAttentionKeys + 1, 1, 4, 4, 4, 4, 4};
  EXPECT_FALSE(attention(s, buf.data(), buf.data(), buf.data(), nullptr, 1, buf.data(), buf.data(), nullptr));
  s = {4, 4, 2, 4, 4, 8, 8, 8};  // ldq narrower than heads · head_dim
  EXPECT_FALSE(attention(s, buf.data(), buf.data(), buf.data(), nullptr, 1, buf.data(), buf.data(), nullptr));
  s = {1, 1, 3, 1, 3, 2, 2, 3, 2};  // 3 query heads cannot share 2 KV heads evenly
  EXPECT_FALSE(attention(s, buf.data(), buf.data(), buf.data(), nullptr, 1, buf.data(), buf.data(), nullptr));
}

}  // namespace
}  // namespace pointact::kernels
