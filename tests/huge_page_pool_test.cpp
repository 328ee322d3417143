#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <random>
#include <thread>
#include <utility>
#include <vector>

#include "core/ascending_indices.h"
#include "core/huge_page_pool.h"
#include "core/large_allocator.h"
#include "core/volume.h"

using namespace tvcast;

// Huge pages from kLargeBytes on, and below it only where rounding up to 2 MiB adds at most an
// eighth: never below 16/9 MiB.
TEST(LargeAllocator, HugePagesWhereRoundingCostsAtMostAnEighth) {
  constexpr std::size_t MiB = std::size_t(1) << 20;
  EXPECT_FALSE(onHugePages(0));
  EXPECT_FALSE(onHugePages(MiB));
  EXPECT_FALSE(onHugePages(16 * MiB / 9 - 1));    // just more than an eighth
  EXPECT_TRUE(onHugePages(16 * MiB / 9 + 1));
  EXPECT_TRUE(onHugePages(2 * MiB - 1));
  EXPECT_TRUE(onHugePages(2 * MiB));
  EXPECT_FALSE(onHugePages(2 * MiB + 1));         // rounds up to 4 MiB
  EXPECT_FALSE(onHugePages(3 * MiB));             // a third more
  EXPECT_FALSE(onHugePages(4 * MiB - MiB / 2));   // 0.5 MiB more than 3.5 MiB: above an eighth
  EXPECT_TRUE(onHugePages(4 * MiB - MiB / 4));    // 0.25 MiB more than 3.75 MiB
  EXPECT_TRUE(onHugePages(8 * MiB - 49152));      // the rank words of a 511^3 grid of cells
  EXPECT_TRUE(onHugePages(8 * MiB + 1));
  EXPECT_TRUE(onHugePages(9 * MiB));
  EXPECT_EQ(roundedToHugePages(2 * MiB + 1), 4 * MiB);
  LargeVector<std::uint32_t> v(std::size_t(4 * MiB) / 4 - 1000, 7);  // 4 MiB less 4000 bytes: huge
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(v.data()) % kHugePage, 0u);
  EXPECT_EQ(v.back(), 7u);
}

// Many arrays of random sizes, some larger than a block, from two threads: aligned, disjoint,
// each keeping what was written into it.
TEST(HugePagePool, ArraysAreAlignedDisjointAndKeepTheirBytes) {
  HugePagePool pool;
  struct Piece {
    std::uint8_t* p;
    std::size_t n;
    std::uint8_t fill;
  };
  std::vector<Piece> pieces[2];
  auto work = [&](int t) {
    std::mt19937 rng(unsigned(t) + 1);
    for (int i = 0; i < 400; ++i) {
      const std::size_t n = i % 97 == 0 ? (std::size_t(3) << 20) + std::size_t(rng() % 1000) : 1 + rng() % 20000;
      auto* p = static_cast<std::uint8_t*>(pool.allocate(n));
      const auto fill = std::uint8_t(rng());
      std::memset(p, fill, n);
      pieces[t].push_back({p, n, fill});
    }
  };
  std::thread other(work, 1);
  work(0);
  other.join();
  std::vector<std::pair<std::uintptr_t, std::uintptr_t>> spans;
  for (const auto& list : pieces)
    for (const Piece& e : list) {
      EXPECT_EQ(reinterpret_cast<std::uintptr_t>(e.p) % 16, 0u);
      for (std::size_t i = 0; i < e.n; i += 997) ASSERT_EQ(e.p[i], e.fill);
      ASSERT_EQ(e.p[e.n - 1], e.fill);
      spans.push_back({reinterpret_cast<std::uintptr_t>(e.p), reinterpret_cast<std::uintptr_t>(e.p) + e.n});
    }
  std::sort(spans.begin(), spans.end());
  for (std::size_t i = 1; i < spans.size(); ++i) ASSERT_LE(spans[i - 1].second, spans[i].first);
  pool.release();
  EXPECT_NE(pool.allocate(1), nullptr);  // usable again after a release
}

// pushAll codes as push one index at a time does (gaps of one to five bytes), and a list copied
// into a pool reads back the same indices.
TEST(AscendingIndices, PushAllAndAPoolCopyReadAsPushedOneByOne) {
  std::mt19937 rng(5);
  for (int round = 0; round < 50; ++round) {
    AscendingIndices one, all;
    std::vector<std::uint32_t> idx;
    std::uint32_t at = rng() % 3;
    for (int i = 0; i < 300; ++i) {
      idx.push_back(at);
      // Gaps of 1 to 2^20 (varints of one to three bytes), and one of 2^29 (five bytes).
      at += i == 10 ? std::uint32_t(1) << 29 : 1 + rng() % (std::uint32_t(1) << (rng() % 21));
    }
    for (std::uint32_t i : idx) one.push(i);
    const std::size_t half = idx.size() / 2;  // pushAll after a push, in two batches
    all.push(idx[0]);
    all.pushAll(idx.data() + 1, half - 1);
    all.pushAll(idx.data() + half, idx.size() - half);
    all.pushAll(idx.data(), 0);
    EXPECT_EQ(all.size(), one.size());
    EXPECT_EQ(all.bytes(), one.bytes());
    HugePagePool pool;
    BasicAscendingIndices<PoolAllocator<std::uint8_t>> pooled{PoolAllocator<std::uint8_t>(&pool)};
    pooled.assign(all);
    std::vector<std::uint32_t> a, b;
    all.forEach([&](std::uint32_t i) { a.push_back(i); });
    pooled.forEach([&](std::uint32_t i) { b.push_back(i); });
    EXPECT_EQ(a, idx) << "round " << round;
    EXPECT_EQ(b, idx) << "round " << round;
    EXPECT_EQ(pooled.size(), idx.size());
  }
}

// A volume on huge pages: from a quarter of one on its voxels start on a huge page, whatever the
// rounding costs (fireball's 100^3 bytes); zeroed, of its dims, type and geometry; bad dims refused.
TEST(LargeAllocator, VolumesOnHugePagesAreZeroedAndAlignedFromAQuarterPage) {
  const glm::dmat4 g = glm::dmat4(2.0);
  for (const VoxelType type : {VoxelType::UInt8, VoxelType::UInt16, VoxelType::Float32}) {
    const Volume v = Volume::onHugePages(Dims{100, 100, 100}, type, g);
    ASSERT_TRUE(v.dims() == (Dims{100, 100, 100}));
    EXPECT_EQ(v.type(), type);
    EXPECT_EQ(v.worldFromIndex(), g);
    const void* data = std::visit([](const auto& s) -> const void* { return s.data(); }, v.storage());
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(data) % kHugePage, 0u);
    EXPECT_EQ(v.valueRange().lo, 0.0);
    EXPECT_EQ(v.valueRange().hi, 0.0);
  }
  const Volume small = Volume::onHugePages(Dims{4, 3, 2}, VoxelType::UInt8);
  EXPECT_EQ(small.get(23), 0.0);
  EXPECT_THROW(Volume::onHugePages(Dims{0, 3, 2}, VoxelType::UInt8), std::invalid_argument);
}
