// The head's weight store (models/src/linear.h): aligned zeroed pieces in order, slabs opened as needed,
// and no more memory kept mapped than the pieces need (mlockall locks whatever stays mapped).
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>

#include "linear.h"

namespace pointact::models {
namespace {

constexpr std::size_t kMiB = std::size_t{1} << 20;

TEST(WeightStore, PiecesAreAlignedZeroedAndInOrder) {
  WeightStore store;
  unsigned char* a = store_bytes(&store, 1000);
  unsigned char* b = store_bytes(&store, 3);
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(a) % (2 * kMiB), 0u) << "a slab starts on a huge-page boundary";
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(b) % 64, 0u);
  EXPECT_EQ(b, a + 1024 + 64) << "1000 bytes round up to 1024, plus 64 of slack";
  for (std::size_t i = 0; i < 1000; ++i) ASSERT_EQ(a[i], 0) << i;
  std::memset(a, 0xff, 1000 + 64);  // the slack is the piece's own
  EXPECT_EQ(b[0], 0);
  EXPECT_EQ(store.slabs.size(), 1u);
}

TEST(WeightStore, OpensANewSlabAndGivesBackTheOldOnesUnusedEnd) {
  WeightStore store;
  ASSERT_NE(store_bytes(&store, 40 * kMiB), nullptr);
  EXPECT_EQ(store_mapped_bytes(store), 64 * kMiB);
  unsigned char* big = store_bytes(&store, 30 * kMiB);  // does not fit the 24 MiB left
  ASSERT_NE(big, nullptr);
  big[30 * kMiB - 1] = 1;
  ASSERT_EQ(store.slabs.size(), 2u);
  EXPECT_LE(store.slabs[0].get_deleter().bytes, 40 * kMiB + 4096 + 128) << "the first slab's end was unmapped";
  unsigned char* huge = store_bytes(&store, 100 * kMiB);  // larger than a slab: a slab of its own size
  ASSERT_NE(huge, nullptr);
  huge[100 * kMiB - 1] = 1;
  EXPECT_EQ(store.slabs.back().get_deleter().bytes, 102 * kMiB) << "rounded up to 2 MiB";
  store_trim(&store);
  const std::size_t pieces = (40 * kMiB + 64) + (30 * kMiB + 64) + (100 * kMiB + 64);
  EXPECT_GE(store_mapped_bytes(store), pieces);
  EXPECT_LE(store_mapped_bytes(store), pieces + store.slabs.size() * 4096) << "under a page per slab beyond the pieces";
  EXPECT_EQ(store.left, 0u);
}

}  // namespace
}  // namespace pointact::models
