#pragma once
#include <glm/glm.hpp>

#include <cmath>
#include <cstddef>

#include "core/clamp_to_range.h"
#include "core/dims.h"

namespace tvcast {

enum class Interpolation { Trilinear, Nearest };

// The cell a sample falls in and its weights. Index-space positions are clamped to the voxel
// centres [0, n-1], so the grid's outer half voxels repeat the edge values.
// Trivial (no default values): the casters keep arrays of them per sample and per batch, written
// only where they are read (locate sets every member).
struct CellPosition {
  int i, j, k;      // cell origin, 0 <= i <= max(nx-2, 0)
  float wx, wy, wz;  // weights of the +1 voxels, in [0, 1]
};

inline CellPosition locate(const Dims& d, const glm::vec3& p) {
  CellPosition c;
  auto axis = [](float x, int n, int& i, float& w) {
    x = clampToRange(x, float(n - 1));
    i = int(x);
    if (i > n - 2) i = n > 1 ? n - 2 : 0;
    w = x - float(i);
  };
  axis(p.x, d.x, c.i, c.wx);
  axis(p.y, d.y, c.j, c.wy);
  axis(p.z, d.z, c.k, c.wz);
  return c;
}

inline std::size_t cellIndex(const Dims& cells, const CellPosition& c) { return cells.linear(c.i, c.j, c.k); }

// Value at a located sample; get(offset) returns the voxel at linear offset as float. Every
// sampler goes through this one function, so all methods interpolate with the same arithmetic.
template <class Get>
inline float sampleWith(const Get& get, const Dims& d, const CellPosition& c, Interpolation interp) {
  const std::size_t sx = d.x > 1 ? 1 : 0;
  const std::size_t sy = d.y > 1 ? std::size_t(d.x) : 0;
  const std::size_t sz = d.z > 1 ? std::size_t(d.x) * std::size_t(d.y) : 0;
  const std::size_t base = d.linear(c.i, c.j, c.k);
  if (interp == Interpolation::Nearest)
    return get(base + (c.wx >= 0.5f ? sx : 0) + (c.wy >= 0.5f ? sy : 0) + (c.wz >= 0.5f ? sz : 0));
  const float v000 = get(base), v100 = get(base + sx);
  const float v010 = get(base + sy), v110 = get(base + sx + sy);
  const float v001 = get(base + sz), v101 = get(base + sx + sz);
  const float v011 = get(base + sy + sz), v111 = get(base + sx + sy + sz);
  const float x00 = v000 + c.wx * (v100 - v000), x10 = v010 + c.wx * (v110 - v010);
  const float x01 = v001 + c.wx * (v101 - v001), x11 = v011 + c.wx * (v111 - v011);
  const float y0 = x00 + c.wy * (x10 - x00), y1 = x01 + c.wy * (x11 - x01);
  return y0 + c.wz * (y1 - y0);
}

// Value at a located sample of a dense grid; T is the stored voxel type.
template <class T>
inline float sampleAt(const T* v, const Dims& d, const CellPosition& c, Interpolation interp) {
  return sampleWith([v](std::size_t o) { return float(v[o]); }, d, c, interp);
}

}  // namespace tvcast
