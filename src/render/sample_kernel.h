#pragma once
#include <algorithm>
#include <climits>
#include <cstdint>
#include <string>
#include <vector>

#include "classify/classifier.h"
#include "core/dims.h"
#include "core/rgba.h"
#include "core/voxel_type.h"
#include "render/index_ray.h"
#include "render/sampler.h"

namespace tvcast {

// Samples of one modality along one ray, taken a batch at a time by the SIMD sampling kernel
// (Google Highway, the best target the CPU has, chosen at run time). The kernel repeats the scalar
// arithmetic lane by lane (IndexRay::position, locate, sampleWith, Classifier::classify: the same
// IEEE operations in the same order, no FMA), so its values and colours are the scalar ones bit for
// bit on every target; the casters composite them one by one, in ray order, as before.
struct SampleBatch {
  static constexpr int kCapacity = 32;  // a multiple of the widest target's lanes (16 floats)
  alignas(64) std::int32_t k[kCapacity];  // the samples' numbers on the ray, k >= 0 (unless run >= 0)
  // >= 0: the samples are run, run + 1, ..., run + count - 1 (run <= INT_MAX - kCapacity), k unused.
  int run = -1;
  alignas(64) float value[kCapacity];     // interpolated value
  alignas(64) float r[kCapacity], g[kCapacity], b[kCapacity], a[kCapacity];  // classified, premultiplied
  // With withCells (the caller's choice), each sample's cell as locate() gives it.
  alignas(64) std::int32_t ci[kCapacity], cj[kCapacity], ck[kCapacity];
  alignas(64) float wx[kCapacity], wy[kCapacity], wz[kCapacity];
  int count = 0;                          // 0 <= count <= kCapacity
  bool withCells = false;
  std::uint32_t visible = 0;              // bit i (i < count): a[i] > 0
  bool anyVisible() const { return visible != 0; }
  int sample(int i) const { return run >= 0 ? run + i : k[i]; }
  // Samples k0 .. k0 + n - 1, 0 < n <= kCapacity: as a run where k0 allows it.
  void setRun(int k0, int n) {
    count = n;
    run = k0 <= INT_MAX - kCapacity ? k0 : -1;
    if (run < 0)
      for (int i = 0; i < n; ++i) k[i] = k0 + i;
  }
  Rgba color(int i) const { return {r[i], g[i], b[i], a[i]}; }
  CellPosition cell(int i) const { return {ci[i], cj[i], ck[i], wx[i], wy[i], wz[i]}; }
};

// The cells of consecutive samples of one ray and whether each cell's bit is set in a bit set
// over the cells (CellActivity::live): the TRL-based casters' first per-sample test, taken a
// batch at a time by the same kernel (the cells are locate()'s, bit for bit).
struct CellBatch {
  static constexpr int kCapacity = SampleBatch::kCapacity;
  alignas(64) std::int32_t ci[kCapacity], cj[kCapacity], ck[kCapacity];
  alignas(64) float wx[kCapacity], wy[kCapacity], wz[kCapacity];
  alignas(64) std::int32_t cell[kCapacity];  // linear, in CellGrid::cellDims(voxels)
  std::uint32_t set = 0;                     // bit i: the bit of cell[i] (sample k0 + i)
  CellPosition position(int i) const { return {ci[i], cj[i], ck[i], wx[i], wy[i], wz[i]}; }
};

// Whether the kernel can sample a grid of `d` voxels: at least 2 voxels along x, 4 in all, and
// byte offsets that fit 31 bits; else the casters take the scalar path (the same bits).
bool batchSamplable(const Dims& d);

// Takes samples k = b.sample(i), 0 <= i < b.count, of `ray` in the grid `data` (voxel type `type`,
// dims d, batchSamplable(d); `quads`: the grid's VoxelQuads words, read instead of `data` by
// trilinear samples of an 8-bit grid, or nullptr): b.value[i] = sampleAt(data, d, locate(d,
// ray.position(k)), interp), b.(r, g, b, a)[i] = classifier.classify(b.value[i]) and bit i of
// b.visible whether b.a[i] > 0; with b.withCells, b.cell(i) = locate(d, ray.position(k)).
void sampleBatch(const void* data, const std::uint32_t* quads, VoxelType type, const Dims& d, Interpolation interp,
                 const Classifier::Table& classifier, const IndexRay& ray, SampleBatch& b);

// An 8-bit grid's brick maxima (VoxelQuads::brickMaxima): per brick of kMaximaBrickCells^3 cells
// (brick (bx, by, bz) at (bz * bricks.y + by) * bricks.x + bx, bricks = maximaBricks(voxels)) the
// largest of the voxels its cells' samples read, kMaximaBrickCells + 1 per axis (clamped to the
// grid). A trilinear sample lies within its cell's 8 voxels (docs/exactness.md §11), so a sample
// whose brick's maximum is at most the classifier's zeroUpTo is zero.
inline constexpr int kMaximaBrickCells = 4;
inline Dims maximaBricks(const Dims& voxels) {
  auto bricks = [](int n) { return (std::max(n - 1, 1) + kMaximaBrickCells - 1) / kMaximaBrickCells; };
  return {bricks(voxels.x), bricks(voxels.y), bricks(voxels.z)};
}

// sampleBatch of two rays in the same grid at once, b0 along ray0 and b1 along ray1 (each batch
// valued as sampleBatch values it): one call, so the kernel's set-up is made once for both. With
// the quads' `brickMax` (their brick maxima, read 4 bytes at a time: 3 bytes after the last), the
// lanes of a group whose bricks' maxima are all at most the classifier's zeroUpTo are made zero
// without being valued: their colours and bits are sampleBatch's, their values are not set (the
// plain casts these batches serve composite colours only).
void sampleBatchPair(const void* data, const std::uint32_t* quads, const std::uint8_t* brickMax, VoxelType type,
                     const Dims& d, Interpolation interp, const Classifier::Table& classifier, const IndexRay& ray0,
                     SampleBatch& b0, const IndexRay& ray1, SampleBatch& b1);

// sampleBatch in a block of a larger grid (the out-of-core walks; no VoxelQuads words): a sample's
// position is located in the grid of `grid` voxels, and its located cell (i, j, k) read as the
// block's cell (i, j, k) - origin. The block holds voxels origin .. origin + d - 1 of the grid
// (batchSamplable(d)), and every sample's located cell is one of the block's. Values, colours and
// (block) cells are then those of sampleView on the block at locate()'s cell less origin, bit for
// bit; a sample outside the block is read at the block's nearest cell (memory stays in bounds).
void sampleBlockBatch(const void* data, VoxelType type, const Dims& d, const Dims& grid, const glm::ivec3& origin,
                      Interpolation interp, const Classifier::Table& classifier, const IndexRay& ray, SampleBatch& b);

// Samples k0 .. k0 + count - 1 (0 < count <= CellBatch::kCapacity, k0 >= 0) of `ray` in a grid of
// `voxels`: b.position(i) = locate(voxels, ray.position(k0 + i)), b.cell[i] its linear cell (-1
// beyond 2^31 - 1: cellIndex of the position then) and
// bit i of b.set the bit of that cell in `bits` (a bit per cell, little-endian 64-bit words).
void cellBatch(const Dims& voxels, const std::uint64_t* bits, const IndexRay& ray, int k0, int count, CellBatch& b);

// cellBatch in a block of a larger grid, as sampleBlockBatch (batchSamplable(d), every sample's
// located cell one of the block's, k0 <= INT_MAX - CellBatch::kCapacity): b.position(i) is
// locate()'s cell less origin, b.cell[i] its linear cell in the block's cells and bit i of b.set
// its bit in `bits` (a bit per cell of the block).
void cellBlockBatch(const Dims& d, const Dims& grid, const glm::ivec3& origin, const std::uint64_t* bits,
                    const IndexRay& ray, int k0, int count, CellBatch& b);

// The SIMD target the kernel runs on ("AVX3", "AVX2", "SSE4", ...).
const char* sampleKernelTarget();
// The targets the kernel was built for that this CPU runs, best first.
std::vector<std::string> sampleKernelTargets();
// Runs the kernel on target `name` from now on (one of sampleKernelTargets(); "" or "best": the
// best); std::invalid_argument otherwise. Every target gives the same frames; this is for the
// tests and the benchmark.
void useSampleKernelTarget(const std::string& name);

}  // namespace tvcast
