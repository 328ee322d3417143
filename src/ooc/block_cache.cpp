#include "ooc/block_cache.h"

#include <climits>
#include <stdexcept>

#include "core/parallel.h"
#include "trl/cell_grid.h"

namespace tvcast {

void ResidentBlock::seek(int t) {
  if (block.trl.frames() > 1) block.trl.seek(t);
  if (activity.frames > 1) activity.seek(t);
}

std::shared_ptr<ResidentBlock> BlockCache::get(int modality, int span, int block, int frames,
                                               const Classifier& classifier, bool withActivity) {
  const Key key{modality, span, block, frames, withActivity ? 1 : 0};
  if (auto it = entries_.find(key); it != entries_.end()) {
    lru_.splice(lru_.begin(), lru_, it->second.lru);
    return it->second.block;
  }
  const StoredModality& m = store_->modalities()[std::size_t(modality)];
  const BlockInfo& info = m.spans[std::size_t(span)].blocks[std::size_t(block)];
  // Room for the block and for what reading it needs for a while (its file, payload and the
  // activity's scratch): about twice its resident size.
  const Dims cells = CellGrid::cellDims(m.blockVoxels(info));
  const std::size_t estimate = std::size_t(info.trlBytes + info.rawBytes + info.bytes) +
                               (withActivity ? cells.count() * 6 : 0);
  evictFor(estimate);
  auto rb = std::make_shared<ResidentBlock>();
  rb->block = store_->read(modality, span, block);
  rb->info = &info;
  ++reads_;
  bytesRead_ += std::int64_t(rb->info->bytes);
  if (!rb->block.regionCells.empty()) {
    auto region = std::make_shared<CellGrid>(rb->block.trl.dims());
    region->flag.assign(rb->block.regionCells.begin(), rb->block.regionCells.end());
    rb->block.regionCells = {};
    rb->region = std::move(region);
  }
  // With a halo, the changes of the voxels a shaded sample's gradients read are the cell's too.
  if (withActivity)
    rb->activity = CellActivity::build(rb->block.trl, classifier, rb->region.get(), frames, threads_, m.halo);
  rb->bytes = rb->block.trl.bytes() + rb->activity.bytes() + (rb->region ? rb->region->flag.size() : 0);
  insert(key, Entry{rb, nullptr, rb->bytes, {}});
  return rb;
}

const BlockInfo& BlockCache::infoOf(int modality, int span, int block) const {
  return store_->modalities()[std::size_t(modality)].spans[std::size_t(span)].blocks[std::size_t(block)];
}

std::shared_ptr<FrameBlock> BlockCache::getFrame(int modality, int span, int block, int t) {
  const Key key{modality, span, block, 0, 2};
  const BlockInfo& info = infoOf(modality, span, block);
  std::shared_ptr<FrameBlock> fb;
  if (auto it = entries_.find(key); it != entries_.end()) {
    lru_.splice(lru_.begin(), lru_, it->second.lru);
    fb = it->second.frame;
  } else {
    // Room for the block and its file while it is decoded.
    evictFor(std::size_t(info.base->rawBytes * 2 + info.base->bytes));
    fb = store_->readBase(modality, span, block);
    ++reads_;
    bytesRead_ += std::int64_t(info.base->bytes);
    insert(key, Entry{nullptr, fb, fb->bytes(), {}});
  }
  if (fb->frame() != t) {
    store_->readSlice(modality, span, block, t, *fb);
    ++reads_;
    bytesRead_ += std::int64_t(info.slices[std::size_t(t)].bytes);
  }
  return fb;
}

void BlockCache::prepareFrames(const std::vector<FrameRef>& blocks, int t) {
  struct Item {
    FrameRef ref;
    std::shared_ptr<FrameBlock> block;  // resident (pinned meanwhile), or read below
  };
  std::vector<Item> moving, missing;
  std::size_t bytes = 0, missingBytes = 0;
  for (const FrameRef& r : blocks) {
    if (auto it = entries_.find(Key{r.modality, r.span, r.block, 0, 2}); it != entries_.end()) {
      lru_.splice(lru_.begin(), lru_, it->second.lru);
      bytes += it->second.bytes;
      if (it->second.frame->frame() != t) moving.push_back({r, it->second.frame});
      continue;
    }
    missing.push_back({r, nullptr});
    const BlockInfo& info = infoOf(r.modality, r.span, r.block);
    missingBytes += std::size_t(info.base->rawBytes * 2 + info.base->bytes);  // getFrame's estimate
  }
  if (bytes + missingBytes > budget_ / 2) missing.clear();
  else evictFor(missingBytes);
  // Each item is a block of its own: its slice (and base) are read and applied independently.
  const int moved = int(moving.size());
  forEachIndex(moved + int(missing.size()), threads_, [&](int i) {
    Item& item = i < moved ? moving[std::size_t(i)] : missing[std::size_t(i - moved)];
    const FrameRef& r = item.ref;
    if (!item.block) item.block = store_->readBase(r.modality, r.span, r.block);
    store_->readSlice(r.modality, r.span, r.block, t, *item.block);
  });
  const auto count = [&](const StoredFile& f) {
    ++reads_;
    bytesRead_ += std::int64_t(f.bytes);
  };
  for (const Item& item : moving)
    count(infoOf(item.ref.modality, item.ref.span, item.ref.block).slices[std::size_t(t)]);
  for (Item& item : missing) {
    const FrameRef& r = item.ref;
    const BlockInfo& info = infoOf(r.modality, r.span, r.block);
    count(*info.base);
    count(info.slices[std::size_t(t)]);
    const std::size_t b = item.block->bytes();
    insert(Key{r.modality, r.span, r.block, 0, 2}, Entry{nullptr, std::move(item.block), b, {}});
  }
}

std::shared_ptr<FrameBlock> BlockCache::getFrameCopy(int modality, int span, int block, int t) {
  const Key key{modality, span, block, t + 1, 3};
  if (auto it = entries_.find(key); it != entries_.end()) {
    lru_.splice(lru_.begin(), lru_, it->second.lru);
    return it->second.frame;
  }
  const BlockInfo& info = infoOf(modality, span, block);
  const std::shared_ptr<FrameBlock> from = residentState(modality, span, block);
  evictFor(from ? from->bytes() : std::size_t(info.base->rawBytes * 2 + info.base->bytes));
  std::shared_ptr<FrameBlock> fb;
  if (from) {
    fb = std::make_shared<FrameBlock>(*from);
  } else {
    fb = store_->readBase(modality, span, block);
    ++reads_;
    bytesRead_ += std::int64_t(info.base->bytes);
  }
  store_->readSlice(modality, span, block, t, *fb);
  ++reads_;
  bytesRead_ += std::int64_t(info.slices[std::size_t(t)].bytes);
  insert(key, Entry{nullptr, fb, fb->bytes(), {}});
  ++copies_;
  return fb;
}

std::vector<std::shared_ptr<FrameBlock>> BlockCache::getFrameCopies(int modality, int span, int block, int t0,
                                                                    int t1) {
  std::vector<std::shared_ptr<FrameBlock>> out(std::size_t(t1 - t0 + 1));
  std::vector<int> missing;  // span frames
  for (int t = t0; t <= t1; ++t)
    if (auto it = entries_.find(Key{modality, span, block, t + 1, 3}); it != entries_.end()) {
      lru_.splice(lru_.begin(), lru_, it->second.lru);
      out[std::size_t(t - t0)] = it->second.frame;
    } else {
      missing.push_back(t);
    }
  if (missing.empty()) return out;
  const std::shared_ptr<const FrameBlock> from = residentState(modality, span, block);
  if (!from) throw std::logic_error("BlockCache::getFrameCopies: no resident state of the block to copy");
  evictFor(from->bytes() * missing.size());
  // Each copy is the resident state with its frame's slice applied (any slice applies to any state),
  // so they are made independently, on the cache's threads.
  forEachIndex(int(missing.size()), threads_, [&](int i) {
    auto fb = std::make_shared<FrameBlock>(*from);
    store_->readSlice(modality, span, block, missing[std::size_t(i)], *fb);
    out[std::size_t(missing[std::size_t(i)] - t0)] = std::move(fb);
  });
  const BlockInfo& info = infoOf(modality, span, block);
  for (const int t : missing) {
    const std::shared_ptr<FrameBlock>& fb = out[std::size_t(t - t0)];
    insert(Key{modality, span, block, t + 1, 3}, Entry{nullptr, fb, fb->bytes(), {}});
    ++reads_;
    bytesRead_ += std::int64_t(info.slices[std::size_t(t)].bytes);
    ++copies_;
  }
  return out;
}

std::pair<BlockCache::Entries::iterator, BlockCache::Entries::iterator> BlockCache::entriesOf(int modality, int span,
                                                                                                int block) {
  // The keys sort by block: the block's entries are consecutive.
  return {entries_.lower_bound(Key{modality, span, block, INT_MIN, INT_MIN}),
          entries_.upper_bound(Key{modality, span, block, INT_MAX, INT_MAX})};
}

std::shared_ptr<FrameBlock> BlockCache::residentState(int modality, int span, int block) {
  for (auto [it, end] = entriesOf(modality, span, block); it != end; ++it)
    if (it->second.frame && it->second.frame->frame() >= 0) return it->second.frame;
  return nullptr;
}

void BlockCache::dropFrameCopies(int modality, int span, int block) {
  for (auto [it, end] = entriesOf(modality, span, block); it != end;) {
    const auto at = it++;
    if (std::get<4>(at->first) == 3 && at->second.users() == 1) erase(at);
  }
}

void BlockCache::erase(Entries::iterator it) {
  resident_ -= it->second.bytes;
  lru_.erase(it->second.lru);
  entries_.erase(it);
}

void BlockCache::insert(const Key& key, Entry e) {
  evictFor(e.bytes);
  lru_.push_front(key);
  e.lru = lru_.begin();
  resident_ += e.bytes;
  entries_[key] = std::move(e);
  peak_ = std::max(peak_, resident_);
}

void BlockCache::evictFor(std::size_t bytes) {
  // The least recently used blocks nobody else holds go first, until `bytes` more fit.
  for (auto it = lru_.end(); it != lru_.begin() && resident_ + bytes > budget_;) {
    --it;
    auto e = entries_.find(*it);
    if (e->second.users() > 1) continue;  // pinned by the unit being rendered
    resident_ -= e->second.bytes;
    entries_.erase(e);
    it = lru_.erase(it);
  }
}

void BlockCache::dropOtherSpans(int modality, int span) {
  for (auto it = entries_.begin(); it != entries_.end();) {
    const auto at = it++;
    if (std::get<0>(at->first) == modality && std::get<1>(at->first) != span && at->second.users() == 1) erase(at);
  }
}

}  // namespace tvcast
