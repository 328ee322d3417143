#include "render/brick_grid.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "core/parallel.h"
#include "core/ranked_bits.h"

namespace tvcast {

BrickGrid BrickGrid::build(const CellActivity& a, int threads) {
  BrickGrid g;
  const Dims& c = a.cells;
  g.bricks = bricksOver(c);
  g.lastActive.assign(g.bricks.count(), -1);
  // The cells ever active, from their bits (the state of the others is not kept), row by row; a
  // plane of bricks (kSize cell planes) per work item, its own bricks.
  forEachIndex(g.bricks.z, threads, [&](int bk) {
    for (int k = bk * kSize; k < std::min(c.z, (bk + 1) * kSize); ++k)
      for (int j = 0; j < c.y; ++j) {
        const std::size_t s = c.linear(0, j, k), e = s + std::size_t(c.x);  // the row's cells [s, e)
        std::int32_t* bricksOfRow = g.lastActive.data() + g.bricks.linear(0, j / kSize, bk);
        a.forEachEverActiveIn(s, e, [&](std::size_t cell, int last) {
          std::int32_t& b = bricksOfRow[(cell - s) / kSize];
          b = std::max(b, std::int32_t(last));
        });
      }
  });
  g.setRadii();
  return g;
}

namespace {

// One row of a pass of the Chebyshev distance transform over a padded grid (a border of 255 on
// every side): a brick takes the least of its distance and one more than that of a neighbour the
// pass has visited. Those are the 3 x 4 bricks of the rows in `earlier` (a row before it in the
// same plane, three in the plane before), then the brick before it in its own row, in the pass's
// direction `dir`. The first part is the same for every brick of the row (it vectorizes); the
// second is a scan. row[-1], row[n] and each earlier row's [-1], [n] are the border.
void relaxRow(std::uint8_t* __restrict row, const std::uint8_t* const earlier[4], int n, int dir) {
  const std::uint8_t *__restrict a = earlier[0], *__restrict b = earlier[1], *__restrict c = earlier[2],
                     *__restrict d = earlier[3];
  for (int i = 0; i < n; ++i) {
    unsigned m = std::min(std::min(a[i - 1], a[i]), a[i + 1]);
    m = std::min<unsigned>(m, std::min(std::min(b[i - 1], b[i]), b[i + 1]));
    m = std::min<unsigned>(m, std::min(std::min(c[i - 1], c[i]), c[i + 1]));
    m = std::min<unsigned>(m, std::min(std::min(d[i - 1], d[i]), d[i + 1]));
    row[i] = std::uint8_t(std::min<unsigned>(row[i], std::min(m + 1, 255u)));
  }
  // The scan keeps the brick before in a register: read back from memory, each step waited on the
  // store of the one before.
  if (dir > 0) {
    for (int i = 0, before = row[-1]; i < n; ++i) row[i] = std::uint8_t(before = std::min(int(row[i]), before + 1));
  } else {
    for (int i = n - 1, before = row[n]; i >= 0; --i) row[i] = std::uint8_t(before = std::min(int(row[i]), before + 1));
  }
}

}  // namespace

void BrickGrid::setRadii() {
  // Chebyshev distance transform: a forward and a backward pass over the 26-neighbourhood (each
  // looks at the 13 neighbours its order has visited), on a copy of the grid with a border of 255
  // on every side, which stands for "no brick" and changes no distance. Row by row (relaxRow).
  const Dims& b = bricks;
  const Dims p{b.x + 2, b.y + 2, b.z + 2};
  LargeVector<std::uint8_t> dist;
  reserveOnHugePages(dist, p.count());  // a temporary: whole huge pages
  dist.assign(p.count(), 255);
  for (int k = 0; k < b.z; ++k)
    for (int j = 0; j < b.y; ++j)
      for (int i = 0; i < b.x; ++i)
        if (lastActive[b.linear(i, j, k)] >= 0) dist[p.linear(i + 1, j + 1, k + 1)] = 0;
  auto rowAt = [&](int j, int k) { return dist.data() + p.linear(1, j, k); };
  auto pass = [&](int k, int j, int dir) {
    const std::uint8_t* const earlier[4] = {rowAt(j - dir, k), rowAt(j - 1, k - dir), rowAt(j, k - dir),
                                            rowAt(j + 1, k - dir)};
    relaxRow(rowAt(j, k), earlier, b.x, dir);
  };
  for (int k = 1; k <= b.z; ++k)
    for (int j = 1; j <= b.y; ++j) pass(k, j, 1);
  for (int k = b.z; k >= 1; --k)
    for (int j = b.y; j >= 1; --j) pass(k, j, -1);
  emptyRadius.resize(b.count());
  for (int k = 0; k < b.z; ++k)
    for (int j = 0; j < b.y; ++j) std::copy_n(rowAt(j + 1, k + 1), b.x, emptyRadius.data() + b.linear(0, j, k));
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
  constexpr int kNone = std::numeric_limits<int>::max();
  // Where the double ray leaves the region, moved in by `shrink` on every side.
  auto exitAt = [&](double shrink, double& exitDir) {
    double tExit = inf;
    for (int a = 0; a < 3; ++a) {
      const double d = ray.d[a], o = ray.o[a];
      if (d > 0 && hi[a] < inf) {
        const double t = (hi[a] - shrink - o) / d;
        if (t < tExit) tExit = t, exitDir = d;
      } else if (d < 0 && lo[a] > -inf) {
        const double t = (lo[a] + shrink - o) / d;
        if (t < tExit) tExit = t, exitDir = -d;
      }
    }
    return tExit;
  };
  double exitDir = 0.0;
  const double tOut = exitAt(0.0, exitDir);
  // Float positions err from the double ray by a few ulps of their magnitude; delta bounds that
  // with a wide margin. The samples leapt must lie at least delta inside the region on every
  // side (the float ones then lie in it): the ray at k must, and it leaves that inner region at
  // tExit (a convex region: the samples in between lie in it too).
  double scale = 1.0;
  for (int a = 0; a < 3; ++a)
    scale = std::max(scale, std::abs(ray.o[a]) + std::abs(ray.d[a]) * (tOut == inf ? double(k) : std::max(tOut, double(k))));
  const double delta = 1e-5 * scale;
  for (int a = 0; a < 3; ++a) {
    const double p = ray.o[a] + double(k) * ray.d[a];
    if ((lo[a] > -inf && p < lo[a] + delta) || (hi[a] < inf && p > hi[a] - delta)) return k + 1;
  }
  if (tOut == inf) return kNone;
  const double tExit = exitAt(delta, exitDir);
  const double kn = std::floor(tExit - 0.01);
  if (kn >= double(kNone)) return kNone;
  return std::max(k + 1, int(kn));
}

}  // namespace tvcast
