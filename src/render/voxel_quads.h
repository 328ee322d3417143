#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/volume.h"
#include "render/sampler.h"

namespace tvcast {

// An 8-bit grid's voxels four to a word, for the SIMD kernel's trilinear samples: word o (o a
// linear voxel index, 0 <= o < voxels) holds voxels o, o + 1, o + sy and o + sy + 1 in bytes 0 to 3
// (sy: the y stride, 0 in a grid of one row; a voxel past the grid's end reads 0, and no cell
// origin needs one). A sample's 8 voxels are then two words, at its cell origin and one slice up,
// so the kernel gathers twice instead of four times; they are the same voxels, so the values are
// the same bits. 4 bytes a voxel: built only for grids of at most kMaxVoxels, whose words stay in
// the last-level cache (tvcast bench studies/fireball.json: BF-SL1 about 8 % faster with them).
class VoxelQuads {
 public:
  static constexpr std::size_t kMaxVoxels = std::size_t(1) << 22;
  // Whether samples of `v` with `interp` take quads: 8-bit, trilinear, at most kMaxVoxels, and a
  // grid the kernel samples (batchSamplable).
  static bool suits(const Volume& v, Interpolation interp);
  // The words of `v` (suits(v, Trilinear)), made on `threads` threads.
  void build(const Volume& v, int threads);
  const std::uint32_t* words() const { return words_.data(); }
  // The grid's brick maxima (sample_kernel.h: maximaBricks(dims) bricks, then 3 bytes of padding),
  // made with the words: the plain casts' pairs make a group of samples in bricks whose maxima
  // are at most the classifier's zeroUpTo zero without valuing it (fireball 800x800: BF-SL1's next
  // frames about 5 % faster, their maxima included: tvcast bench studies/fireball.json).
  const std::uint8_t* brickMaxima() const { return brickMax_.data(); }

 private:
  void buildBrickMaxima(const Volume& v, int threads);
  LargeVector<std::uint32_t> words_;  // huge pages (4 MB at 100^3: rewritten every frame by the threads)
  LargeVector<std::uint8_t> brickMax_;
  LargeVector<std::uint8_t> rowMax_;  // per voxel slice and brick row, each brick column's maximum
};

}  // namespace tvcast
