#include <gtest/gtest.h>

#include "core/box.h"
#include "render/index_ray.h"

using namespace tvcast;

TEST(Box, RayThroughCentreEntersAndLeaves) {
  const Box b{glm::dvec3(0), glm::dvec3(10)};
  auto hit = intersect(b, {-5, 5, 5}, {1, 0, 0});
  ASSERT_TRUE(hit);
  EXPECT_DOUBLE_EQ(hit->t0, 5.0);
  EXPECT_DOUBLE_EQ(hit->t1, 15.0);
}

TEST(Box, RayStartingInsideStartsAtZero) {
  const Box b{glm::dvec3(0), glm::dvec3(10)};
  auto hit = intersect(b, {5, 5, 5}, glm::normalize(glm::dvec3(1, 1, 0)));
  ASSERT_TRUE(hit);
  EXPECT_DOUBLE_EQ(hit->t0, 0.0);
  EXPECT_NEAR(hit->t1, 5.0 * std::sqrt(2.0), 1e-12);
}

TEST(Box, ParallelRayOutsideSlabMisses) {
  const Box b{glm::dvec3(0), glm::dvec3(10)};
  EXPECT_FALSE(intersect(b, {-5, 11, 5}, {1, 0, 0}));
  EXPECT_FALSE(intersect(b, {-5, -0.001, 5}, {1, 0, 0}));
}

TEST(Box, GrazingRayAlongFaceHits) {
  const Box b{glm::dvec3(0), glm::dvec3(10)};
  // Exactly on the face y = 10, parallel to it: inside the closed box.
  auto hit = intersect(b, {-5, 10, 5}, {1, 0, 0});
  ASSERT_TRUE(hit);
  EXPECT_DOUBLE_EQ(hit->t0, 5.0);
  EXPECT_DOUBLE_EQ(hit->t1, 15.0);
  // Along an edge.
  EXPECT_TRUE(intersect(b, {-5, 10, 10}, {1, 0, 0}));
}

TEST(Box, GrazingCornerTouch) {
  const Box b{glm::dvec3(0), glm::dvec3(1)};
  auto hit = intersect(b, {-1, 1, 0.5}, glm::normalize(glm::dvec3(1, 1, 0)));  // passes y=2 at x=0: misses
  EXPECT_FALSE(hit);
  auto touch = intersect(b, {-1, 0, 0.5}, glm::normalize(glm::dvec3(1, 1, 0)));  // touches corner (0,1)
  ASSERT_TRUE(touch);
  EXPECT_NEAR(touch->t0, touch->t1, 1e-12);
}

TEST(Box, BoxBehindRayMisses) {
  const Box b{glm::dvec3(0), glm::dvec3(10)};
  EXPECT_FALSE(intersect(b, {20, 5, 5}, {1, 0, 0}));
}

TEST(Box, SamplesInBoxAreTheLatticePointsInside) {
  const Box b{glm::dvec3(-0.5), glm::dvec3(9.5)};
  IndexRay r;
  r.o = {-10.25, 4, 4};
  r.d = {0.5, 0, 0};  // index-space step
  const SampleRange s = samplesInBox(r, b);
  EXPECT_EQ(s.k0, 20);  // t = 10 -> x = -0.25
  EXPECT_EQ(s.k1, 39);  // x = 9.25; k = 40 would be 9.75
}
