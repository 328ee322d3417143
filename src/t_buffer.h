#pragma once
#include <cstdint>
#include <vector>

#include "caster.h"

namespace tvcast {

// The paper's T-Buffer: per pixel the next frame at which the pixel must be recast and its
// sampling interval (samples k0..k1 of the ray's lattice), and where that cast may resume.
struct TBuffer {
  static constexpr std::uint16_t kNever = 0xFFFF;
  int width = 0, height = 0;
  std::vector<std::uint16_t> next;     // row-major; kNever: never again
  std::vector<SampleRange> interval;
  std::vector<RayResume> resume;

  TBuffer() = default;
  TBuffer(int w, int h) : width(w), height(h), next(std::size_t(w) * std::size_t(h), kNever),
                          interval(std::size_t(w) * std::size_t(h)), resume(std::size_t(w) * std::size_t(h)) {}
  std::size_t bytes() const {
    return next.size() * sizeof(next[0]) + interval.size() * sizeof(interval[0]) + resume.size() * sizeof(resume[0]);
  }
};

}  // namespace tvcast
