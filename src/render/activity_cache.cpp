#include "render/activity_cache.h"

namespace tvcast {

ActivityCache::Entry& ActivityCache::at(int modality, const TransferFunction& tf, int stencil) {
  for (auto& e : entries_)
    if (e->modality == modality && e->stencil == stencil && e->tf == tf) return e->entry;
  entries_.push_back(std::make_unique<Keyed>(Keyed{modality, stencil, tf, {}}));
  ++builds_;
  return entries_.back()->entry;
}

}  // namespace tvcast
