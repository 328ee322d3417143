// Clipping to one brain hemisphere (the midline plane, or the AAL atlas's labels from
// mricron-data): no voxel of the other hemisphere may reach the image, with any method.
#include <gtest/gtest.h>

#include "atlas_labels.h"
#include "nifti_loader.h"
#include "render/renderer_factory.h"
#include "study/region.h"
#include "test_data.h"
#include "tracer_simulator.h"

using namespace tvcast;

namespace {

struct Brain {
  std::shared_ptr<const Volume> atlas;
  AtlasLabels labels;
  Sequence spect;
};

const Brain& brain() {
  static const Brain b = [] {
    auto atlas = std::make_shared<const Volume>(loadNifti(testdata::aal(), std::size_t(8) << 30).frame(0));
    const AtlasLabels labels = AtlasLabels::read(testdata::require("/usr/share/mricron/templates/aal.nii.txt", "mricron-data"));
    TracerSimulation sim;
    sim.size = 28;
    sim.spacing_mm = 7.0;
    sim.frames = 4;
    return Brain{atlas, labels, sim.run(*atlas, labels)};
  }();
  return b;
}

Region hemisphere(const char* pattern) { return Region::labels(*brain().atlas, brain().labels.matching(pattern)); }

// The SPECT with every voxel whose centre is outside `keep` set to 0 (empty), at every frame.
Sequence only(const Region& keep) {
  const Sequence& s = brain().spect;
  std::vector<Volume> frames;
  for (int f = 0; f < s.frameCount(); ++f) {
    Volume v = s.frame(f);
    const Dims d = v.dims();
    for (int k = 0; k < d.z; ++k)
      for (int j = 0; j < d.y; ++j)
        for (int i = 0; i < d.x; ++i)
          if (!keep.contains(glm::dvec3(s.worldFromIndex() * glm::dvec4(i, j, k, 1.0)))) v.set(d.linear(i, j, k), 0.0);
    frames.push_back(v);
  }
  return Sequence::fromFrames("spect", std::move(frames), s.timing());
}

// Pixels with any opacity over all frames, for each method (all must agree).
std::int64_t visiblePixels(const Sequence& spect, const Region* clip) {
  TransferFunction tf;
  tf.colormap = "hot";
  tf.emptyThreshold = 1;  // any SPECT value
  tf.opacity = {{1, 0.05}, {3000, 0.6}};
  const ModalityData data = makeModalityData(spect, tf, 0.0, clip ? clip->inIndexSpace(spect.worldFromIndex()) : nullptr);
  const Dims d = spect.dims();
  Camera cam;
  cam.center = glm::dvec3(spect.worldFromIndex() * glm::dvec4((d.x - 1) / 2.0, (d.y - 1) / 2.0, (d.z - 1) / 2.0, 1));
  cam.eye = cam.center + glm::dvec3(0.3, -0.2, 1.0) * 450.0;  // from above
  cam.up = {0, -1, 0};
  cam.width = cam.height = 40;
  RenderSettings rs;
  rs.step_mm = 2.0;
  std::int64_t reference = -1;
  for (Method m : kAllMethods) {
    rs.method = m;
    auto r = makeRenderer(data, cam, rs);
    r->preprocess();
    std::int64_t visible = 0;
    r->render(0, spect.frameCount() - 1, [&](int, const Image& im, const FrameStats&) {
      for (const Rgba& p : im.pixels) visible += p.a > 0 ? 1 : 0;
    });
    if (reference < 0) reference = visible;
    EXPECT_EQ(visible, reference) << toString(m);
  }
  return reference;
}

}  // namespace

TEST(Hemisphere, TheLeftHemisphereClipLeavesNothingOfTheRightHemisphere) {
  // The SPECT more than two voxels (14 mm) right of the midline x = 0 (LPS: -x is the right): a
  // sample left of the midline reads none of it (its cell spans less than 14 mm along x on the
  // simulation's grid, rotated 8 degrees).
  const Region left = Region::plane({0, 0, 0}, {1, 0, 0}), right = Region::plane({0, 0, 0}, {-1, 0, 0});
  const Sequence rightOnly = only(Region::plane({-14.01, 0, 0}, {-1, 0, 0}));
  EXPECT_GT(visiblePixels(rightOnly, nullptr), 500);  // the right-hemisphere SPECT is visible unclipped
  EXPECT_GT(visiblePixels(rightOnly, &right), 500);   // and inside its own hemisphere
  EXPECT_EQ(visiblePixels(rightOnly, &left), 0);      // but nothing of it is left in the left one
  // The TRL built for the clipped study codes no change of a voxel outside the region's cells.
  const Sequence& s = rightOnly;
  const std::vector<std::uint8_t> in = voxelsOfCells(left.inIndexSpace(s.worldFromIndex())->cells(s.dims()), s.dims());
  TransferFunction tf;
  tf.emptyThreshold = 1;
  EXPECT_EQ(Trl::build(rightOnly, tf, 0.0, &in).stats().changingVoxels, 0u);
  EXPECT_GT(Trl::build(rightOnly, tf).stats().changingVoxels, 100u);
}

TEST(Hemisphere, AtlasLabelsClipAtEachSample) {
  // The left hemisphere's labels, looked up at each sample in the atlas's grid: the SPECT of the
  // left labels shows, and nothing of the SPECT more than three voxels right of the midline.
  const Region left = hemisphere("*_L");
  EXPECT_GT(visiblePixels(only(left), &left), 500);
  EXPECT_EQ(visiblePixels(only(Region::plane({-21.01, 0, 0}, {-1, 0, 0})), &left), 0);
}
