#include <gtest/gtest.h>

#include <random>

#include "core/volume.h"
#include "render/sampler.h"

using namespace tvcast;

namespace {
// f(x, y, z) = 3 + 2x - y + 0.5z is reproduced exactly by trilinear interpolation.
double linear(double x, double y, double z) { return 3 + 2 * x - y + 0.5 * z; }
}  // namespace

TEST(Sampler, TrilinearReproducesLinearFunctions) {
  Volume v(Dims{6, 5, 4}, VoxelType::Float32);
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 6; ++i) v.set(i, j, k, linear(i, j, k));
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> ux(0, 5), uy(0, 4), uz(0, 3);
  for (int n = 0; n < 1000; ++n) {
    const glm::vec3 p(ux(rng), uy(rng), uz(rng));
    const float f = sampleAt(v.data<float>(), v.dims(), locate(v.dims(), p), Interpolation::Trilinear);
    EXPECT_NEAR(f, linear(p.x, p.y, p.z), 1e-4);
  }
}

TEST(Sampler, TrilinearMixesTheEightCorners) {
  Volume v(Dims{2, 2, 2}, VoxelType::UInt8);
  v.set(1, 1, 1, 200);  // one corner
  const CellPosition c = locate(v.dims(), {0.25f, 0.5f, 1.0f});
  EXPECT_FLOAT_EQ(sampleAt(v.data<std::uint8_t>(), v.dims(), c, Interpolation::Trilinear), 200 * 0.25f * 0.5f);
}

TEST(Sampler, OutsideVoxelCentresClampsToEdge) {
  Volume v(Dims{3, 3, 3}, VoxelType::UInt8);
  for (int i = 0; i < 3; ++i) v.set(i, 1, 1, 10 * (i + 1));
  const auto* d = v.data<std::uint8_t>();
  EXPECT_FLOAT_EQ(sampleAt(d, v.dims(), locate(v.dims(), {-0.5f, 1, 1}), Interpolation::Trilinear), 10);
  EXPECT_FLOAT_EQ(sampleAt(d, v.dims(), locate(v.dims(), {2.5f, 1, 1}), Interpolation::Trilinear), 30);
  EXPECT_FLOAT_EQ(sampleAt(d, v.dims(), locate(v.dims(), {2.0f, 1, 1}), Interpolation::Trilinear), 30);
}

TEST(Sampler, SingleVoxelAxisIsConstant) {
  Volume v(Dims{3, 1, 2}, VoxelType::UInt16);
  v.set(1, 0, 1, 1000);
  const CellPosition c = locate(v.dims(), {1.0f, 0.3f, 1.0f});
  EXPECT_EQ(c.j, 0);
  EXPECT_FLOAT_EQ(sampleAt(v.data<std::uint16_t>(), v.dims(), c, Interpolation::Trilinear), 1000);
}

TEST(Sampler, NearestPicksTheClosestVoxel) {
  Volume v(Dims{3, 3, 3}, VoxelType::UInt8);
  v.set(2, 1, 0, 77);
  const auto* d = v.data<std::uint8_t>();
  EXPECT_FLOAT_EQ(sampleAt(d, v.dims(), locate(v.dims(), {1.6f, 0.9f, 0.2f}), Interpolation::Nearest), 77);
  EXPECT_FLOAT_EQ(sampleAt(d, v.dims(), locate(v.dims(), {1.4f, 0.9f, 0.2f}), Interpolation::Nearest), 0);
}
