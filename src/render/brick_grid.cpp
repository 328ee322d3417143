#include "render/brick_grid.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

namespace tvcast {

BrickGrid BrickGrid::build(const CellActivity& a) {
  BrickGrid g;
  const Dims& c = a.cells;
  g.bricks = {(c.x + kSize - 1) / kSize, (c.y + kSize - 1) / kSize, (c.z + kSize - 1) / kSize};
  g.lastActive.assign(g.bricks.count(), -1);
  // The cells ever active, from their bits (the state of the others is not kept).
  for (std::size_t w = 0; w < a.everActiveBits.size(); ++w)
    for (std::uint64_t bits = a.everActiveBits[w]; bits; bits &= bits - 1) {
      const std::size_t cell = w * 64 + std::size_t(std::countr_zero(bits));
      const int i = int(cell % std::size_t(c.x)), j = int((cell / std::size_t(c.x)) % std::size_t(c.y));
      const int k = int(cell / (std::size_t(c.x) * std::size_t(c.y)));
      auto& b = g.lastActive[g.bricks.linear(i / kSize, j / kSize, k / kSize)];
      b = std::max(b, std::int32_t(a.state[cell].lastActive));
    }
  // Chebyshev distance transform: a forward and a backward pass over the 26-neighbourhood.
  const Dims& b = g.bricks;
  std::vector<int> dist(b.count());
  for (std::size_t n = 0; n < dist.size(); ++n) dist[n] = g.lastActive[n] >= 0 ? 0 : 255;
  auto relax = [&](int i, int j, int k, int sign) {
    int& d = dist[b.linear(i, j, k)];
    for (int dk = -1; dk <= 1; ++dk)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          // Only the neighbours already visited in this pass's order.
          const int order = dk * 9 + dj * 3 + di;
          if (order * sign >= 0) continue;
          const int ni = i + di, nj = j + dj, nk = k + dk;
          if (ni < 0 || nj < 0 || nk < 0 || ni >= b.x || nj >= b.y || nk >= b.z) continue;
          d = std::min(d, dist[b.linear(ni, nj, nk)] + 1);
        }
  };
  for (int k = 0; k < b.z; ++k)
    for (int j = 0; j < b.y; ++j)
      for (int i = 0; i < b.x; ++i) relax(i, j, k, 1);
  for (int k = b.z - 1; k >= 0; --k)
    for (int j = b.y - 1; j >= 0; --j)
      for (int i = b.x - 1; i >= 0; --i) relax(i, j, k, -1);
  g.emptyRadius.resize(dist.size());
  for (std::size_t n = 0; n < dist.size(); ++n) g.emptyRadius[n] = std::uint8_t(std::min(dist[n], 255));
  return g;
}

int BrickGrid::leap(const IndexRay& ray, const CellPosition& c, int k, int radius) const {
  // The cube's region of index space: positions whose (clamped) cell is in it; at the grid's edges
  // it extends outwards, where positions clamp onto the edge cells.
  const int ci[3] = {c.i / kSize, c.j / kSize, c.k / kSize};
  const int nb[3] = {bricks.x, bricks.y, bricks.z};
  constexpr double inf = std::numeric_limits<double>::infinity();
  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    const int blo = ci[a] - (radius - 1), bhi = ci[a] + (radius - 1);
    lo[a] = blo <= 0 ? -inf : double(blo * kSize);
    hi[a] = bhi >= nb[a] - 1 ? inf : double((bhi + 1) * kSize);
  }
  return leapOutOf(ray, lo, hi, k);
}

int leapOutOf(const IndexRay& ray, const double lo[3], const double hi[3], int k) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  double tExit = inf, exitDir = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double d = ray.d[a], o = ray.o[a];
    if (d > 0 && hi[a] < inf) {
      const double t = (hi[a] - o) / d;
      if (t < tExit) tExit = t, exitDir = d;
    } else if (d < 0 && lo[a] > -inf) {
      const double t = (lo[a] - o) / d;
      if (t < tExit) tExit = t, exitDir = -d;
    }
  }
  if (tExit == inf) return std::numeric_limits<int>::max();
  double scale = 1.0;
  for (int a = 0; a < 3; ++a)
    scale = std::max(scale, std::abs(ray.o[a]) + std::abs(ray.d[a]) * std::max(tExit, double(k)));
  // Float positions err by a few ulps of their magnitude: stay well inside the cube.
  const double margin = 0.01 + 1e-5 * scale / exitDir;
  const double kn = std::floor(tExit - margin);
  if (kn >= double(std::numeric_limits<int>::max())) return std::numeric_limits<int>::max();
  return std::max(k + 1, int(kn));
}

}  // namespace tvcast
