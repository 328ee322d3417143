#include "block_cache.h"

#include "region.h"

namespace tvcast {

void ResidentBlock::seek(int t) {
  if (block.trl.frames() > 1) block.trl.seek(t);
  if (activity.frames > 1) activity.seek(t);
}

std::shared_ptr<ResidentBlock> BlockCache::get(int modality, int span, int block, int frames,
                                               const Classifier& classifier, bool withActivity) {
  const Key key{modality, span, block, frames, withActivity};
  if (auto it = entries_.find(key); it != entries_.end()) {
    lru_.splice(lru_.begin(), lru_, it->second.lru);
    return it->second.block;
  }
  const StoredModality& m = store_->modalities()[std::size_t(modality)];
  const BlockInfo& info = m.spans[std::size_t(span)].blocks[std::size_t(block)];
  // Room for the block and for what reading it needs for a while (its file, payload and the
  // activity's scratch): about twice its resident size.
  const Dims cells = CellGrid::cellDims(info.voxelDims(m.layout.dims));
  const std::size_t estimate = std::size_t(info.trlBytes + info.rawBytes + info.bytes) +
                               (withActivity ? cells.count() * 6 : 0);
  evictFor(estimate);
  auto rb = std::make_shared<ResidentBlock>();
  rb->block = store_->read(modality, span, block);
  rb->info = &info;
  ++reads_;
  bytesRead_ += std::int64_t(rb->info->bytes);
  if (!rb->block.inside.empty())
    rb->region = std::make_shared<const CellGrid>(cellsInside(rb->block.inside, rb->block.trl.dims()));
  if (withActivity) rb->activity = CellActivity::build(rb->block.trl, classifier, rb->region.get(), frames, threads_);
  rb->bytes = rb->block.trl.bytes() + rb->activity.bytes() + rb->block.inside.size() +
              (rb->region ? rb->region->flag.size() : 0);
  evictFor(rb->bytes);
  lru_.push_front(key);
  entries_[key] = Entry{rb, lru_.begin()};
  resident_ += rb->bytes;
  peak_ = std::max(peak_, resident_);
  return rb;
}

void BlockCache::evictFor(std::size_t bytes) {
  // The least recently used blocks nobody else holds go first, until `bytes` more fit.
  for (auto it = lru_.end(); it != lru_.begin() && resident_ + bytes > budget_;) {
    --it;
    auto e = entries_.find(*it);
    if (e->second.block.use_count() > 1) continue;  // pinned by the unit being rendered
    resident_ -= e->second.block->bytes;
    entries_.erase(e);
    it = lru_.erase(it);
  }
}

void BlockCache::dropOtherSpans(int modality, int span) {
  for (auto it = entries_.begin(); it != entries_.end();) {
    if (std::get<0>(it->first) == modality && std::get<1>(it->first) != span && it->second.block.use_count() == 1) {
      resident_ -= it->second.block->bytes;
      lru_.erase(it->second.lru);
      it = entries_.erase(it);
    } else {
      ++it;
    }
  }
}

}  // namespace tvcast
