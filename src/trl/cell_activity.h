#pragma once
#include <algorithm>
#include <bit>
#include <cstdint>
#include <vector>

#include "classify/classifier.h"
#include "core/dims.h"
#include "core/ranked_bits.h"
#include "core/uninitialized_allocator.h"
#include "trl/cell_grid.h"
#include "trl/trl.h"

namespace tvcast {

// When a sample's contribution can change, judged on its interpolation cell (the 8 voxels around
// it, docs/exactness.md §2-3): a plain acceleration grid built from the TRL for one
// classifier (transfer function, selection, step).
//
// A cell is active at frame t when its value range at t may contribute (Classifier::mayContribute);
// otherwise every sample in it is exactly zero at t. A change of one of its voxels at frame tau is
// relevant unless the cell is inactive both at tau-1 and at tau. Between relevant changes every
// sample in the cell contributes the same as before.
//
// Like the TRL, the grid has a cursor frame, and the per-sample queries of the casters are a rank
// and one load (stateOf, nextOf). A state is kept for the cells with relevant changes only, by
// their rank among them: a cell ever active without one is active at every frame and never
// changes (steady()), and one never active is never read. Memory in proportion to what changes,
// not to the grid. How a cell with changes keeps them (docs/exactness.md §3):
// - up to kMaskFrames frames, as a mask of frames beside its last active frame, in one 4-byte
//   word (eventBits, as small as a state): its next change after the cursor is the mask's lowest
//   bit above it, so a seek moves no state and none is ever stale;
// - beyond, as a list (eventStart, eventFrame), with a state holding its first relevant change
//   after the cursor. A lazy seek leaves the `next` of the cells whose change fell due as it was;
//   nextOf then finds it again.
struct CellActivity {
  static constexpr std::uint16_t kNever = 0xFFFF;
  static constexpr int kMaskFrames = 24;  // a change at frame f (1 <= f < frames) is bit f
  static constexpr std::uint32_t kMaskBits = (std::uint32_t(1) << kMaskFrames) - 1;
  // How a built activity keeps its cells' changes: masks where they fit (Auto), or lists.
  enum class Events { Auto, Lists };

  struct State {
    // First relevant change after the cursor frame, `frames` if none; or, after a lazy seek, a
    // frame <= cursor (stale: read it through nextOf).
    std::uint16_t next;
    std::uint16_t lastActive;  // last frame the cell is active; kNever: never
  };

  Dims cells;
  int frames = 0;
  int cursor = 0;
  int threads = 0;  // seek's (build's; 0: all cores)
  bool stale = false;  // a lazy seek since the last eager one: some `next` may be stale
  // With lists (eventMasks false): per cell with events, by its rank among them (rank), its state.
  UninitializedVector<State> state;
  // With masks: per cell with events, by rank, its change frames (bits 0-23) and its last active
  // frame (bits 24-31); state, eventStart, eventFrame and wordNext are then empty.
  bool eventMasks = false;
  LargeVector<std::uint32_t> eventBits;
  std::uint32_t laterThanCursor = 0;  // with masks: the bits of the frames after the cursor (seek's)
  // The arrays per cell or per word of cells come from the LargeAllocator (huge pages, see there).
  LargeVector<std::uint64_t> everActiveBits;  // bit per cell: active at some frame
  LargeVector<std::uint64_t> liveBits;        // bit per cell: active at some frame >= cursor
  LargeVector<std::uint64_t> hasEvents;   // bit per cell: it has a relevant change
  LargeVector<std::uint32_t> rankBase;    // set bits of hasEvents before word w
  UninitializedVector<std::uint32_t> eventStart;  // per cell with events, plus one end entry
  // Relevant change frames, ascending per cell from eventStart: a byte each for TRLs of up to 256
  // frames (changes are at frames 1 .. 255), else two (byteFrames: which; the other is empty).
  UninitializedVector<std::uint8_t> eventFrame8;
  UninitializedVector<std::uint16_t> eventFrame16;
  bool byteFrames = true;
  int eventFrame(std::size_t i) const { return byteFrames ? int(eventFrame8[i]) : int(eventFrame16[i]); }
  LargeVector<std::uint16_t> wordNext;    // per 64-cell word of hasEvents: min of its cells' `next`
  // The cells that die after frame f (last active at f), as words of cells: entries
  // [dyingStart[f], dyingStart[f + 1]), word indices ascending, each with the mask of its cells
  // (a word shared by two of the build's plane chunks has two entries, one after the other).
  std::vector<std::uint32_t> dyingStart;
  UninitializedVector<std::uint32_t> dyingWord;
  UninitializedVector<std::uint64_t> dyingMask;

  // Seeks `trl` through every frame and leaves it and the cursor at frame 0. With `region`, cells
  // outside it (flag 0) are never active. `frames` > trl.frames() (a static modality, one frame, in
  // a study of `frames` frames) keeps the cells' state for every frame. `threads` (0: all cores)
  // share the cell planes; the result is the same for any number. With `stencil` = 1 (shaded
  // samples, whose gradients read one voxel more on every side), a change of any voxel of the
  // 4 x 4 x 4 around a cell is a change of the cell (docs/exactness.md §7); 0: its 8 corners.
  // `events`: how the cells' changes are kept (Auto: masks up to kMaskFrames frames).
  static CellActivity build(Trl& trl, const Classifier& classifier, const CellGrid* region = nullptr, int frames = 0,
                            int threads = 0, int stencil = 0, Events events = Events::Auto);
  // Moves the cursor to frame t (any direction), on the threads given to build(). Lazily (only
  // forward; backward seeks are eager), the cells' `next` is left as it was: a step then costs
  // the cells that die only, and a query of a cell whose change fell due costs a search of its
  // changes. The casters' rays visit far fewer cells per frame than change (in-core rendering).
  // With masks only the live bits move, lazily or not.
  void seek(int t, bool lazy = false);
  // The state of a cell ever active (a cell live or with events is).
  State stateOf(std::size_t cell) const {
    if (!((hasEvents[cell >> 6] >> (cell & 63)) & 1u)) return steady();
    const std::size_t r = rankOf(hasEvents, rankBase, cell);
    if (eventMasks) {
      const std::uint32_t e = eventBits[r];
      return {std::uint16_t(lowestFrame(e & laterThanCursor)), std::uint16_t(e >> kMaskFrames)};
    }
    return state[r];
  }
  // The state of an ever-active cell without events: active at every frame, no change ahead.
  State steady() const { return {std::uint16_t(frames), std::uint16_t(frames - 1)}; }
  // The cell's first relevant change after the cursor frame; s = stateOf(cell).
  int nextOf(std::size_t cell, State s) const { return int(s.next) > cursor ? int(s.next) : staleNext(cell); }

  // fn(cell, last active frame) for the cells ever active in [first, end), ascending: word by
  // word, the ranks of a word's cells with events counted on from its first (no rank per cell).
  template <class Fn>
  void forEachEverActiveIn(std::size_t first, std::size_t end, const Fn& fn) const {
    for (std::size_t w = first >> 6; w <= (end - 1) >> 6; ++w) {
      std::uint64_t bits = bitsWithin(everActiveBits[w], w, first, end);
      if (!bits) continue;
      const std::uint64_t events = hasEvents[w];
      const std::uint64_t before = (std::uint64_t(1) << std::countr_zero(bits)) - 1;  // the cells before the first
      std::size_t r = rankBase[w] + std::size_t(std::popcount(events & before));
      for (; bits; bits &= bits - 1) {
        const int b = std::countr_zero(bits);
        if (!((events >> b) & 1u)) {
          fn(w * 64 + std::size_t(b), frames - 1);
          continue;
        }
        fn(w * 64 + std::size_t(b), eventMasks ? int(eventBits[r] >> kMaskFrames) : int(state[r].lastActive));
        ++r;
      }
    }
  }
  bool everActive(std::size_t cell) const { return (everActiveBits[cell >> 6] >> (cell & 63)) & 1u; }
  // Active at some frame >= the cursor frame (activeFrom(cell, cursor), from a bit: the casters'
  // first test, on an array 32 times smaller than `state`).
  bool live(std::size_t cell) const { return (liveBits[cell >> 6] >> (cell & 63)) & 1u; }
  // Active at some frame >= t.
  static bool activeFrom(State s, int t) { return s.lastActive != kNever && int(s.lastActive) >= t; }
  bool activeFrom(std::size_t cell, int t) const { return everActive(cell) && activeFrom(stateOf(cell), t); }
  // The first relevant change frame > t, for any t; `frames` when there is none.
  int nextRelevantChange(std::size_t cell, int t) const;
  // Relevant change frames in (a, b], ascending, appended to out.
  void relevantChangesIn(std::size_t cell, int a, int b, std::vector<int>& out) const;
  std::size_t bytes() const;
  // Rank of a cell among those with events (valid when its bit is set).
  std::size_t rank(std::size_t cell) const { return rankOf(hasEvents, rankBase, cell); }

 private:
  // Clears the live bits of the cells whose last active frame is f.
  void clearLive(int f);
  int staleNext(std::size_t cell) const;
  // The first change frame > t of the cell of rank r among those with events; `frames` if none.
  int changeAfter(std::size_t r, int t) const;
  // The same from a cell's mask word e (eventMasks), for any t.
  int maskChangeAfter(std::uint32_t e, int t) const { return lowestFrame(e & maskAfter(t)); }
  // The lowest frame among mask bits; `frames` for none (countr_zero is then 32, past every frame).
  int lowestFrame(std::uint32_t bits) const { return std::min(std::countr_zero(bits), frames); }
  // The mask bits of the frames after t, for any t.
  static std::uint32_t maskAfter(int t) {
    return t < 0 ? kMaskBits : t >= kMaskFrames ? 0 : kMaskBits & (~std::uint32_t(1) << t);
  }
};

}  // namespace tvcast
