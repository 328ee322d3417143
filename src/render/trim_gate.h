#pragma once
#include <cstdint>

#include "render/index_ray.h"
#include "render/sample_kernel.h"

namespace tvcast {

// Whether the rays of one tile are worth trimming to the bricks active at their frame
// (FrameBricks::trim). A trim costs about as much as valuing a batch of samples that are all zero,
// so where the active bricks fill most of their box (a growing ball) trimming loses, and where they
// are scattered (several balls) it wins (tvcast bench of camera orbits, docs/exactness.md §12). The
// tile trims while its trims save at least a batch each on average: its first kProbe rays are
// trimmed, then every kEvery-th ray (to keep measuring), and the others while the average holds.
// Either way the frames are the same (only zero samples are left out); the choice depends on the
// tile's rays alone, so it is the same for any thread count.
class TrimGate {
 public:
  static constexpr int kProbe = 8, kEvery = 16;
  static constexpr std::int64_t kPays = SampleBatch::kCapacity;  // samples saved per trim

  // Whether to trim the tile's next ray.
  bool next() {
    ++rays_;
    return trims_ < kProbe || rays_ % kEvery == 0 || saved_ >= kPays * trims_;
  }
  // A ray's range before and after its trim.
  void took(const SampleRange& before, const SampleRange& after) {
    ++trims_;
    saved_ += length(before) - length(after);
  }

 private:
  static std::int64_t length(const SampleRange& r) { return r.empty() ? 0 : std::int64_t(r.k1) - r.k0 + 1; }
  std::int64_t rays_ = 0, trims_ = 0, saved_ = 0;
};

}  // namespace tvcast
