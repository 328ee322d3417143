#include "render/voxel_quads.h"

#include <algorithm>
#include <stdexcept>

#include "core/parallel.h"
#include "render/sample_kernel.h"

namespace tvcast {

bool VoxelQuads::suits(const Volume& v, Interpolation interp) {
  return v.type() == VoxelType::UInt8 && interp == Interpolation::Trilinear && v.dims().count() <= kMaxVoxels &&
         batchSamplable(v.dims());
}

void VoxelQuads::build(const Volume& v, int threads) {
  if (!suits(v, Interpolation::Trilinear)) throw std::logic_error("VoxelQuads::build of a grid without quads");
  const Dims d = v.dims();
  const std::size_t n = d.count(), sy = d.y > 1 ? std::size_t(d.x) : 0;
  const std::size_t plane = std::size_t(d.x) * std::size_t(d.y);
  const std::uint8_t* p = v.data<std::uint8_t>();
  words_.resize(n);
  std::uint32_t* w = words_.data();
  const std::size_t inner = n - std::min(n, sy + 1);  // words o < inner have all four voxels
  forEachIndex(d.z, threads, [&](int z) {             // slice z: words z * plane ..
    const std::size_t o0 = std::size_t(z) * plane, o1 = o0 + plane, mid = std::clamp(inner, o0, o1);
    for (std::size_t o = o0; o < mid; ++o)
      w[o] = std::uint32_t(p[o]) | std::uint32_t(p[o + 1]) << 8 | std::uint32_t(p[o + sy]) << 16 |
             std::uint32_t(p[o + sy + 1]) << 24;
    for (std::size_t o = mid; o < o1; ++o) {
      auto at = [&](std::size_t i) { return i < n ? std::uint32_t(p[i]) : 0u; };
      w[o] = at(o) | at(o + 1) << 8 | at(o + sy) << 16 | at(o + sy + 1) << 24;
    }
  });
  buildBrickMaxima(v, threads);
}

// Separably: per voxel row the maximum of each brick column's voxels (x in [B bx, B bx + B],
// clamped), per slice those of each brick row's voxel rows, then per brick those of its slices
// (B = kMaximaBrickCells).
void VoxelQuads::buildBrickMaxima(const Volume& v, int threads) {
  constexpr int B = kMaximaBrickCells;
  static_assert(B == 4, "a row's windows are its voxels x .. x + 4");
  const Dims d = v.dims(), n = maximaBricks(d);
  const std::size_t nx = std::size_t(n.x), plane = std::size_t(n.x) * std::size_t(n.y);
  const std::uint8_t* p = v.data<std::uint8_t>();
  rowMax_.resize(std::size_t(d.z) * plane);
  forEachIndex(d.z, threads, [&](int z) {
    thread_local std::vector<std::uint8_t> window, columns;
    window.resize(std::size_t(d.x));
    columns.resize(std::size_t(d.y) * nx);
    // Windows wholly inside the row: x + B <= d.x - 1.
    const std::size_t inside = d.x > B ? std::size_t(d.x - B) : 0;
    for (int y = 0; y < d.y; ++y) {
      const std::uint8_t* __restrict r = p + d.linear(0, y, z);
      std::uint8_t* __restrict c = columns.data() + std::size_t(y) * nx;
      std::uint8_t* __restrict win = window.data();
      for (std::size_t x = 0; x < inside; ++x)  // the compiler's vector loop
        win[x] = std::max(std::max(std::max(r[x], r[x + 1]), std::max(r[x + 2], r[x + 3])), r[x + 4]);
      for (std::size_t b = 0; b < nx; ++b) {
        const std::size_t x0 = b * B;
        if (x0 < inside) {
          c[b] = win[x0];
          continue;
        }
        std::uint8_t m = r[x0];
        for (std::size_t x = x0 + 1; x <= std::min(x0 + B, std::size_t(d.x - 1)); ++x) m = std::max(m, r[x]);
        c[b] = m;
      }
    }
    std::uint8_t* out = rowMax_.data() + std::size_t(z) * plane;
    for (int by = 0; by < n.y; ++by) {
      std::uint8_t* o = out + std::size_t(by) * nx;
      std::copy_n(columns.begin() + std::ptrdiff_t(std::size_t(by * B) * nx), nx, o);
      for (int y = by * B + 1; y <= std::min(by * B + B, d.y - 1); ++y)
        for (std::size_t b = 0; b < nx; ++b) o[b] = std::max(o[b], columns[std::size_t(y) * nx + b]);
    }
  });
  brickMax_.assign(plane * std::size_t(n.z) + 3, 0);
  forEachIndex(n.z, threads, [&](int bz) {
    std::uint8_t* o = brickMax_.data() + std::size_t(bz) * plane;
    for (int z = bz * B; z <= std::min(bz * B + B, d.z - 1); ++z)
      for (std::size_t i = 0; i < plane; ++i) o[i] = std::max(o[i], rowMax_[std::size_t(z) * plane + i]);
  });
}

}  // namespace tvcast
