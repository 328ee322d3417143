#include <gtest/gtest.h>

#include <random>

#include "classify/classifier.h"
#include "classify/colormap.h"
#include "classify/transfer_function.h"

using namespace tvcast;

TEST(TransferFunction, PiecewiseLinearOpacityAndColour) {
  TransferFunction tf;
  tf.opacity = {{10, 0.0}, {20, 0.5}, {40, 1.0}};
  EXPECT_DOUBLE_EQ(tf.opacityAt(0), 0.0);
  EXPECT_DOUBLE_EQ(tf.opacityAt(15), 0.25);
  EXPECT_DOUBLE_EQ(tf.opacityAt(30), 0.75);
  EXPECT_DOUBLE_EQ(tf.opacityAt(100), 1.0);
  tf.colors = {{0, glm::dvec3(0, 0, 1)}, {100, glm::dvec3(1, 0, 0)}};
  EXPECT_NEAR(tf.colorAt(25).x, 0.25, 1e-12);
  EXPECT_NEAR(tf.colorAt(25).z, 0.75, 1e-12);
}

TEST(TransferFunction, NamedColormaps) {
  for (const auto& n : Colormap::names()) {
    auto cm = Colormap::named(n);
    ASSERT_TRUE(cm) << n;
    EXPECT_EQ(cm->at(0.0), glm::dvec3(0)) << n;  // every ramp starts black
    EXPECT_EQ(cm->at(1.0), glm::dvec3(1)) << n;  // and ends white
  }
  EXPECT_EQ(Colormap::named("hot")->at(0.375), glm::dvec3(1, 0, 0));
  EXPECT_FALSE(Colormap::named("jet"));
}

TEST(Classifier, TableMatchesTransferFunctionAtIntegerValues) {
  TransferFunction tf;
  tf.opacity = {{0, 0.0}, {255, 0.8}};
  tf.colormap = "grey";
  tf.colormapRange = {0, 255};
  const double step = 0.5;
  const Classifier cl(tf, step, {0, 255}, 256);
  for (int v : {1, 64, 128, 255}) {
    const Rgba c = cl.classify(float(v));
    const double a = 1.0 - std::pow(1.0 - tf.opacityAt(v), step);
    EXPECT_NEAR(c.a, a, 1e-6);
    EXPECT_NEAR(c.r, a * v / 255.0, 1e-6);
  }
}

TEST(Classifier, EmptyAndNonSelectedValuesAreZero) {
  TransferFunction tf;
  tf.opacity = {{0, 0.5}, {255, 0.5}};
  tf.emptyThreshold = 20;
  tf.selection = {{50, 60}, {100, 120}};
  const Classifier cl(tf, 1.0, {0, 255}, 256);
  EXPECT_EQ(cl.classify(19.9f), Rgba{});
  EXPECT_EQ(cl.classify(49.0f), Rgba{});
  EXPECT_GT(cl.classify(55.0f).a, 0);
  EXPECT_EQ(cl.classify(80.0f), Rgba{});
  EXPECT_GT(cl.classify(120.0f).a, 0);
  EXPECT_EQ(cl.classify(120.5f), Rgba{});
}

TEST(Classifier, MayContributeIsConservative) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> u(0, 255);
  for (int scene = 0; scene < 50; ++scene) {
    TransferFunction tf;
    const float a = u(rng), b = u(rng);
    tf.opacity = {{std::min(a, b), 0.0}, {std::min(a, b) + 1, 0.3}, {std::max(a, b), 0.3}, {std::max(a, b) + 1, 0.0}};
    tf.emptyThreshold = u(rng) * 0.5f;
    const float s = u(rng);
    tf.selection = {{s, s + 30}};
    const Classifier cl(tf, 1.0, {0, 255}, 256);
    for (int q = 0; q < 200; ++q) {
      float lo = u(rng), hi = u(rng);
      if (lo > hi) std::swap(lo, hi);
      if (cl.mayContribute(lo, hi)) continue;
      for (int t = 0; t <= 64; ++t) EXPECT_EQ(cl.classify(lo + (hi - lo) * t / 64.0f), Rgba{});
    }
  }
}
