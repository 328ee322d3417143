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
  const int r = stencil;
  const std::size_t rowWords = std::size_t(d.x + 63) / 64, rowCells = std::size_t(hi.x - lo.x + 1);
  std::visit([&](const auto& data) {
    const std::uint64_t* changing = data.changing.data();
    const std::size_t changingWords = data.changing.size();
    forEachIndex(hi.z - lo.z + 1, threads, [&](int p) {
      const int ck = lo.z + p;
      // Per cell row: the changing voxels of the rows its cells read (over y and z), then per cell
      // those of the columns it reads (voxels ci - r .. ci + 1 + r; zeros past the grid).
      std::vector<std::uint64_t> voxels(rowWords), row(rowWords), kept(rowWords);
      const int z0 = std::max(ck - r, 0), z1 = std::min(ck + 1 + r, d.z - 1);
      for (int cj = lo.y; cj <= hi.y; ++cj) {
        std::fill(voxels.begin(), voxels.end(), 0);
        for (int z = z0; z <= z1; ++z)
          for (int y = std::max(cj - r, 0); y <= std::min(cj + 1 + r, d.y - 1); ++y)
            orBitsFrom(changing, changingWords, d.linear(0, y, z), std::size_t(d.x), voxels.data());
        std::fill(row.begin(), row.end(), 0);
        for (int o = -r; o <= 1 + r; ++o) orShifted(voxels.data(), rowWords, o, row.data(), rowWords);
        // The box's cells lo.x .. hi.x of the row (cell ci at bit ci of `row`).
        std::fill(kept.begin(), kept.end(), 0);
        orBitsFrom(row.data(), rowWords, std::size_t(lo.x), rowCells, kept.data());
        orBitsAt(kept.data(), rowCells, cells.linear(lo.x, cj, ck) - c.word0_ * 64, c.words_.data());
      }
    });
  }, trl.data());
  c.count_ = fillRankBase(c.words_, c.rankBase_);
  return c;
}

}  // namespace tvcast
