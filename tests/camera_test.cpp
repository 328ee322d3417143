#include <gtest/gtest.h>

#include <cmath>

#include "core/camera.h"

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
