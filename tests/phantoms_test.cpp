#include <gtest/gtest.h>

#include <cmath>

#include "phantoms.h"

using namespace tvcast;

TEST(Phantoms, FireballLayersFreezeFromTheOutsideIn) {
  const int n = 24, frames = 6;
  const Sequence s = makeFireball(n, frames);
  std::vector<Volume> v;
  for (int f = 0; f < frames; ++f) v.push_back(s.frame(f));
  const double c = 0.5 * (n - 1), R = 0.5 * n;
  int changedInside = 0;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double r = std::sqrt((i - c) * (i - c) + (j - c) * (j - c) + (k - c) * (k - c));
        const int frozen = int(std::ceil((frames - 1) * (1.0 - r / R)));
        for (int f = 1; f < frames; ++f) {
          if (r > R) {
            EXPECT_EQ(v[std::size_t(f)].get(i, j, k), 0.0);
          } else if (f > frozen) {
            ASSERT_EQ(v[std::size_t(f)].get(i, j, k), v[std::size_t(f - 1)].get(i, j, k)) << "frozen voxel changed";
          } else {
            changedInside += v[std::size_t(f)].get(i, j, k) != v[std::size_t(f - 1)].get(i, j, k);
          }
        }
        if (r <= R) EXPECT_GE(v[0].get(i, j, k), 1.0);  // inside: never empty
      }
  EXPECT_GT(changedInside, 1000);
}

TEST(Phantoms, FireballIsDeterministic) {
  EXPECT_TRUE(makeFireball(20, 4).frame(2).storage() == makeFireball(20, 4).frame(2).storage());
}

TEST(Phantoms, MovingballMovesAndKeepsItsValues) {
  const Sequence s = makeMovingball(32, 4);
  const Volume a = s.frame(0), b = s.frame(3);
  auto centroid = [](const Volume& v) {
    glm::dvec3 sum(0);
    double w = 0;
    for (int k = 0; k < 32; ++k)
      for (int j = 0; j < 32; ++j)
        for (int i = 0; i < 32; ++i)
          if (v.get(i, j, k) > 0) sum += glm::dvec3(i, j, k), w += 1;
    return sum / w;
  };
  EXPECT_GT(glm::length(centroid(b) - centroid(a)), 10.0);
  EXPECT_EQ(a.valueRange().hi, b.valueRange().hi);
  EXPECT_EQ(s.frameCount(), 4);
  EXPECT_EQ(s.worldFromIndex()[3], glm::dvec4(-15.5, -15.5, -15.5, 1.0));  // centred on the origin
}

TEST(Phantoms, MultiballHasTwoModalities) {
  const auto m = makeMultiball(16, 3);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].name(), "fireball");
  EXPECT_EQ(m[1].name(), "movingball");
}

TEST(Phantoms, AbsurdSizesAreRefused) {
  EXPECT_THROW(makeFireball(100000, 10), std::invalid_argument);
  EXPECT_THROW(makeMovingball(64, 0), std::invalid_argument);
}

TEST(Phantoms, NoiseChangesTheRequestedShareOfVoxels) {
  const Sequence s = makeNoise(Dims{20, 10, 5}, 4, 0.25, 0.5, 9, glm::dvec3(1, 1, 3));
  ASSERT_EQ(s.frameCount(), 4);
  EXPECT_NEAR(glm::length(glm::dvec3(s.worldFromIndex()[2])), 3.0, 1e-12);
  const Volume a = s.frame(1), b = s.frame(2), again = s.frame(1);
  EXPECT_TRUE(a.storage() == again.storage());  // any frame, any order, the same values
  int changed = 0, empty = 0;
  for (std::size_t v = 0; v < a.dims().count(); ++v) {
    changed += a.get(v) != b.get(v) ? 1 : 0;
    empty += a.get(v) == 0 ? 1 : 0;
  }
  // About 25% redrawn (some redraws give the same value), about half empty.
  EXPECT_GT(changed, 150);
  EXPECT_LT(changed, 300);
  EXPECT_GT(empty, 400);
  EXPECT_LT(empty, 600);
  EXPECT_ANY_THROW(makeNoise(Dims{0, 1, 1}, 2, 0.5, 0.5, 1));
  EXPECT_ANY_THROW(makeNoise(Dims{2, 2, 2}, 2, 1.5, 0.5, 1));
}
