#include "core/box.h"

#include <limits>

namespace tvcast {

Box sampleBoxAround(const Box& voxels, const glm::dvec3& gridLo, const glm::dvec3& gridHi) {
  return Box{voxels.lo - 1.5, voxels.hi + 1.5}.intersect(Box{gridLo, gridHi});
}

std::optional<Interval> intersect(const Box& box, const glm::dvec3& o, const glm::dvec3& d, double tMin) {
  if (box.empty()) return std::nullopt;
  double t0 = tMin, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (o[a] < box.lo[a] || o[a] > box.hi[a]) return std::nullopt;
      continue;
    }
    const double inv = 1.0 / d[a];
    double ta = (box.lo[a] - o[a]) * inv, tb = (box.hi[a] - o[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    if (ta > t0) t0 = ta;
    if (tb < t1) t1 = tb;
    if (t0 > t1) return std::nullopt;
  }
  return Interval{t0, t1};
}

}  // namespace tvcast
