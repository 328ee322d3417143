#include "cell_activity.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <stdexcept>

#include "ascending_indices.h"
#include "cell_grid.h"
#include "parallel.h"

namespace tvcast {

namespace {

// Per-cell range of the 8 corner voxels (edge voxels repeat on axes of one voxel), typed values.
template <class T>
void cellRange(const T* v, const Dims& d, int i, int j, int k, float& lo, float& hi) {
  std::size_t o[8];
  CellGrid::corners(d, i, j, k, o);
  lo = hi = float(v[o[0]]);
  for (int c = 1; c < 8; ++c) {
    const float x = float(v[o[c]]);
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
}

template <class T>
CellActivity buildTyped(Trl& trl, const Classifier& cl, const CellGrid* region, int frames, int threads) {
  CellActivity a;
  const Dims d = trl.dims();
  a.cells = CellGrid::cellDims(d);
  const int nf = trl.frames();
  a.frames = std::max(nf, frames);  // a static modality is the same at every frame of the study
  const std::size_t nc = a.cells.count();
  trl.seek(0);
  const T* v = static_cast<const T*>(trl.currentData());
  // For uint8 data, every (lo, hi) pair of cell range is tabulated once.
  std::vector<std::uint8_t> table;
  if constexpr (std::is_same_v<T, std::uint8_t>) {
    table.resize(256 * 256);
    for (int lo = 0; lo < 256; ++lo)
      for (int hi = lo; hi < 256; ++hi) table[std::size_t(lo) * 256 + std::size_t(hi)] = cl.mayContribute(float(lo), float(hi));
  }
  auto mayValues = [&](float lo, float hi) -> bool {
    if constexpr (std::is_same_v<T, std::uint8_t>) return table[std::size_t(lo) * 256 + std::size_t(hi)] != 0;
    else return cl.mayContribute(lo, hi);
  };
  // A cell outside the region is never active: its changes are never relevant.
  auto may = [&](std::size_t c, float lo, float hi) { return (!region || region->at(c)) && mayValues(lo, hi); };
  // While frame tau is read, a cell is active at tau exactly when its last active frame is still
  // the last frame (a cell that stops being active gets tau - 1 < frames - 1).
  const std::uint16_t stillActive = std::uint16_t(a.frames - 1);
  // Filled by the threads, so that they share the first touch of its pages.
  a.state.resize(nc);
  constexpr int kCellsPerItem = 1 << 16;
  forEachIndex(int((nc + kCellsPerItem - 1) / kCellsPerItem), threads, [&](int i) {
    std::fill(a.state.begin() + std::ptrdiff_t(i) * kCellsPerItem,
              a.state.begin() + std::ptrdiff_t(std::min(nc, std::size_t(i + 1) * kCellsPerItem)),
              CellActivity::State{std::uint16_t(a.frames), CellActivity::kNever});
  });
  // Only cells with a corner among the voxels non-empty at some frame can be active: every value
  // of the others is below the empty threshold at every frame.
  glm::ivec3 clo(0), chi(-1);  // inclusive cell box
  if (const auto& ne = trl.nonEmptyVoxels()) {
    const glm::ivec3 cmax(a.cells.x - 1, a.cells.y - 1, a.cells.z - 1);
    clo = glm::clamp(glm::ivec3(ne->lo) - 1, glm::ivec3(0), cmax);
    chi = glm::clamp(glm::ivec3(ne->hi), glm::ivec3(0), cmax);
  }
  // Cell planes clo.z..chi.z are handed to the threads in fixed chunks of kPlanesPerChunk planes;
  // each chunk keeps its own changes, so the result does not depend on the thread count.
  constexpr int kPlanesPerChunk = 4;
  const int chunks = chi.z < clo.z ? 0 : (chi.z - clo.z) / kPlanesPerChunk + 1;
  // fn(chunk, k0, k1) for the chunks that hold planes of z0..z1, with their planes clipped to it.
  auto forPlaneChunks = [&](int z0, int z1, const auto& fn) {
    if (z1 < z0) return;
    const int first = (z0 - clo.z) / kPlanesPerChunk, last = (z1 - clo.z) / kPlanesPerChunk;
    forEachIndex(last - first + 1, threads, [&](int i) {
      const int c = first + i, k0 = clo.z + c * kPlanesPerChunk;
      fn(c, std::max(z0, k0), std::min(z1, k0 + kPlanesPerChunk - 1));
    });
  };
  forPlaneChunks(clo.z, chi.z, [&](int, int k0, int k1) {
    for (int k = k0; k <= k1; ++k)
      for (int j = clo.y; j <= chi.y; ++j)
        for (int i = clo.x; i <= chi.x; ++i) {
          float lo, hi;
          cellRange(v, d, i, j, k, lo, hi);
          const std::size_t c = a.cells.linear(i, j, k);
          if (may(c, lo, hi)) a.state[c].lastActive = stillActive;
        }
  });
  // Relevant changes of chunk c at frame tau: its cells, ascending, at c * nf + tau.
  std::vector<AscendingIndices> chunkEvents(std::size_t(chunks) * std::size_t(nf));
  std::vector<std::uint8_t> voxelChanged(d.count(), 0);
  const std::size_t planeVoxels = std::size_t(d.x) * std::size_t(d.y);
  const std::size_t sx = d.x > 1 ? 1 : 0, sz = d.z > 1 ? planeVoxels : 0;
  for (int tau = 1; tau < nf; ++tau) {
    const auto changed = trl.seekMarking(tau, voxelChanged.data());  // lowest and highest changed voxel
    if (!changed) continue;
    // The cells with a changed corner lie in the cell planes next to the changed voxel planes,
    // within the cells that can be active at all.
    const glm::ivec3 blo(clo.x, clo.y, std::max(int(changed->first / planeVoxels) - 1, clo.z));
    const glm::ivec3 bhi(chi.x, chi.y, std::min(int(changed->second / planeVoxels), chi.z));
    forPlaneChunks(blo.z, bhi.z, [&](int chunk, int k0, int k1) {
      AscendingIndices& events = chunkEvents[std::size_t(chunk) * std::size_t(nf) + std::size_t(tau)];
      std::vector<std::uint8_t> plane(std::size_t(a.cells.x) * std::size_t(d.y)),
          cellChanged(std::size_t(a.cells.x) * std::size_t(a.cells.y));
      for (int ck = k0; ck <= k1; ++ck) {
        // Separable OR over the 2x2x2 corners: x and z into `plane`, then y into `cellChanged`.
        const std::uint8_t* f0 = voxelChanged.data() + std::size_t(ck) * planeVoxels;
        const std::uint8_t* f1 = f0 + sz;
        const int rowHi = std::min(bhi.y + 1, d.y - 1);
        for (int j = blo.y; j <= rowHi; ++j) {
          const std::size_t row = std::size_t(j) * std::size_t(d.x);
          std::uint8_t* out = plane.data() + std::size_t(j) * std::size_t(a.cells.x);
          for (int i = blo.x; i <= bhi.x; ++i)
            out[i] = std::uint8_t(f0[row + std::size_t(i)] | f0[row + std::size_t(i) + sx] | f1[row + std::size_t(i)] |
                                  f1[row + std::size_t(i) + sx]);
        }
        const std::size_t sy = d.y > 1 ? std::size_t(a.cells.x) : 0;
        for (int cj = blo.y; cj <= bhi.y; ++cj) {
          const std::uint8_t* p0 = plane.data() + std::size_t(cj) * std::size_t(a.cells.x);
          std::uint8_t* out = cellChanged.data() + std::size_t(cj) * std::size_t(a.cells.x);
          for (int i = blo.x; i <= bhi.x; ++i) out[i] = std::uint8_t(p0[i] | p0[std::size_t(i) + sy]);
        }
        for (int cj = blo.y; cj <= bhi.y; ++cj)
          for (int ci = blo.x; ci <= bhi.x; ++ci) {
            if (!cellChanged[std::size_t(cj) * std::size_t(a.cells.x) + std::size_t(ci)]) continue;
            const std::size_t c = a.cells.linear(ci, cj, ck);
            float lo, hi;
            cellRange(v, d, ci, cj, ck, lo, hi);
            const bool now = may(c, lo, hi), before = a.state[c].lastActive == stillActive;
            if (!now && !before) continue;
            events.push(std::uint32_t(c));
            if (before && !now) a.state[c].lastActive = std::uint16_t(tau - 1);
            if (!before && now) a.state[c].lastActive = stillActive;
          }
      }
    });
    std::fill(voxelChanged.begin() + std::ptrdiff_t(changed->first), voxelChanged.begin() + std::ptrdiff_t(changed->second) + 1,
              std::uint8_t(0));
  }
  trl.seek(0);

  // Group the events by cell, frames ascending: per chunk, its cells' event counts; then each
  // chunk's first event; then per chunk its list starts and, frame by frame, lists.
  const std::size_t planeCells = std::size_t(a.cells.x) * std::size_t(a.cells.y);
  auto chunkCells = [&](int c) {  // the chunk's cells [first, second)
    const int k0 = clo.z + c * kPlanesPerChunk, k1 = std::min(chi.z, k0 + kPlanesPerChunk - 1);
    return std::pair<std::size_t, std::size_t>(std::size_t(k0) * planeCells, std::size_t(k1 + 1) * planeCells);
  };
  std::vector<std::vector<std::uint16_t>> counts(static_cast<std::size_t>(chunks));  // per chunk, per cell
  // Per chunk its events, then (prefix sums) the index of its first.
  std::vector<std::uint32_t> chunkEvent(std::size_t(chunks) + 1, 0);
  a.hasEvents.assign((nc + 63) / 64, 0);
  forEachIndex(chunks, threads, [&](int c) {
    const auto [first, end] = chunkCells(c);
    std::vector<std::uint16_t>& n = counts[std::size_t(c)];
    n.assign(end - first, 0);
    for (int tau = 1; tau < nf; ++tau)
      chunkEvents[std::size_t(c) * std::size_t(nf) + std::size_t(tau)].forEach([&](std::uint32_t cell) { ++n[cell - first]; });
    std::uint32_t events = 0;
    for (std::size_t i = 0; i < n.size(); ++i) {
      if (!n[i]) continue;
      events += n[i];
      const std::size_t cell = first + i;
      // Chunks share the words at their ends; OR commutes, so the bits are the same for any order.
      std::atomic_ref<std::uint64_t>(a.hasEvents[cell >> 6]).fetch_or(std::uint64_t(1) << (cell & 63),
                                                                      std::memory_order_relaxed);
    }
    chunkEvent[std::size_t(c) + 1] = events;
  });
  for (int c = 0; c < chunks; ++c) chunkEvent[std::size_t(c) + 1] += chunkEvent[std::size_t(c)];
  a.rankBase.assign(a.hasEvents.size(), 0);
  std::uint32_t running = 0;
  for (std::size_t w = 0; w < a.hasEvents.size(); ++w) {
    a.rankBase[w] = running;
    running += std::uint32_t(std::popcount(a.hasEvents[w]));
  }
  a.eventStart.resize(std::size_t(running) + 1);
  a.eventStart.back() = chunkEvent.back();
  a.eventFrame.resize(chunkEvent.back());
  forEachIndex(chunks, threads, [&](int c) {
    const std::size_t first = chunkCells(c).first;
    const std::vector<std::uint16_t>& n = counts[std::size_t(c)];
    std::vector<std::uint32_t> at(n.size(), 0);  // per cell of the chunk: where its next event goes
    std::size_t r = a.rank(first);
    std::uint32_t e = chunkEvent[std::size_t(c)];
    for (std::size_t i = 0; i < n.size(); ++i) {
      if (!n[i]) continue;
      a.eventStart[r++] = e;
      at[i] = e;
      e += n[i];
    }
    for (int tau = 1; tau < nf; ++tau)
      chunkEvents[std::size_t(c) * std::size_t(nf) + std::size_t(tau)].forEach(
          [&](std::uint32_t cell) { a.eventFrame[at[cell - first]++] = std::uint16_t(tau); });
  });
  // Only the cells of the box's planes can be active. Cells by their last active frame, for the
  // live bits' updates as the cursor moves on.
  const std::size_t boxBegin = chunks ? std::size_t(clo.z) * planeCells : 0;
  const std::size_t boxEnd = chunks ? std::size_t(chi.z + 1) * planeCells : 0;
  a.everActiveBits.assign((nc + 63) / 64, 0);
  a.byLastActiveStart.assign(std::size_t(a.frames) + 1, 0);
  for (std::size_t c = boxBegin; c < boxEnd; ++c) {
    const std::uint16_t last = a.state[c].lastActive;
    if (last == CellActivity::kNever) continue;
    a.everActiveBits[c >> 6] |= std::uint64_t(1) << (c & 63);
    ++a.byLastActiveStart[std::size_t(last) + 1];
  }
  for (std::size_t f = 1; f < a.byLastActiveStart.size(); ++f) a.byLastActiveStart[f] += a.byLastActiveStart[f - 1];
  a.byLastActive.resize(a.byLastActiveStart.back());
  {
    std::vector<std::uint32_t> at(a.byLastActiveStart.begin(), a.byLastActiveStart.end() - 1);
    for (std::size_t c = boxBegin; c < boxEnd; ++c)
      if (a.state[c].lastActive != CellActivity::kNever) a.byLastActive[at[a.state[c].lastActive]++] = std::uint32_t(c);
  }
  a.cursor = -1;
  a.seek(0);
  return a;
}

}  // namespace

CellActivity CellActivity::build(Trl& trl, const Classifier& cl, const CellGrid* region, int frames, int threads) {
  if (frames > trl.frames() && trl.frames() != 1)
    throw std::invalid_argument("CellActivity: only a static modality spans more frames than its TRL");
  if (region && region->cells.count() != CellGrid::cellDims(trl.dims()).count())
    throw std::invalid_argument("CellActivity: the region's cells do not match the grid");
  switch (trl.type()) {
    case VoxelType::UInt8: return buildTyped<std::uint8_t>(trl, cl, region, frames, threads);
    case VoxelType::UInt16: return buildTyped<std::uint16_t>(trl, cl, region, frames, threads);
    case VoxelType::Float32: return buildTyped<float>(trl, cl, region, frames, threads);
  }
  return {};
}

std::size_t CellActivity::rank(std::size_t cell) const {
  const std::uint64_t w = hasEvents[cell >> 6];
  const std::uint64_t below = (cell & 63) ? w & ((std::uint64_t(1) << (cell & 63)) - 1) : 0;
  return rankBase[cell >> 6] + std::size_t(std::popcount(below));
}

void CellActivity::seek(int t) {
  if (t == cursor) return;
  if (t > cursor && cursor >= 0) {  // forward: the cells last active before t die
    for (std::uint32_t i = byLastActiveStart[std::size_t(cursor)]; i < byLastActiveStart[std::size_t(t)]; ++i) {
      const std::uint32_t c = byLastActive[i];
      liveBits[c >> 6] &= ~(std::uint64_t(1) << (c & 63));
    }
  } else {
    liveBits = everActiveBits;
    for (std::uint32_t i = 0; i < byLastActiveStart[std::size_t(t)]; ++i) {
      const std::uint32_t c = byLastActive[i];
      liveBits[c >> 6] &= ~(std::uint64_t(1) << (c & 63));
    }
  }
  const bool forward = t > cursor && cursor >= 0 && wordNext.size() == hasEvents.size();
  cursor = t;
  // Forward, only the cells whose next change is due by t move on (per 64-cell word, the first
  // next change); otherwise every cell with events finds its next change again.
  if (!forward) wordNext.assign(hasEvents.size(), std::uint16_t(frames));
  for (std::size_t w = 0; w < hasEvents.size(); ++w) {
    if (forward && int(wordNext[w]) > t) continue;
    std::uint64_t bits = hasEvents[w];
    std::size_t r = rankBase[w];
    int soonest = frames;
    while (bits) {
      const std::size_t cell = w * 64 + std::size_t(std::countr_zero(bits));
      if (!forward || int(state[cell].next) <= t) {
        const auto* b = eventFrame.data() + eventStart[r];
        const auto* e = eventFrame.data() + eventStart[r + 1];
        const auto* it = std::upper_bound(b, e, std::uint16_t(t));
        state[cell].next = it == e ? std::uint16_t(frames) : *it;
      }
      soonest = std::min<int>(soonest, state[cell].next);
      ++r;
      bits &= bits - 1;
    }
    wordNext[w] = std::uint16_t(soonest);
  }
}

int CellActivity::nextRelevantChange(std::size_t cell, int t) const {
  if (t == cursor) return state[cell].next;
  if (!((hasEvents[cell >> 6] >> (cell & 63)) & 1u)) return frames;
  const std::size_t r = rank(cell);
  const auto* b = eventFrame.data() + eventStart[r];
  const auto* e = eventFrame.data() + eventStart[r + 1];
  const auto* it = std::upper_bound(b, e, std::uint16_t(t));
  return it == e ? frames : int(*it);
}

void CellActivity::relevantChangesIn(std::size_t cell, int a, int b, std::vector<int>& out) const {
  if (!((hasEvents[cell >> 6] >> (cell & 63)) & 1u)) return;
  const std::size_t r = rank(cell);
  for (std::uint32_t i = eventStart[r]; i < eventStart[r + 1]; ++i) {
    const int f = eventFrame[i];
    if (f > b) break;
    if (f > a) out.push_back(f);
  }
}

std::size_t CellActivity::bytes() const {
  return state.size() * sizeof(State) + everActiveBits.size() * 8 + liveBits.size() * 8 + byLastActiveStart.size() * 4 +
         byLastActive.size() * 4 + hasEvents.size() * 8 + rankBase.size() * 4 + eventStart.size() * 4 +
         eventFrame.size() * 2 + wordNext.size() * 2;
}

}  // namespace tvcast
