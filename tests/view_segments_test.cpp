#include <gtest/gtest.h>

#include "output/view_segments.h"
#include "render/renderer_factory.h"
#include "phantoms.h"
#include "random_scene.h"

using namespace tvcast;

namespace {
LoadedStudy fireballStudy(int frames) {
  LoadedStudy d;
  d.sequences.push_back(makeFireball(24, frames));
  d.tfs.push_back(scenes::fireballTf());
  d.regions.push_back(nullptr);
  d.tfChanges.emplace_back();
  return d;
}

struct Frames {
  std::vector<Image> images;
};

Frames render(const LoadedStudy& d, const Camera& cam, Method m) {
  RenderSettings rs;
  rs.method = m;
  rs.step_mm = 0.7;
  Frames out;
  double pp = 0;
  renderSegments(d.makeScene(), viewSegments(d, cam, 0, d.frames() - 1), rs,
                 [&](int, const Image& im, const FrameStats&) { out.images.push_back(im); }, pp);
  return out;
}
}  // namespace

TEST(ViewSegments, AnOrbitCutsEveryFrameAndATransferFunctionChangeCutsOnce) {
  LoadedStudy d = fireballStudy(6);
  const Camera cam = scenes::obliqueCamera(60, 16);
  EXPECT_EQ(viewSegments(d, cam, 0, 5).size(), 1u);
  TransferFunction later = scenes::fireballTf();
  later.selection = {{150, 255}};
  d.tfChanges[0].push_back({3, later});
  const auto s = viewSegments(d, cam, 0, 5);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].last, 2);
  EXPECT_EQ(s[1].first, 3);
  EXPECT_EQ(s[1].tfs[0].selection, later.selection);
  d.study.camera.orbitDegPerFrame = 30;
  const auto o = viewSegments(d, cam, 0, 5);
  ASSERT_EQ(o.size(), 6u);
  EXPECT_NEAR(glm::length(o[3].camera.eye - cam.center), glm::length(cam.eye - cam.center), 1e-9);
  EXPECT_NEAR(glm::dot(glm::normalize(o[3].camera.eye - cam.center), glm::normalize(cam.eye - cam.center)),
              std::cos(glm::radians(90.0)), 0.2);  // turned about up, not along it: not exact in 3D
}

TEST(ViewSegments, EveryMethodEqualsBruteForceWhenTheViewOrTransferFunctionChanges) {
  LoadedStudy d = fireballStudy(7);
  TransferFunction later = scenes::fireballTf();
  later.selection = {{150, 255}};
  later.opacity = {{1, 0.0}, {150, 0.3}, {255, 1.0}};
  d.tfChanges[0].push_back({4, later});
  const Camera cam = scenes::obliqueCamera(60, 20);
  for (double orbit : {0.0, 25.0}) {
    d.study.camera.orbitDegPerFrame = orbit;
    const Frames ref = render(d, cam, Method::BfSl1);
    EXPECT_FALSE(ref.images[3] == ref.images[4]);  // the change shows
    for (Method m : kAllMethods) {
      const Frames got = render(d, cam, m);
      ASSERT_EQ(got.images.size(), ref.images.size());
      for (std::size_t f = 0; f < ref.images.size(); ++f)
        EXPECT_TRUE(got.images[f] == ref.images[f]) << toString(m) << " orbit " << orbit << " frame " << f;
    }
  }
}

TEST(ViewSegments, ARunThatComesBackToATransferFunctionReusesItsActivity) {
  LoadedStudy d = fireballStudy(9);
  TransferFunction other = scenes::fireballTf();
  other.selection = {{150, 255}};
  d.tfChanges[0].push_back({3, other});
  d.tfChanges[0].push_back({6, scenes::fireballTf()});
  const Camera cam = scenes::obliqueCamera(60, 20);
  const Scene scene = d.makeScene();
  const auto segments = viewSegments(d, cam, 0, 8);
  ASSERT_EQ(segments.size(), 3u);
  for (Method m : {Method::CohSl1, Method::CohSl2, Method::CohSl3, Method::Simul}) {
    RenderSettings rs;
    rs.method = m;
    rs.step_mm = 0.7;
    ActivityCache cache;
    std::vector<Image> kept, fresh;
    for (const ViewSegment& s : segments) {
      const Scene run = withTransferFunctions(scene, s.tfs);
      auto a = makeRenderer(run, s.camera, rs, &cache), b = makeRenderer(run, s.camera, rs);
      a->preprocess();
      b->preprocess();
      a->render(s.first, s.last, [&](int, const Image& im, const FrameStats&) { kept.push_back(im); });
      b->render(s.first, s.last, [&](int, const Image& im, const FrameStats&) { fresh.push_back(im); });
    }
    EXPECT_EQ(cache.builds(), 2) << toString(m);  // the first transfer function's, and the other's
    ASSERT_EQ(kept.size(), fresh.size());
    for (std::size_t f = 0; f < kept.size(); ++f) EXPECT_TRUE(kept[f] == fresh[f]) << toString(m) << " frame " << f;
  }
}
