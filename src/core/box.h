#pragma once
#include <glm/glm.hpp>

#include <optional>

#include "core/interval.h"
#include "core/ray.h"

namespace tvcast {

// An axis-aligned box [lo, hi] in some space (index space for the caster's boxes).
struct Box {
  glm::dvec3 lo{0.0}, hi{-1.0};
  bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
  bool contains(const glm::dvec3& p) const {
    return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z;
  }
  Box intersect(const Box& o) const { return {glm::max(lo, o.lo), glm::min(hi, o.hi)}; }
  // Corner c, 0 <= c < 8: bit 0 takes hi.x, bit 1 hi.y, bit 2 hi.z.
  glm::dvec3 corner(int c) const { return {(c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z}; }
  // The axis-aligned box around this box's corners mapped by `m` (e.g. worldFromIndex).
  Box transformed(const glm::dmat4& m) const {
    Box out{glm::dvec3(1e300), glm::dvec3(-1e300)};
    for (int c = 0; c < 8; ++c) {
      const glm::dvec3 p(m * glm::dvec4(corner(c), 1.0));
      out.lo = glm::min(out.lo, p);
      out.hi = glm::max(out.hi, p);
    }
    return out;
  }
};

// The index-space box of the samples that can depend on the voxels (voxel centres) of `voxels`:
// one voxel around them, plus half a voxel for rounding, within the grid box [-0.5, n-0.5].
Box sampleBoxAround(const Box& voxels, const glm::dvec3& gridLo, const glm::dvec3& gridHi);

// The t-range of o + t*d inside `box`, clipped to t >= tMin; nullopt on a miss. d need not be
// unit length; a zero component of d is handled as a ray parallel to that slab (inside it or not).
std::optional<Interval> intersect(const Box& box, const glm::dvec3& o, const glm::dvec3& d, double tMin = 0.0);

}  // namespace tvcast
