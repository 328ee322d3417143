#pragma once
#include <cstdint>
#include <vector>

#include "render/caster.h"
#include "render/ray_intervals.h"

namespace tvcast {

// The rows of an image that a view's rays may sample: per row y the pixels rowX0[y] <= x <
// rowX1[y] (from the first to the last whose interval list is not empty; none when equal), and
// their slots, rowSlot[y] + x - rowX0[y], numbered row by row. Pixels outside are never cast.
struct Footprint {
  std::vector<int> rowX0, rowX1;
  std::vector<std::size_t> rowSlot;  // rows + 1 entries; the last is the number of slots
  std::size_t slots() const { return rowSlot.empty() ? 0 : rowSlot.back(); }
  std::size_t slot(int x, int y) const { return rowSlot[std::size_t(y)] + std::size_t(x - rowX0[std::size_t(y)]); }
};

// The paper's T-Buffer, over a view's footprint (the pixels outside it are never cast): per pixel
// the next frame at which the pixel must be recast, its sampling interval list and where that cast
// may resume. The list is kept as one sample range per modality (samples k0..k1 of the ray's
// lattice inside that modality's box); RayIntervals cuts it into the intervals of each modality
// combination, e.g. [MR], [MR+SPECT], [MR]. Entries are by footprint slot.
struct TBuffer {
  static constexpr std::uint16_t kNever = 0xFFFF;
  int modalities = 1;
  std::vector<std::uint16_t> next;     // kNever: never again
  std::vector<SampleRange> ranges;     // slot s, modality m at s * modalities + m
  std::vector<RayResume> resume;

  TBuffer() = default;
  TBuffer(std::size_t slots, int n)
      : modalities(n), next(slots, kNever), ranges(slots * std::size_t(n)), resume(slots) {}
  SampleRange* rangesOf(std::size_t slot) { return ranges.data() + slot * std::size_t(modalities); }
  // No interval at all: nothing to sample.
  bool empty(std::size_t slot) const {
    for (int m = 0; m < modalities; ++m)
      if (!ranges[slot * std::size_t(modalities) + std::size_t(m)].empty()) return false;
    return true;
  }
  std::size_t bytes() const {
    return next.size() * sizeof(next[0]) + ranges.size() * sizeof(ranges[0]) + resume.size() * sizeof(resume[0]);
  }
};

}  // namespace tvcast
