#include "brick_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tvcast {

BrickGrid BrickGrid::build(const CellActivity& a) {
  BrickGrid g;
  g.cells = a.cells;
  g.bricks = {(a.cells.x + kSize - 1) / kSize, (a.cells.y + kSize - 1) / kSize, (a.cells.z + kSize - 1) / kSize};
  g.lastActive.assign(g.bricks.count(), -1);
  for (int k = 0; k < a.cells.z; ++k)
    for (int j = 0; j < a.cells.y; ++j)
      for (int i = 0; i < a.cells.x; ++i) {
        const auto s = a.state[a.cells.linear(i, j, k)];
        if (s.lastActive == CellActivity::kNever) continue;
        auto& b = g.lastActive[g.bricks.linear(i / kSize, j / kSize, k / kSize)];
        b = std::max(b, std::int32_t(s.lastActive));
      }
  return g;
}

int BrickGrid::leap(const IndexRay& ray, const CellPosition& c, int k) const {
  // The brick's region of index space: positions whose (clamped) cell is in it; edge bricks extend
  // outwards, where positions clamp onto their cells.
  const int ci[3] = {c.i / kSize, c.j / kSize, c.k / kSize};
  const int nb[3] = {bricks.x, bricks.y, bricks.z};
  constexpr double inf = std::numeric_limits<double>::infinity();
  double tExit = inf, exitDir = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double lo = ci[a] == 0 ? -inf : double(ci[a] * kSize);
    const double hi = ci[a] == nb[a] - 1 ? inf : double((ci[a] + 1) * kSize);
    const double d = ray.d[a], o = ray.o[a];
    if (d > 0 && hi < inf) {
      const double t = (hi - o) / d;
      if (t < tExit) tExit = t, exitDir = d;
    } else if (d < 0 && lo > -inf) {
      const double t = (lo - o) / d;
      if (t < tExit) tExit = t, exitDir = -d;
    }
  }
  if (tExit == inf) return std::numeric_limits<int>::max();
  double scale = 1.0;
  for (int a = 0; a < 3; ++a) scale = std::max(scale, std::abs(ray.o[a]) + std::abs(ray.d[a]) * std::max(tExit, double(k)));
  // Float positions err by a few ulps of their magnitude: stay well inside the brick.
  const double margin = 0.01 + 1e-5 * scale / exitDir;
  const double kn = std::floor(tExit - margin);
  if (kn >= double(std::numeric_limits<int>::max())) return std::numeric_limits<int>::max();
  return std::max(k + 1, int(kn));
}

}  // namespace tvcast
