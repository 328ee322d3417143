#include "trl/cell_activity.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <limits>
#include <new>
#include <span>
#include <stdexcept>
#include <utility>

#include "core/ascending_indices.h"
#include "core/huge_page_pool.h"
#include "core/parallel.h"
#include "core/ranked_bits.h"
#include "core/zeroed_pages.h"
#include "trl/cell_grid.h"
#include "trl/changing_cells.h"

namespace tvcast {

namespace {

// Sets bits of a bit set shared by threads, ascending (or at least word by word): a word's bits
// are gathered and ORed into it atomically once. Threads share the words at the ends of their
// ranges; OR commutes, so the bits are the same for any order.
class WordOr {
 public:
  explicit WordOr(LargeVector<std::uint64_t>& words) : words_(words) {}
  void set(std::size_t i) {
    if ((i >> 6) != word_) {
      store();
      word_ = i >> 6;
    }
    bits_ |= std::uint64_t(1) << (i & 63);
  }
  void store() {
    if (bits_) std::atomic_ref<std::uint64_t>(words_[word_]).fetch_or(bits_, std::memory_order_relaxed);
    bits_ = 0;
  }

 private:
  LargeVector<std::uint64_t>& words_;
  std::size_t word_ = 0;
  std::uint64_t bits_ = 0;  // of word_, not yet stored
};

// The cell activity of one TRL, built in the steps of docs/exactness.md §3: which cells are
// active at frame 0, the relevant changes frame by frame, those changes grouped by cell, and the
// cells ever active with the states of those with changes. Cell planes are handed to the threads
// in fixed chunks of kPlanesPerChunk planes; each chunk keeps its own changes, so the result does
// not depend on the thread count. T: the voxels' type; L: the type of a cell's last active frame
// while building (a byte for up to 255 frames).
template <class T, class L>
class ActivityBuilder {
  // The relevant changes of a plane chunk at one frame, in memory of the pool (freed with it).
  using EventList = BasicAscendingIndices<PoolAllocator<std::uint8_t>>;

 public:
  ActivityBuilder(Trl& trl, const Classifier& cl, const CellGrid* region, int frames, int threads, int stencil,
                  CellActivity::Events events)
      : trl_(trl), cl_(cl), region_(region), threads_(threads), r_(stencil), d_(trl.dims()), nf_(trl.frames()) {
    a_.cells = CellGrid::cellDims(d_);
    a_.frames = std::max(nf_, frames);  // a static modality is the same at every frame of the study
    a_.threads = threads;
    a_.eventMasks = events == CellActivity::Events::Auto && a_.frames <= CellActivity::kMaskFrames;
    nc_ = a_.cells.count();
    stillActive_ = L(a_.frames - 1);
    if constexpr (std::is_same_v<T, std::uint8_t>) {  // every (lo, hi) pair of a cell range, once
      table_.resize(256 * 256);
      for (int lo = 0; lo < 256; ++lo)
        for (int hi = lo; hi < 256; ++hi)
          table_[std::size_t(lo) * 256 + std::size_t(hi)] = cl.mayContribute(float(lo), float(hi));
      // The largest h such that no cell whose values are all <= h may contribute.
      for (int hi = 0; hi < 256; ++hi) {
        bool any = false;
        for (int lo = 0; lo <= hi; ++lo) any = any || table_[std::size_t(lo) * 256 + std::size_t(hi)];
        if (any) break;
        emptyUpTo_ = hi;
      }
    }
  }

  CellActivity build() {
    trl_.seek(0);
    v_ = static_cast<const T*>(trl_.currentData());
    initialState();
    markActiveAtFirstFrame();
    collectRelevantChanges();
    trl_.seek(0);
    groupChangesByCell();
    // The lists by frame are placed.
    std::vector<EventList>().swap(chunkEvents_);
    eventPool_.release();
    indexEverActive();
    a_.cursor = -1;
    a_.seek(0);
    return std::move(a_);
  }

 private:
  static constexpr int kPlanesPerChunk = 4;

  // A cell outside the region is never active: its changes are never relevant.
  bool may(std::size_t c, float lo, float hi) const {
    if (region_ && !region_->at(c)) return false;
    if constexpr (std::is_same_v<T, std::uint8_t>) return table_[std::size_t(lo) * 256 + std::size_t(hi)] != 0;
    else return cl_.mayContribute(lo, hi);
  }

  // fn(chunk, k0, k1) for the chunks that hold cell planes of z0..z1, their planes clipped to it.
  template <class Fn>
  void forPlaneChunks(int z0, int z1, const Fn& fn) const {
    if (z1 < z0) return;
    const int first = (z0 - clo_.z) / kPlanesPerChunk, last = (z1 - clo_.z) / kPlanesPerChunk;
    forEachIndex(last - first + 1, threads_, [&](int i) {
      const int c = first + i, k0 = clo_.z + c * kPlanesPerChunk;
      fn(c, std::max(z0, k0), std::min(z1, k0 + kPlanesPerChunk - 1));
    });
  }

  // The chunk's cells [first, second) from its first cell in the box to its last.
  std::pair<std::size_t, std::size_t> chunkCells(int c) const {
    const int k0 = clo_.z + c * kPlanesPerChunk, k1 = std::min(chi_.z, k0 + kPlanesPerChunk - 1);
    return {a_.cells.linear(clo_.x, clo_.y, k0), a_.cells.linear(chi_.x, chi_.y, k1) + 1};
  }

  // The box of cells that can be active at all: those with a corner among the voxels non-empty at
  // some frame (every value of the others is below the empty threshold at every frame). Cells
  // outside it are never active and have no events. Of the box's cells only those that read a
  // changing voxel (cand_) can change: the build keeps their last active frames (and with masks
  // their change frames) alone, by their rank among them, every one never active so far: memory
  // in proportion to the cells that change, not to the box (a moving ball's box holds every
  // place it passes, and the space between).
  void initialState() {
    if (const auto& ne = trl_.nonEmptyVoxels()) {
      const glm::ivec3 cmax(a_.cells.x - 1, a_.cells.y - 1, a_.cells.z - 1);
      clo_ = glm::clamp(glm::ivec3(ne->lo) - 1, glm::ivec3(0), cmax);
      chi_ = glm::clamp(glm::ivec3(ne->hi), glm::ivec3(0), cmax);
    }
    chunks_ = glm::any(glm::greaterThan(clo_, chi_)) ? 0 : (chi_.z - clo_.z) / kPlanesPerChunk + 1;
    if (chunks_ && trl_.frames() > 1) cand_ = ChangingCells::build(trl_, clo_, chi_, r_, threads_);
    last_.assign(cand_.count(), kNever);
    if (a_.eventMasks) mask_.assign(cand_.count(), 0);
    a_.everActiveBits.assign((nc_ + 63) / 64, 0);
  }

  // The cells active at frame 0 are ever active. While frame tau is read, a cell that can change
  // is active at tau exactly when its last active frame is still the last frame (one that stops
  // being active gets tau - 1 < frames - 1). A row of cells whose voxels are all at most
  // emptyUpTo_ has none active (most rows of a sparse frame).
  void markActiveAtFirstFrame() {
    forPlaneChunks(clo_.z, chi_.z, [&](int, int k0, int k1) {
      WordOr active(a_.everActiveBits);  // the chunks' end words are shared
      const ChangingCells::Ranks cand = cand_.ranks();
      thread_local std::vector<T> lo, hi;
      thread_local std::vector<std::uint8_t> rowMax;
      lo.resize(std::size_t(chi_.x - clo_.x + 1));
      hi.resize(lo.size());
      const bool skip = voxelRowMaxima(k0, k1, rowMax);
      const std::size_t rows = std::size_t(chi_.y - clo_.y + 2);
      for (int k = k0; k <= k1; ++k)
        for (int j = clo_.y; j <= chi_.y; ++j) {
          if (skip) {
            const std::uint8_t* r = rowMax.data() + std::size_t(k - k0) * rows + std::size_t(j - clo_.y);
            if (std::max(std::max(r[0], r[1]), std::max(r[rows], r[rows + 1])) <= emptyUpTo_) continue;
          }
          CellGrid::rowRanges(v_, d_, j, k, clo_.x, chi_.x, lo.data(), hi.data());
          const std::size_t row = a_.cells.linear(clo_.x, j, k);
          for (std::size_t m = 0; m < lo.size(); ++m) {
            if (!may(row + m, float(lo[m]), float(hi[m]))) continue;
            active.set(row + m);
            if (cand.has(row + m)) last_[cand.rank(row + m)] = stillActive_;
          }
        }
      active.store();
    });
  }

  // uint8 voxels with an emptyUpTo_: per voxel row (y, z) of planes k0 .. k1 + 1 and rows clo_.y ..
  // chi_.y + 1, (z - k0) * rows + (y - clo_.y), the maximum of its voxels clo_.x .. chi_.x + 1 (rows
  // and planes past the grid repeat its last, as rowRanges reads them); false: no such maxima.
  bool voxelRowMaxima(int k0, int k1, std::vector<std::uint8_t>& rowMax) const {
    if constexpr (!std::is_same_v<T, std::uint8_t>) return false;
    else {
      if (emptyUpTo_ < 0) return false;
      const int x1 = std::min(chi_.x + 1, d_.x - 1), rows = chi_.y - clo_.y + 2;
      rowMax.resize(std::size_t(rows) * std::size_t(k1 - k0 + 2));
      for (int z = k0; z <= k1 + 1; ++z)
        for (int y = clo_.y; y <= chi_.y + 1; ++y) {
          const T* v = v_ + d_.linear(clo_.x, std::min(y, d_.y - 1), std::min(z, d_.z - 1));
          std::uint8_t m = 0;
          for (int x = 0; x <= x1 - clo_.x; ++x) m = std::max(m, v[x]);
          rowMax[std::size_t(z - k0) * std::size_t(rows) + std::size_t(y - clo_.y)] = m;
        }
      return true;
    }
  }

  // Per frame tau >= 1, the cells with a changed corner whose change is relevant: with masks as
  // bit tau of their mask_ (hasEvents follows from the masks), else per plane chunk in a list
  // (chunkEvents_[chunk * nf + tau], ascending), each marked in hasEvents. Their last active
  // frames follow.
  void collectRelevantChanges() {
    a_.hasEvents.assign((nc_ + 63) / 64, 0);
    if (!a_.eventMasks)
      chunkEvents_.assign(std::size_t(chunks_) * std::size_t(nf_), EventList(PoolAllocator<std::uint8_t>(&eventPool_)));
    // One bit per voxel (its bit of the TRL's 64-voxel words), set by the walk for the voxels that
    // change. Zero pages: only those that hold changes are ever faulted in, and the marks are
    // cleared row by row within the changed box.
    ZeroedPages marks((d_.count() + 63) / 64 * 8);
    std::uint64_t* voxelChanged = marks.words();
    for (int tau = 1; tau < nf_; ++tau) {
      std::pair<glm::ivec3, glm::ivec3> box;  // of the changed voxels
      if (!trl_.seekMarking(tau, voxelChanged, &box)) continue;
      // The cells with a changed corner (or stencil voxel) lie next to the changed voxels' box,
      // within the cells that can be active at all.
      const glm::ivec3 blo = glm::max(box.first - 1 - r_, clo_), bhi = glm::min(box.second + r_, chi_);
      if (!glm::any(glm::greaterThan(blo, bhi)))
        forPlaneChunks(blo.z, bhi.z, [&](int chunk, int k0, int k1) {
          const std::size_t list = std::size_t(chunk) * std::size_t(nf_) + std::size_t(tau);
          chunkChanges(voxelChanged, tau, k0, k1, blo, bhi, a_.eventMasks ? nullptr : &chunkEvents_[list]);
        });
      clearMarks(voxelChanged, box);
    }
  }

  // Zeroes the marks of the voxels in `box` (inclusive index-space box holding every mark): the
  // words of each of its rows (a word it shares with a row outside the box holds no mark of it).
  void clearMarks(std::uint64_t* voxelChanged, const std::pair<glm::ivec3, glm::ivec3>& box) const {
    for (int z = box.first.z; z <= box.second.z; ++z)
      for (int y = box.first.y; y <= box.second.y; ++y) {
        const std::size_t w0 = d_.linear(box.first.x, y, z) >> 6, w1 = d_.linear(box.second.x, y, z) >> 6;
        std::fill(voxelChanged + w0, voxelChanged + w1 + 1, std::uint64_t(0));
      }
  }

  // The relevant changes at frame tau of the cells of planes k0..k1 within blo..bhi (into `out`
  // without masks).
  void chunkChanges(const std::uint64_t* voxelChanged, int tau, int k0, int k1, const glm::ivec3& blo,
                    const glm::ivec3& bhi, EventList* out) {
    const int w = bhi.x - blo.x + 1;
    const std::size_t rowWords = (std::size_t(w) + 63) / 64;
    thread_local std::vector<std::uint64_t> cellChanged;
    thread_local std::vector<T> lo, hi;
    thread_local AscendingIndices events;  // grown here, then copied into the pool at its size
    thread_local std::vector<std::uint32_t> rowEvents;
    events.clear();
    WordOr hasEvents(a_.hasEvents);  // the chunks' end words are shared
    cellChanged.resize(rowWords * std::size_t(bhi.y - blo.y + 1));
    lo.resize(std::size_t(w));
    hi.resize(std::size_t(w));
    rowEvents.resize(std::size_t(w));
    for (int ck = k0; ck <= k1; ++ck) {
      cellsReadingSetVoxels(voxelChanged, d_, r_, ck, blo, bhi, cellChanged.data());
      for (int cj = blo.y; cj <= bhi.y; ++cj) {
        const std::uint64_t* changed = cellChanged.data() + std::size_t(cj - blo.y) * rowWords;
        std::size_t f = 0, l = rowWords;  // the row's first and last words with a changed cell
        while (f < rowWords && !changed[f]) ++f;
        if (f == rowWords) continue;
        while (!changed[l - 1]) --l;
        const int m0 = int(f * 64) + std::countr_zero(changed[f]);
        const int m1 = int(l * 64) - 1 - std::countl_zero(changed[l - 1]);
        CellGrid::rowRanges(v_, d_, cj, ck, blo.x + m0, blo.x + m1, lo.data(), hi.data());
        const std::size_t row = a_.cells.linear(blo.x, cj, ck);
        if (!out) {
          rowChanges<true>(changed, f, l, lo.data() - m0, hi.data() - m0, row, tau, nullptr);
          continue;
        }
        const std::size_t n =
            rowChanges<false>(changed, f, l, lo.data() - m0, hi.data() - m0, row, tau, rowEvents.data());
        events.pushAll(rowEvents.data(), n);
        for (std::size_t e = 0; e < n; ++e) hasEvents.set(rowEvents[e]);
      }
    }
    if (out) out->assign(events);
    hasEvents.store();
  }

  // The row's relevant changes at frame tau: of its cells row + m, those changed (bit m of
  // `changed`, in words f .. l - 1) that are active at tau or were at tau - 1 (their last active
  // frame, which follows), their cell ranges lo[m], hi[m]. With masks (Masks) bit tau of their
  // mask_ is set; else they go into events (ascending), and the count is returned. A changed cell
  // reads a changing voxel: it is one of cand_'s. The mask is updated with no branch on the
  // cell's state; everything in locals: a byte store may alias any member, so the members are
  // read once.
  template <bool Masks>
  std::size_t rowChanges(const std::uint64_t* changed, std::size_t f, std::size_t l, const T* lo, const T* hi,
                         std::size_t row, int tau, std::uint32_t* events) {
    const std::uint8_t* table = table_.empty() ? nullptr : table_.data();
    const std::uint8_t* inside = region_ ? region_->flag.data() + row : nullptr;
    const ChangingCells::Ranks cand = cand_.ranks();
    L* const last = last_.data();
    std::uint32_t* const mask = mask_.data();
    const L still = stillActive_, stopped = L(tau - 1);
    const std::uint32_t bit = std::uint32_t(1) << (tau & 31);
    std::size_t n = 0;
    for (std::size_t cw = f; cw < l; ++cw) {
      for (std::uint64_t bits = changed[cw]; bits; bits &= bits - 1) {
        const std::size_t m = cw * 64 + std::size_t(std::countr_zero(bits));
        bool now;
        if constexpr (std::is_same_v<T, std::uint8_t>) now = table[std::size_t(lo[m]) * 256 + std::size_t(hi[m])] != 0;
        else now = cl_.mayContribute(float(lo[m]), float(hi[m]));
        now = now && (!inside || inside[m]);
        const std::size_t cell = row + m, q = cand.rank(cell);
        const L was = last[q];
        const bool before = was == still, relevant = now || before;
        if constexpr (Masks) {
          mask[q] |= bit & (std::uint32_t(0) - std::uint32_t(relevant));
        } else {
          events[n] = std::uint32_t(cell);
          n += std::size_t(relevant);
        }
        last[q] = now ? still : before ? stopped : was;
      }
    }
    return n;
  }

  // The changes by cell, frames ascending: per chunk its cells' change counts, then each chunk's
  // first change (prefix sums), then per chunk its list starts and, frame by frame, lists. A
  // cell changes at most once per frame after the first: with at most 256 frames its count is a
  // byte.
  void groupChangesByCell() {
    if (a_.eventMasks) groupChangesByCellMasks();
    else if (nf_ <= 256) groupChangesByCellCounting<std::uint8_t>();
    else groupChangesByCellCounting<std::uint16_t>();
  }
  // Masks: the cells with events are those whose mask_ has a change; their masks become their
  // eventBits, with their last active frames (indexEverActive).
  void groupChangesByCellMasks() {
    forEachIndex(chunks_, threads_, [&](int c) {
      WordOr events(a_.hasEvents);  // the chunks' end words are shared
      const auto range = chunkCells(c);
      cand_.forEachIn(range.first, range.second, [&](std::size_t cell, std::size_t q) {
        if (mask_[q]) events.set(cell);
      });
      events.store();
    });
    a_.eventBits.resize(fillRankBase(a_.hasEvents, a_.rankBase));
  }

  template <class Count>
  void groupChangesByCellCounting() {
    // Per cell of the chunks, cell - the first chunk's first cell; each chunk zeroes its own.
    const std::size_t base = chunks_ ? chunkCells(0).first : 0;
    UninitializedVector<Count> counts(chunks_ ? chunkCells(chunks_ - 1).second - base : 0);
    auto countsOf = [&](int c) {
      const auto range = chunkCells(c);
      return std::span<Count>(counts.data() + (range.first - base), range.second - range.first);
    };
    std::vector<std::uint32_t> chunkEvent(std::size_t(chunks_) + 1, 0);  // per chunk its changes, then their prefix
    forEachIndex(chunks_, threads_, [&](int c) {
      // Plain variables: clang 14 (the fuzz build) cannot capture structured bindings.
      const auto range = chunkCells(c);
      const std::size_t first = range.first;
      const std::span<Count> n = countsOf(c);
      std::fill(n.begin(), n.end(), Count(0));
      std::uint32_t events = 0;
      for (int tau = 1; tau < nf_; ++tau) {
        const EventList& list = chunkEvents_[std::size_t(c) * std::size_t(nf_) + std::size_t(tau)];
        events += std::uint32_t(list.size());
        list.forEach([&](std::uint32_t cell) { ++n[cell - first]; });
      }
      chunkEvent[std::size_t(c) + 1] = events;
    });
    for (int c = 0; c < chunks_; ++c) chunkEvent[std::size_t(c) + 1] += chunkEvent[std::size_t(c)];
    const std::uint32_t cellsWithEvents = fillRankBase(a_.hasEvents, a_.rankBase);
    a_.eventStart.resize(std::size_t(cellsWithEvents) + 1);
    a_.eventStart.back() = chunkEvent.back();
    // The changes' frames, a byte each when the counts are (up to 256 frames).
    a_.byteFrames = std::is_same_v<Count, std::uint8_t>;
    auto& frameOf = [&]() -> auto& {
      if constexpr (std::is_same_v<Count, std::uint8_t>) return a_.eventFrame8;
      else return a_.eventFrame16;
    }();
    frameOf.resize(chunkEvent.back());
    forEachIndex(chunks_, threads_, [&](int c) {
      const auto range = chunkCells(c);
      const std::size_t first = range.first;
      const std::span<const Count> n = countsOf(c);
      std::size_t r = a_.rank(first);
      std::uint32_t e = chunkEvent[std::size_t(c)];
      forEachSetBitIn(a_.hasEvents, first, range.second, [&](std::size_t cell) {
        a_.eventStart[r++] = e;
        e += n[cell - first];
      });
    });
    // A cell's next change goes n changes before the start of the next cell with changes.
    forEachIndex(chunks_, threads_, [&](int c) {
      const std::size_t first = chunkCells(c).first;
      const std::span<Count> n = countsOf(c);  // per cell of the chunk: its changes not yet placed
      for (int tau = 1; tau < nf_; ++tau)
        chunkEvents_[std::size_t(c) * std::size_t(nf_) + std::size_t(tau)].forEach([&](std::uint32_t cell) {
          frameOf[a_.eventStart[a_.rank(cell) + 1] - n[cell - first]--] = Count(tau);
        });
    });
  }

  // The cells that can change and are ever active (the others ever active are those active at
  // frame 0), the states of those with events by rank, and the cells by the frame after which they
  // die, as words of cells (for the live bits' updates as the cursor moves on). Per plane chunk on
  // the threads: its cells that can change in order, from its first cell's rank, and its words of
  // dying cells (a cell that cannot change never dies); then (after the prefix sums, frame by
  // frame and chunk by chunk) those in place, ascending within each frame as one pass would put
  // them. The build's per-cell state is freed after.
  void indexEverActive() {
    const std::size_t nfr = std::size_t(a_.frames);
    if (!a_.eventMasks) a_.state.resize(a_.eventStart.size() - 1);  // per cell with events
    HugePagePool pool;  // the chunks' lists of dying words, placed below
    std::vector<DyingList> dying(static_cast<std::size_t>(chunks_), DyingList(PoolAllocator<Dying>(&pool)));
    std::vector<std::uint32_t> at(std::size_t(chunks_) * nfr, 0);  // per chunk, per frame: count, then slot
    forEachIndex(chunks_, threads_, [&](int c) {
      DyingWords words(dying[std::size_t(c)]);
      WordOr everActive(a_.everActiveBits);
      const auto range = chunkCells(c);
      std::size_t r = a_.rank(range.first);
      cand_.forEachIn(range.first, range.second, [&](std::size_t cell, std::size_t q) {
        const L last = last_[q];
        if (last == kNever) return;
        everActive.set(cell);
        // A cell without events is active at every frame (it never stops): steady().
        if (!((a_.hasEvents[cell >> 6] >> (cell & 63)) & 1u)) return;
        if (a_.eventMasks) a_.eventBits[r++] = mask_[q] | std::uint32_t(last) << CellActivity::kMaskFrames;
        else a_.state[r++] = {std::uint16_t(a_.frames), last};
        if (last != stillActive_) words.add(cell, last);
      });
      words.flush();
      everActive.store();
      for (const Dying& e : dying[std::size_t(c)]) ++at[std::size_t(c) * nfr + e.frame];
    });
    UninitializedVector<L>().swap(last_);
    UninitializedVector<std::uint32_t>().swap(mask_);
    cand_ = ChangingCells();
    a_.dyingStart.assign(nfr + 1, 0);
    std::uint32_t total = 0;
    for (std::size_t f = 0; f < nfr; ++f) {
      a_.dyingStart[f] = total;
      for (int c = 0; c < chunks_; ++c) {
        const std::uint32_t n = at[std::size_t(c) * nfr + f];
        at[std::size_t(c) * nfr + f] = total;
        total += n;
      }
    }
    a_.dyingStart[nfr] = total;
    a_.dyingWord.resize(total);
    a_.dyingMask.resize(total);
    forEachIndex(chunks_, threads_, [&](int c) {
      std::uint32_t* slot = at.data() + std::size_t(c) * nfr;
      for (const Dying& e : dying[std::size_t(c)]) {
        const std::uint32_t i = slot[e.frame]++;
        a_.dyingWord[i] = e.word;
        a_.dyingMask[i] = e.mask;
      }
    });
  }

  // A word of cells dying after one frame.
  struct Dying {
    std::uint64_t mask;
    std::uint32_t word;
    std::uint16_t frame;
  };
  // Gathers the dying cells of a chunk (ascending) word by word: per word, a mask per frame.
  using DyingList = std::vector<Dying, PoolAllocator<Dying>>;
  class DyingWords {
   public:
    explicit DyingWords(DyingList& out) : out_(out) {}
    void add(std::size_t cell, int frame) {
      const auto word = std::uint32_t(cell >> 6);
      if (word != word_) flush(), word_ = word;
      const std::uint64_t bit = std::uint64_t(1) << (cell & 63);
      for (Dying& d : pending_)
        if (d.frame == frame) {
          d.mask |= bit;
          return;
        }
      pending_.push_back({bit, word, std::uint16_t(frame)});
    }
    void flush() {
      out_.insert(out_.end(), pending_.begin(), pending_.end());
      pending_.clear();
    }

   private:
    DyingList& out_;
    std::vector<Dying> pending_;  // of word_
    std::uint32_t word_ = ~std::uint32_t(0);
  };

  Trl& trl_;
  const Classifier& cl_;
  const CellGrid* region_;
  const int threads_;
  const int r_;  // voxels read beyond a cell's corners on every side
  const Dims d_;
  const int nf_;
  std::size_t nc_ = 0;
  static constexpr L kNever = std::numeric_limits<L>::max();  // in last_: never active so far
  L stillActive_ = 0;
  std::vector<std::uint8_t> table_;  // uint8: mayContribute of every (lo, hi)
  int emptyUpTo_ = -1;               // uint8: no cell of values <= it may contribute (-1: none)
  const T* v_ = nullptr;             // the values at frame 0, then at the frame being read
  glm::ivec3 clo_{0}, chi_{-1};      // inclusive box of the cells that can be active
  // During the build, per cell that can change (cand_, by its rank there): the last frame it is
  // active so far, kNever: never, stillActive_ while it is active at the frame being read; with
  // masks, its relevant change frames as bits (bit tau: a change at frame tau).
  ChangingCells cand_;
  UninitializedVector<L> last_;
  UninitializedVector<std::uint32_t> mask_;
  int chunks_ = 0;
  HugePagePool eventPool_;
  std::vector<EventList> chunkEvents_;
  CellActivity a_;
};

}  // namespace

CellActivity CellActivity::build(Trl& trl, const Classifier& cl, const CellGrid* region, int frames, int threads,
                                 int stencil, Events events) {
  if (frames > trl.frames() && trl.frames() != 1)
    throw std::invalid_argument("CellActivity: only a static modality spans more frames than its TRL");
  if (region && region->cells.count() != CellGrid::cellDims(trl.dims()).count())
    throw std::invalid_argument("CellActivity: the region's cells do not match the grid");
  // A cell's last active frame fits a byte (below its "never", 255) with up to 255 frames.
  const bool byte = std::max(trl.frames(), frames) <= 255;
  auto run = [&]<class T>() {
    if (byte) return ActivityBuilder<T, std::uint8_t>(trl, cl, region, frames, threads, stencil, events).build();
    return ActivityBuilder<T, std::uint16_t>(trl, cl, region, frames, threads, stencil, events).build();
  };
  switch (trl.type()) {
    case VoxelType::UInt8: return run.template operator()<std::uint8_t>();
    case VoxelType::UInt16: return run.template operator()<std::uint16_t>();
    case VoxelType::Float32: return run.template operator()<float>();
  }
  return {};
}

int CellActivity::changeAfter(std::size_t r, int t) const {
  auto after = [&](const auto* f) {
    const auto *b = f + eventStart[r], *e = f + eventStart[r + 1];
    const auto* it = std::upper_bound(b, e, t, [](int x, auto y) { return x < int(y); });
    return it == e ? frames : int(*it);
  };
  return byteFrames ? after(eventFrame8.data()) : after(eventFrame16.data());
}

void CellActivity::clearLive(int f) {
  const std::uint32_t a = dyingStart[std::size_t(f)], b = dyingStart[std::size_t(f) + 1];
  // Parts of the frame's words (ascending) on the threads; a word of two chunks (two entries) is
  // kept in one part, so no two threads write one word.
  constexpr std::uint32_t kPart = 1u << 14;
  const std::uint32_t parts = (b - a) / kPart + 1;
  auto bound = [&](std::uint32_t p) {
    std::uint32_t i = p >= parts ? b : a + p * kPart;
    while (i > a && i < b && dyingWord[i] == dyingWord[i - 1]) ++i;
    return i;
  };
  forEachIndex(int(parts), threads, [&](int p) {
    const std::uint32_t i1 = bound(std::uint32_t(p) + 1);
    for (std::uint32_t i = bound(std::uint32_t(p)); i < i1; ++i) liveBits[dyingWord[i]] &= ~dyingMask[i];
  });
}

void CellActivity::seek(int t, bool lazy) {
  if (t == cursor && (lazy || !stale)) return;
  // The live bits (at t == cursor, an eager seek after lazy ones, they hold); forward, the cells
  // last active before t die.
  if (t > cursor && cursor >= 0) {
    for (int f = cursor; f < t; ++f) clearLive(f);
  } else if (t != cursor) {
    liveBits = everActiveBits;
    for (int f = 0; f < t; ++f) clearLive(f);
  }
  const bool forward = t >= cursor && cursor >= 0 && wordNext.size() == hasEvents.size();
  cursor = t;
  if (eventMasks) {  // the masks answer for any cursor: nothing else moves
    laterThanCursor = maskAfter(t);
    stale = false;
    return;
  }
  // Lazily the states stay: every cell's `next` is its first change after the cursor of the last
  // eager seek, so a stale one is <= t, and wordNext stays the minimum of its word's (an eager
  // seek after lazy ones still finds every cell whose `next` is due).
  if (forward && lazy) {
    stale = true;
    return;
  }
  stale = false;
  // Forward, only the cells whose next change is due by t move on (per 64-cell word, the first
  // next change); otherwise every cell with events finds its next change again. Words in fixed
  // chunks, on the threads (each word is its own).
  if (!forward) wordNext.assign(hasEvents.size(), std::uint16_t(frames));
  constexpr std::size_t kWordsPerChunk = 4096;
  const std::size_t words = hasEvents.size();
  forEachIndex(int((words + kWordsPerChunk - 1) / kWordsPerChunk), threads, [&](int chunk) {
    const std::size_t w1 = std::min(words, (std::size_t(chunk) + 1) * kWordsPerChunk);
    for (std::size_t w = std::size_t(chunk) * kWordsPerChunk; w < w1; ++w) {
      if (forward && int(wordNext[w]) > t) continue;
      std::uint64_t bits = hasEvents[w];
      std::size_t r = rankBase[w];
      int soonest = frames;
      while (bits) {
        std::uint16_t& next = state[r].next;
        // Every change is at a frame >= 1: at t = 0 a cell's next is its first, with no search (the
        // same test inside changeAfter, measured, made the build's last seek slower).
        if (t == 0) next = std::uint16_t(eventFrame(eventStart[r]));
        else if (!forward || int(next) <= t) next = std::uint16_t(changeAfter(r, t));
        soonest = std::min<int>(soonest, next);
        ++r;
        bits &= bits - 1;
      }
      wordNext[w] = std::uint16_t(soonest);
    }
  });
}

// A stale `next` is one of the cell's changes, at or before the cursor: the cell has changes.
int CellActivity::staleNext(std::size_t cell) const { return changeAfter(rank(cell), cursor); }

int CellActivity::nextRelevantChange(std::size_t cell, int t) const {
  if (!((hasEvents[cell >> 6] >> (cell & 63)) & 1u)) return frames;
  const std::size_t r = rank(cell);
  if (eventMasks) return maskChangeAfter(eventBits[r], t);
  if (t == cursor && int(state[r].next) > t) return state[r].next;
  return changeAfter(r, t);
}

void CellActivity::relevantChangesIn(std::size_t cell, int a, int b, std::vector<int>& out) const {
  if (!((hasEvents[cell >> 6] >> (cell & 63)) & 1u)) return;
  const std::size_t r = rank(cell);
  if (eventMasks) {  // the bits of the frames after a and not after b
    for (std::uint32_t m = eventBits[r] & maskAfter(a) & ~maskAfter(b); m; m &= m - 1)
      out.push_back(std::countr_zero(m));
    return;
  }
  for (std::uint32_t i = eventStart[r]; i < eventStart[r + 1]; ++i) {
    const int f = eventFrame(i);
    if (f > b) break;
    if (f > a) out.push_back(f);
  }
}

std::size_t CellActivity::bytes() const {
  return state.size() * sizeof(State) + eventBits.size() * 4 + everActiveBits.size() * 8 + liveBits.size() * 8 +
         dyingStart.size() * 4 + dyingWord.size() * 4 + dyingMask.size() * 8 +
         hasEvents.size() * 8 + rankBase.size() * 4 + eventStart.size() * 4 +
         eventFrame8.size() + eventFrame16.size() * 2 + wordNext.size() * 2;
}

}  // namespace tvcast
