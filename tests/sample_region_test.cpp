// Regions at sample precision (docs/exactness.md §10): the test at a sample's index-space point is
// the world test, the cells' states are conservative, and a cut through a coarse grid is smooth.
#include <gtest/gtest.h>

#include <random>

#include "random_scene.h"
#include "render/renderer_factory.h"
#include "render/sample_region.h"
#include "study/region.h"

using namespace tvcast;

namespace {

struct RegionOnGrid {
  Region region;
  std::shared_ptr<const SampleRegion> sampled;
  Dims dims;
  glm::dmat4 worldFromIndex;
};

RegionOnGrid randomRegionOnGrid(unsigned seed) {
  const auto s = scenes::makeRandomScene(seed, 1);
  std::mt19937 rng(seed * 613u);
  const Dims d = s.sequence.dims();
  const glm::dmat4& w = s.sequence.worldFromIndex();
  const glm::dvec3 centre(w * glm::dvec4((d.x - 1) / 2.0, (d.y - 1) / 2.0, (d.z - 1) / 2.0, 1));
  const double radius = glm::length(glm::dvec3(w * glm::dvec4(d.x, d.y, d.z, 0))) * 0.5;
  // Now and then a box smaller than a cell, which may hold no corner of the cells it cuts.
  Region r = seed % 4 == 0 ? Region::box(centre + glm::dvec3(0.3, -0.2, 0.1), glm::dvec3(0.4, 0.3, 0.2))
                           : scenes::randomRegion(rng, centre, radius);
  auto sampled = r.inIndexSpace(w);
  return {std::move(r), std::move(sampled), d, w};
}

}  // namespace

TEST(SampleRegion, TheIndexSpaceTestIsTheWorldTest) {
  int inside = 0, points = 0;
  for (unsigned seed = 1; seed <= 60; ++seed) {
    const RegionOnGrid g = randomRegionOnGrid(seed);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-0.5f, 1.0f);
    for (int n = 0; n < 400; ++n) {
      const glm::vec3 p(u(rng) * float(g.dims.x), u(rng) * float(g.dims.y), u(rng) * float(g.dims.z));
      const bool world = g.region.contains(glm::dvec3(g.worldFromIndex * glm::dvec4(glm::dvec3(p), 1.0)));
      // Away from the boundary both agree; right at it rounding may differ (1e-6 mm).
      bool nearBoundary = false;
      for (int a = 0; a < 3 && !nearBoundary; ++a)
        for (const float e : {-1e-4f, 1e-4f}) {
          glm::vec3 q = p;
          q[a] += e;
          nearBoundary = nearBoundary || g.sampled->contains(q) != world;
        }
      if (nearBoundary) continue;
      ASSERT_EQ(g.sampled->contains(p), world) << "seed " << seed;
      inside += world ? 1 : 0;
      ++points;
    }
  }
  EXPECT_GT(inside, points / 10);
  EXPECT_LT(inside, points - points / 10);
}

TEST(SampleRegion, CellStatesAreConservative) {
  std::int64_t counts[3] = {0, 0, 0};
  for (unsigned seed = 1; seed <= 200; ++seed) {
    const RegionOnGrid g = randomRegionOnGrid(seed);
    const CellGrid cells = g.sampled->cells(g.dims);
    EXPECT_EQ(cells.flag, g.sampled->cells(g.dims, 1).flag);  // any thread count
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int k = 0; k < cells.cells.z; ++k)
      for (int j = 0; j < cells.cells.y; ++j)
        for (int i = 0; i < cells.cells.x; ++i) {
          const std::uint8_t state = cells.flag[cells.cells.linear(i, j, k)];
          ASSERT_LE(state, kCellPartial);
          ++counts[state];
          // Points a sample of the cell may take, out to the grid's faces at the edge cells: its
          // 8 corners (where a plane or a box is nearest or farthest) and random ones.
          auto coord = [&](int c, int nc, int nv, int n, int bit) {
            const float lo = c == 0 ? -0.5f : float(c), hi = c == nc - 1 ? float(nv) - 0.5f : float(c + 1);
            return lo + (n < 8 ? float((n >> bit) & 1) : u(rng)) * (hi - lo);
          };
          for (int n = 0; n < 20; ++n) {
            const glm::vec3 p(coord(i, cells.cells.x, g.dims.x, n, 0), coord(j, cells.cells.y, g.dims.y, n, 1),
                              coord(k, cells.cells.z, g.dims.z, n, 2));
            const bool in = g.sampled->contains(p);
            ASSERT_FALSE(in && state == kCellOutside) << "seed " << seed << " cell " << i << " " << j << " " << k;
            ASSERT_FALSE(!in && state == kCellInside) << "seed " << seed << " cell " << i << " " << j << " " << k;
          }
        }
  }
  // Every state occurs, and most cells are decided without a test per sample.
  EXPECT_GT(counts[kCellOutside], 0);
  EXPECT_GT(counts[kCellInside], 0);
  EXPECT_GT(counts[kCellPartial], 0);
  EXPECT_LT(counts[kCellPartial] * 2, counts[kCellOutside] + counts[kCellInside]);
}

TEST(SampleRegion, SmoothLabelsTakeTheMasksTrilinearValue) {
  Volume atlas(Dims{4, 1, 1}, VoxelType::UInt8, makeWorldFromIndex({2, 2, 2}, {0, 0, 0}));
  for (int i = 0; i < 4; ++i) atlas.set(i, 0, 0, i == 1 || i == 2 ? 5 : 1);  // label 5 at x = 2 and 4 mm
  const Region nearest = Region::labels(atlas, {5}), smooth = Region::labels(atlas, {5}, true);
  // Nearest: inside from x = 1 to 5 mm. Smooth: the mask's value is >= 0.5 from x = 1 to 5 mm
  // along x too, but across y it falls off within one atlas voxel (2 mm) of the grid.
  EXPECT_FALSE(nearest.contains({0.9, 0, 0}));
  EXPECT_TRUE(nearest.contains({1.1, 0, 0}));
  EXPECT_TRUE(smooth.contains({1.1, 0, 0}));
  EXPECT_FALSE(smooth.contains({0.9, 0, 0}));
  EXPECT_TRUE(nearest.contains({3, 0.9, 0}));   // nearest voxel row 0
  EXPECT_TRUE(smooth.contains({3, 0.9, 0}));    // 1 - 0.45 = 0.55
  EXPECT_FALSE(smooth.contains({3, 1.1, 0}));   // 0.45
  EXPECT_FALSE(nearest.contains({3, 1.1, 0}));  // nearest row 1: outside the atlas
}

TEST(SampleRegion, ACutThroughACoarseGridIsSmooth) {
  // A uniform 8^3 volume of 4 mm voxels seen along z, clipped by planes: the cut's edge on the
  // image lies where the plane crosses the volume, to a pixel (0.5 mm), not to a voxel.
  Volume v(Dims{8, 8, 8}, VoxelType::UInt8, makeWorldFromIndex({4, 4, 4}, {0, 0, 0}));
  for (std::size_t i = 0; i < v.dims().count(); ++i) v.set(i, 200);
  const Sequence seq = Sequence::fromFrames("coarse", {v});
  TransferFunction tf;
  tf.emptyThreshold = 10;
  tf.opacity = {{10, 0.5}, {255, 0.5}};
  Camera cam;
  cam.projection = Projection::Orthographic;
  cam.center = {14, 14, 14};
  cam.eye = {14, 14, -200};
  cam.up = {0, -1, 0};
  cam.orthoHeight_mm = 32;
  cam.width = cam.height = 64;  // 0.5 mm pixels over [-2, 30] mm
  RenderSettings rs;
  rs.step_mm = 1.0;
  for (const double slope : {0.0, 0.3}) {
    // Keeps x >= 9.3 + slope * (y - 14) mm.
    const Region plane = Region::plane({9.3, 14, 0}, {1, -slope, 0});
    const ModalityData data = makeModalityData(seq, tf, 0.0, plane.inIndexSpace(seq.worldFromIndex()));
    for (Method m : kAllMethods) {
      rs.method = m;
      auto r = makeRenderer(data, cam, rs);
      r->preprocess();
      r->render(0, 0, [&](int, const Image& im, const FrameStats&) {
        for (int py = 8; py < 56; ++py) {
          const Ray ray = cam.ray(0, py);
          const double y = ray.origin.y, xCut = 9.3 + slope * (y - 14);
          for (int px = 0; px < 64; ++px) {
            const double x = cam.ray(px, py).origin.x;
            if (std::abs(x - xCut) < 0.5 || x < -0.5 || x > 28.5) continue;
            ASSERT_EQ(im.at(px, py).a > 0, x > xCut) << toString(m) << " slope " << slope << " pixel " << px << ", " << py;
          }
        }
      });
    }
  }
}
