#pragma once
#include <glm/glm.hpp>

#include <algorithm>
#include <climits>
#include <cmath>

#include "core/box.h"
#include "core/dims.h"
#include "core/ray.h"

namespace tvcast {

// A ray in one modality's continuous index space with one sample per step: sample k >= 0 lies at
// index position o + k * d (world t = (k + the pixel's lattice offset) * step_mm from the eye). Every method samples this one lattice, so
// leaping over samples never shifts the others.
struct IndexRay {
  glm::dvec3 o{0.0}, d{0.0};  // index space; d is the index-space step per sample
  glm::vec3 of{0.0f}, df{0.0f};
  glm::vec3 position(int k) const { return of + float(k) * df; }
};
IndexRay toIndexRay(const Ray& ray, const glm::dmat4& indexFromWorld, double step_mm);

// Inclusive range of sample numbers k0..k1 (empty when k0 > k1).
struct SampleRange {
  int k0 = 0, k1 = -1;
  bool empty() const { return k0 > k1; }
  SampleRange intersect(const SampleRange& o) const { return {std::max(k0, o.k0), std::min(k1, o.k1)}; }
};

// The lattice offset of pixel (x, y), in [0, 1) steps: interleaved gradient noise (Jimenez 2014),
// a low-discrepancy pattern of the pixel index alone, so every method, thread count, tile and
// out-of-core unit samples the same points.
inline double latticeOffset(int x, int y) {
  const double a = 0.06711056 * double(x) + 0.00583715 * double(y);
  const double b = 52.9829189 * (a - std::floor(a));
  return b - std::floor(b);
}

// SL3 (docs/exactness.md §4): a modality's sample range `r` after a cast at some frame, narrowed to
// the samples whose cell is still active at a later frame. firstActive..lastActive: the first and
// last such samples the cast visited (INT_MAX and anything below r.k0 when none); stop: the sample
// of early termination (INT_MAX: none); resumeK: the first sample of a resumed cast (INT_MIN: cast
// from the start). Samples the cast did not visit stay: those before resumeK and those after stop.
inline SampleRange refineSl3(const SampleRange& r, int firstActive, int lastActive, int stop, int resumeK = INT_MIN) {
  const bool terminated = stop != INT_MAX;
  if (r.empty() || (terminated && stop < r.k0)) return r;
  const bool resumed = resumeK > r.k0, cut = terminated && stop < r.k1;
  SampleRange o;
  o.k0 = resumed ? r.k0 : firstActive != INT_MAX ? firstActive : cut ? stop + 1 : r.k1 + 1;
  o.k1 = cut ? r.k1 : resumed ? std::max(lastActive, std::min(resumeK - 1, r.k1)) : lastActive;
  return o;
}

// The samples k >= 0 whose index position lies inside `box` (index space).
SampleRange samplesInBox(const IndexRay& ray, const Box& box);

// The grid box of a volume in index space: [-0.5, n-0.5] on each axis.
Box gridBox(const Dims& d);

}  // namespace tvcast
