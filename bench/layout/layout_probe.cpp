// The bench of the issue's question "does a bricked voxel layout help oblique rays on large
// volumes?": the sampling kernel's steps (locate, trilinear interpolation from 32-bit gathers of
// voxel pairs, the classifier's interpolated table lookup) over the same rays of the same uint8
// volume, stored linearly (x fastest, as tvcast keeps its frames) and in bricks of B³ cells whose
// (B + 1)³ voxels (a one-voxel apron) are stored together, so that every cell's 8 corners lie in
// one brick. Only the voxel addresses differ; both give the same values (the checksums match).
//
//   build/layout_probe [--size N] [--image N] [--threads N]
//
// prints per layout and view the samples per ray, ns per sample per thread and the checksum.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "bench/layout/layout_probe.cpp"
#include <hwy/foreach_target.h>  // must come before highway.h
#include <hwy/highway.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "core/parallel.h"

#ifndef LAYOUT_PROBE_TYPES  // once, though foreach_target includes the file once per target
#define LAYOUT_PROBE_TYPES
namespace probe {

// A layout's voxels, one byte each. Linear (brick 0): voxel (i, j, k) at (k n + j) n + i. Bricked
// (B a power of two): cell (i, j, k) in brick (i / B, j / B, k / B), whose (B + 1)³ voxels are stored
// x fastest from the brick's start, padded to a multiple of 64 bytes.
struct Layout {
  int brick = 0;  // B; 0: linear
  int n = 0;      // voxels per axis
  int nb = 0;     // bricks per axis
  int side = 0, brickBytes = 0;
  std::vector<std::uint8_t> bytes;
};

struct Rays {  // index-space rays: o + s * d, s = 0, 1, ... count - 1 (float, as tvcast's IndexRay)
  std::vector<float> ox, oy, oz, dx, dy, dz;
  std::vector<int> count;
};

}  // namespace probe
#endif

HWY_BEFORE_NAMESPACE();
namespace probe {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;
using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using DU = hn::RebindToUnsigned<DF>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;

HWY_INLINE VF lerp(VF a, VF b, VF w) { return hn::Add(a, hn::Mul(w, hn::Sub(b, a))); }

// The voxels at byte offsets o and o + 1 (one 32-bit gather, as tvcast's pairAt).
HWY_INLINE void pairAt(const std::uint8_t* bytes, VI o, VF& v0, VF& v1) {
  const DF df;
  const DI di;
  const DU du;
  const auto w = hn::GatherOffset(du, reinterpret_cast<const std::uint32_t*>(bytes), o);
  v0 = hn::ConvertTo(df, hn::BitCast(di, hn::And(w, hn::Set(du, 0xFFu))));
  v1 = hn::ConvertTo(df, hn::BitCast(di, hn::And(hn::ShiftRight<8>(w), hn::Set(du, 0xFFu))));
}

// Samples of one ray, a vector at a time; returns the sum of their classified opacities.
double castRay(const Layout& L, const float* table, float ox, float oy, float oz, float dx, float dy, float dz,
               int count) {
  const DF df;
  const DI di;
  const int lanes = int(hn::Lanes(df));
  const VF hi = hn::Set(df, float(L.n - 1)), zero = hn::Zero(df);
  const VI maxCell = hn::Set(di, L.n - 2);
  const int side = L.brick ? L.side : L.n;  // voxel strides within a brick (linear: the grid)
  const VI sy = hn::Set(di, side), sz = hn::Set(di, side * side);
  VF sum = zero;
  for (int s = 0; s < count; s += lanes) {
    const VF kf = hn::ConvertTo(df, hn::Min(hn::Iota(di, s), hn::Set(di, count - 1)));
    VI c[3];
    VF w[3];
    const float o[3] = {ox, oy, oz}, d[3] = {dx, dy, dz};
    for (int a = 0; a < 3; ++a) {
      VF x = hn::Add(hn::Set(df, o[a]), hn::Mul(kf, hn::Set(df, d[a])));
      x = hn::IfThenElse(x < zero, zero, hn::IfThenElse(x > hi, hi, x));
      c[a] = hn::Min(hn::ConvertTo(di, x), maxCell);
      w[a] = hn::Sub(x, hn::ConvertTo(df, c[a]));
    }
    VI base;
    if (!L.brick) {
      base = hn::Add(hn::Mul(hn::Add(hn::Mul(c[2], hn::Set(di, L.n)), c[1]), hn::Set(di, L.n)), c[0]);
    } else {  // brick index, then the cell's corner within it
      const int shift = std::countr_zero(unsigned(L.brick));
      const VI bm = hn::Set(di, L.brick - 1);
      const VI b = hn::Add(hn::Mul(hn::Add(hn::Mul(hn::ShiftRightSame(c[2], shift), hn::Set(di, L.nb)),
                                           hn::ShiftRightSame(c[1], shift)),
                                   hn::Set(di, L.nb)),
                           hn::ShiftRightSame(c[0], shift));
      const VI local = hn::Add(hn::Mul(hn::Add(hn::Mul(hn::And(c[2], bm), sy), hn::And(c[1], bm)), sy), hn::And(c[0], bm));
      base = hn::Add(hn::Mul(b, hn::Set(di, L.brickBytes)), local);
    }
    VF v000, v100, v010, v110, v001, v101, v011, v111;
    pairAt(L.bytes.data(), base, v000, v100);
    pairAt(L.bytes.data(), hn::Add(base, sy), v010, v110);
    pairAt(L.bytes.data(), hn::Add(base, sz), v001, v101);
    pairAt(L.bytes.data(), hn::Add(hn::Add(base, sy), sz), v011, v111);
    const VF y0 = lerp(lerp(v000, v100, w[0]), lerp(v010, v110, w[0]), w[1]);
    const VF y1 = lerp(lerp(v001, v101, w[0]), lerp(v011, v111, w[0]), w[1]);
    const VF v = lerp(y0, y1, w[2]);
    // The classifier's step: its 256-entry table interpolated (opacity channel of rgba entries).
    const VI i = hn::Min(hn::ConvertTo(di, v), hn::Set(di, 254));
    const VF f = hn::Sub(v, hn::ConvertTo(df, i));
    const VI p = hn::Add(hn::ShiftLeft<2>(i), hn::Set(di, 3));
    const VF a = lerp(hn::GatherIndex(df, table, p), hn::GatherIndex(df, table, hn::Add(p, hn::Set(di, 4))), f);
    sum = hn::Add(sum, hn::IfThenElseZero(hn::FirstN(df, std::size_t(std::max(0, count - s))), a));
  }
  return double(hn::GetLane(hn::SumOfLanes(df, sum)));
}

const char* TargetName() { return hwy::TargetName(HWY_TARGET); }

}  // namespace HWY_NAMESPACE
}  // namespace probe
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace probe {

HWY_EXPORT(castRay);
HWY_EXPORT(TargetName);

// A smooth volume with structure at several scales (values 0..255).
std::uint8_t valueAt(int i, int j, int k, int n) {
  const double x = double(i) / n, y = double(j) / n, z = double(k) / n;
  const double f = 0.5 + 0.25 * std::sin(17.0 * x + 3.0 * y) * std::cos(13.0 * z) + 0.25 * std::sin(41.0 * (x + y + z));
  return std::uint8_t(std::clamp(f, 0.0, 1.0) * 255.0);
}

Layout makeLayout(int n, int brick) {
  Layout L;
  L.brick = brick;
  L.n = n;
  if (!brick) {
    L.bytes.resize(std::size_t(n) * n * n + 4);  // + 4: a 32-bit gather at the last voxel
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) L.bytes[(std::size_t(k) * n + j) * n + i] = valueAt(i, j, k, n);
    return L;
  }
  L.nb = (n - 1 + brick - 1) / brick;  // bricks of cells: n - 1 cells per axis
  L.side = brick + 1;
  L.brickBytes = (L.side * L.side * L.side + 63) / 64 * 64;
  L.bytes.assign(std::size_t(L.nb) * L.nb * L.nb * std::size_t(L.brickBytes) + 4, 0);
  for (int bk = 0; bk < L.nb; ++bk)
    for (int bj = 0; bj < L.nb; ++bj)
      for (int bi = 0; bi < L.nb; ++bi) {
        std::uint8_t* b = L.bytes.data() + ((std::size_t(bk) * L.nb + bj) * L.nb + bi) * std::size_t(L.brickBytes);
        for (int lk = 0; lk < L.side; ++lk)
          for (int lj = 0; lj < L.side; ++lj)
            for (int li = 0; li < L.side; ++li) {
              const int i = std::min(bi * brick + li, n - 1), j = std::min(bj * brick + lj, n - 1),
                        k = std::min(bk * brick + lk, n - 1);
              b[(lk * L.side + lj) * L.side + li] = valueAt(i, j, k, n);
            }
      }
  return L;
}

constexpr int kTile = 16;

// An image of rays from a pinhole on direction `view` (unit), through the grid's centre, with a
// field of view that just holds the grid; each ray's samples span its chord through the grid.
Rays makeRays(int n, int image, const double view[3], double step) {
  Rays r;
  const double c = 0.5 * (n - 1), dist = 2.5 * n;
  const double eye[3] = {c - dist * view[0], c - dist * view[1], c - dist * view[2]};
  double up[3] = {0, 0, 1};
  if (std::abs(view[2]) > 0.9) up[0] = 1, up[2] = 0;
  double u[3] = {view[1] * up[2] - view[2] * up[1], view[2] * up[0] - view[0] * up[2], view[0] * up[1] - view[1] * up[0]};
  const double ul = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  for (double& x : u) x /= ul;
  const double v[3] = {u[1] * view[2] - u[2] * view[1], u[2] * view[0] - u[0] * view[2], u[0] * view[1] - u[1] * view[0]};
  const double half = 0.9 * n / dist;
  for (int t = 0; t < image * image; ++t) {  // in tiles of kTile x kTile pixels, as tvcast casts them
      const int tilesX = (image + kTile - 1) / kTile, tile = t / (kTile * kTile), in = t % (kTile * kTile);
      const int px = (tile % tilesX) * kTile + in % kTile, py = (tile / tilesX) * kTile + in / kTile;
      if (px >= image || py >= image) continue;
      const double sx = (2.0 * (px + 0.5) / image - 1.0) * half, sy = (2.0 * (py + 0.5) / image - 1.0) * half;
      double d[3];
      for (int a = 0; a < 3; ++a) d[a] = view[a] + sx * u[a] + sy * v[a];
      const double dl = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      double t0 = 0, t1 = 1e30;
      for (int a = 0; a < 3; ++a) {
        d[a] /= dl;
        if (std::abs(d[a]) < 1e-12) continue;
        double ta = (0 - eye[a]) / d[a], tb = (n - 1 - eye[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta), t1 = std::min(t1, tb);
      }
      if (t1 <= t0) continue;
      r.ox.push_back(float(eye[0] + t0 * d[0])), r.oy.push_back(float(eye[1] + t0 * d[1])), r.oz.push_back(float(eye[2] + t0 * d[2]));
      r.dx.push_back(float(d[0] * step)), r.dy.push_back(float(d[1] * step)), r.dz.push_back(float(d[2] * step));
      r.count.push_back(int((t1 - t0) / step) + 1);
    }
  return r;
}

struct Result {
  double nsPerSample, samplesPerRay, checksum;
};

// Casts every ray in runs of kTile² consecutive rays (a tile, as tvcast schedules them) on the
// threads, three times; the best time.
Result run(const Layout& L, const Rays& r, const std::vector<float>& table, int threads) {
  const int rays = int(r.count.size()), per = kTile * kTile, runs = (rays + per - 1) / per;
  std::vector<double> sums(static_cast<std::size_t>(runs));
  double best = 1e30;
  for (int round = 0; round < 3; ++round) {
    const auto t0 = std::chrono::steady_clock::now();
    tvcast::forEachIndex(runs, threads, [&](int c) {
      double s = 0;
      for (int i = c * per; i < std::min(rays, (c + 1) * per); ++i)
        s += HWY_DYNAMIC_DISPATCH(castRay)(L, table.data(), r.ox[i], r.oy[i], r.oz[i], r.dx[i], r.dy[i], r.dz[i], r.count[i]);
      sums[std::size_t(c)] = s;
    });
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  double samples = 0, checksum = 0;
  for (int c : r.count) samples += c;
  for (double s : sums) checksum += s;
  return {best * 1e9 * threads / samples, samples / rays, checksum};
}

}  // namespace probe

int main(int argc, char** argv) {
  int n = 512, image = 512, threads = 2;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    const int v = std::atoi(argv[i + 1]);
    if (a == "--size" && v >= 16 && v <= 1024) n = v;
    else if (a == "--image" && v >= 16 && v <= 4096) image = v;
    else if (a == "--threads" && v >= 1 && v <= 256) threads = v;
    else {
      std::fprintf(stderr, "layout_probe: bad option %s %s (--size 16..1024, --image 16..4096, --threads 1..256)\n", argv[i], argv[i + 1]);
      return 2;
    }
  }
  std::vector<float> table(256 * 4);
  for (int e = 0; e < 256; ++e) table[std::size_t(e) * 4 + 3] = float(e) / 255.0f;
  const probe::Layout layouts[] = {probe::makeLayout(n, 0), probe::makeLayout(n, 4), probe::makeLayout(n, 8)};
  const char* names[] = {"linear", "bricks 4^3 (+apron)", "bricks 8^3 (+apron)"};
  struct View {
    const char* name;
    double d[3];
  };
  const double s3 = 1.0 / std::sqrt(3.0), s2 = 1.0 / std::sqrt(2.0);
  const View views[] = {{"along x", {1, 0, 0}}, {"along y", {0, 1, 0}}, {"along z", {0, 0, 1}},
                        {"oblique (1,1,0)", {s2, s2, 0}}, {"oblique (1,1,1)", {s3, s3, s3}}};
  std::printf("layout_probe: %d^3 uint8 voxels, %dx%d rays, step 0.5 voxel, %d threads, SIMD %s\n", n, image, image,
              threads, HWY_DYNAMIC_DISPATCH(probe::TargetName)());
  std::printf("%-18s %-22s %14s %16s %16s\n", "view", "layout", "samples/ray", "ns/sample/thread", "checksum");
  for (const View& v : views) {
    const probe::Rays rays = probe::makeRays(n, image, v.d, 0.5);
    for (int l = 0; l < 3; ++l) {
      const probe::Result r = probe::run(layouts[l], rays, table, threads);
      std::printf("%-18s %-22s %14.1f %16.2f %16.6e\n", v.name, names[l], r.samplesPerRay, r.nsPerSample, r.checksum);
    }
  }
  return 0;
}
#endif  // HWY_ONCE
