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
        forEachSetBitIn(a.everActiveBits, s, e, [&](std::size_t cell) {
          std::int32_t& b = bricksOfRow[(cell - s) / kSize];
          b = std::max(b, std::int32_t(a.stateOf(cell).lastActive));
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
  if (dir > 0)
    for (int i = 0; i < n; ++i) row[i] = std::uint8_t(std::min(int(row[i]), int(row[i - 1]) + 1));
  else
    for (int i = n - 1; i >= 0; --i) row[i] = std::uint8_t(std::min(int(row[i]), int(row[i + 1]) + 1));
}

}  // namespace

void BrickGrid::setRadii() {
  // Chebyshev distance transform: a forward and a backward pass over the 26-neighbourhood (each
  // looks at the 13 neighbours its order has visited), on a copy of the grid with a border of 255
  // on every side, which stands for "no brick" and changes no distance. Row by row (relaxRow).
  const Dims& b = bricks;
  const Dims p{b.x + 2, b.y + 2, b.z + 2};
  std::vector<std::uint8_t> dist(p.count(), 255);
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

void BrickGrid::setNearRadii(int threads) {
  const Dims& b = bricks;
  emptyRadius.resize(b.count());
  forEachIndex(b.z, threads, [&](int k) {
    for (int j = 0; j < b.y; ++j)
      for (int i = 0; i < b.x; ++i) {
        const std::size_t n = b.linear(i, j, k);
        if (lastActive[n] >= 0) {
          emptyRadius[n] = 0;
          continue;
        }
        std::uint8_t r = 2;
        for (int nk = std::max(k - 1, 0); nk <= std::min(k + 1, b.z - 1) && r == 2; ++nk)
          for (int nj = std::max(j - 1, 0); nj <= std::min(j + 1, b.y - 1) && r == 2; ++nj)
            for (int ni = std::max(i - 1, 0); ni <= std::min(i + 1, b.x - 1); ++ni)
              if (lastActive[b.linear(ni, nj, nk)] >= 0) {
                r = 1;
                break;
              }
        emptyRadius[n] = r;
      }
  });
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

namespace {

// Whether the ray, in brick idx over s .. min(next[exit], sMax), comes within delta of a
// neighbour active at `frame` (the brick ahead on the exit axis is the walk's next, the one behind
// on the entry axis its last: not looked at here).
bool nearActive(const BrickGrid& g, const glm::dvec3& o, const glm::dvec3& d, double s, const int idx[3],
                const double next[3], int exit, int entered, double sMax, int frame, double delta) {
  constexpr int kSize = BrickGrid::kSize;
  const int nb[3] = {g.bricks.x, g.bricks.y, g.bricks.z};
  const double sEnd = std::min(next[exit], sMax);
  int offsets[3];  // per axis the neighbours to look at: -1, 0, +1 (bits 0, 1, 2)
  for (int a = 0; a < 3; ++a) {
    const double x0 = o[a] + s * d[a], x1 = o[a] + sEnd * d[a];
    const bool nearLo = idx[a] > 0 && std::min(x0, x1) < idx[a] * kSize + delta;
    const bool nearHi = idx[a] < nb[a] - 1 && std::max(x0, x1) > (idx[a] + 1) * kSize - delta;
    const bool ahead = a == exit && next[exit] <= sMax, behind = a == entered;
    offsets[a] = 2 | (nearLo && !((ahead && d[a] < 0) || (behind && d[a] > 0)) ? 1 : 0) |
                 (nearHi && !((ahead && d[a] > 0) || (behind && d[a] < 0)) ? 4 : 0);
  }
  for (int dk = -1; dk <= 1; ++dk) {
    if (!((offsets[2] >> (dk + 1)) & 1)) continue;
    for (int dj = -1; dj <= 1; ++dj) {
      if (!((offsets[1] >> (dj + 1)) & 1)) continue;
      for (int di = -1; di <= 1; ++di)
        if (((offsets[0] >> (di + 1)) & 1) && g.lastActive[g.bricks.linear(idx[0] + di, idx[1] + dj, idx[2] + dk)] >= frame)
          return true;
    }
  }
  return false;
}

// A walk over the bricks a ray passes (a DDA over the brick planes, in double precision) from
// index-space position o at s = 0 along d (index space per sample) up to s = sMax: the s at which
// the first brick begins whose samples may lie in a brick active at `frame` — the brick itself,
// or a neighbour the ray comes within `delta` of (a float position's error); inf when none.
// `enterDir` gets |d| along the axis the ray entered that brick by (inf for the first).
double firstActiveS(const BrickGrid& g, const glm::dvec3& o, const glm::dvec3& d, double sMax, int frame,
                    double delta, double& enterDir) {
  constexpr int kSize = BrickGrid::kSize;
  constexpr double inf = std::numeric_limits<double>::infinity();
  const int nb[3] = {g.bricks.x, g.bricks.y, g.bricks.z};
  int idx[3];
  double next[3], step[3];  // s of the next brick plane per axis; s per brick
  for (int a = 0; a < 3; ++a) {
    idx[a] = std::clamp(int(std::floor(o[a] / kSize)), 0, nb[a] - 1);
    next[a] = inf;
    if (d[a] > 0 && idx[a] < nb[a] - 1) next[a] = ((idx[a] + 1) * kSize - o[a]) / d[a], step[a] = kSize / d[a];
    if (d[a] < 0 && idx[a] > 0) next[a] = (idx[a] * kSize - o[a]) / d[a], step[a] = -kSize / d[a];
  }
  int entered = -1;
  for (double s = 0.0; s <= sMax;) {
    const int exit = next[0] <= next[1] && next[0] <= next[2] ? 0 : (next[1] <= next[2] ? 1 : 2);
    const std::size_t here = g.bricks.linear(idx[0], idx[1], idx[2]);
    // emptyRadius >= 2: no neighbour is ever active (so none at `frame`), nothing to look at.
    if (g.lastActive[here] >= frame ||
        (g.emptyRadius[here] < 2 && nearActive(g, o, d, s, idx, next, exit, entered, sMax, frame, delta))) {
      enterDir = entered >= 0 ? std::abs(d[entered]) : inf;
      return s;
    }
    if (next[exit] > sMax) break;
    s = next[exit];
    idx[exit] += d[exit] > 0 ? 1 : -1;
    const bool edge = d[exit] > 0 ? idx[exit] == nb[exit] - 1 : idx[exit] == 0;
    next[exit] = edge ? inf : next[exit] + step[exit];
    entered = exit;
  }
  return inf;
}

}  // namespace

SampleRange BrickGrid::trim(const IndexRay& ray, SampleRange r, int frame) const {
  if (r.empty()) return r;
  // A float position errs from the double ray by at most delta (index units), a few ulps of its
  // magnitude with a wide margin; the samples are kept from a little before the walk's find.
  double scale = 1.0;
  for (int a = 0; a < 3; ++a)
    scale = std::max(scale, std::abs(ray.o[a]) + std::abs(ray.d[a]) * std::max(std::abs(double(r.k0)), std::abs(double(r.k1))));
  const double delta = 1e-5 * scale;
  const double span = double(r.k1) - double(r.k0);
  double dir = 0;
  const glm::dvec3 front = ray.o + double(r.k0) * ray.d;
  const double s0 = firstActiveS(*this, front, ray.d, span, frame, delta, dir);
  if (s0 == std::numeric_limits<double>::infinity()) return {};
  const double k0 = std::floor(double(r.k0) + s0 - 0.01 - delta / dir);
  const glm::dvec3 back = ray.o + double(r.k1) * ray.d;
  const double s1 = firstActiveS(*this, back, -ray.d, span, frame, delta, dir);
  // The walk back meets the brick the walk forward met; should rounding let it pass, keep the end.
  const double k1 = s1 == std::numeric_limits<double>::infinity() ? double(r.k1)
                                                                 : std::ceil(double(r.k1) - s1 + 0.01 + delta / dir);
  return {int(std::max(k0, double(r.k0))), int(std::min(k1, double(r.k1)))};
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
