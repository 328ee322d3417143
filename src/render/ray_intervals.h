#pragma once
#include <algorithm>
#include <optional>

#include "render/fusion.h"
#include "render/index_ray.h"

namespace tvcast {

// One sampling interval of a ray: samples k0..k1 of its lattice (t = k * step, world mm from the
// ray's origin), inside the boxes of exactly the modalities in `modalities`.
struct RayInterval {
  SampleRange samples;
  ModalityMask modalities = 0;
  double t0_mm = 0, t1_mm = 0;  // world mm along the ray: k0 * step, k1 * step
};

// The interval list of a ray, from the sample range of each modality (what the T-Buffer stores):
// the ray is cut wherever a modality's range starts or ends, and every piece sampled by at least
// one modality is an interval, e.g. [MR], [MR+SPECT], [MR]. Intervals come front to back.
class RayIntervals {
 public:
  // ranges[m], 0 <= m < n; only samples k >= fromK are listed.
  RayIntervals(const SampleRange* ranges, int n, double step_mm, int fromK = 0)
      : ranges_(ranges), n_(n), step_(step_mm) {
    for (int m = 0; m < n; ++m) {
      if (ranges[m].empty() || ranges[m].k1 < fromK) continue;
      cuts_[cutCount_++] = std::max(ranges[m].k0, fromK);
      cuts_[cutCount_++] = ranges[m].k1 + 1;
    }
    std::sort(cuts_, cuts_ + cutCount_);
    cutCount_ = int(std::unique(cuts_, cuts_ + cutCount_) - cuts_);
  }

  std::optional<RayInterval> next() {
    while (i_ + 1 < cutCount_) {
      const int k0 = cuts_[i_], k1 = cuts_[i_ + 1] - 1;
      ++i_;
      ModalityMask mask = 0;
      for (int m = 0; m < n_; ++m)
        if (!ranges_[m].empty() && ranges_[m].k0 <= k0 && k1 <= ranges_[m].k1) mask |= ModalityMask(1u << m);
      if (mask) return RayInterval{{k0, k1}, mask, k0 * step_, k1 * step_};
    }
    return std::nullopt;
  }

 private:
  const SampleRange* ranges_;
  int n_;
  double step_;
  int cuts_[2 * kMaxModalities] = {};
  int cutCount_ = 0, i_ = 0;
};

}  // namespace tvcast
