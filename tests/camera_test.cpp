#include <gtest/gtest.h>

#include <cmath>

#include "core/camera.h"
#include "render/view_rays.h"

using namespace tvcast;

TEST(Camera, CentrePixelLooksAtTheCentre) {
  Camera c;
  c.eye = {0, -100, 0};
  c.center = {0, 0, 0};
  c.width = c.height = 101;  // odd: one pixel is centred
  const Ray r = c.ray(50, 50);
  EXPECT_NEAR(glm::length(r.direction - glm::dvec3(0, 1, 0)), 0.0, 1e-12);
  EXPECT_EQ(r.origin, c.eye);
}

TEST(Camera, PerspectiveEdgeRaysSpanTheFieldOfView) {
  Camera c;
  c.eye = {0, -100, 0};
  c.center = {0, 0, 0};
  c.up = {0, 0, 1};
  c.fovY_deg = 40;
  c.width = 200;
  c.height = 100;
  // The top edge of the image (pixel centre of row 0 is half a pixel inside).
  const Ray top = c.ray(100, 0);
  const double angle = std::atan2(top.direction.z, top.direction.y);
  const double expected = std::atan(std::tan(glm::radians(20.0)) * (1.0 - 1.0 / 100));
  EXPECT_NEAR(angle, expected, 1e-9);
  // Row 0 is at the top: +z (up).
  EXPECT_GT(top.direction.z, 0);
  // Column 0 is on the left: with forward +y and up +z, right is +x... so left is -x.
  EXPECT_LT(c.ray(0, 50).direction.x, 0);
  EXPECT_NEAR(glm::length(top.direction), 1.0, 1e-12);
}

TEST(Camera, OrthographicRaysAreParallel) {
  Camera c;
  c.projection = Projection::Orthographic;
  c.eye = {0, -100, 0};
  c.center = {0, 0, 0};
  c.orthoHeight_mm = 50;
  c.width = c.height = 10;
  const Ray a = c.ray(0, 0), b = c.ray(9, 9);
  EXPECT_EQ(a.direction, b.direction);
  EXPECT_NEAR(b.origin.z - a.origin.z, -45.0, 1e-9);  // 9 pixels of 5 mm
  EXPECT_NEAR(a.origin.y, -100.0, 1e-12);
}

// Sample k of pixel (x, y) lies at t = (k + latticeOffset(x, y)) * step: a fraction of a step in
// [0, 1) of the pixel alone, spread over the pixels; without jitter at t = k * step.
TEST(ViewRays, JitterOffsetsEachPixelsLatticeByAFractionOfAStep) {
  Camera c;
  c.eye = {0, 0, -100};
  c.center = {0, 0, 0};
  c.up = {0, 1, 0};
  c.width = c.height = 32;
  RenderSettings rs;
  rs.step_mm = 0.7;
  const glm::dmat4 indexFromWorld = glm::dmat4(1.0) * 0.5;
  const ViewRays jittered(c, indexFromWorld, rs);
  rs.jitter = false;
  const ViewRays plain(c, indexFromWorld, rs);
  std::vector<double> offsets;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      const double o = latticeOffset(x, y);
      ASSERT_GE(o, 0.0);
      ASSERT_LT(o, 1.0);
      offsets.push_back(o);
      const IndexRay j = jittered.ray(x, y), p = plain.ray(x, y), u = jittered.unjitteredRay(x, y);
      EXPECT_EQ(p.o, u.o);
      EXPECT_EQ(j.d, p.d);
      const glm::dvec3 expected = p.o + o * p.d;
      EXPECT_NEAR(glm::length(j.o - expected), 0.0, 1e-12);
    }
  // Spread over [0, 1): every tenth of a step holds some pixels, and neighbours differ.
  int bins[10] = {};
  for (double o : offsets) ++bins[int(o * 10)];
  for (int b : bins) EXPECT_GT(b, 40);
  EXPECT_NE(latticeOffset(3, 4), latticeOffset(4, 4));
  EXPECT_NE(latticeOffset(3, 4), latticeOffset(3, 5));
}
