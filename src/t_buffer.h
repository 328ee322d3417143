#pragma once
#include <cstdint>
#include <vector>

#include "caster.h"
#include "ray_intervals.h"

namespace tvcast {

// The paper's T-Buffer: per pixel the next frame at which the pixel must be recast, its sampling
// interval list and where that cast may resume. The list is kept as one sample range per modality
// (samples k0..k1 of the ray's lattice inside that modality's box); RayIntervals cuts it into the
// intervals of each modality combination, e.g. [MR], [MR+SPECT], [MR].
struct TBuffer {
  static constexpr std::uint16_t kNever = 0xFFFF;
  int width = 0, height = 0, modalities = 1;
  std::vector<std::uint16_t> next;     // row-major; kNever: never again
  std::vector<SampleRange> ranges;     // pixel p, modality m at p * modalities + m
  std::vector<RayResume> resume;

  TBuffer() = default;
  TBuffer(int w, int h, int n)
      : width(w), height(h), modalities(n), next(std::size_t(w) * std::size_t(h), kNever),
        ranges(std::size_t(w) * std::size_t(h) * std::size_t(n)), resume(std::size_t(w) * std::size_t(h)) {}
  SampleRange* rangesOf(std::size_t pixel) { return ranges.data() + pixel * std::size_t(modalities); }
  // No interval at all: nothing to sample.
  bool empty(std::size_t pixel) const {
    for (int m = 0; m < modalities; ++m)
      if (!ranges[pixel * std::size_t(modalities) + std::size_t(m)].empty()) return false;
    return true;
  }
  std::size_t bytes() const {
    return next.size() * sizeof(next[0]) + ranges.size() * sizeof(ranges[0]) + resume.size() * sizeof(resume[0]);
  }
};

}  // namespace tvcast
