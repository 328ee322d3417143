#include "render/active_brick_sums.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/parallel.h"

namespace tvcast {

namespace {

constexpr double kInvSize = 1.0 / BrickGrid::kSize;
static_assert(BrickGrid::kSize == 4, "kInvSize must be exact");
// Trimming's runs of samples: the first one tested, and the shortest, so the range kept starts and
// ends within kMinRun samples of where the samples may meet an active brick. Shorter runs trim a few
// more samples with more tests, which cost more than the samples (tvcast bench of camera orbits,
// docs/exactness.md §12).
constexpr int kFirstRun = 16, kMinRun = 8;

}  // namespace

void ActiveBrickSums::build(const BrickGrid& grid, int frame, int threads) {
  const Dims& b = grid.bricks;
  if (b.count() >= std::size_t(std::numeric_limits<std::int32_t>::max()))
    throw std::length_error("ActiveBrickSums: too many bricks for 32-bit counts");
  nb_[0] = b.x, nb_[1] = b.y, nb_[2] = b.z;
  const std::size_t sx = std::size_t(b.x) + 1, sy = std::size_t(b.y) + 1, sz = std::size_t(b.z) + 1;
  sums_.assign(sx * sy * sz, 0);
  std::int32_t* s = sums_.data();
  // Per plane k + 1, the sums within brick plane k; then along z, plane by plane, per row.
  forEachIndex(b.z, threads, [&](int k) {
    std::int32_t* plane = s + (std::size_t(k) + 1) * sx * sy;
    for (int j = 0; j < b.y; ++j) {
      std::int32_t row = 0;
      const std::int32_t* last = grid.lastActive.data() + b.linear(0, j, k);
      std::int32_t* out = plane + (std::size_t(j) + 1) * sx;
      const std::int32_t* above = plane + std::size_t(j) * sx;
      for (int i = 0; i < b.x; ++i) {
        row += last[i] >= frame ? 1 : 0;
        out[i + 1] = above[i + 1] + row;
      }
    }
  });
  forEachIndex(b.y, threads, [&](int j) {
    for (int k = 1; k < b.z; ++k) {
      std::int32_t* out = s + (std::size_t(k) + 1) * sx * sy + (std::size_t(j) + 1) * sx;
      const std::int32_t* below = out - sx * sy;
      for (std::size_t i = 1; i < sx; ++i) out[i] += below[i];
    }
  });
}

inline std::int64_t ActiveBrickSums::countIn(const int lo[3], const int hi[3]) const {
  const std::size_t sx = std::size_t(nb_[0]) + 1, sxy = sx * (std::size_t(nb_[1]) + 1);
  const std::size_t x0 = std::size_t(lo[0]), x1 = std::size_t(hi[0]) + 1;
  const std::size_t y0 = std::size_t(lo[1]) * sx, y1 = (std::size_t(hi[1]) + 1) * sx;
  const std::size_t z0 = std::size_t(lo[2]) * sxy, z1 = (std::size_t(hi[2]) + 1) * sxy;
  const std::int32_t* s = sums_.data();
  const std::int64_t top = std::int64_t(s[z1 + y1 + x1]) - s[z1 + y1 + x0] - s[z1 + y0 + x1] + s[z1 + y0 + x0];
  const std::int64_t bottom = std::int64_t(s[z0 + y1 + x1]) - s[z0 + y1 + x0] - s[z0 + y0 + x1] + s[z0 + y0 + x0];
  return top - bottom;
}

std::int64_t ActiveBrickSums::count(const int lo[3], const int hi[3]) const { return countIn(lo, hi); }

bool ActiveBrickSums::mayMeetActive(const IndexRay& ray, int ka, int kb, double delta) const {
  int lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    const double pa = ray.o[a] + double(ka) * ray.d[a], pb = ray.o[a] + double(kb) * ray.d[a];
    // A position's cell is its floor clamped to the grid's cells, its brick that over kSize: the
    // bricks of positions lo..hi are those of the ends (monotonic), clamped to the grid's bricks.
    // Clamped first, so that the truncation to int is the floor (a quarter is exact, kSize = 4).
    const double top = double(nb_[a] - 1);
    lo[a] = int(std::clamp((std::min(pa, pb) - delta) * kInvSize, 0.0, top));
    hi[a] = int(std::clamp((std::max(pa, pb) + delta) * kInvSize, 0.0, top));
  }
  return countIn(lo, hi) > 0;
}

SampleRange ActiveBrickSums::trim(const IndexRay& ray, SampleRange r) const {
  if (r.empty()) return r;
  // A float position errs from the double ray by at most delta (index units), a few ulps of its
  // magnitude with a wide margin (docs/exactness.md §12).
  const double kFar = std::max(std::abs(double(r.k0)), std::abs(double(r.k1)));
  double scale = 1.0;
  for (int a = 0; a < 3; ++a) scale = std::max(scale, std::abs(ray.o[a]) + std::abs(ray.d[a]) * kFar);
  const double delta = 1e-5 * scale;
  // From sample `from` on in direction dir (+1, -1), `count` samples: the offset of the first run of
  // at most kMinRun samples that may meet an active brick (count: none). Runs double while they
  // miss; a run that may meet one is halved, its first half looked at before its second.
  auto first = [&](int from, int dir, int count) {
    auto meets = [&](int t0, int t1) { return mayMeetActive(ray, from + dir * t0, from + dir * t1, delta); };
    int t = 0, run = kFirstRun;
    bool known = false;  // the run [t, t + run) may meet one (tested)
    while (t < count) {
      const int n = std::min(run, count - t);
      if (!known && !meets(t, t + n - 1)) {
        t += n;
        run = std::min(run * 2, 1 << 20);
        continue;
      }
      if (n <= kMinRun) return t;
      const int half = n / 2;
      known = meets(t, t + half - 1);
      if (known) {
        run = half;
      } else {
        t += half;
        run = n - half;
      }
    }
    return count;
  };
  if (std::int64_t(r.k1) - r.k0 >= std::numeric_limits<int>::max()) return r;  // kept whole: exact too
  const int len = r.k1 - r.k0 + 1;
  const int front = first(r.k0, 1, len);
  if (front == len) return {};
  const int back = first(r.k1, -1, len - front);
  return {r.k0 + front, r.k1 - back};
}

}  // namespace tvcast
