#include <gtest/gtest.h>

#include "phantoms.h"
#include "random_scene.h"
#include "render/caster.h"
#include "render/renderer_factory.h"

using namespace tvcast;

namespace {
struct Rendered {
  std::vector<Image> frames;
  std::vector<FrameStats> stats;
};

Rendered renderAll(const ModalityData& data, const Camera& cam, RenderSettings rs, Method m, int first = 0,
                   int last = -1) {
  rs.method = m;
  auto r = makeRenderer(data, cam, rs);
  r->preprocess();
  Rendered out;
  if (last < 0) last = data.trl->frames() - 1;
  r->render(first, last, [&](int, const Image& im, const FrameStats& s) {
    out.frames.push_back(im);
    out.stats.push_back(s);
  });
  return out;
}

const Method kAccelerated[] = {Method::BfSl2, Method::CohSl1, Method::CohSl2, Method::CohSl3, Method::Simul};


void expectSameAsBruteForce(const ModalityData& data, const Camera& cam, const RenderSettings& rs,
                            const std::string& what) {
  const Rendered ref = renderAll(data, cam, rs, Method::BfSl1);
  for (Method m : kAccelerated) {
    const Rendered got = renderAll(data, cam, rs, m);
    ASSERT_EQ(got.frames.size(), ref.frames.size());
    for (std::size_t f = 0; f < ref.frames.size(); ++f)
      ASSERT_TRUE(got.frames[f] == ref.frames[f]) << what << ": " << toString(m) << " frame " << f;
  }
}
}  // namespace

TEST(Methods, EveryMethodEqualsBruteForceOnRandomScenes) {
  for (unsigned seed = 1; seed <= 400; ++seed) {
    const auto scene = scenes::makeRandomScene(seed);
    const ModalityData data = makeModalityData(scene.sequence, scene.tf);
    expectSameAsBruteForce(data, scene.camera, scene.settings, "seed " + std::to_string(seed));
  }
}

TEST(Methods, EveryMethodEqualsBruteForceOnFireball) {
  const ModalityData data = makeModalityData(makeFireball(40, 8), scenes::fireballTf());
  RenderSettings rs;
  rs.step_mm = 0.5;
  expectSameAsBruteForce(data, scenes::obliqueCamera(110, 64), rs, "fireball");
  rs.maxOpacity = 1.0f;  // no early termination
  rs.interpolation = Interpolation::Nearest;
  expectSameAsBruteForce(data, scenes::obliqueCamera(110, 48), rs, "fireball, nearest, no termination");
}

TEST(Methods, EveryMethodEqualsBruteForceOnMovingball) {
  TransferFunction tf;
  tf.colormap = "rainbow";
  tf.emptyThreshold = 1;
  tf.opacity = {{1, 0.0}, {100, 0.05}, {255, 0.4}};
  const ModalityData data = makeModalityData(makeMovingball(40, 9), tf);
  RenderSettings rs;
  rs.step_mm = 0.7;
  expectSameAsBruteForce(data, scenes::obliqueCamera(120, 64), rs, "movingball");
}

TEST(Methods, FrameRangesStartAnywhere) {
  const ModalityData data = makeModalityData(makeFireball(32, 7), scenes::fireballTf());
  const Camera cam = scenes::obliqueCamera(90, 40);
  const Rendered ref = renderAll(data, cam, RenderSettings{}, Method::BfSl1);
  for (Method m : kAccelerated) {
    const Rendered got = renderAll(data, cam, RenderSettings{}, m, 3, 5);
    ASSERT_EQ(got.frames.size(), 3u);
    for (int f = 0; f < 3; ++f) EXPECT_TRUE(got.frames[std::size_t(f)] == ref.frames[std::size_t(3 + f)]) << toString(m);
    EXPECT_EQ(got.stats[0].frame, 3);
  }
}

TEST(Methods, SameFramesForAnyThreadCount) {
  const ModalityData data = makeModalityData(makeFireball(32, 5), scenes::fireballTf());
  const Camera cam = scenes::obliqueCamera(90, 50);
  for (Method m : kAccelerated) {
    RenderSettings one;
    one.threads = 1;
    RenderSettings three;
    three.threads = 3;
    three.tileSize = 5;
    const Rendered a = renderAll(data, cam, one, m), b = renderAll(data, cam, three, m);
    for (std::size_t f = 0; f < a.frames.size(); ++f) EXPECT_TRUE(a.frames[f] == b.frames[f]) << toString(m);
    for (std::size_t f = 0; f < a.stats.size(); ++f) {
      EXPECT_EQ(a.stats[f].raysCast, b.stats[f].raysCast);
      EXPECT_EQ(a.stats[f].samples, b.stats[f].samples);
    }
  }
}

// Every voxel changing at every frame: the coherent methods fall back to plain casts, with the
// same frames.
TEST(Methods, EveryMethodEqualsBruteForceOnIncoherentData) {
  TransferFunction tf;
  tf.colormap = "hot";
  tf.emptyThreshold = 1;
  tf.opacity = {{1, 0.0}, {255, 0.3}};
  for (double change : {1.0, 0.5}) {
    const ModalityData data = makeModalityData(makeNoise(Dims{14, 12, 10}, 7, change, 0.4, 3), tf);
    RenderSettings rs;
    rs.step_mm = 0.6;
    expectSameAsBruteForce(data, scenes::obliqueCamera(40, 30), rs, "noise " + std::to_string(change));
  }
}

TEST(Methods, RayAccountingCoversEveryPixel) {
  const ModalityData data = makeModalityData(makeFireball(32, 6), scenes::fireballTf());
  const Camera cam = scenes::obliqueCamera(90, 40);
  for (Method m : kAllMethods) {
    const Rendered r = renderAll(data, cam, RenderSettings{}, m);
    for (const auto& s : r.stats) EXPECT_EQ(s.raysCast + s.raysMissed + s.raysUnchanged, 40 * 40) << toString(m);
    if (m == Method::BfSl1 || m == Method::BfSl2) continue;
    // Layers freeze: later frames recast fewer rays than the first.
    EXPECT_LT(r.stats.back().raysCast, r.stats.front().raysCast) << toString(m);
    std::int64_t unchanged = 0;
    for (const auto& s : r.stats) unchanged += s.raysUnchanged;
    EXPECT_GT(unchanged, 0) << toString(m);
  }
  const Rendered coh = renderAll(data, cam, RenderSettings{}, Method::CohSl1);
  // The T-Buffer covers the footprint's row spans only: every ray cast at the first frame, and
  // less than the image, which the ball does not fill.
  const std::int64_t perSlot = std::int64_t(2 + sizeof(SampleRange) + sizeof(RayResume));
  EXPECT_EQ(coh.stats[0].tbufferBytes % perSlot, 0);
  EXPECT_GE(coh.stats[0].tbufferBytes / perSlot, coh.stats[0].raysCast);
  EXPECT_LT(coh.stats[0].tbufferBytes / perSlot, 40 * 40);
}

TEST(Methods, StaticSequenceCastsOnlyTheFirstFrame) {
  const Sequence s = makeFireball(24, 1);
  std::vector<Volume> frames(4, s.frame(0));
  const ModalityData data = makeModalityData(Sequence::fromFrames("static", frames), scenes::fireballTf());
  for (Method m : {Method::CohSl1, Method::CohSl3, Method::Simul}) {
    const Rendered r = renderAll(data, scenes::obliqueCamera(70, 30), RenderSettings{}, m);
    for (std::size_t f = 1; f < r.stats.size(); ++f) EXPECT_EQ(r.stats[f].raysCast, 0) << toString(m);
  }
}
