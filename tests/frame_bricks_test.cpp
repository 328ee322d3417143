#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>
#include <algorithm>
#include <random>

#include "classify/classifier.h"
#include "render/active_brick_sums.h"
#include "phantoms.h"
#include "random_scene.h"
#include "render/brick_grid.h"
#include "render/brute_force_renderer.h"
#include "render/frame_bricks.h"
#include "render/sampler.h"
#include "render/trim_gate.h"
#include "render/view_rays.h"
#include "study/region.h"
#include "trl/cell_activity.h"

using namespace tvcast;

namespace {

struct Draw {
  std::mt19937 rng;
  double uni(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }
  int pick(int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); }
};

// A sparse grid of a few random blobs (values around the selection) in an empty background, up to
// ten bricks per axis, on a rotated anisotropic grid; `frames` frames, the blobs moving.
Sequence sparseBlobs(Draw& r, int frames) {
  const Dims d{r.pick(2, 40), r.pick(2, 40), r.pick(1, 40)};
  const glm::dvec3 spacing(r.uni(0.5, 2.0), r.uni(0.5, 2.0), r.uni(0.5, 2.0));
  const glm::dmat3 dir(glm::rotate(glm::dmat4(1.0), r.uni(0, 6.283), glm::normalize(glm::dvec3(r.uni(-1, 1), r.uni(-1, 1), r.uni(-1, 1)) + 1e-3)));
  const glm::dmat4 worldFromIndex = makeWorldFromIndex(spacing, -0.5 * glm::dvec3(d.x - 1, d.y - 1, d.z - 1) * spacing, dir);
  const int blobs = r.pick(0, 4);
  std::vector<glm::dvec4> blob;  // index-space centre, radius
  for (int b = 0; b < blobs; ++b) blob.push_back({r.uni(0, d.x), r.uni(0, d.y), r.uni(0, d.z), r.uni(0.5, 6.0)});
  const glm::dvec3 drift(r.uni(-3, 3), r.uni(-3, 3), r.uni(-3, 3));
  std::vector<Volume> out;
  for (int f = 0; f < frames; ++f) {
    Volume v(d, VoxelType::UInt8, worldFromIndex);
    for (int k = 0; k < d.z; ++k)
      for (int j = 0; j < d.y; ++j)
        for (int i = 0; i < d.x; ++i)
          for (const glm::dvec4& b : blob) {
            const double dist = glm::length(glm::dvec3(i, j, k) - glm::dvec3(b) - drift * double(f)) / b.w;
            if (dist < 1.0) v.set(i, j, k, 255.0 - 200.0 * dist);
          }
    out.push_back(v);
  }
  return Sequence::fromFrames("blobs", std::move(out));
}

Camera randomCamera(Draw& r, const Sequence& s) {
  const Dims d = s.dims();
  const glm::dvec3 centre(s.worldFromIndex() * glm::dvec4((d.x - 1) / 2.0, (d.y - 1) / 2.0, (d.z - 1) / 2.0, 1.0));
  const double radius = glm::length(glm::dvec3(s.worldFromIndex() * glm::dvec4(d.x, d.y, d.z, 0.0)));
  Camera c;
  c.width = r.pick(8, 40);
  c.height = r.pick(8, 40);
  c.center = centre + glm::dvec3(r.uni(-2, 2), r.uni(-2, 2), r.uni(-2, 2));
  const glm::dvec3 away = glm::normalize(glm::dvec3(r.uni(-1, 1), r.uni(-1, 1), r.uni(-1, 1)) + 1e-3);
  c.eye = centre + away * radius * (r.pick(0, 4) == 0 ? r.uni(0.0, 0.3) : r.uni(0.8, 3.0));  // sometimes inside
  c.projection = r.pick(0, 2) ? Projection::Perspective : Projection::Orthographic;
  c.fovY_deg = r.uni(20, 90);
  c.orthoHeight_mm = radius * r.uni(0.3, 1.5);
  if (glm::length(glm::cross(c.center - c.eye, c.up)) < 1e-6) c.up = {1, 0, 0};
  return c;
}

TransferFunction blobTf(Draw& r) {
  TransferFunction tf = scenes::fireballTf();
  tf.selection = {{r.uni(40, 150), 255}};
  return tf;
}

// The bricks of a random activity with a few active bricks (lastActive 0, the others -1), their
// radii set.
BrickGrid randomBricks(Draw& r, const Dims& voxels) {
  BrickGrid g;
  const Dims c = CellGrid::cellDims(voxels);
  g.bricks = BrickGrid::bricksOver(c);
  g.lastActive.assign(g.bricks.count(), -1);
  const double share = r.pick(0, 1) ? r.uni(0.0, 0.05) : r.uni(0.0, 0.5);
  for (auto& a : g.lastActive) a = r.uni(0, 1) < share ? 0 : -1;
  g.setRadii();
  return g;
}

ActiveBrickSums sumsOf(const BrickGrid& g, int frame, int threads) {
  ActiveBrickSums s;
  s.build(g, frame, threads);
  return s;
}

// A caster's leap at frame 0 from sample k in cell c: past the cube of inactive bricks around
// c's brick (its empty radius, at least the brick itself), or -1 in an active brick.
int leapAtFrame0(const BrickGrid& g, const IndexRay& ray, const CellPosition& c, int k) {
  const std::size_t b = g.brickOf(c);
  if (g.lastActive[b] >= 0) return -1;
  return g.leap(ray, c, k, std::max<int>(g.emptyRadius[b], 1));
}

}  // namespace

TEST(FrameBricks, EveryCellThatMayContributeLiesInAnActiveBrickInsideTheActiveBox) {
  Draw r{std::mt19937(11)};
  int active = 0;
  for (int scene = 0; scene < 60; ++scene) {
    const Sequence seq = sparseBlobs(r, 2);
    const TransferFunction tf = blobTf(r);
    const Classifier c = Classifier::forVoxels(tf, 1.0, VoxelType::UInt8, {0.0, 255.0});
    std::shared_ptr<const SampleRegion> region;
    if (r.pick(0, 1)) region = scenes::randomRegion(r.rng, glm::dvec3(0.0), 20.0).inIndexSpace(seq.worldFromIndex());
    const ModalityData data = makeModalityData(seq, tf, 0.0, region);
    FrameBricks bricks(seq.dims(), data.region.get());
    for (int f = 0; f < seq.frameCount(); ++f) {
      const Volume v = seq.frame(f);
      const BrickGrid& g = bricks.build(VolumeView::of(v), c, r.pick(1, 3));
      const Dims cells = CellGrid::cellDims(v.dims());
      std::size_t o[8];
      for (int k = 0; k < cells.z; ++k)
        for (int j = 0; j < cells.y; ++j)
          for (int i = 0; i < cells.x; ++i) {
            if (data.region && !data.region->at(cells.linear(i, j, k))) continue;
            CellGrid::corners(v.dims(), i, j, k, o);
            float lo = 1e30f, hi = -1e30f;
            for (std::size_t n : o) lo = std::min(lo, float(v.get(n))), hi = std::max(hi, float(v.get(n)));
            if (!c.mayContribute(lo, hi)) continue;
            ++active;
            const CellPosition cp{i, j, k};
            ASSERT_GE(g.lastActive[g.brickOf(cp)], 0) << "scene " << scene << " cell " << i << "," << j << "," << k;
            ASSERT_TRUE(bricks.activeBox());
            for (int corner = 0; corner < 8; ++corner) {
              const glm::dvec3 p(i + (corner & 1), j + ((corner >> 1) & 1), k + ((corner >> 2) & 1));
              ASSERT_TRUE(bricks.activeBox()->contains(glm::min(p, glm::dvec3(v.dims().x - 1, v.dims().y - 1, v.dims().z - 1))));
            }
          }
    }
  }
  EXPECT_GT(active, 1000);
}

TEST(ActiveBrickSums, CountsTheActiveBricksOfEveryBoxForAnyThreadCount) {
  Draw r{std::mt19937(12)};
  for (int grid = 0; grid < 100; ++grid) {
    BrickGrid g;
    g.bricks = {r.pick(1, 12), r.pick(1, 12), r.pick(1, 12)};
    g.lastActive.resize(g.bricks.count());
    for (auto& a : g.lastActive) a = r.pick(-1, 3);
    const int frame = r.pick(0, 3);
    const ActiveBrickSums one = sumsOf(g, frame, 1), three = sumsOf(g, frame, 3);
    const Dims& b = g.bricks;
    for (int n = 0; n < 60; ++n) {
      int lo[3], hi[3];
      const int nb[3] = {b.x, b.y, b.z};
      for (int a = 0; a < 3; ++a) {
        lo[a] = r.pick(0, nb[a] - 1);
        hi[a] = r.pick(lo[a], nb[a] - 1);
      }
      std::int64_t want = 0;
      for (int k = lo[2]; k <= hi[2]; ++k)
        for (int j = lo[1]; j <= hi[1]; ++j)
          for (int i = lo[0]; i <= hi[0]; ++i) want += g.lastActive[b.linear(i, j, k)] >= frame ? 1 : 0;
      ASSERT_EQ(one.count(lo, hi), want) << "grid " << grid << " box " << n;
      ASSERT_EQ(three.count(lo, hi), want) << "grid " << grid << " box " << n;
    }
  }
}

TEST(ActiveBrickSums, TrimLeavesOutOnlySamplesInInactiveBricks) {
  Draw r{std::mt19937(5)};
  int trimmed = 0;
  for (int grid = 0; grid < 200; ++grid) {
    const Dims voxels{r.pick(2, 60), r.pick(1, 60), r.pick(2, 60)};
    const BrickGrid g = randomBricks(r, voxels);
    const ActiveBrickSums sums = sumsOf(g, 0, 1);
    for (int n = 0; n < 40; ++n) {
      IndexRay ray;
      SampleRange all{r.pick(0, 50), r.pick(50, 400)};
      if (n % 4 == 0) {
        // Along an axis, on brick planes or a hair beside them, where a float position may fall in
        // the brick beside the double one.
        const int axis = r.pick(0, 2);
        const double hair[] = {0.0, 1e-9, -1e-9, 1e-7, -1e-7, 3e-6, -3e-6};
        for (int a = 0; a < 3; ++a) ray.o[a] = 4.0 * r.pick(0, 15) + hair[r.pick(0, 6)];
        ray.o[axis] = r.uni(-10, 0);
        ray.d = glm::dvec3(0.0);
        ray.d[axis] = r.uni(0.05, 1.5) * (r.pick(0, 1) ? 1 : -1);
        if (ray.d[axis] < 0) ray.o[axis] += 70;
        if (r.pick(0, 1)) ray.d[(axis + 1) % 3] = hair[r.pick(0, 6)];
      } else if (n % 4 == 1) {
        // A tiny step far along the ray: float positions err by a good part of a step.
        ray.o = glm::dvec3(r.uni(-20, 80), r.uni(-20, 80), r.uni(-20, 80));
        ray.d = glm::dvec3(r.uni(-1, 1), r.uni(-1, 1), r.uni(-1, 1)) * 2e-5;
        all = {r.pick(0, 1000000), 0};
        all.k1 = all.k0 + 3000000;
      } else {
        ray.o = glm::dvec3(r.uni(-20, 80), r.uni(-20, 80), r.uni(-20, 80));
        ray.d = glm::dvec3(r.uni(-1, 1), r.uni(-1, 1), r.uni(-1, 1)) * r.uni(0.05, 2.0);
      }
      ray.of = glm::vec3(ray.o);
      ray.df = glm::vec3(ray.d);
      const SampleRange kept = sums.trim(ray, all);
      for (int k = all.k0; k <= all.k1; ++k) {
        if (!kept.empty() && k >= kept.k0 && k <= kept.k1) continue;
        // Long ranges: the samples next to where the kept range starts and ends.
        if (all.k1 - all.k0 > 1000 && !kept.empty() && std::abs(k - kept.k0) > 500 && std::abs(k - kept.k1) > 500) continue;
        if (all.k1 - all.k0 > 1000 && kept.empty() && k > all.k0 + 5000) break;
        ++trimmed;
        ASSERT_LT(g.lastActive[g.brickOf(locate(voxels, ray.position(k)))], 0)
            << "grid " << grid << " ray " << n << " sample " << k << " kept " << kept.k0 << ".." << kept.k1;
      }
    }
  }
  EXPECT_GT(trimmed, 100000);
}

// A tile's gate: the first rays and every kEvery-th are trimmed; the others while the trims have
// saved at least kPays samples each on average, so a tile whose rays start to pay is trimmed again.
TEST(TrimGate, TrimsWhileTrimsSaveABatchEachAndKeepsMeasuring) {
  const SampleRange all{0, 999};
  auto run = [&](TrimGate& g, int rays, std::int64_t saves) {
    int trims = 0;
    for (int n = 0; n < rays; ++n)
      if (g.next()) {
        ++trims;
        g.took(all, {0, int(999 - saves)});
      }
    return trims;
  };
  TrimGate pays, loses, edge;
  EXPECT_EQ(run(pays, 200, TrimGate::kPays), 200);
  // Rays 1..8 probed, then rays 16, 32, ..., 192 of the 200.
  EXPECT_EQ(run(loses, 200, 0), TrimGate::kProbe + 200 / TrimGate::kEvery);
  EXPECT_EQ(run(edge, 200, TrimGate::kPays - 1), TrimGate::kProbe + 200 / TrimGate::kEvery);
  // Trims that save many samples bring the average back up: every ray is trimmed again.
  const int before = run(loses, 16 * 40, 1000);
  EXPECT_GT(before, 40);
  EXPECT_EQ(run(loses, 100, 1000), 100);
  TrimGate empty;
  for (int n = 0; n < 100; ++n) {
    ASSERT_TRUE(empty.next() || n >= TrimGate::kProbe);
    empty.took({}, {});  // an empty range: nothing saved, nothing lost
  }
}

TEST(ViewRays, NoRayOutsideTheFootprintMeetsTheBox) {
  Draw r{std::mt19937(3)};
  int outside = 0;
  for (int n = 0; n < 200; ++n) {
    const Sequence seq = sparseBlobs(r, 1);
    const Camera cam = randomCamera(r, seq);
    const ViewRays view(cam, glm::inverse(seq.worldFromIndex()), RenderSettings{});
    const Dims d = seq.dims();
    const glm::dvec3 a(r.uni(-0.5, d.x), r.uni(-0.5, d.y), r.uni(-0.5, d.z));
    const Box box{a, a + glm::dvec3(r.uni(0, d.x), r.uni(0, d.y), r.uni(0, d.z))};
    const ViewRays::PixelRect rect = view.footprint(box);
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        if (rect.contains(x, y)) continue;
        ++outside;
        ASSERT_TRUE(view.sl1(view.ray(x, y), box).empty()) << "case " << n << " pixel " << x << "," << y;
      }
  }
  EXPECT_GT(outside, 10000);
}

TEST(BruteForce, LeapingFrameBricksGivesTheSameFramesWithFewerSamples) {
  Draw r{std::mt19937(9)};
  std::int64_t leapt = 0, plain = 0;
  for (int n = 0; n < 80; ++n) {
    const bool random = n % 2 == 0;
    const scenes::RandomScene rs = scenes::makeRandomScene(unsigned(n) + 1000u);
    const Sequence seq = random ? rs.sequence : sparseBlobs(r, r.pick(1, 4));
    const TransferFunction tf = random ? rs.tf : blobTf(r);
    const Camera cam = random ? rs.camera : randomCamera(r, seq);
    RenderSettings settings = rs.settings;
    settings.method = Method::BfSl1;
    std::shared_ptr<const SampleRegion> region;
    if (n % 3 == 0) {
      const Dims d = seq.dims();
      const glm::dvec3 centre(seq.worldFromIndex() * glm::dvec4((d.x - 1) / 2.0, (d.y - 1) / 2.0, (d.z - 1) / 2.0, 1));
      region = scenes::randomRegion(r.rng, centre, 10.0).inIndexSpace(seq.worldFromIndex());
    }
    Scene scene;
    scene.modalities.push_back(makeModalityData(seq, tf, 0.0, region));
    BruteForceRenderer ref(scene, cam, settings), leaping(scene, cam, settings), gated(scene, cam, settings);
    leaping.leapFrameBricks(true, true);
    gated.leapFrameBricks(true);
    ref.preprocess();
    leaping.preprocess();
    gated.preprocess();
    for (int f = 0; f < seq.frameCount(); ++f) {
      FrameStats a, b, c;
      const Image want = ref.renderFrame(f, a), got = leaping.renderFrame(f, b);
      ASSERT_TRUE(want == got) << "scene " << n << " frame " << f;
      ASSERT_TRUE(want == gated.renderFrame(f, c)) << "scene " << n << " frame " << f << " (trims where they pay)";
      ASSERT_LE(b.samples, a.samples);
      ASSERT_LE(c.samples, a.samples);
      plain += a.samples;
      leapt += b.samples;
    }
  }
  EXPECT_LT(double(leapt), 0.7 * double(plain));  // the blobs leave most bricks inactive
}

TEST(BruteForce, ANewCameraGivesTheFramesOfANewRenderer) {
  const Sequence seq = makeMovingball(32, 3);
  Scene scene;
  scene.modalities.push_back(makeModalityData(seq, scenes::fireballTf()));
  RenderSettings settings;
  for (Method m : {Method::BfSl1, Method::BfSl2}) {
    settings.method = m;
    BruteForceRenderer kept(scene, scenes::obliqueCamera(90, 24), settings);
    kept.preprocess();
    FrameStats before;
    kept.renderFrame(2, before);  // the renderer's image then holds the first view's frame
    Camera turned = scenes::obliqueCamera(90, 24);
    turned.eye = glm::dvec3(turned.eye.y, -turned.eye.x, turned.eye.z);
    kept.setCamera(turned);
    BruteForceRenderer fresh(scene, turned, settings);
    fresh.preprocess();
    FrameStats a, b;
    EXPECT_TRUE(kept.renderFrame(2, a) == fresh.renderFrame(2, b)) << toString(m);
    EXPECT_EQ(a.samples, b.samples);
  }
}

TEST(BrickGrid, ALeapPassesOnlySamplesInInactiveBricks) {
  Draw r{std::mt19937(8)};
  int passed = 0;
  for (int grid = 0; grid < 200; ++grid) {
    const Dims voxels{r.pick(2, 60), r.pick(1, 60), r.pick(2, 60)};
    BrickGrid g = randomBricks(r, voxels);
    if (grid % 2)  // a lower bound of the radius, as a leap may be given
      for (auto& e : g.emptyRadius) e = std::min<std::uint8_t>(e, 2);
    for (int n = 0; n < 40; ++n) {
      IndexRay ray;
      const double hair[] = {0.0, 1e-9, -1e-9, 1e-7, -1e-7, 3e-6, -3e-6};
      if (n % 2 == 0) {  // along an axis, on brick planes or a hair beside them
        const int axis = r.pick(0, 2);
        for (int a = 0; a < 3; ++a) ray.o[a] = 4.0 * r.pick(0, 15) + hair[r.pick(0, 6)];
        ray.o[axis] = r.uni(-10, 0);
        ray.d = glm::dvec3(0.0);
        ray.d[axis] = r.uni(0.05, 1.5);
        if (r.pick(0, 1)) ray.d[(axis + 1) % 3] = hair[r.pick(0, 6)];
      } else {
        ray.o = glm::dvec3(r.uni(-20, 80), r.uni(-20, 80), r.uni(-20, 80));
        ray.d = glm::dvec3(r.uni(-1, 1), r.uni(-1, 1), r.uni(-1, 1)) * r.uni(0.05, 2.0);
      }
      ray.of = glm::vec3(ray.o);
      ray.df = glm::vec3(ray.d);
      for (int k = 0; k < 400;) {
        const CellPosition c = locate(voxels, ray.position(k));
        const int to = leapAtFrame0(g, ray, c, k);
        if (to < 0) {
          ++k;
          continue;
        }
        for (int q = k + 1; q < std::min(to, 400); ++q, ++passed)
          ASSERT_LT(g.lastActive[g.brickOf(locate(voxels, ray.position(q)))], 0)
              << "grid " << grid << " ray " << n << " leap " << k << " -> " << to << " sample " << q;
        k = to;
      }
    }
  }
  EXPECT_GT(passed, 100000);
}

// The empty radius is the Chebyshev distance in bricks to the nearest brick ever active (capped at
// 255), by brute force; the grid's bricks hold the last active frame of their cells.
TEST(BrickGrid, RadiiAreChebyshevDistancesToTheNearestActiveBrick) {
  Draw r{std::mt19937(5)};
  for (int grid = 0; grid < 60; ++grid) {
    const Dims voxels{r.pick(2, 50), r.pick(1, 50), r.pick(2, 50)};
    BrickGrid g = randomBricks(r, voxels);
    if (grid % 7 == 0) std::fill(g.lastActive.begin(), g.lastActive.end(), -1);  // none active: 255 everywhere
    g.setRadii();
    const Dims& b = g.bricks;
    for (int k = 0; k < b.z; ++k)
      for (int j = 0; j < b.y; ++j)
        for (int i = 0; i < b.x; ++i) {
          int best = 255;
          for (int n = 0; n < int(b.count()); ++n) {
            if (g.lastActive[std::size_t(n)] < 0) continue;
            const int ni = n % b.x, nj = (n / b.x) % b.y, nk = n / (b.x * b.y);
            best = std::min(best, std::max({std::abs(ni - i), std::abs(nj - j), std::abs(nk - k)}));
          }
          ASSERT_EQ(int(g.emptyRadius[b.linear(i, j, k)]), best) << "grid " << grid << " brick " << i << " " << j << " " << k;
        }
  }
}

TEST(BrickGrid, BuildHoldsEachBricksLastActiveFrameForAnyThreadCount) {
  for (unsigned seed = 1; seed <= 40; ++seed) {
    const auto scene = scenes::makeRandomScene(seed);
    Trl trl = Trl::build(scene.sequence, scene.tf);
    const Classifier cl = Classifier::forVoxels(scene.tf, scene.settings.step_mm, scene.sequence.type(), scene.sequence.valueRange());
    const CellActivity act = CellActivity::build(trl, cl);
    const BrickGrid one = BrickGrid::build(act, 1), two = BrickGrid::build(act, 2);
    EXPECT_EQ(one.lastActive, two.lastActive) << "seed " << seed;
    EXPECT_EQ(one.emptyRadius, two.emptyRadius) << "seed " << seed;
    std::vector<std::int32_t> expected(one.bricks.count(), -1);
    for (int k = 0; k < act.cells.z; ++k)
      for (int j = 0; j < act.cells.y; ++j)
        for (int i = 0; i < act.cells.x; ++i) {
          const std::size_t c = act.cells.linear(i, j, k);
          if (!act.everActive(c)) continue;
          std::int32_t& e = expected[one.bricks.linear(i / BrickGrid::kSize, j / BrickGrid::kSize, k / BrickGrid::kSize)];
          e = std::max(e, std::int32_t(act.stateOf(c).lastActive));
        }
    EXPECT_EQ(std::vector<std::int32_t>(one.lastActive.begin(), one.lastActive.end()), expected) << "seed " << seed;
  }
}
