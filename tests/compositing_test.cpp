#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "classify/classifier.h"
#include "render/caster.h"
#include "render/sample_region.h"
#include "trl/cell_grid.h"

using namespace tvcast;

namespace {
// A constant slab: every voxel 100, opacity `alpha` per 1 mm, white.
struct Slab {
  Volume volume{Dims{10, 10, 10}, VoxelType::UInt8};
  TransferFunction tf;
  explicit Slab(double alpha) {
    for (std::size_t n = 0; n < volume.dims().count(); ++n) volume.set(n, 100);
    tf.opacity = {{0, alpha}, {255, alpha}};
    tf.colors = {{0, glm::dvec3(1)}, {255, glm::dvec3(1)}};
    tf.emptyThreshold = 1;
  }
};

// An axis-aligned ray along +z through the slab (index space = world, 1 mm voxels) whose samples
// cover exactly `samples * step` mm of the slab.
RayResult castThrough(const Slab& s, double step, float maxOpacity, int& samplesInSlab) {
  RenderSettings rs;
  rs.step_mm = step;
  rs.maxOpacity = maxOpacity;
  const Classifier cl(s.tf, step, {0, 255}, 256);
  Ray ray;
  ray.origin = {4.3, 5.1, -10.0 - 0.25 * step};
  ray.direction = {0, 0, 1};
  const IndexRay ir = toIndexRay(ray, glm::dmat4(1.0), step);
  const SampleRange range = samplesInBox(ir, gridBox(s.volume.dims()));
  samplesInSlab = range.k1 - range.k0 + 1;
  return castRay(VolumeView::of(s.volume), ir, range, cl, rs);
}
}  // namespace

TEST(Compositing, ConstantSlabOpacityMatchesBeerLambert) {
  for (double alpha : {0.01, 0.05, 0.2}) {
    for (double step : {0.25, 0.5, 1.0}) {
      Slab s(alpha);
      int n = 0;
      const RayResult r = castThrough(s, step, 1.0f, n);
      const double length = n * step;  // mm of slab sampled
      EXPECT_NEAR(length, 10.0, step);
      const double expected = 1.0 - std::pow(1.0 - alpha, length);
      EXPECT_NEAR(r.color.a, expected, 2e-5) << "alpha " << alpha << " step " << step;
      EXPECT_NEAR(r.color.r, expected, 2e-5);  // white, premultiplied
      EXPECT_EQ(r.samples, n);
    }
  }
}

TEST(Compositing, OpacityIsIndependentOfTheStep) {
  Slab s(0.1);
  int n1 = 0, n2 = 0;
  const float a1 = castThrough(s, 1.0, 1.0f, n1).color.a;
  const float a2 = castThrough(s, 0.125, 1.0f, n2).color.a;
  EXPECT_EQ(n1 * 1.0, 10.0);
  EXPECT_EQ(n2 * 0.125, 10.0);
  EXPECT_NEAR(a1, a2, 1e-5);
}

TEST(Compositing, EarlyTerminationStopsAtMaxOpacity) {
  Slab s(0.5);
  int n = 0;
  const RayResult r = castThrough(s, 1.0, 0.9f, n);
  // 1 - 0.5^k >= 0.9 first at k = 4.
  EXPECT_EQ(r.samples, 4);
  EXPECT_FLOAT_EQ(r.color.a, 1.0f - 0.0625f);
}

TEST(Compositing, EmptyVolumeStaysTransparent) {
  Slab s(0.5);
  s.tf.emptyThreshold = 200;  // every voxel (100) is empty
  int n = 0;
  const RayResult r = castThrough(s, 1.0, 0.98f, n);
  EXPECT_EQ(r.color, Rgba{});
}

// The plain casts (castScene of a plain scene, castPlainPair) against the general cast, ray by
// ray: the same scene with a region holding every cell takes castScene's per-sample path, which
// composites every sample (a zero one leaves the colour as it is). Random grids of each voxel type,
// random opacities (rays that end early and rays that do not), random rays through and past the
// grid, empty ranges among them.
TEST(Compositing, PlainRayPairsAreCastScenesBitForBit) {
  std::mt19937 rng(19);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int pairs = 0, ended = 0;
  for (int scene = 0; scene < 30; ++scene) {
    const VoxelType type = scene % 3 == 0 ? VoxelType::UInt8 : scene % 3 == 1 ? VoxelType::UInt16 : VoxelType::Float32;
    const Dims d{5 + int(rng() % 12), 2 + int(rng() % 12), 1 + int(rng() % 12)};
    Volume volume(d, type);
    for (std::size_t v = 0; v < d.count(); ++v) volume.set(v, unit(rng) < 0.4 ? 0.0 : 255.0 * unit(rng));
    TransferFunction tf;
    tf.emptyThreshold = 20;
    tf.opacity = {{0, 0.0}, {128, 0.3 * unit(rng)}, {255, unit(rng)}};
    tf.colors = {{0, glm::dvec3(unit(rng), 0.2, 0.9)}, {255, glm::dvec3(1.0, unit(rng), 0.1)}};
    RenderSettings rs;
    rs.step_mm = 0.1 + unit(rng);
    rs.maxOpacity = float(0.3 + 0.7 * unit(rng));
    const Classifier classifier(tf, rs.step_mm, {0, 255}, 256);
    SceneSampler sampler;
    sampler.count = 1;
    sampler.modality[0].volume = VolumeView::of(volume);
    sampler.modality[0].classifier = &classifier;
    ASSERT_TRUE(plainCasts(sampler, rs));
    CellGrid everyCell(d);
    std::fill(everyCell.flag.begin(), everyCell.flag.end(), kCellInside);
    SceneSampler general = sampler;
    general.modality[0].region = &everyCell;
    ASSERT_FALSE(plainCasts(general, rs));
    const auto randomRay = [&](SampleRange& range) {
      Ray ray;
      ray.origin = {d.x * unit(rng), d.y * unit(rng), -5.0};
      ray.direction = glm::normalize(glm::dvec3(unit(rng) - 0.5, unit(rng) - 0.5, 1.0));
      const IndexRay ir = toIndexRay(ray, glm::dmat4(1.0), rs.step_mm);
      range = samplesInBox(ir, gridBox(d));
      if (rng() % 6 == 0) range = {range.k0, range.k0 - 1};              // empty
      else if (rng() % 6 == 0) range = {range.k0 - 3, range.k1 + 40};    // past the grid: clamped samples
      return ir;
    };
    for (int p = 0; p < 40; ++p) {
      SampleRange ranges[2];
      const IndexRay r0 = randomRay(ranges[0]), r1 = randomRay(ranges[1]);
      const IndexRay* rays[2] = {&r0, &r1};
      RayResult got[2];
      castPlainPair(sampler, rays, ranges, rs, got);
      for (int j = 0; j < 2; ++j) {
        SceneRay ray;
        ray.modality[0] = *rays[j];
        const RayResult want = castScene(general, ray, &ranges[j], rs), alone = castScene(sampler, ray, &ranges[j], rs);
        for (const RayResult& r : {got[j], alone}) {
          ASSERT_EQ(std::memcmp(&r.color, &want.color, sizeof(Rgba)), 0) << "scene " << scene << " pair " << p << " ray " << j;
          ASSERT_EQ(r.samples, want.samples) << "scene " << scene << " pair " << p << " ray " << j;
        }
        ended += want.color.a >= rs.maxOpacity;
      }
      ++pairs;
    }
  }
  EXPECT_EQ(pairs, 1200);
  EXPECT_GT(ended, 50);  // early termination happens
}
