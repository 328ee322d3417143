#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "core/sequence.h"
#include "trl/cell_grid.h"
#include "trl/changing_cells.h"
#include "trl/trl.h"

using namespace tvcast;

namespace {

// A few frames of uint8 voxels, most of them empty and still, some changing (a share `change`
// of the voxels draw a new value at each frame).
Sequence randomFrames(const Dims& d, int frames, double change, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::uniform_int_distribution<int> value(0, 255);
  std::vector<Volume> out;
  Volume v(d, VoxelType::UInt8);
  for (std::size_t i = 0; i < d.count(); ++i) v.set(i, u(rng) < 0.3 ? value(rng) : 0);
  for (int t = 0; t < frames; ++t) {
    if (t > 0)
      for (std::size_t i = 0; i < d.count(); ++i)
        if (u(rng) < change) v.set(i, value(rng));
    out.push_back(v);
  }
  return Sequence::fromFrames("random", std::move(out));
}

}  // namespace

// Every cell of the box whose samples read a changing voxel (its 8 corners, or with the stencil
// the 4 x 4 x 4 around it, clipped to the grid), and no other, ranked in order: rows of cells of
// any length across the 64-cell words, boxes anywhere, for 1 and 3 threads.
TEST(ChangingCells, MatchesItsDefinitionOnRandomGrids) {
  const Dims shapes[] = {{70, 5, 4}, {130, 3, 3}, {1, 6, 5}, {65, 1, 3}, {9, 8, 7}, {200, 2, 2}};
  std::mt19937 rng(7);
  int set = 0;
  for (int n = 0; n < 60; ++n) {
    const Dims d = shapes[n % 6];
    const Sequence seq = randomFrames(d, 3, n % 3 == 0 ? 0.002 : 0.02, rng);
    TransferFunction tf;
    tf.emptyThreshold = 1;
    const Trl trl = Trl::build(seq, tf);
    const Dims cells = CellGrid::cellDims(d);
    auto pick = [&](int size) {
      std::uniform_int_distribution<int> a(0, size - 1);
      const int p = a(rng), q = a(rng);
      return std::pair<int, int>(std::min(p, q), std::max(p, q));
    };
    const auto [x0, x1] = pick(cells.x);
    const auto [y0, y1] = pick(cells.y);
    const auto [z0, z1] = pick(cells.z);
    const glm::ivec3 lo(x0, y0, z0), hi(x1, y1, z1);
    for (int stencil = 0; stencil <= 1; ++stencil) {
      const ChangingCells one = ChangingCells::build(trl, lo, hi, stencil, 1);
      const ChangingCells three = ChangingCells::build(trl, lo, hi, stencil, 3);
      std::size_t rank = 0;
      for (int k = 0; k < cells.z; ++k)
        for (int j = 0; j < cells.y; ++j)
          for (int i = 0; i < cells.x; ++i) {
            bool reads = false;
            const bool inBox = i >= x0 && i <= x1 && j >= y0 && j <= y1 && k >= z0 && k <= z1;
            for (int z = std::max(k - stencil, 0); inBox && z <= std::min(k + 1 + stencil, d.z - 1); ++z)
              for (int y = std::max(j - stencil, 0); y <= std::min(j + 1 + stencil, d.y - 1); ++y)
                for (int x = std::max(i - stencil, 0); x <= std::min(i + 1 + stencil, d.x - 1); ++x)
                  reads = reads || trl.isChanging(d.linear(x, y, z));
            const std::size_t c = cells.linear(i, j, k);
            ASSERT_EQ(one.has(c), reads) << "grid " << n << " stencil " << stencil << " cell " << i << "," << j << "," << k;
            ASSERT_EQ(three.has(c), reads) << "grid " << n << " (3 threads)";
            if (!reads) continue;
            ASSERT_EQ(one.rank(c), rank) << "grid " << n;
            ASSERT_EQ(three.rank(c), rank) << "grid " << n;
            ++rank;
          }
      ASSERT_EQ(one.count(), rank);
      ASSERT_EQ(three.count(), rank);
      std::size_t walked = 0, before = ~std::size_t(0);
      one.forEachIn(0, cells.count(), [&](std::size_t c, std::size_t r) {
        EXPECT_TRUE(before == ~std::size_t(0) || c > before);
        EXPECT_TRUE(one.has(c));
        EXPECT_EQ(r, walked);  // the walk hands each cell its rank
        before = c;
        ++walked;
      });
      ASSERT_EQ(walked, rank);
      set += int(rank);
    }
  }
  EXPECT_GT(set, 1000);  // the grids hold many changing cells
}
