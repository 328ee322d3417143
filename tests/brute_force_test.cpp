#include <gtest/gtest.h>

#include "phantoms.h"
#include "random_scene.h"
#include "render/brute_force_renderer.h"

using namespace tvcast;

namespace {
std::vector<Image> renderAll(const Sequence& seq, const TransferFunction& tf, const Camera& cam, RenderSettings rs,
                             Method m, std::vector<FrameStats>* stats = nullptr) {
  rs.method = m;
  Scene scene;
  scene.modalities.push_back(makeModalityData(seq, tf));
  BruteForceRenderer r(scene, cam, rs);
  r.preprocess();
  std::vector<Image> out;
  for (int f = 0; f < seq.frameCount(); ++f) {
    FrameStats s;
    out.push_back(r.renderFrame(f, s));
    if (stats) stats->push_back(s);
  }
  return out;
}

}  // namespace

TEST(BruteForce, Sl2EqualsSl1OnFireball) {
  const Sequence seq = makeFireball(48, 6);
  RenderSettings rs;
  rs.step_mm = 0.7;
  std::vector<FrameStats> s1, s2;
  const auto a = renderAll(seq, scenes::fireballTf(), scenes::obliqueCamera(150, 96), rs, Method::BfSl1, &s1);
  const auto b = renderAll(seq, scenes::fireballTf(), scenes::obliqueCamera(150, 96), rs, Method::BfSl2, &s2);
  for (std::size_t f = 0; f < a.size(); ++f) {
    EXPECT_TRUE(a[f] == b[f]) << "frame " << f;
    EXPECT_LE(s2[f].samples, s1[f].samples);
  }
  // The selection leaves the dim shell out: BF-SL2 takes fewer samples.
  EXPECT_LT(s2[0].samples, s1[0].samples);
  EXPECT_GT(s1[0].raysCast, 0);
}

TEST(BruteForce, Sl2EqualsSl1OnMovingball) {
  const Sequence seq = makeMovingball(40, 5);
  TransferFunction tf;
  tf.colormap = "rainbow";
  tf.emptyThreshold = 1;
  tf.opacity = {{1, 0.0}, {100, 0.05}, {255, 0.4}};
  tf.selection = {{180, 255}};
  RenderSettings rs;
  rs.step_mm = 0.5;
  const auto a = renderAll(seq, tf, scenes::obliqueCamera(120, 80), rs, Method::BfSl1);
  const auto b = renderAll(seq, tf, scenes::obliqueCamera(120, 80), rs, Method::BfSl2);
  for (std::size_t f = 0; f < a.size(); ++f) EXPECT_TRUE(a[f] == b[f]) << "frame " << f;
  // The ball moves: frames differ.
  EXPECT_FALSE(a.front() == a.back());
}

TEST(BruteForce, Sl2EqualsSl1OnRandomScenes) {
  int nonEmpty = 0;
  for (unsigned seed = 1; seed <= 300; ++seed) {
    const auto scene = scenes::makeRandomScene(seed);
    const auto a = renderAll(scene.sequence, scene.tf, scene.camera, scene.settings, Method::BfSl1);
    const auto b = renderAll(scene.sequence, scene.tf, scene.camera, scene.settings, Method::BfSl2);
    for (std::size_t f = 0; f < a.size(); ++f) {
      ASSERT_TRUE(a[f] == b[f]) << "seed " << seed << " frame " << f;
      for (const auto& p : a[f].pixels) nonEmpty += p.a > 0;
    }
  }
  EXPECT_GT(nonEmpty, 1000);  // the scenes are not all empty
}

TEST(BruteForce, SameFramesForAnyThreadCount) {
  const Sequence seq = makeFireball(32, 3);
  RenderSettings rs;
  rs.threads = 1;
  const auto one = renderAll(seq, scenes::fireballTf(), scenes::obliqueCamera(100, 70), rs, Method::BfSl1);
  rs.threads = 3;
  rs.tileSize = 7;
  const auto three = renderAll(seq, scenes::fireballTf(), scenes::obliqueCamera(100, 70), rs, Method::BfSl1);
  for (std::size_t f = 0; f < one.size(); ++f) EXPECT_TRUE(one[f] == three[f]);
}

TEST(BruteForce, AllEmptySequenceCastsNoRay) {
  const Sequence seq = makeFireball(16, 2);
  TransferFunction tf = scenes::fireballTf();
  tf.emptyThreshold = 256;  // every voxel empty
  std::vector<FrameStats> stats;
  const auto a = renderAll(seq, tf, scenes::obliqueCamera(60, 20), RenderSettings{}, Method::BfSl1, &stats);
  EXPECT_EQ(stats[0].raysCast, 0);
  EXPECT_EQ(stats[0].raysMissed, 400);
  for (const auto& p : a[0].pixels) EXPECT_EQ(p, Rgba{});
}

// The benchmark's oracle casts the pixels of a mask only; the renderer draws every frame into the
// image it keeps, so the pixels a frame does not cast must be transparent again, whatever the
// frame before drew there.
TEST(BruteForce, PixelsOutsideTheMaskAreTransparentAfterAWholeFrame) {
  const Sequence seq = makeFireball(32, 3);
  Scene scene;
  scene.modalities.push_back(makeModalityData(seq, scenes::fireballTf()));
  BruteForceRenderer r(scene, scenes::obliqueCamera(100, 40), RenderSettings{});
  r.preprocess();
  FrameStats s;
  const Image whole = r.renderFrame(1, s);
  std::vector<std::uint8_t> only(whole.pixels.size(), 0);
  for (std::size_t p = 0; p < only.size(); p += 3) only[p] = 1;
  const Image masked = r.renderFrame(1, s, &only);
  int drawn = 0;
  for (std::size_t p = 0; p < only.size(); ++p) {
    ASSERT_EQ(masked.pixels[p], only[p] ? whole.pixels[p] : Rgba{}) << "pixel " << p;
    drawn += only[p] && whole.pixels[p].a > 0;
  }
  EXPECT_GT(drawn, 50);  // the mask holds pixels the ball covers
  EXPECT_TRUE(r.renderFrame(1, s) == whole);
}
