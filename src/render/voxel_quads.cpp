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
}

}  // namespace tvcast
