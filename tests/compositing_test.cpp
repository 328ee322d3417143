#include <gtest/gtest.h>

#include <cmath>

#include "classify/classifier.h"
#include "render/caster.h"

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
