#include "trl/changing_cells.h"

#include <algorithm>
#include <atomic>
#include <variant>
#include <vector>

#include "core/bit_rows.h"
#include "core/parallel.h"
#include "trl/cell_grid.h"

namespace tvcast {

namespace {

// The n bits of src ORed into `words` from bit `at`. The first and last words a row writes may
// hold another row's cells (another plane's, on another thread): ORed atomically.
void orBitsAt(const std::uint64_t* src, std::size_t n, std::size_t at, std::uint64_t* words) {
  const std::size_t firstWord = at >> 6, lastWord = (at + n - 1) >> 6, sh = at & 63;
  auto put = [&](std::size_t w, std::uint64_t v) {
    if (!v) return;
    if (w == firstWord || w == lastWord) std::atomic_ref<std::uint64_t>(words[w]).fetch_or(v, std::memory_order_relaxed);
    else words[w] |= v;
  };
  for (std::size_t i = 0; i * 64 < n; ++i) {
    const std::uint64_t v = src[i];
    put(firstWord + i, v << sh);
    if (sh && firstWord + i + 1 <= lastWord) put(firstWord + i + 1, v >> (64 - sh));
  }
}

}  // namespace

ChangingCells ChangingCells::build(const Trl& trl, const glm::ivec3& lo, const glm::ivec3& hi, int stencil,
                                   int threads) {
  ChangingCells c;
  if (lo.x > hi.x || lo.y > hi.y || lo.z > hi.z) return c;
  const Dims d = trl.dims(), cells = CellGrid::cellDims(d);
  const std::size_t first = cells.linear(lo.x, lo.y, lo.z), last = cells.linear(hi.x, hi.y, hi.z);
  c.word0_ = first >> 6;
  c.words_.assign((last >> 6) - c.word0_ + 1, 0);
  const std::size_t rowCells = std::size_t(hi.x - lo.x + 1), rowWords = (rowCells + 63) / 64;
  std::visit([&](const auto& data) {
    forEachIndex(hi.z - lo.z + 1, threads, [&](int p) {
      const int ck = lo.z + p;
      std::vector<std::uint64_t> rows(rowWords * std::size_t(hi.y - lo.y + 1));
      cellsReadingSetVoxels(data.changing.data(), d, stencil, ck, lo, hi, rows.data());
      for (int cj = lo.y; cj <= hi.y; ++cj)
        orBitsAt(rows.data() + std::size_t(cj - lo.y) * rowWords, rowCells,
                 cells.linear(lo.x, cj, ck) - c.word0_ * 64, c.words_.data());
    });
  }, trl.data());
  c.count_ = fillRankBase(c.words_, c.rankBase_);
  return c;
}

void cellsReadingSetVoxels(const std::uint64_t* voxelBits, const Dims& voxels, int stencil, int ck,
                           const glm::ivec3& lo, const glm::ivec3& hi, std::uint64_t* out) {
  const Dims& d = voxels;
  const int r = stencil;
  const std::size_t w = std::size_t(hi.x - lo.x + 1), rowWords = (w + 63) / 64;
  const std::size_t voxelWords = (d.count() + 63) / 64;
  const int z0 = std::max(ck - r, 0), z1 = std::min(ck + 1 + r, d.z - 1);
  const int j0 = std::max(lo.y - r, 0), j1 = std::min(hi.y + 1 + r, d.y - 1);
  // Voxels x0..x1 of the grid, at bit x - x0 of a voxel row; cell ci reads bits ci - x0 - r ..
  // ci - x0 + 1 + r (those below 0 or past x1 are no voxels: zero).
  const int x0 = std::max(lo.x - r, 0), x1 = std::min(hi.x + 1 + r, d.x - 1);
  const std::size_t words = std::max(std::size_t(x1 - x0) / 64 + 1, rowWords);
  thread_local std::vector<std::uint64_t> zOr, xOr;
  zOr.resize(words + 1);
  xOr.resize(rowWords * std::size_t(j1 - j0 + 1));
  for (int j = j0; j <= j1; ++j) {
    std::fill(zOr.begin(), zOr.end(), std::uint64_t(0));
    for (int z = z0; z <= z1; ++z)
      orBitsFrom(voxelBits, voxelWords, d.linear(x0, j, z), std::size_t(x1 - x0 + 1), zOr.data());
    std::uint64_t* row = xOr.data() + std::size_t(j - j0) * rowWords;
    std::fill(row, row + rowWords, std::uint64_t(0));
    for (int o = -r; o <= 1 + r; ++o) orShifted(zOr.data(), words, lo.x - x0 + o, row, rowWords);
  }
  for (int cj = lo.y; cj <= hi.y; ++cj) {
    std::uint64_t* row = out + std::size_t(cj - lo.y) * rowWords;
    std::fill(row, row + rowWords, std::uint64_t(0));
    for (int y = std::max(cj - r, 0); y <= std::min(cj + 1 + r, d.y - 1); ++y) {
      const std::uint64_t* in = xOr.data() + std::size_t(y - j0) * rowWords;
      for (std::size_t m = 0; m < rowWords; ++m) row[m] |= in[m];
    }
    if (w & 63) row[rowWords - 1] &= (std::uint64_t(1) << (w & 63)) - 1;  // no cells past hi.x
  }
}

}  // namespace tvcast
