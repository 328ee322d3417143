#include <gtest/gtest.h>

#include <random>

#include "output/animation.h"
#include "phantoms.h"
#include "random_scene.h"

using namespace tvcast;

namespace {

// A study of a noise phantom (values straddling the empty threshold) or the fireball, with a
// transfer function that changes at frame 3 and, with `orbit`, a camera turning every frame.
LoadedStudy shareStudy(unsigned seed, bool orbit) {
  LoadedStudy d;
  d.study.name = "share";
  d.study.width = 40;
  d.study.height = 32;
  d.study.camera.view = "oblique";
  d.study.camera.orbitDegPerFrame = orbit ? 7.0 : 0.0;
  d.study.render.step_mm = 0.8;
  d.study.render.jitter = seed % 2 == 0;
  d.sequences.push_back(seed % 3 == 0 ? makeFireball(24, 8) : makeNoise({20, 18, 16}, 8, 0.3, 0.5, seed, glm::dvec3(1.2)));
  d.tfs.push_back(scenes::fireballTf());
  TransferFunction later = scenes::fireballTf();
  later.emptyThreshold = 40;
  d.tfChanges.push_back({{3, later}});
  d.regions.push_back(nullptr);
  ModalitySpec m;
  m.name = "m";
  d.study.modalities.push_back(m);
  return d;
}

std::vector<Image> frames(const LoadedStudy& d, int first, int last, const FrameShare& share) {
  std::vector<Image> out;
  renderStudyFrames(d, first, last, 0, [&](int, const Image& im, const FrameStats&) { out.push_back(im); }, share);
  return out;
}

}  // namespace

// An MPI time decomposition's run (a TRL of its frames alone) and image decomposition's tile give
// the whole render's frames and pixels, bit for bit, for every method, with transfer-function
// changes and orbits cutting the runs.
TEST(FrameShare, ARunsOwnTrlAndATileGiveTheWholeRendersFrames) {
  const Method methods[] = {Method::BfSl1, Method::BfSl2, Method::CohSl1, Method::CohSl2, Method::CohSl3, Method::Simul};
  for (unsigned seed = 1; seed <= 12; ++seed) {
    LoadedStudy d = shareStudy(seed, seed % 4 == 1);
    std::mt19937 rng(seed);
    const int first = int(rng() % 6), last = first + int(rng() % unsigned(8 - first));
    for (Method m : methods) {
      d.study.render.method = m;
      const std::vector<Image> whole = frames(d, first, last, {});
      FrameShare run;
      run.ownTrl = true;
      const std::vector<Image> own = frames(d, first, last, run);
      ASSERT_EQ(own.size(), whole.size());
      for (std::size_t f = 0; f < whole.size(); ++f)
        ASSERT_TRUE(own[f] == whole[f]) << "seed " << seed << " " << toString(m) << " frame " << first + int(f) << " (run "
                                        << first << ".." << last << ")";
      FrameShare band;
      band.tile = FrameShare::Tile{0, 9, 40, 11};
      band.ownTrl = seed % 2 == 0;
      const std::vector<Image> rows = frames(d, first, last, band);
      for (std::size_t f = 0; f < whole.size(); ++f)
        for (int y = 0; y < 11; ++y)
          for (int x = 0; x < 40; ++x)
            ASSERT_TRUE(rows[f].at(x, y) == whole[f].at(x, 9 + y)) << "seed " << seed << " " << toString(m) << " tile";
    }
  }
}
