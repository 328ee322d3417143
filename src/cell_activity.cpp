#include "cell_activity.h"

#include <algorithm>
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
  std::vector<std::uint8_t> active(nc);
  a.state.assign(nc, CellActivity::State{std::uint16_t(a.frames), CellActivity::kNever});
  // Only cells with a corner among the voxels non-empty at some frame can be active: every value
  // of the others is below the empty threshold at every frame.
  glm::ivec3 clo(0), chi(-1);  // inclusive cell box
  if (const auto& ne = trl.nonEmptyVoxels()) {
    const glm::ivec3 cmax(a.cells.x - 1, a.cells.y - 1, a.cells.z - 1);
    clo = glm::clamp(glm::ivec3(ne->lo) - 1, glm::ivec3(0), cmax);
    chi = glm::clamp(glm::ivec3(ne->hi), glm::ivec3(0), cmax);
  }
  // Cell planes are handed to the threads in fixed chunks, and each chunk's changes are kept
  // apart and joined in plane order: the result does not depend on the thread count.
  constexpr int kPlanesPerChunk = 4;
  auto planeChunks = [](int z0, int z1) { return z1 < z0 ? 0 : (z1 - z0) / kPlanesPerChunk + 1; };
  auto forPlaneChunks = [&](int z0, int z1, const auto& fn) {
    forEachTile(planeChunks(z0, z1), 1, 1, threads, [&](int c0, int, int c1, int) {
      for (int c = c0; c < c1; ++c) fn(c, z0 + c * kPlanesPerChunk, std::min(z1, z0 + c * kPlanesPerChunk + kPlanesPerChunk - 1));
    });
  };
  forPlaneChunks(clo.z, chi.z, [&](int, int k0, int k1) {
    for (int k = k0; k <= k1; ++k)
      for (int j = clo.y; j <= chi.y; ++j)
        for (int i = clo.x; i <= chi.x; ++i) {
          float lo, hi;
          cellRange(v, d, i, j, k, lo, hi);
          const std::size_t c = a.cells.linear(i, j, k);
          active[c] = may(c, lo, hi);
          if (active[c]) a.state[c].lastActive = std::uint16_t(a.frames - 1);
        }
  });
  // Relevant changes by frame: the cells, ascending.
  std::vector<AscendingIndices> eventsByFrame(static_cast<std::size_t>(nf));
  std::vector<AscendingIndices> chunkEvents;  // per chunk of the frame being read
  std::vector<std::uint8_t> voxelChanged(d.count(), 0);
  std::vector<std::uint32_t> changed;
  const std::size_t planeVoxels = std::size_t(d.x) * std::size_t(d.y);
  const std::size_t sx = d.x > 1 ? 1 : 0, sz = d.z > 1 ? planeVoxels : 0;
  for (int tau = 1; tau < nf; ++tau) {
    changed.clear();
    trl.seek(tau, &changed);
    if (changed.empty()) continue;
    for (const std::uint32_t v : changed) voxelChanged[v] = 1;
    // The cells with a changed corner lie in the cell planes next to the changed voxel planes
    // (`changed` ascends), within the cells that can be active at all.
    const glm::ivec3 blo(clo.x, clo.y, std::max(int(changed.front() / planeVoxels) - 1, clo.z));
    const glm::ivec3 bhi(chi.x, chi.y, std::min(int(changed.back() / planeVoxels), chi.z));
    chunkEvents.assign(std::size_t(planeChunks(blo.z, bhi.z)), {});
    forPlaneChunks(blo.z, bhi.z, [&](int chunk, int k0, int k1) {
      AscendingIndices& events = chunkEvents[std::size_t(chunk)];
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
            const bool now = may(c, lo, hi), before = active[c] != 0;
            if (!now && !before) continue;
            events.push(std::uint32_t(c));
            if (before && !now) a.state[c].lastActive = std::uint16_t(tau - 1);
            if (!before && now) a.state[c].lastActive = std::uint16_t(a.frames - 1);
            active[c] = now;
          }
      }
    });
    for (const std::uint32_t v : changed) voxelChanged[v] = 0;
    AscendingIndices& events = eventsByFrame[std::size_t(tau)];
    for (const auto& part : chunkEvents) events.append(part);
  }
  trl.seek(0);

  // Group the events by cell (stable: frames stay ascending).
  a.hasEvents.assign((nc + 63) / 64, 0);
  a.rankBase.assign(a.hasEvents.size(), 0);
  for (const auto& events : eventsByFrame)
    events.forEach([&](std::uint32_t c) { a.hasEvents[c >> 6] |= std::uint64_t(1) << (c & 63); });
  std::uint32_t running = 0;
  for (std::size_t w = 0; w < a.hasEvents.size(); ++w) {
    a.rankBase[w] = running;
    running += std::uint32_t(std::popcount(a.hasEvents[w]));
  }
  a.eventStart.assign(std::size_t(running) + 1, 0);
  for (const auto& events : eventsByFrame) events.forEach([&](std::uint32_t c) { ++a.eventStart[a.rank(c) + 1]; });
  for (std::size_t r = 1; r < a.eventStart.size(); ++r) a.eventStart[r] += a.eventStart[r - 1];
  a.eventFrame.resize(a.eventStart.back());
  std::vector<std::uint32_t> fill(a.eventStart.begin(), a.eventStart.end() - 1);
  for (int tau = 1; tau < nf; ++tau)
    eventsByFrame[std::size_t(tau)].forEach([&](std::uint32_t c) { a.eventFrame[fill[a.rank(c)]++] = std::uint16_t(tau); });
  a.everActiveBits.assign((nc + 63) / 64, 0);
  for (std::size_t c = 0; c < nc; ++c)
    if (a.state[c].lastActive != CellActivity::kNever) a.everActiveBits[c >> 6] |= std::uint64_t(1) << (c & 63);
  // Cells by their last active frame, for the live bits' updates as the cursor moves on.
  a.byLastActiveStart.assign(std::size_t(a.frames) + 1, 0);
  for (std::size_t c = 0; c < nc; ++c)
    if (a.state[c].lastActive != CellActivity::kNever) ++a.byLastActiveStart[std::size_t(a.state[c].lastActive) + 1];
  for (std::size_t f = 1; f < a.byLastActiveStart.size(); ++f) a.byLastActiveStart[f] += a.byLastActiveStart[f - 1];
  a.byLastActive.resize(a.byLastActiveStart.back());
  {
    std::vector<std::uint32_t> at(a.byLastActiveStart.begin(), a.byLastActiveStart.end() - 1);
    for (std::size_t c = 0; c < nc; ++c)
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
