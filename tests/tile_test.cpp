#include <gtest/gtest.h>

#include <random>

#include "random_scene.h"
#include "render/renderer_factory.h"

using namespace tvcast;

namespace {

std::vector<Image> renderFrames(const ModalityData& data, const Camera& cam, RenderSettings rs, Method m) {
  rs.method = m;
  auto r = makeRenderer(data, cam, rs);
  r->preprocess();
  std::vector<Image> out;
  r->render(0, data.trl->frames() - 1, [&](int, const Image& im, const FrameStats&) { out.push_back(im); });
  return out;
}

}  // namespace

// Sort-first decomposition (an MPI rank's tile): every method's frames cut from the whole
// image's, bit for bit, for tiles of random sizes and offsets, jittered or not.
TEST(Tiles, EveryMethodsTileIsTheWholeImagesPixels) {
  const Method methods[] = {Method::BfSl1, Method::BfSl2, Method::CohSl1, Method::CohSl2, Method::CohSl3, Method::Simul};
  for (unsigned seed = 1; seed <= 40; ++seed) {
    auto scene = scenes::makeRandomScene(seed);
    const ModalityData data = makeModalityData(scene.sequence, scene.tf);
    std::mt19937 rng(seed);
    scene.settings.jitter = seed % 2 == 0;
    const Camera& cam = scene.camera;
    const int x0 = int(rng() % unsigned(cam.width)), y0 = int(rng() % unsigned(cam.height));
    const int w = 1 + int(rng() % unsigned(cam.width - x0)), h = 1 + int(rng() % unsigned(cam.height - y0));
    const Camera tile = cam.tile(x0, y0, w, h);
    for (Method m : methods) {
      const std::vector<Image> whole = renderFrames(data, cam, scene.settings, m);
      const std::vector<Image> part = renderFrames(data, tile, scene.settings, m);
      ASSERT_EQ(whole.size(), part.size());
      for (std::size_t f = 0; f < whole.size(); ++f)
        for (int y = 0; y < h; ++y)
          for (int x = 0; x < w; ++x)
            ASSERT_TRUE(part[f].at(x, y) == whole[f].at(x0 + x, y0 + y))
                << "seed " << seed << " " << toString(m) << " frame " << f << " pixel " << x0 + x << ", " << y0 + y;
    }
  }
}
