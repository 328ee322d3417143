#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <random>
#include <tuple>
#include <vector>

#include "core/parallel.h"
#include "random_scene.h"
#include "render/renderer_factory.h"
#include "render/tile_order.h"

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

// Tile order numbers every pixel once, within its size, a tile's pixels together from its
// start, for image sizes that are and are not whole tiles.
TEST(TileOrder, EveryPixelHasItsOwnRecordAndATilesRecordsLieTogether) {
  for (const auto& [w, h, t] : {std::tuple{64, 48, 16}, {50, 37, 16}, {7, 3, 4}, {1, 1, 16}, {33, 17, 1}}) {
    const TileOrder order(w, h, t);
    std::vector<int> seen(order.size, 0);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const std::size_t q = order.at(x, y);
        ASSERT_LT(q, order.size);
        ++seen[q];
        const int x0 = x / t * t, y0 = y / t * t;
        EXPECT_EQ(q, order.tileStart(x0, y0) + std::size_t(y - y0) * std::size_t(t) + std::size_t(x - x0));
        EXPECT_LT(q - order.tileStart(x0, y0), std::size_t(t) * std::size_t(t));
      }
    EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), std::ptrdiff_t(w) * h) << w << "x" << h;
    EXPECT_EQ(order.size, std::size_t((w + t - 1) / t) * std::size_t((h + t - 1) / t) * std::size_t(t * t));
  }
}

// startThreads sets oneTBB up on a thread of its own while its caller goes on; the loops after it
// (on its thread count, another, or one thread) still run every item exactly once, and a second
// call does nothing.
TEST(Parallel, LoopsAfterStartThreadsRunEveryItemOnce) {
  startThreads(3);
  startThreads(3);
  for (int threads : {3, 2, 1, 3}) {
    std::vector<std::atomic<int>> runs(5000);
    forEachIndex(int(runs.size()), threads, [&](int i) { runs[std::size_t(i)].fetch_add(1); });
    for (std::size_t i = 0; i < runs.size(); ++i) ASSERT_EQ(runs[i].load(), 1) << "item " << i << ", " << threads << " threads";
  }
}
