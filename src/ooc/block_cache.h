#pragma once
#include <cstdint>
#include <list>
#include <map>
#include <memory>
#include <tuple>
#include <utility>
#include <vector>

#include "classify/classifier.h"
#include "ooc/block_store.h"
#include "trl/cell_activity.h"
#include "trl/cell_grid.h"

namespace tvcast {

// A block in memory as the out-of-core casters sample it: its TRL and the cell activity of its
// cells for the classifier (cursors at the same span frame), and its region's cells.
struct ResidentBlock {
  LoadedBlock block;
  CellActivity activity;
  std::shared_ptr<const CellGrid> region;  // nullptr: no region
  const BlockInfo* info = nullptr;
  std::size_t bytes = 0;
  // Moves the TRL and activity cursors to span frame t (static blocks: activity only).
  void seek(int t);
};

// The blocks resident under a byte budget, least recently used evicted first. Blocks in use by the
// unit being rendered are pinned: a unit whose blocks exceed the budget on their own still loads.
class BlockCache {
 public:
  // threads: for each block's cell activity (0: all cores).
  BlockCache(std::shared_ptr<const BlockStore> store, std::size_t budget, int threads = 0)
      : store_(std::move(store)), budget_(budget), threads_(threads) {}

  // The block, read and prepared when not resident; `frames`: the span's frames (a static
  // modality's blocks keep their activity for that many). Without `withActivity` (brute force)
  // no cell activity is built.
  std::shared_ptr<ResidentBlock> get(int modality, int span, int block, int frames, const Classifier& classifier,
                                     bool withActivity = true);

  // The block at span frame t from its frame-to-frame files (FrameBlock): its base when it is not
  // resident, then its slice of frame t unless it is at t already.
  std::shared_ptr<FrameBlock> getFrame(int modality, int span, int block, int t);

  // Moves the listed frame blocks (modality, span, block: each once) to span frame t on the
  // cache's threads, so that getFrame finds them there: each resident one by its slice, and each
  // other one read (base and slice) and kept when the listed blocks fit half the budget together
  // (else those are left to getFrame, one by one).
  struct FrameRef {
    int modality, span, block;
  };
  void prepareFrames(const std::vector<FrameRef>& blocks, int t);

  // The block at span frame t as a copy of its own, for a block that several units share (Simul
  // renders every frame of a span through one unit before the next): one copy per frame, each
  // made from a resident state of the block (any slice applies to any state) or its base, while
  // the budget holds them.
  std::shared_ptr<FrameBlock> getFrameCopy(int modality, int span, int block, int t);

  // The block at each span frame t0..t1 as copies (getFrameCopy), those not resident made in
  // parallel from one resident state of the block, which must exist (getFrame or getFrameCopy
  // first). Element i is frame t0 + i.
  std::vector<std::shared_ptr<FrameBlock>> getFrameCopies(int modality, int span, int block, int t0, int t1);

  // Drops the block's frame copies nobody holds (the last unit that shares it is done).
  void dropFrameCopies(int modality, int span, int block);

  // Evicts the blocks of a modality's other spans (a time-varying modality never goes back).
  void dropOtherSpans(int modality, int span);

  std::size_t residentBytes() const { return resident_; }
  std::size_t peakBytes() const { return peak_; }
  std::int64_t reads() const { return reads_; }
  std::int64_t copies() const { return copies_; }  // frame copies made (getFrameCopy)
  std::int64_t bytesRead() const { return bytesRead_; }
  std::size_t budget() const { return budget_; }

 private:
  void evictFor(std::size_t bytes);
  const BlockInfo& infoOf(int modality, int span, int block) const;
  // modality, span, block, frames (a frame copy: its frame + 1), kind (0: TRL only, 1: with
  // activity, 2: frame block, 3: frame copy)
  using Key = std::tuple<int, int, int, int, int>;
  struct Entry {
    std::shared_ptr<ResidentBlock> block;  // or
    std::shared_ptr<FrameBlock> frame;
    std::size_t bytes = 0;
    std::list<Key>::iterator lru;
    long users() const { return block ? block.use_count() : frame.use_count(); }
  };
  using Entries = std::map<Key, Entry>;
  void insert(const Key& key, Entry e);
  // The block's entries, [first, second).
  std::pair<Entries::iterator, Entries::iterator> entriesOf(int modality, int span, int block);
  // A resident state of the block (its frame block at a frame, or a frame copy); nullptr: none.
  std::shared_ptr<FrameBlock> residentState(int modality, int span, int block);
  void erase(Entries::iterator it);
  std::shared_ptr<const BlockStore> store_;
  std::size_t budget_;
  int threads_ = 0;
  Entries entries_;
  std::list<Key> lru_;  // most recent first
  std::size_t resident_ = 0, peak_ = 0;
  std::int64_t reads_ = 0, bytesRead_ = 0, copies_ = 0;
};

}  // namespace tvcast
