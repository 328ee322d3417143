#include <gtest/gtest.h>

#include <glm/vec3.hpp>

#include <algorithm>
#include <bit>
#include <climits>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "phantoms.h"
#include "random_scene.h"
#include "render/renderer_factory.h"
#include "render/sample_kernel.h"
#include "render/scene_sampler.h"
#include "render/voxel_quads.h"
#include "trl/cell_grid.h"

using namespace tvcast;

namespace {

// Restores the best target when a test ends, whatever it forced.
struct BestTargetAfter {
  ~BestTargetAfter() { useSampleKernelTarget("best"); }
};

bool sameBits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct RandomGrid {
  Dims dims;
  VoxelType type;
  std::vector<std::uint8_t> u8;
  std::vector<std::uint16_t> u16;
  std::vector<float> f32;
  const void* data() const {
    return type == VoxelType::UInt8 ? static_cast<const void*>(u8.data())
           : type == VoxelType::UInt16 ? static_cast<const void*>(u16.data())
                                       : static_cast<const void*>(f32.data());
  }
};

RandomGrid randomGrid(std::mt19937& rng) {
  auto pick = [&](int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); };
  RandomGrid g;
  // Thin grids too (one voxel along y or z), and grids of only a few voxels.
  g.dims = {pick(2, 9), pick(0, 3) == 0 ? 1 : pick(1, 9), pick(0, 3) == 0 ? 1 : pick(1, 9)};
  if (g.dims.count() < 4) g.dims.x = 4;
  g.type = VoxelType(pick(0, 2));
  const std::size_t n = g.dims.count();
  for (std::size_t i = 0; i < n; ++i) {
    // Values around the thresholds and the selection's bounds, the type's extremes among them.
    const int v = pick(0, 5) == 0 ? pick(0, 1) * 255 : pick(0, 255);
    g.u8.push_back(std::uint8_t(v));
    g.u16.push_back(std::uint16_t(pick(0, 5) == 0 ? pick(0, 1) * 65535 : v * 256 + pick(0, 255)));
    g.f32.push_back(pick(0, 9) == 0 ? -float(v) : float(v) + 0.25f * float(pick(0, 3)));
  }
  return g;
}

// An 8-bit grid of up to 24^3 voxels, most of them 0 and the others anything: bricks of
// kMaximaBrickCells^3 cells below and above the classifiers' thresholds side by side.
RandomGrid sparseGrid(std::mt19937& rng) {
  auto pick = [&](int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); };
  RandomGrid g;
  g.dims = {pick(2, 24), pick(0, 5) == 0 ? 1 : pick(1, 24), pick(0, 5) == 0 ? 1 : pick(1, 24)};
  if (g.dims.count() < 4) g.dims.x = 4;
  g.type = VoxelType::UInt8;
  for (std::size_t i = 0; i < g.dims.count(); ++i) g.u8.push_back(std::uint8_t(pick(0, 30) == 0 ? pick(0, 255) : 0));
  return g;
}

Classifier randomClassifier(std::mt19937& rng, VoxelType type) {
  auto pick = [&](int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); };
  TransferFunction tf = scenes::fireballTf();
  const double hi = type == VoxelType::UInt16 ? 65535 : 255;
  tf.emptyThreshold = pick(0, 2) == 0 ? 0 : pick(1, 80) * hi / 255;
  tf.selection.clear();
  for (int s = pick(0, 2); s-- > 0;) {
    const double a = pick(0, 255) * hi / 255, b = a + pick(0, 120) * hi / 255;
    tf.selection.push_back({a, b});
  }
  const ValueRange range = type == VoxelType::Float32 ? ValueRange{-200.0, 260.0} : ValueRange{0.0, hi};
  return Classifier::forVoxels(tf, 0.25 * pick(1, 8), type, range);
}

// A ray through (or past) the grid, from outside it, its samples before and after the grid too.
IndexRay randomRay(std::mt19937& rng, const Dims& d) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  IndexRay r;
  r.of = {u(rng) * 2.0f * float(d.x), u(rng) * 2.0f * float(d.y), u(rng) * 2.0f * float(d.z)};
  r.df = {u(rng) * 0.7f, u(rng) * 0.7f, u(rng) * 0.7f};
  return r;
}

// Random samples of ray `ray` of a batch: 1..kCapacity of them from k0, runs with gaps too, as
// a run without k[] where `run` allows; the cells too when `cells`.
void randomBatch(std::mt19937& rng, int ray, bool run, bool cells, SampleBatch& b) {
  b.count = std::uniform_int_distribution<int>(1, SampleBatch::kCapacity)(rng);
  const int k0 = std::uniform_int_distribution<int>(0, 40)(rng);
  for (int i = 0; i < b.count; ++i) b.k[i] = k0 + i * (1 + ray % 3);
  if (run) b.setRun(k0, b.count);
  b.withCells = cells;
}

// The value a test leaves in a batch's values before a pair's call: one the kernel never gives
// (a NaN with a payload of its own), so a value left as it was is a sample made zero unvalued.
float unvalued() { return std::bit_cast<float>(0x7FC0BEEFu); }

// Batch b of ray r against the scalar functions, sample by sample: the value, the cell (withCells),
// the colour and the visible bits, bit for bit; adds its samples to `compared` and the visible
// ones to `visible`. With `zeroed`, a sample whose scalar colour is zero may be left unvalued
// (sampleBatchPair's zero test), and is counted there.
void expectScalarSamples(const RandomGrid& g, const Classifier& c, Interpolation interp, const IndexRay& r,
                         const SampleBatch& b, const std::string& what, long& compared, long& visible,
                         long* zeroed = nullptr) {
  std::uint32_t visibleBits = 0;
  for (int i = 0; i < b.count; ++i) {
    VolumeView v{g.data(), g.type, g.dims};
    const CellPosition cp = locate(g.dims, r.position(b.sample(i)));
    const float value = sampleView(v, cp, interp);
    if (b.withCells) {
      const CellPosition got = b.cell(i);
      ASSERT_TRUE(got.i == cp.i && got.j == cp.j && got.k == cp.k && sameBits(got.wx, cp.wx) &&
                  sameBits(got.wy, cp.wy) && sameBits(got.wz, cp.wz))
          << what << " sample " << i;
    }
    const Rgba s = c.classify(value);
    if (zeroed && !(s.a > 0.0f) && sameBits(b.value[i], unvalued())) ++*zeroed;
    else ASSERT_TRUE(sameBits(b.value[i], value)) << what << " sample " << i;
    ASSERT_TRUE(sameBits(b.r[i], s.r) && sameBits(b.g[i], s.g) && sameBits(b.b[i], s.b) && sameBits(b.a[i], s.a))
        << what << " sample " << i << " value " << value;
    if (s.a > 0.0f) visibleBits |= std::uint32_t(1) << i;
    visible += s.a > 0.0f ? 1 : 0;
    ++compared;
  }
  EXPECT_EQ(b.visible, visibleBits) << what;
}

// An 8-bit grid's VoxelQuads (none for other types).
VoxelQuads quadsOf(const RandomGrid& g, int threads) {
  VoxelQuads quads;
  if (g.type == VoxelType::UInt8) {
    Volume v(g.dims, VoxelType::UInt8);
    std::memcpy(v.data<std::uint8_t>(), g.u8.data(), g.u8.size());
    quads.build(v, threads);
  }
  return quads;
}

// sampleBatchPair of batches b0 along r0 and b1 along r1 (with `quads`' words and brick maxima, or
// none), their values pre-set to unvalued(), each batch against the scalar functions
// (expectScalarSamples, zero-test samples counted in `zeroed`).
void expectPairSamples(const RandomGrid& g, const Classifier& c, Interpolation interp, const VoxelQuads* quads,
                       const IndexRay& r0, SampleBatch& b0, const IndexRay& r1, SampleBatch& b1,
                       const std::string& what, long& compared, long& visible, long& zeroed) {
  std::fill(std::begin(b0.value), std::end(b0.value), unvalued());
  std::fill(std::begin(b1.value), std::end(b1.value), unvalued());
  sampleBatchPair(g.data(), quads ? quads->words() : nullptr, quads ? quads->brickMaxima() : nullptr, g.type, g.dims,
                  interp, c.table(), r0, b0, r1, b1);
  expectScalarSamples(g, c, interp, r0, b0, what + " ray 0", compared, visible, &zeroed);
  expectScalarSamples(g, c, interp, r1, b1, what + " ray 1", compared, visible, &zeroed);
}

}  // namespace

TEST(SampleKernel, EveryTargetGivesTheScalarSamplesBitForBit) {
  BestTargetAfter restore;
  const std::vector<std::string> targets = sampleKernelTargets();
  ASSERT_FALSE(targets.empty());
  long compared = 0, visible = 0;
  for (const std::string& target : targets) {
    useSampleKernelTarget(target);
    EXPECT_EQ(std::string(sampleKernelTarget()), target);
    std::mt19937 rng(17);
    for (int scene = 0; scene < 300; ++scene) {
      const RandomGrid g = randomGrid(rng);
      const Classifier c = randomClassifier(rng, g.type);
      const Interpolation interp = scene % 4 == 3 ? Interpolation::Nearest : Interpolation::Trilinear;
      // An 8-bit grid's odd rays read its VoxelQuads (with nearest samples too: they ignore them).
      const VoxelQuads quads = quadsOf(g, 1 + scene % 2);
      for (int ray = 0; ray < 8; ++ray) {
        const IndexRay r = randomRay(rng, g.dims);
        SampleBatch b;
        randomBatch(rng, ray, ray % 3 == 0 && scene % 2 == 0, ray % 2 == 0, b);
        const bool withQuads = g.type == VoxelType::UInt8 && ray % 2 == 1;
        sampleBatch(g.data(), withQuads ? quads.words() : nullptr, g.type, g.dims, interp, c.table(), r, b);
        const std::string what = target + " scene " + std::to_string(scene) + " quads " + std::to_string(withQuads);
        expectScalarSamples(g, c, interp, r, b, what, compared, visible);
      }
    }
  }
  EXPECT_GT(visible, compared / 10);  // the samples are not all transparent
}

// Positions at -0 and beyond both ends of an axis clamp as locate() does (clampToRange: -0 to +0,
// the weight +0 too), on every target: rays along the grid's faces with -0 terms, and rays that
// start outside and leave it.
TEST(SampleKernel, NegativeZeroAndOutOfRangePositionsClampAsLocateDoes) {
  BestTargetAfter restore;
  long compared = 0, visible = 0, negativeZeros = 0;
  for (const std::string& target : sampleKernelTargets()) {
    useSampleKernelTarget(target);
    std::mt19937 rng(31);
    for (int scene = 0; scene < 60; ++scene) {
      const RandomGrid g = randomGrid(rng);
      const Classifier c = randomClassifier(rng, g.type);
      for (int ray = 0; ray < 8; ++ray) {
        IndexRay r = randomRay(rng, g.dims);
        // Some axes held at -0 (of -0, step -0: -0 + k * -0 is -0), others reaching past the grid.
        if (ray & 1) r.of.x = -0.0f, r.df.x = -0.0f;
        if (ray & 2) r.of.y = -0.0f, r.df.y = -0.0f;
        if (ray & 4) r.of.z = -0.0f, r.df.z = -0.0f;
        SampleBatch b;
        randomBatch(rng, ray, ray % 2 == 0, true, b);
        sampleBatch(g.data(), nullptr, g.type, g.dims, Interpolation::Trilinear, c.table(), r, b);
        for (int i = 0; i < b.count; ++i) {
          const glm::vec3 p = r.position(b.sample(i));
          for (int a = 0; a < 3; ++a) negativeZeros += p[a] == 0.0f && std::signbit(p[a]) ? 1 : 0;
          EXPECT_FALSE(std::signbit(b.wx[i]) || std::signbit(b.wy[i]) || std::signbit(b.wz[i]))
              << target << " scene " << scene << " sample " << i;
        }
        expectScalarSamples(g, c, Interpolation::Trilinear, r, b,
                            target + " scene " + std::to_string(scene) + " ray " + std::to_string(ray), compared,
                            visible);
      }
    }
  }
  EXPECT_GT(negativeZeros, 1000);
}

// The two-ray kernel (plain casts' pairs): each of its batches is the scalar samples of its own
// ray, bit for bit, on every target, whatever the other batch holds (its count, run or list, cells).
// With the quads' brick maxima, groups of samples in bricks below the classifier's lowest passing
// value are made zero without being valued: their colours are the scalar ones too.
TEST(SampleKernel, PairsGiveEachRayItsScalarSamplesOnEveryTarget) {
  BestTargetAfter restore;
  long compared = 0, visible = 0, unequal = 0, zeroed = 0;
  for (const std::string& target : sampleKernelTargets()) {
    useSampleKernelTarget(target);
    std::mt19937 rng(23);
    for (int scene = 0; scene < 300; ++scene) {
      const RandomGrid g = scene % 3 == 2 ? sparseGrid(rng) : randomGrid(rng);
      const Classifier c = randomClassifier(rng, g.type);
      const Interpolation interp = scene % 4 == 3 ? Interpolation::Nearest : Interpolation::Trilinear;
      const VoxelQuads quads = quadsOf(g, 1);
      const bool withQuads = g.type == VoxelType::UInt8 && scene % 3 != 0;
      for (int pair = 0; pair < 6; ++pair) {
        const IndexRay r0 = randomRay(rng, g.dims), r1 = randomRay(rng, g.dims);
        SampleBatch b0, b1;
        randomBatch(rng, pair, pair % 2 == 0, pair % 3 == 0, b0);
        randomBatch(rng, pair + 1, pair % 3 != 2, pair % 2 == 1, b1);
        unequal += b0.count != b1.count ? 1 : 0;
        const std::string what = target + " scene " + std::to_string(scene) + " pair " + std::to_string(pair);
        expectPairSamples(g, c, interp, withQuads ? &quads : nullptr, r0, b0, r1, b1, what, compared, visible, zeroed);
      }
    }
  }
  EXPECT_GT(zeroed, compared / 20);  // the zero test was taken
  EXPECT_GT(visible, compared / 10);
  EXPECT_GT(unequal, 100);  // pairs of batches of different lengths, either one the longer
}

// The zero test's bound is the classifier's zeroUpTo itself: in a grid of zeros holding a box of
// voxels of value zeroUpTo + 1 (whose inner samples are exactly that value, which may contribute)
// and one of zeroUpTo, the pairs give the scalar colours on every target, the first box's inner
// samples visible where the scalar ones are.
TEST(SampleKernel, PairsZeroOnlyBricksAtMostTheClassifiersZeroUpTo) {
  BestTargetAfter restore;
  long visible = 0, compared = 0, zeroed = 0;
  for (const std::string& target : sampleKernelTargets()) {
    useSampleKernelTarget(target);
    std::mt19937 rng(31);
    auto pick = [&](int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); };
    for (int scene = 0; scene < 60; ++scene) {
      const Classifier c = randomClassifier(rng, VoxelType::UInt8);
      if (c.zeroUpTo() >= 255) continue;
      RandomGrid g{{20, 20, 20}, VoxelType::UInt8, {}, {}, {}};
      g.u8.assign(g.dims.count(), 0);
      const glm::ivec3 a{pick(0, 12), pick(0, 12), pick(0, 4)}, b{pick(0, 12), pick(0, 12), pick(12, 16)};
      for (int z = 0; z < 4; ++z)
        for (int y = 0; y < 6; ++y)
          for (int x = 0; x < 6; ++x) {
            g.u8[g.dims.linear(a.x + x, a.y + y, a.z + z)] = std::uint8_t(c.zeroUpTo() + 1);
            if (c.zeroUpTo() >= 0) g.u8[g.dims.linear(b.x + x, b.y + y, b.z + z)] = std::uint8_t(c.zeroUpTo());
          }
      const VoxelQuads quads = quadsOf(g, 1);
      for (int pair = 0; pair < 8; ++pair) {
        // Rays along z through the first box's inner columns, then anywhere.
        IndexRay r0, r1;
        r0.of = {float(a.x) + 1.0f + float(pick(0, 30)) / 10.0f, float(a.y) + 1.0f + float(pick(0, 30)) / 10.0f, -1.0f};
        r0.df = {0.0f, 0.0f, 0.25f};
        r1 = randomRay(rng, g.dims);
        SampleBatch b0, b1;
        randomBatch(rng, pair, true, false, b0);
        randomBatch(rng, pair + 1, pair % 2 == 0, false, b1);
        const std::string what = target + " scene " + std::to_string(scene) + " pair " + std::to_string(pair);
        expectPairSamples(g, c, Interpolation::Trilinear, &quads, r0, b0, r1, b1, what, compared, visible, zeroed);
      }
    }
  }
  EXPECT_GT(visible, 100);  // samples of value zeroUpTo + 1 that contribute
  EXPECT_GT(zeroed, 1000);
}

// Every brick's maximum is the largest voxel its cells' samples read: per axis voxels B b .. B b + B
// of the grid (B = kMaximaBrickCells), on grids thin along y or z and of every length modulo B.
TEST(VoxelQuads, BrickMaximaAreTheLargestVoxelsTheirCellsRead) {
  std::mt19937 rng(5);
  long bricks = 0;
  for (int scene = 0; scene < 150; ++scene) {
    RandomGrid g = sparseGrid(rng);
    if (scene % 2) for (auto& v : g.u8) v = std::uint8_t(rng());  // dense too
    const VoxelQuads quads = quadsOf(g, 1 + scene % 3);
    const Dims d = g.dims, n = maximaBricks(d);
    constexpr int B = kMaximaBrickCells;
    for (int bz = 0; bz < n.z; ++bz)
      for (int by = 0; by < n.y; ++by)
        for (int bx = 0; bx < n.x; ++bx) {
          std::uint8_t m = 0;
          for (int z = bz * B; z <= std::min(bz * B + B, d.z - 1); ++z)
            for (int y = by * B; y <= std::min(by * B + B, d.y - 1); ++y)
              for (int x = bx * B; x <= std::min(bx * B + B, d.x - 1); ++x) m = std::max(m, g.u8[d.linear(x, y, z)]);
          ASSERT_EQ(int(quads.brickMaxima()[(std::size_t(bz) * n.y + by) * n.x + bx]), int(m))
              << "scene " << scene << " dims " << d.x << "x" << d.y << "x" << d.z << " brick " << bx << "," << by << ","
              << bz;
          ++bricks;
        }
  }
  EXPECT_GT(bricks, 2000);
}

// The casters' cell batches: locate()'s cells of consecutive samples, their linear cells and the
// cells' bits, on every target.
TEST(SampleKernel, CellBatchesGiveTheScalarCellsAndTheirBitsOnEveryTarget) {
  BestTargetAfter restore;
  long set = 0, compared = 0;
  for (const std::string& target : sampleKernelTargets()) {
    useSampleKernelTarget(target);
    std::mt19937 rng(23);
    for (int scene = 0; scene < 300; ++scene) {
      const RandomGrid g = randomGrid(rng);
      const Dims cells = CellGrid::cellDims(g.dims);
      std::vector<std::uint64_t> bits((cells.count() + 63) / 64);
      const double share = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
      for (std::size_t c = 0; c < cells.count(); ++c)
        if (std::uniform_real_distribution<double>(0.0, 1.0)(rng) < share) bits[c >> 6] |= std::uint64_t(1) << (c & 63);
      for (int ray = 0; ray < 8; ++ray) {
        const IndexRay r = randomRay(rng, g.dims);
        // Samples near INT_MAX too, which take the scalar path.
        const int k0 = ray == 7 ? INT_MAX - 40 : std::uniform_int_distribution<int>(0, 40)(rng);
        const int count = std::uniform_int_distribution<int>(1, CellBatch::kCapacity)(rng);
        CellBatch b;
        b.set = ~0u;
        cellBatch(g.dims, bits.data(), r, k0, count, b);
        for (int i = 0; i < count; ++i) {
          const CellPosition cp = locate(g.dims, r.position(k0 + i));
          const CellPosition got = b.position(i);
          ASSERT_TRUE(got.i == cp.i && got.j == cp.j && got.k == cp.k && sameBits(got.wx, cp.wx) &&
                      sameBits(got.wy, cp.wy) && sameBits(got.wz, cp.wz))
              << target << " scene " << scene << " sample " << i;
          const std::size_t cell = cellIndex(cells, cp);
          ASSERT_EQ(b.cell[i], std::int32_t(cell)) << target << " scene " << scene << " sample " << i;
          const bool bit = (bits[cell >> 6] >> (cell & 63)) & 1u;
          ASSERT_EQ(bool((b.set >> i) & 1u), bit) << target << " scene " << scene << " sample " << i;
          set += bit ? 1 : 0;
          ++compared;
        }
        if (count < CellBatch::kCapacity) EXPECT_EQ(b.set >> count, 0u) << target << " scene " << scene;
      }
    }
  }
  EXPECT_GT(set, compared / 10);
  EXPECT_LT(set, compared - compared / 10);
}

// The out-of-core walks' batches: samples located in the whole grid and read from a block of it
// (voxels origin .. origin + d - 1, as a copy), on every target. Samples whose cell is the block's
// give sampleView's bits on the block; the others (lanes a walk does not use) stay in its memory,
// which AddressSanitizer checks.
TEST(SampleKernel, BlockBatchesGiveTheScalarSamplesOfTheBlockOnEveryTarget) {
  BestTargetAfter restore;
  long inBlock = 0, cellsSet = 0;
  for (const std::string& target : sampleKernelTargets()) {
    useSampleKernelTarget(target);
    std::mt19937 rng(29);
    auto pick = [&](int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); };
    for (int scene = 0; scene < 300; ++scene) {
      const RandomGrid g = randomGrid(rng);
      const Classifier c = randomClassifier(rng, g.type);
      const Interpolation interp = scene % 4 == 3 ? Interpolation::Nearest : Interpolation::Trilinear;
      // The block: cells lo .. hi - 1 of the grid's, with the voxels they read.
      const Dims cellsOf = CellGrid::cellDims(g.dims);
      const glm::ivec3 lo{pick(0, cellsOf.x - 1), pick(0, cellsOf.y - 1), pick(0, cellsOf.z - 1)};
      const glm::ivec3 hi{pick(lo.x + 1, cellsOf.x), pick(lo.y + 1, cellsOf.y), pick(lo.z + 1, cellsOf.z)};
      const Dims d{std::min(hi.x + 1, g.dims.x) - lo.x, std::min(hi.y + 1, g.dims.y) - lo.y,
                   std::min(hi.z + 1, g.dims.z) - lo.z};
      if (!batchSamplable(d)) continue;
      RandomGrid block{d, g.type, {}, {}, {}};
      for (int z = 0; z < d.z; ++z)
        for (int y = 0; y < d.y; ++y)
          for (int x = 0; x < d.x; ++x) {
            const std::size_t o = g.dims.linear(lo.x + x, lo.y + y, lo.z + z);
            block.u8.push_back(g.u8[o]), block.u16.push_back(g.u16[o]), block.f32.push_back(g.f32[o]);
          }
      const Dims blockCells = CellGrid::cellDims(d);
      std::vector<std::uint64_t> bits((blockCells.count() + 63) / 64);
      for (auto& w : bits) w = (std::uint64_t(rng()) << 32) | rng();
      for (int ray = 0; ray < 8; ++ray) {
        const IndexRay r = randomRay(rng, g.dims);
        SampleBatch b;
        const int k0 = pick(0, 40), count = pick(1, SampleBatch::kCapacity);
        if (ray % 2) {
          b.setRun(k0, count);
        } else {
          b.count = count;
          for (int i = 0; i < count; ++i) b.k[i] = k0 + 2 * i;
        }
        b.withCells = ray % 3 != 0;
        sampleBlockBatch(block.data(), g.type, d, g.dims, lo, interp, c.table(), r, b);
        CellBatch cb;
        cellBlockBatch(d, g.dims, lo, bits.data(), r, k0, count, cb);
        for (int i = 0; i < count; ++i) {
          CellPosition cp = locate(g.dims, r.position(b.sample(i)));
          if (cp.i >= lo.x && cp.i < hi.x && cp.j >= lo.y && cp.j < hi.y && cp.k >= lo.z && cp.k < hi.z) {
            cp.i -= lo.x, cp.j -= lo.y, cp.k -= lo.z;
            const float value = sampleView(VolumeView{block.data(), g.type, d}, cp, interp);
            const Rgba s = c.classify(value);
            ASSERT_TRUE(sameBits(b.value[i], value)) << target << " scene " << scene << " sample " << i;
            ASSERT_TRUE(sameBits(b.r[i], s.r) && sameBits(b.g[i], s.g) && sameBits(b.b[i], s.b) &&
                        sameBits(b.a[i], s.a))
                << target << " scene " << scene << " sample " << i;
            ASSERT_EQ(bool((b.visible >> i) & 1u), s.a > 0.0f) << target << " scene " << scene;
            if (b.withCells)
              ASSERT_TRUE(b.cell(i).i == cp.i && b.cell(i).j == cp.j && b.cell(i).k == cp.k && sameBits(b.wx[i], cp.wx))
                  << target << " scene " << scene << " sample " << i;
            ++inBlock;
          }
          CellPosition cc = locate(g.dims, r.position(k0 + i));
          if (cc.i >= lo.x && cc.i < hi.x && cc.j >= lo.y && cc.j < hi.y && cc.k >= lo.z && cc.k < hi.z) {
            cc.i -= lo.x, cc.j -= lo.y, cc.k -= lo.z;
            const std::size_t cell = cellIndex(blockCells, cc);
            ASSERT_EQ(cb.cell[i], std::int32_t(cell)) << target << " scene " << scene << " sample " << i;
            const bool bit = (bits[cell >> 6] >> (cell & 63)) & 1u;
            ASSERT_EQ(bool((cb.set >> i) & 1u), bit) << target << " scene " << scene << " sample " << i;
            cellsSet += bit ? 1 : 0;
          }
        }
      }
    }
  }
  EXPECT_GT(inBlock, 2000);  // many samples fall in their blocks
  EXPECT_GT(cellsSet, 500);
}

TEST(SampleKernel, AnUnknownTargetIsRefusedByName) {
  BestTargetAfter restore;
  try {
    useSampleKernelTarget("NEON-9000");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("NEON-9000"), std::string::npos);
  }
}

TEST(SampleKernel, EveryMethodGivesTheSameFramesOnEveryTarget) {
  BestTargetAfter restore;
  const ModalityData data = makeModalityData(makeFireball(32, 4), scenes::fireballTf());
  RenderSettings rs;
  rs.step_mm = 0.5;
  const Camera cam = scenes::obliqueCamera(100, 48);
  std::vector<Image> reference;
  for (Method m : {Method::BfSl1, Method::BfSl2, Method::CohSl1, Method::CohSl2, Method::CohSl3, Method::Simul})
    for (const std::string& target : sampleKernelTargets()) {
      useSampleKernelTarget(target);
      rs.method = m;
      auto r = makeRenderer(data, cam, rs);
      r->preprocess();
      std::vector<Image> frames;
      r->render(0, data.trl->frames() - 1, [&](int, const Image& im, const FrameStats&) { frames.push_back(im); });
      if (reference.empty()) reference = frames;
      ASSERT_EQ(frames.size(), reference.size());
      for (std::size_t f = 0; f < frames.size(); ++f)
        ASSERT_TRUE(frames[f] == reference[f]) << toString(m) << " on " << target << " frame " << f;
    }
}
