#include "render/active_brick_sums.h"

#include <algorithm>
#include <cmath>
#include <limits>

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
  const std::int32_t* last = grid.lastActive.data();
  sums_.build(b, threads, [&](int i, int j, int k) { return last[b.linear(i, j, k)] >= frame; });
}

bool ActiveBrickSums::mayMeetActive(const IndexRay& ray, int ka, int kb, double delta) const {
  const Dims& b = sums_.dims();
  const int nb[3] = {b.x, b.y, b.z};
  int lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    const double pa = ray.o[a] + double(ka) * ray.d[a], pb = ray.o[a] + double(kb) * ray.d[a];
    // A position's cell is its floor clamped to the grid's cells, its brick that over kSize: the
    // bricks of positions lo..hi are those of the ends (monotonic), clamped to the grid's bricks.
    // Clamped first, so that the truncation to int is the floor (a quarter is exact, kSize = 4).
    const double top = double(nb[a] - 1);
    lo[a] = int(std::clamp((std::min(pa, pb) - delta) * kInvSize, 0.0, top));
    hi[a] = int(std::clamp((std::max(pa, pb) + delta) * kInvSize, 0.0, top));
  }
  return count(lo, hi) > 0;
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
