#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "random_scene.h"
#include "render/brute_force_renderer.h"
#include "render/fusion.h"
#include "render/ray_intervals.h"
#include "render/renderer_factory.h"
#include "render/scene_sampler.h"
#include "study/region.h"

using namespace tvcast;

TEST(Fusion, ASingleContributionIsUnchanged) {
  Rgba s[3] = {{}, {0.1f, 0.2f, 0.3f, 0.4f}, {}};
  for (FusionMode mode : {FusionMode::Overlay, FusionMode::Mix}) {
    EXPECT_EQ(fuseSamples(mode, s, 0b111), s[1]);
    EXPECT_EQ(fuseSamples(mode, s, 0b010), s[1]);
    EXPECT_EQ(fuseSamples(mode, s, 0b101), Rgba{});
  }
}

TEST(Fusion, MixOpacityIsOneMinusTheProductOfTransparencies) {
  // Premultiplied: red at 0.5, blue at 0.25.
  const Rgba s[2] = {{0.5f, 0, 0, 0.5f}, {0, 0, 0.25f, 0.25f}};
  const Rgba f = fuseSamples(FusionMode::Mix, s, 0b11);
  EXPECT_NEAR(f.a, 1.0 - 0.5 * 0.75, 1e-6);
  // Colour weighted by opacity: red 2/3, blue 1/3, premultiplied by the fused opacity.
  EXPECT_NEAR(f.r, f.a * 2.0 / 3.0, 1e-6);
  EXPECT_NEAR(f.b, f.a * 1.0 / 3.0, 1e-6);
  EXPECT_EQ(f.g, 0.0f);
}

TEST(Fusion, OverlayPutsTheLaterModalityOverTheEarlier) {
  const Rgba s[2] = {{0.4f, 0.4f, 0.4f, 0.4f}, {0.5f, 0, 0, 0.5f}};  // grey MR, red SPECT on top
  const Rgba f = fuseSamples(FusionMode::Overlay, s, 0b11);
  EXPECT_NEAR(f.r, 0.5 + 0.5 * 0.4, 1e-6);
  EXPECT_NEAR(f.g, 0.5 * 0.4, 1e-6);
  EXPECT_NEAR(f.a, 0.5 + 0.5 * 0.4, 1e-6);
  const Rgba opaque[2] = {{0.4f, 0.4f, 0.4f, 0.4f}, {1, 0, 0, 1}};
  EXPECT_EQ(fuseSamples(FusionMode::Overlay, opaque, 0b11), opaque[1]);
}

TEST(RayIntervals, CutsTheRayWhereAModalityBoxStartsOrEnds) {
  const SampleRange r[3] = {{0, 10}, {3, 5}, {20, 22}};
  RayIntervals it(r, 3, 0.5);
  std::vector<RayInterval> got;
  while (auto i = it.next()) got.push_back(*i);
  ASSERT_EQ(got.size(), 4u);
  EXPECT_EQ(got[0].samples.k0, 0);
  EXPECT_EQ(got[0].samples.k1, 2);
  EXPECT_EQ(got[0].modalities, 0b001);
  EXPECT_EQ(got[1].samples.k0, 3);
  EXPECT_EQ(got[1].samples.k1, 5);
  EXPECT_EQ(got[1].modalities, 0b011);
  EXPECT_EQ(got[2].samples.k0, 6);
  EXPECT_EQ(got[2].samples.k1, 10);
  EXPECT_EQ(got[2].modalities, 0b001);
  EXPECT_EQ(got[3].samples.k0, 20);
  EXPECT_EQ(got[3].modalities, 0b100);
  EXPECT_DOUBLE_EQ(got[3].t0_mm, 10.0);
  EXPECT_DOUBLE_EQ(got[3].t1_mm, 11.0);
  // From sample 4 on: the first interval starts there.
  RayIntervals later(r, 3, 0.5, 4);
  const auto first = later.next();
  ASSERT_TRUE(first);
  EXPECT_EQ(first->samples.k0, 4);
  EXPECT_EQ(first->modalities, 0b011);
  const SampleRange none[2] = {{}, {}};
  EXPECT_FALSE(RayIntervals(none, 2, 1.0).next());
}

TEST(Region, PlanesBoxesAndTheirCombinations) {
  const Region left = Region::plane({0, 0, 0}, {1, 0, 0});  // LPS: +x is the patient's left
  EXPECT_TRUE(left.contains({1, 5, 5}));
  EXPECT_TRUE(left.contains({0, 0, 0}));
  EXPECT_FALSE(left.contains({-0.1, 0, 0}));
  const glm::dmat3 rotated(glm::dvec3(1, 1, 0), glm::dvec3(-1, 1, 0), glm::dvec3(0, 0, 1));
  const Region box = Region::box({10, 0, 0}, {2, 4, 6}, rotated);
  EXPECT_TRUE(box.contains({10, 0, 2.9}));
  EXPECT_FALSE(box.contains({10, 0, 3.1}));
  EXPECT_TRUE(box.contains({10.6, 0.6, 0}));   // along the first (diagonal) axis, |q| = 0.85 < 1
  EXPECT_FALSE(box.contains({10.8, 0.8, 0}));  // |q| = 1.13 > 1
  const Region both = Region::combine(Region::Kind::Intersection, {left, box});
  const Region either = Region::combine(Region::Kind::Union, {left, box});
  const Region outside = Region::combine(Region::Kind::Complement, {left});
  EXPECT_TRUE(both.contains({10, 0, 0}));
  EXPECT_FALSE(both.contains({1, 0, 0}));
  EXPECT_TRUE(either.contains({1, 0, 0}));
  EXPECT_TRUE(outside.contains({-1, 0, 0}));
  EXPECT_FALSE(outside.contains({1, 0, 0}));
  EXPECT_ANY_THROW(Region::plane({0, 0, 0}, {0, 0, 0}));
  EXPECT_ANY_THROW(Region::combine(Region::Kind::Complement, {left, box}));
}

TEST(Region, LabelsAreLookedUpAtTheNearestAtlasVoxel) {
  Volume atlas(Dims{4, 1, 1}, VoxelType::UInt8, makeWorldFromIndex({2, 2, 2}, {0, 0, 0}));
  for (int i = 0; i < 4; ++i) atlas.set(i, 0, 0, i + 1);  // labels 1..4 at x = 0, 2, 4, 6 mm
  const Region r = Region::labels(atlas, {2, 4});
  EXPECT_FALSE(r.contains({0.9, 0, 0}));
  EXPECT_TRUE(r.contains({1.1, 0, 0}));
  EXPECT_TRUE(r.contains({6.9, 0, 0}));
  EXPECT_FALSE(r.contains({7.1, 0, 0}));  // outside the atlas
  EXPECT_FALSE(r.contains({4, 0, 0}));
}

namespace {

struct Rendered {
  std::vector<Image> frames;
};

Rendered renderAll(const Scene& scene, const Camera& cam, RenderSettings rs, Method m) {
  rs.method = m;
  auto r = makeRenderer(scene, cam, rs);
  r->preprocess();
  Rendered out;
  r->render(0, scene.frames() - 1, [&](int, const Image& im, const FrameStats&) { out.frames.push_back(im); });
  return out;
}

// 2 or 3 modalities on their own random grids (rotated, anisotropic, offset), some static, with
// random regions and a random fusion mode.
struct MultiScene {
  Scene scene;
  Camera camera;
  RenderSettings settings;
};

MultiScene makeMultiScene(unsigned seed) {
  std::mt19937 rng(seed * 7919u);
  auto pick = [&](int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); };
  const int n = pick(2, 3), frames = pick(1, 5);
  MultiScene out;
  out.scene.fusion = pick(0, 1) ? FusionMode::Overlay : FusionMode::Mix;
  for (int m = 0; m < n; ++m) {
    const bool isStatic = pick(0, 2) == 0;
    const auto s = scenes::makeRandomScene(seed * 31u + unsigned(m), isStatic ? 1 : frames);
    if (m == 0) {
      out.camera = s.camera;
      out.settings = s.settings;
    }
    std::shared_ptr<const SampleRegion> region;
    if (pick(0, 2) > 0) {
      const Dims d = s.sequence.dims();
      const glm::dvec3 centre(s.sequence.worldFromIndex() * glm::dvec4((d.x - 1) / 2.0, (d.y - 1) / 2.0, (d.z - 1) / 2.0, 1));
      const double radius = glm::length(glm::dvec3(s.sequence.worldFromIndex() * glm::dvec4(d.x, d.y, d.z, 0))) * 0.5;
      region = scenes::randomRegion(rng, centre, radius).inIndexSpace(s.sequence.worldFromIndex());
    }
    out.scene.modalities.push_back(makeModalityData(s.sequence, s.tf, 0.0, region));
  }
  return out;
}

}  // namespace

TEST(Fusion, EveryMethodEqualsBruteForceOnMultimodalRandomScenes) {
  const Method accelerated[] = {Method::BfSl2, Method::CohSl1, Method::CohSl2, Method::CohSl3, Method::Simul};
  int nonEmpty = 0;
  for (unsigned seed = 1; seed <= 250; ++seed) {
    const MultiScene s = makeMultiScene(seed);
    const Rendered ref = renderAll(s.scene, s.camera, s.settings, Method::BfSl1);
    for (const Image& im : ref.frames)
      for (const Rgba& p : im.pixels) nonEmpty += p.a > 0 ? 1 : 0;
    for (Method m : accelerated) {
      const Rendered got = renderAll(s.scene, s.camera, s.settings, m);
      ASSERT_EQ(got.frames.size(), ref.frames.size());
      for (std::size_t f = 0; f < ref.frames.size(); ++f)
        ASSERT_TRUE(got.frames[f] == ref.frames[f]) << "seed " << seed << ": " << toString(m) << " frame " << f;
    }
  }
  EXPECT_GT(nonEmpty, 1000);  // the scenes are not all empty
}

TEST(Fusion, ARegionOutsideEveryVoxelRendersNothing) {
  const auto s = scenes::makeRandomScene(5, 3);
  // A plane that keeps the half space beyond every corner of the grid.
  const glm::dvec3 far(s.sequence.worldFromIndex() * glm::dvec4(glm::dvec3(s.sequence.dims().x, s.sequence.dims().y, s.sequence.dims().z) * 3.0, 1.0));
  const glm::dvec3 away = far - glm::dvec3(s.sequence.worldFromIndex() * glm::dvec4(0, 0, 0, 1));
  Scene scene;
  scene.modalities.push_back(makeModalityData(s.sequence, s.tf, 0.0, Region::plane(far, away).inIndexSpace(s.sequence.worldFromIndex())));
  EXPECT_EQ(std::count(scene.modalities[0].region->flag.begin(), scene.modalities[0].region->flag.end(), kCellOutside),
            std::ptrdiff_t(scene.modalities[0].region->flag.size()));
  EXPECT_EQ(scene.modalities[0].trl->stats().changingVoxels, 0u);  // no change of a voxel outside is coded
  for (Method m : kAllMethods)
    for (const Image& im : renderAll(scene, s.camera, s.settings, m).frames)
      for (const Rgba& p : im.pixels) ASSERT_EQ(p, Rgba{}) << toString(m);
}

TEST(Fusion, ModalitiesWithDifferentFramesAreRefused) {
  Scene scene;
  scene.modalities.push_back(makeModalityData(scenes::makeRandomScene(1, 3).sequence, {}));
  scene.modalities.push_back(makeModalityData(scenes::makeRandomScene(2, 4).sequence, {}));
  EXPECT_ANY_THROW(makeRenderer(scene, scenes::obliqueCamera(50, 8), RenderSettings{}));
}

TEST(Fusion, LeapingFrameBricksGivesBruteForceFramesOnMultimodalRandomScenes) {
  for (unsigned seed = 1; seed <= 120; ++seed) {
    const MultiScene s = makeMultiScene(seed);
    RenderSettings rs = s.settings;
    rs.method = Method::BfSl1;
    BruteForceRenderer ref(s.scene, s.camera, rs), leaping(s.scene, s.camera, rs);
    leaping.leapFrameBricks(true, true);
    ref.preprocess();
    leaping.preprocess();
    for (int f = 0; f < s.scene.frames(); ++f) {
      FrameStats a, b;
      ASSERT_TRUE(ref.renderFrame(f, a) == leaping.renderFrame(f, b)) << "seed " << seed << " frame " << f;
      ASSERT_LE(b.samples, a.samples);
    }
  }
}
