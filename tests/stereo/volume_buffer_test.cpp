// The large-volume storage: blocks of one match are kept for the next match of the same sizes,
// and never add to the peak of a match of other sizes.

#include "diastereo/stereo/volume_buffer.hpp"

#include <gtest/gtest.h>

#include <cstdint>

namespace diastereo::stereo {
namespace {

constexpr std::size_t kLarge = std::size_t{24} << 20;  // above the 8 MiB of "large"

TEST(VolumeBuffer, TheNextMatchOfTheSameSizeTakesTheKeptBlocksBack) {
  const std::uint8_t* first = nullptr;
  const std::int16_t* second = nullptr;
  {
    VolumeBuffer<std::uint8_t> costs(kLarge);
    VolumeBuffer<std::int16_t> sums(kLarge);
    costs[0] = 7, costs[kLarge - 1] = 9, sums[kLarge - 1] = -3;  // the whole block is usable
    first = costs.data(), second = sums.data();
  }
  VolumeBuffer<std::int16_t> sums(kLarge);
  VolumeBuffer<std::uint8_t> costs(kLarge);
  EXPECT_EQ(costs.data(), first);
  EXPECT_EQ(sums.data(), second);
  EXPECT_EQ(detail::kept_volume_bytes(), 0u);
  costs[kLarge - 1] = 1, sums[kLarge - 1] = 2;
  EXPECT_EQ(costs.size(), kLarge);
}

TEST(VolumeBuffer, AnotherSizeReleasesTheKeptBlocksFirst) {
  // Sizes no other test uses: the first allocation misses, whatever ran before in the process.
  { VolumeBuffer<std::uint8_t> costs(3 * kLarge); }
  EXPECT_EQ(detail::kept_volume_bytes(), 3 * kLarge);
  {
    // Another size is not served from the kept block, and the kept block is released before
    // it is allocated: the peak stays what this match needs.
    VolumeBuffer<std::uint8_t> larger(5 * kLarge);
    EXPECT_EQ(detail::kept_volume_bytes(), 0u);
    larger[5 * kLarge - 1] = 5;
    EXPECT_EQ(larger.size(), 5 * kLarge);
  }
  EXPECT_EQ(detail::kept_volume_bytes(), 5 * kLarge);
  { VolumeBuffer<std::uint8_t> small(1000); }  // small buffers are not kept
  EXPECT_EQ(detail::kept_volume_bytes(), 5 * kLarge);
}

TEST(VolumeBuffer, SmallBuffersAndEmptyOnesAreOrdinaryAllocations) {
  VolumeBuffer<float> small(1000);
  small[999] = 1.5f;
  EXPECT_EQ(small.size(), 1000u);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(small.data()) % 64, 0u);
  VolumeBuffer<float> none(0);
  EXPECT_EQ(none.size(), 0u);
}

}  // namespace
}  // namespace diastereo::stereo
