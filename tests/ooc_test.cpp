#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <map>
#include <fstream>
#include <functional>
#include <random>

#include "ooc/block_cache.h"
#include "ooc/block_store.h"
#include "ooc/bon_octree.h"
#include "ooc/frame_block.h"
#include "ooc/ooc_renderer.h"
#include "ooc/store_manifest.h"
#include "phantoms.h"
#include "random_scene.h"
#include "render/renderer_factory.h"
#include "render/sample_kernel.h"
#include "study/region.h"
#include "trl/trl_codec.h"

using namespace tvcast;
namespace fs = std::filesystem;

namespace {

struct StoreDir {
  fs::path path;
  StoreDir() {
    static int n = 0;
    path = fs::temp_directory_path() / ("tvcast_ooc_" + std::to_string(::getpid()) + "_" + std::to_string(n++));
    fs::remove_all(path);
  }
  ~StoreDir() {
    fs::remove_all(path);
    for (const auto& e : fs::directory_iterator(path.parent_path()))
      if (e.path().filename().string().rfind(path.filename().string() + ".partial-", 0) == 0) fs::remove_all(e.path());
  }
};

// 1 to 3 modalities on their own random grids, some static, some clipped by random regions; the
// raw inputs for a store and the same scene in core, without time spans: out of core with any spans must give its frames.
struct OocScene {
  std::vector<StoreInput> inputs;
  Scene scene;
  Camera camera;
  RenderSettings settings;
  StoreOptions options;
};

OocScene makeOocScene(unsigned seed) {
  std::mt19937 rng(seed * 104729u);
  auto pick = [&](int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); };
  const int n = pick(1, 3), frames = pick(1, 6);
  OocScene out;
  out.scene.fusion = pick(0, 1) ? FusionMode::Overlay : FusionMode::Mix;
  out.options.spanFrames = pick(0, 1) ? 0 : pick(1, frames);
  // Blocks from a single cell to the whole grid.
  out.options.blockBytes = std::size_t(pick(0, 3) == 0 ? 1 << 20 : pick(40, 3000));
  out.options.buildBytes = std::size_t(pick(0, 1) ? 1 << 20 : pick(1, 4000));
  for (int m = 0; m < n; ++m) {
    const bool isStatic = n > 1 && pick(0, 2) == 0;
    auto s = scenes::makeRandomScene(seed * 31u + unsigned(m) + 7u, isStatic ? 1 : frames);
    if (m == 0) {
      out.camera = s.camera;
      out.settings = s.settings;
    }
    std::shared_ptr<const SampleRegion> region;
    std::shared_ptr<const CellGrid> cells;
    if (pick(0, 2) == 0) {
      const Dims d = s.sequence.dims();
      const glm::dvec3 centre(s.sequence.worldFromIndex() * glm::dvec4((d.x - 1) / 2.0, (d.y - 1) / 2.0, (d.z - 1) / 2.0, 1));
      const double radius = glm::length(glm::dvec3(s.sequence.worldFromIndex() * glm::dvec4(d.x, d.y, d.z, 0))) * 0.5;
      region = scenes::randomRegion(rng, centre, radius).inIndexSpace(s.sequence.worldFromIndex());
      cells = std::make_shared<const CellGrid>(region->cells(d));
    }
    out.inputs.push_back(StoreInput{s.sequence, s.tf, 0.0, cells});
    out.scene.modalities.push_back(makeModalityData(s.sequence, s.tf, 0.0, region));
  }
  return out;
}

// One modality with the fireball's transfer function, spans of `spanFrames`, an oblique camera.
OocScene singleModalityScene(const Sequence& seq, int spanFrames, std::size_t blockBytes, double distance, int size,
                             double step_mm) {
  const TransferFunction tf = scenes::fireballTf();
  OocScene s;
  s.options.spanFrames = spanFrames;
  s.options.blockBytes = blockBytes;
  s.inputs.push_back(StoreInput{seq, tf, 0.0, nullptr});
  s.scene.modalities.push_back(makeModalityData(seq, tf, 0.0, nullptr, spanFrames));
  s.camera = scenes::obliqueCamera(distance, size);
  s.settings.step_mm = step_mm;
  return s;
}

std::vector<Image> renderInCore(const Scene& scene, const Camera& cam, RenderSettings rs) {
  rs.method = Method::BfSl1;
  auto r = makeRenderer(scene, cam, rs);
  r->preprocess();
  std::vector<Image> out;
  r->render(0, scene.frames() - 1, [&](int, const Image& im, const FrameStats&) { out.push_back(im); });
  return out;
}

std::vector<Image> renderOutOfCore(std::shared_ptr<const BlockStore> store, const OocScene& s, Method m,
                                   std::size_t budget, std::vector<FrameStats>* stats = nullptr) {
  RenderSettings rs = s.settings;
  rs.method = m;
  std::vector<TransferFunction> tfs;
  std::vector<std::shared_ptr<const GradientVolume>> gradients;
  std::vector<std::shared_ptr<const SampleRegion>> regions;
  for (const auto& md : s.scene.modalities) {
    tfs.push_back(md.tf);
    gradients.push_back(md.gradients);
    regions.push_back(md.sampleRegion);
  }
  OutOfCoreRenderer r(store, tfs, s.scene.fusion, s.camera, rs, budget, false, gradients, regions);
  r.preprocess();
  std::vector<Image> out;
  r.render(0, r.frames() - 1, [&](int, const Image& im, const FrameStats& st) {
    out.push_back(im);
    if (stats) stats->push_back(st);
  });
  return out;
}

}  // namespace

TEST(OutOfCore, EveryMethodEqualsInCoreOnRandomScenesAndBudgets) {
  int nonEmpty = 0, multiBlock = 0, evicting = 0, copying = 0;
  for (unsigned seed = 1; seed <= 160; ++seed) {
    const OocScene s = makeOocScene(seed);
    StoreDir dir;
    auto store = std::make_shared<const BlockStore>(BlockStore::build(dir.path, s.inputs, s.options, "test"));
    multiBlock += store->blockCount() > s.inputs.size() ? 1 : 0;
    const std::vector<Image> ref = renderInCore(s.scene, s.camera, s.settings);
    for (const Image& im : ref)
      for (const Rgba& p : im.pixels) nonEmpty += p.a > 0 ? 1 : 0;
    std::mt19937 rng(seed);
    for (Method m : {Method::BfSl1, Method::CohSl1, Method::CohSl3, Method::Simul}) {
      // Unlimited, or a budget that holds about one block: blocks are evicted and read again.
      std::size_t budget = 0;
      if (std::uniform_int_distribution<int>(0, 1)(rng)) {
        RenderSettings rs = s.settings;
        rs.method = m;
        std::vector<TransferFunction> tfs;
        std::vector<std::shared_ptr<const GradientVolume>> gradients;
        std::vector<std::shared_ptr<const SampleRegion>> regions;
        for (const auto& md : s.scene.modalities) {
          tfs.push_back(md.tf);
          gradients.push_back(md.gradients);
          regions.push_back(md.sampleRegion);
        }
        const OutOfCoreRenderer probe(store, tfs, s.scene.fusion, s.camera, rs, 0, false, gradients, regions);
        budget = probe.fixedBytes() * 2 + std::size_t(std::uniform_int_distribution<int>(1, 3000)(rng));
      }
      std::vector<FrameStats> stats;
      const std::vector<Image> got = renderOutOfCore(store, s, m, budget, &stats);
      ASSERT_EQ(got.size(), ref.size());
      for (std::size_t f = 0; f < ref.size(); ++f)
        ASSERT_TRUE(got[f] == ref[f]) << "seed " << seed << ": " << toString(m) << " frame " << f << " of "
                                      << ref.size() << ", " << store->blockCount() << " blocks, budget " << budget;
      std::int64_t reads = 0, copies = 0;
      for (const auto& st : stats) reads += st.blocksRead, copies += st.blockCopies;
      copying += copies > 0 ? 1 : 0;
      evicting += std::size_t(reads) > store->blockCount() ? 1 : 0;
    }
  }
  EXPECT_GT(nonEmpty, 1000);  // the scenes are not all empty
  EXPECT_GT(multiBlock, 80);  // most stores split into several blocks
  EXPECT_GT(evicting, 20);    // and some budgets make blocks be read more than once
  EXPECT_GT(copying, 20);     // and Simul keeps blocks several units share as copies per frame
}

// The walks take their samples a run at a time with the SIMD kernel: the same frames on every
// target the CPU runs.
TEST(OutOfCore, EverySimdTargetGivesTheInCoreFrames) {
  const std::vector<std::string> targets = sampleKernelTargets();
  struct BestAfter {
    ~BestAfter() { useSampleKernelTarget("best"); }
  } restore;
  for (unsigned seed = 1; seed <= 24; ++seed) {
    const OocScene s = makeOocScene(seed);
    StoreDir dir;
    auto store = std::make_shared<const BlockStore>(BlockStore::build(dir.path, s.inputs, s.options, "test"));
    const std::vector<Image> ref = renderInCore(s.scene, s.camera, s.settings);
    for (const std::string& target : targets) {
      useSampleKernelTarget(target);
      for (Method m : {Method::BfSl1, Method::CohSl3, Method::Simul}) {
        const std::vector<Image> got = renderOutOfCore(store, s, m, 0);
        ASSERT_EQ(got.size(), ref.size());
        for (std::size_t f = 0; f < ref.size(); ++f)
          ASSERT_TRUE(got[f] == ref[f]) << "seed " << seed << ", " << target << ": " << toString(m) << " frame " << f;
      }
      useSampleKernelTarget("best");
    }
  }
}

TEST(OutOfCore, AStoreBuiltUnshadedIsRefusedForAShadedTimeVaryingModalityByName) {
  OocScene s = singleModalityScene(makeFireball(12, 2), 0, 1 << 20, 110, 16, 1.0);
  StoreDir dir;
  auto store = std::make_shared<const BlockStore>(BlockStore::build(dir.path, s.inputs, s.options, "test"));
  EXPECT_EQ(store->modalities()[0].halo, 0);
  s.scene.modalities[0].tf.shading = TransferFunction::Shading{};
  try {
    renderOutOfCore(store, s, Method::CohSl3, 0);
    FAIL() << "a shaded time-varying modality was rendered from a store without halos";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("block store of modality 'fireball' was built without shading"), std::string::npos)
        << e.what();
  }
}

TEST(OutOfCore, AShadedTimeVaryingModalityEqualsInCoreAcrossSpansAndBlocks) {
  // The fireball shaded, with a gradient opacity: spans of 1 to 5 frames, blocks from a few cells
  // to the whole grid; every method's every frame is the in-core one's.
  const Sequence seq = makeFireball(20, 6);
  int shadedPixels = 0;
  const std::pair<int, std::size_t> cases[] = {{0, std::size_t(1) << 20}, {1, 9000}, {2, 2000}, {5, 3000}};
  for (const auto& [spanFrames, blockBytes] : cases) {
    OocScene s = singleModalityScene(seq, spanFrames, blockBytes, 70, 40, 0.6);
    TransferFunction tf = scenes::fireballTf();
    tf.shading = TransferFunction::Shading{};
    tf.gradientOpacity = {{0.0, 0.2}, {30.0, 1.0}};
    s.inputs[0].coding = tf;
    s.scene.modalities[0] = makeModalityData(seq, tf, 0.0, nullptr, spanFrames);
    StoreDir dir;
    auto store = std::make_shared<const BlockStore>(BlockStore::build(dir.path, s.inputs, s.options, "shaded"));
    ASSERT_EQ(store->modalities()[0].halo, 1);
    const std::vector<Image> ref = renderInCore(s.scene, s.camera, s.settings);
    for (const Image& im : ref)
      for (const Rgba& p : im.pixels) shadedPixels += p.a > 0 ? 1 : 0;
    auto expectInCoreFrames = [&](const OocScene& sc, const std::vector<Image>& want, const char* what) {
      for (Method m : {Method::BfSl1, Method::CohSl1, Method::CohSl3, Method::Simul}) {
        const std::vector<Image> got = renderOutOfCore(store, sc, m, 0);
        ASSERT_EQ(got.size(), want.size());
        for (std::size_t f = 0; f < want.size(); ++f)
          ASSERT_TRUE(got[f] == want[f]) << toString(m) << " frame " << f << ", spans of " << spanFrames << ", "
                                         << store->blockCount() << " blocks, " << what;
      }
    };
    expectInCoreFrames(s, ref, "the store's transfer function (frame files)");
    // Another empty threshold: the frame files' activity does not serve, the blocks' TRLs do.
    TransferFunction other = tf;
    other.emptyThreshold = 20;
    s.scene.modalities[0] = makeModalityData(seq, other, 0.0, nullptr, spanFrames);
    expectInCoreFrames(s, renderInCore(s.scene, s.camera, s.settings), "a higher empty threshold (TRL blocks)");
  }
  EXPECT_GT(shadedPixels, 2000);
}

// Every voxel of the slab y < size / 3 changes at every frame, within the fireball's selection;
// the rest stays selected. The slab's cells are active and change relevantly at every frame, whole
// rows of them, so a block's frame files hold whole words of changing voxels and of cells with
// changes, while the rays that miss the slab are not recast.
static Sequence slabChanging(int size, int frames) {
  std::vector<Volume> v;
  for (int t = 0; t < frames; ++t) {
    Volume f(Dims{size, size, size}, VoxelType::UInt8);
    std::uint8_t* p = f.data<std::uint8_t>();
    for (int z = 0; z < size; ++z)
      for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) *p++ = std::uint8_t(80 + (x * 7 + y * 3 + z * 5 + (3 * y < size ? t * 11 : 0)) % 150);
    v.push_back(std::move(f));
  }
  return Sequence::fromFrames("slab", std::move(v));
}

TEST(OutOfCore, BlocksWithWholeWordsOfChangesEqualInCore) {
  // Frame files apply runs of 64 changing voxels and of cells with changes at once.
  const Sequence seq = slabChanging(24, 5);
  const OocScene s = singleModalityScene(seq, 3, std::size_t(1) << 24, 80, 32, 0.7);
  StoreDir dir;
  auto store = std::make_shared<const BlockStore>(BlockStore::build(dir.path, s.inputs, s.options, "w"));
  const std::vector<Image> ref = renderInCore(s.scene, s.camera, s.settings);
  for (Method m : {Method::CohSl1, Method::CohSl3, Method::Simul}) {
    const std::vector<Image> got = renderOutOfCore(store, s, m, 0);
    ASSERT_EQ(got.size(), ref.size());
    for (std::size_t f = 0; f < ref.size(); ++f) ASSERT_TRUE(got[f] == ref[f]) << toString(m) << " frame " << f;
  }
}

TEST(OutOfCore, FrameToFrameReadsOnlyEachFramesSlices) {
  // The fireball changes everywhere at every frame until its layers freeze: a span's block files
  // hold every code of the span, a frame's slices only the current ones.
  const Sequence seq = makeFireball(24, 16);
  const OocScene s = singleModalityScene(seq, 8, 12000, 80, 40, 0.7);
  StoreDir dir;
  auto store = std::make_shared<const BlockStore>(BlockStore::build(dir.path, s.inputs, s.options, "f"));
  const StoredModality& sm = store->modalities()[0];
  for (Method m : {Method::BfSl1, Method::CohSl1, Method::CohSl3}) {
    std::vector<FrameStats> stats;
    renderOutOfCore(store, s, m, 0, &stats);
    for (const FrameStats& st : stats) {
      const int span = sm.spanOf(st.frame), t = st.frame - sm.spans[std::size_t(span)].first;
      std::int64_t slices = 0, bases = 0, blockFiles = 0, nonEmpty = 0;
      for (const BlockInfo& b : sm.spans[std::size_t(span)].blocks) {
        if (!b.nonEmpty) continue;
        ++nonEmpty;
        slices += std::int64_t(b.slices[std::size_t(t)].bytes);
        bases += std::int64_t(b.base->bytes);
        blockFiles += std::int64_t(b.bytes);
      }
      // The blocks stay resident (no budget): after a span's first frame only slices of this frame are read.
      if (t > 0) {
        EXPECT_LE(st.bytesRead, slices) << toString(m) << " frame " << st.frame;
        EXPECT_LE(st.blocksRead, nonEmpty) << toString(m) << " frame " << st.frame;
      } else {
        EXPECT_LE(st.bytesRead, slices + bases) << toString(m) << " frame " << st.frame;
      }
      if (m == Method::BfSl1) EXPECT_GT(st.bytesRead, 0) << "frame " << st.frame;
      EXPECT_LT(3 * slices, blockFiles) << "frame " << st.frame;  // the data make the difference real
    }
  }
  // Simul reads each file of a span at most once.
  std::vector<FrameStats> stats;
  renderOutOfCore(store, s, Method::Simul, 0, &stats);
  std::int64_t read = 0, files = 0;
  for (const FrameStats& st : stats) read += st.bytesRead;
  for (const SpanInfo& si : sm.spans)
    for (const BlockInfo& b : si.blocks)
      if (b.nonEmpty) {
        files += std::int64_t(b.base->bytes);
        for (const StoredFile& f : b.slices) files += std::int64_t(f.bytes);
      }
  EXPECT_GT(read, 0);
  EXPECT_LE(read, files);
}

// The block's state at its frame: voxel values, cursor, live bits and the cells' states.
void expectSameFrameBlock(const FrameBlock& a, const FrameBlock& b, const std::string& what) {
  ASSERT_EQ(a.frame(), b.frame()) << what;
  ASSERT_TRUE(a.dims() == b.dims()) << what;
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.dims().count() * bytesPerVoxel(a.type())), 0) << what;
  EXPECT_TRUE(a.activity().liveBits == b.activity().liveBits) << what;
  ASSERT_EQ(a.activity().state.size(), b.activity().state.size()) << what;
  for (std::size_t i = 0; i < a.activity().state.size(); ++i) {
    EXPECT_EQ(a.activity().state[i].next, b.activity().state[i].next) << what << ", state " << i;
    EXPECT_EQ(a.activity().state[i].lastActive, b.activity().state[i].lastActive) << what << ", state " << i;
  }
}

TEST(BlockCache, PreparedFramesAreTheBlocksGetFrameReads) {
  const Sequence seq = makeFireball(24, 16);
  const OocScene s = singleModalityScene(seq, 8, 12000, 80, 40, 0.7);
  StoreDir dir;
  auto store = std::make_shared<const BlockStore>(BlockStore::build(dir.path, s.inputs, s.options, "f"));
  const SpanInfo& span = store->modalities()[0].spans[0];
  std::vector<BlockCache::FrameRef> refs;
  std::int64_t slices3 = 0, bases = 0;
  for (int b = 0; b < int(span.blocks.size()); ++b)
    if (span.blocks[std::size_t(b)].nonEmpty) {
      refs.push_back({0, 0, b});
      bases += std::int64_t(span.blocks[std::size_t(b)].base->bytes);
      slices3 += std::int64_t(span.blocks[std::size_t(b)].slices[3].bytes);
    }
  ASSERT_GE(refs.size(), 4u);
  BlockCache cache(store, std::size_t(1) << 30, 2);
  // Not resident: each block's base and slice are read, once, and getFrame reads nothing more.
  cache.prepareFrames(refs, 3);
  EXPECT_EQ(cache.reads(), 2 * std::int64_t(refs.size()));
  EXPECT_EQ(cache.bytesRead(), bases + slices3);
  for (const int t : {3, 5, 2}) {
    if (t != 3) cache.prepareFrames(refs, t);  // resident: moved by their slices
    const std::int64_t reads = cache.reads();
    for (const auto& r : refs) {
      BlockCache fresh(store, std::size_t(1) << 30, 1);
      expectSameFrameBlock(*cache.getFrame(0, 0, r.block, t), *fresh.getFrame(0, 0, r.block, t),
                           "block " + std::to_string(r.block) + " at frame " + std::to_string(t));
    }
    EXPECT_EQ(cache.reads(), reads) << "frame " << t;
  }
  // Blocks read only when they fit half the budget together (getFrame's estimate: twice the raw
  // base and its file); else they are left to getFrame.
  std::size_t estimate = 0;
  for (const auto& r : refs) {
    const StoredFile& base = *span.blocks[std::size_t(r.block)].base;
    estimate += std::size_t(base.rawBytes * 2 + base.bytes);
  }
  BlockCache small(store, estimate, 2), ample(store, 2 * estimate, 2);
  small.prepareFrames(refs, 3);
  ample.prepareFrames(refs, 3);
  EXPECT_EQ(small.reads(), 0);
  EXPECT_EQ(ample.reads(), 2 * std::int64_t(refs.size()));
}

TEST(OutOfCore, FrameFilesAreExactForAnyOpacity) {
  // The slices' cell activity ignores opacity: a store coded with a transfer function that is
  // transparent over random stretches, rendered with the same threshold and selection but other
  // opacities (opaque where the store's was transparent, or transparent elsewhere), still gives
  // the in-core frames of the rendered transfer function.
  int differing = 0;
  for (unsigned seed = 200; seed < 240; ++seed) {
    OocScene s = makeOocScene(seed);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    auto randomOpacity = [&](TransferFunction& tf, double zeros) {
      const double lo = tf.emptyThreshold, hi = lo + 255.0;
      tf.opacity.clear();
      for (int i = 0; i < 8; ++i) tf.opacity.push_back({lo + (hi - lo) * i / 7.0, u(rng) < zeros ? 0.0 : 0.05 + u(rng)});
    };
    for (auto& in : s.inputs) randomOpacity(in.coding, 0.5);
    StoreDir dir;
    auto store = std::make_shared<const BlockStore>(BlockStore::build(dir.path, s.inputs, s.options, "o"));
    for (auto& md : s.scene.modalities) {
      randomOpacity(md.tf, seed % 2 ? 0.0 : 0.5);
      // Another threshold: the store's activity is not exact for it, the span files are read.
      if (seed % 4 == 3) md.tf.emptyThreshold += 3.0;
    }
    const std::vector<Image> ref = renderInCore(s.scene, s.camera, s.settings);
    for (Method m : {Method::BfSl1, Method::CohSl1, Method::CohSl3, Method::Simul}) {
      const std::vector<Image> got = renderOutOfCore(store, s, m, 0);
      ASSERT_EQ(got.size(), ref.size());
      for (std::size_t f = 0; f < ref.size(); ++f)
        ASSERT_TRUE(got[f] == ref[f]) << "seed " << seed << ": " << toString(m) << " frame " << f;
    }
    differing += s.inputs[0].coding.opacity != s.scene.modalities[0].tf.opacity ? 1 : 0;
  }
  EXPECT_EQ(differing, 40);
}

TEST(OutOfCore, RaysKeepTheirColourAcrossSpansUnlessTheirSamplesChange) {
  // The moving ball leaves blocks at span starts (empty in the new span, not in the last frame of
  // the previous one) and enters others; a ray is recast at a span's first frame only when a
  // sample it composited changes there.
  const Sequence seq = makeMovingball(64, 9);
  const OocScene s = singleModalityScene(seq, 2, 20000, 160, 60, 0.9);
  StoreDir dir;
  auto store = std::make_shared<const BlockStore>(BlockStore::build(dir.path, s.inputs, s.options, "x"));
  int leftBlocks = 0, enteredBlocks = 0;
  for (std::size_t si = 1; si < store->modalities()[0].spans.size(); ++si)
    for (const BlockInfo& b : store->modalities()[0].spans[si].blocks) {
      leftBlocks += b.changedAtStart && !b.nonEmpty ? 1 : 0;
      enteredBlocks += b.changedAtStart && b.nonEmpty ? 1 : 0;
    }
  EXPECT_GT(leftBlocks, 0);
  EXPECT_GT(enteredBlocks, 0);
  const std::vector<Image> ref = renderInCore(s.scene, s.camera, s.settings);
  std::vector<FrameStats> bf;
  renderOutOfCore(store, s, Method::BfSl1, 0, &bf);
  for (Method m : {Method::CohSl1, Method::CohSl3}) {
    std::vector<FrameStats> stats;
    const std::vector<Image> got = renderOutOfCore(store, s, m, 0, &stats);
    ASSERT_EQ(got.size(), ref.size());
    for (std::size_t f = 0; f < ref.size(); ++f) ASSERT_TRUE(got[f] == ref[f]) << toString(m) << " frame " << f;
    // At a later span's first frame far fewer rays are cast than brute force casts.
    for (std::size_t f = 2; f < stats.size(); f += 2)
      EXPECT_LT(stats[f].raysCast * 2, bf[f].raysCast) << toString(m) << " frame " << f;
  }
}

TEST(OutOfCore, ARayThroughWhatVanishesIsRecastAtOrAfterASpanStart) {
  // A cube that vanishes at the second span's first frame (its blocks are then empty in that span,
  // and only their flag says that they changed) or at its second frame (a ray that keeps its colour
  // at the span's start must still be recast then); another cube stays.
  for (const int vanishAt : {3, 4}) {
    std::vector<Volume> frames;
    for (int f = 0; f < 6; ++f) {
      Volume v(Dims{48, 48, 48}, VoxelType::UInt8);
      for (int k = 0; k < 48; ++k)
        for (int j = 0; j < 48; ++j)
          for (int i = 0; i < 48; ++i) {
            const bool vanishing = f < vanishAt && i >= 8 && i < 14 && j >= 8 && j < 14 && k >= 8 && k < 14;
            const bool staying = i >= 30 && i < 40 && j >= 30 && j < 40 && k >= 30 && k < 40;
            v.set(i, j, k, vanishing ? 200 : staying ? 150 : 0);
          }
      frames.push_back(std::move(v));
    }
    const Sequence seq = Sequence::fromFrames("vanishing", frames);
    const OocScene s = singleModalityScene(seq, 3, 4000, 120, 50, 0.8);
    StoreDir dir;
    auto store = std::make_shared<const BlockStore>(BlockStore::build(dir.path, s.inputs, s.options, "v"));
    int vanished = 0;
    for (const BlockInfo& b : store->modalities()[0].spans[1].blocks) vanished += b.changedAtStart && !b.nonEmpty ? 1 : 0;
    if (vanishAt == 3) EXPECT_GT(vanished, 0);
    const std::vector<Image> ref = renderInCore(s.scene, s.camera, s.settings);
    EXPECT_FALSE(ref[std::size_t(vanishAt) - 1] == ref[std::size_t(vanishAt)]);
    for (Method m : {Method::CohSl1, Method::CohSl3}) {
      const std::vector<Image> got = renderOutOfCore(store, s, m, 0);
      ASSERT_EQ(got.size(), ref.size());
      for (std::size_t f = 0; f < ref.size(); ++f)
        ASSERT_TRUE(got[f] == ref[f]) << toString(m) << " frame " << f << ", vanishing at " << vanishAt;
    }
  }
}

TEST(OutOfCore, TheStoreSplitsWhereTheDataChanges) {
  // A 32^3 volume whose changes are all in one corner: the octree splits there and not elsewhere.
  std::vector<Volume> frames;
  for (int f = 0; f < 4; ++f) {
    Volume v(Dims{32, 32, 32}, VoxelType::UInt8);
    for (int k = 0; k < 32; ++k)
      for (int j = 0; j < 32; ++j)
        for (int i = 0; i < 32; ++i) v.set(i, j, k, 50 + ((i < 8 && j < 8 && k < 8) ? (i * 7 + j * 3 + k + f * 11) % 200 : 0));
    frames.push_back(std::move(v));
  }
  TransferFunction tf;
  tf.emptyThreshold = 10;
  StoreDir dir;
  StoreOptions o;
  o.blockBytes = 30000;  // a 16^3 octant fits unless it holds the changing corner
  const BlockStore store = BlockStore::build(dir.path, {StoreInput{Sequence::fromFrames("corner", frames), tf}}, o, "t");
  const auto& blocks = store.modalities()[0].spans[0].blocks;
  ASSERT_GT(blocks.size(), 8u);
  std::size_t cornerCells = SIZE_MAX, farCells = 0;
  for (const auto& b : blocks) {
    const glm::ivec3 e = b.hi - b.lo;
    const std::size_t cells = std::size_t(e.x) * std::size_t(e.y) * std::size_t(e.z);
    if (b.lo == glm::ivec3(0)) cornerCells = cells;
    if (b.hi == glm::ivec3(31)) farCells = cells;
  }
  EXPECT_LT(cornerCells * 8, farCells);  // the changing corner has far smaller blocks
  for (const auto& b : blocks) EXPECT_TRUE(fs::exists(dir.path / b.file)) << b.file;
}

TEST(OutOfCore, CorruptTruncatedAndMissingBlocksAreErrorsNamingTheBlock) {
  const OocScene s = makeOocScene(3);
  StoreDir dir;
  StoreOptions o = s.options;
  o.blockBytes = 200;
  auto store = std::make_shared<const BlockStore>(BlockStore::build(dir.path, s.inputs, o, "t"));
  ASSERT_GT(store->blockCount(), 2u);
  const StoredModality& sm = store->modalities()[0];
  ASSERT_TRUE(sm.hasSlices());
  // A non-empty block: it has frame files, and every method reads it.
  int bi = -1;
  for (std::size_t i = 0; i < sm.spans[0].blocks.size() && bi < 0; ++i)
    if (sm.spans[0].blocks[i].nonEmpty) bi = int(i);
  ASSERT_GE(bi, 0);
  const BlockInfo& b = sm.spans[0].blocks[std::size_t(bi)];
  ASSERT_TRUE(b.base.has_value());
  ASSERT_EQ(b.slices.size(), std::size_t(sm.spans[0].frames));
  // The span's file (Simul), the base and a slice (the frame-to-frame methods).
  const std::string lastSlice = b.slices.back().file;
  const int lastFrame = sm.spans[0].frames - 1;
  // The span's file is read when the transfer function's threshold is not the store's.
  OocScene other = s;
  other.scene.modalities[0].tf.emptyThreshold += 0.5;
  struct Case {
    std::string file;
    std::function<void()> read;
    Method method;
    const OocScene* scene;
  } cases[] = {
      {b.file, [&] { store->read(0, 0, bi); }, Method::Simul, &other},
      {b.base->file, [&] { store->readBase(0, 0, bi); }, Method::CohSl1, &s},
      {lastSlice, [&] { store->readSlice(0, 0, bi, lastFrame, *store->readBase(0, 0, bi)); }, Method::BfSl1, &s},
      {b.slices.front().file, [&] { store->readSlice(0, 0, bi, 0, *store->readBase(0, 0, bi)); }, Method::Simul, &s},
  };
  for (const Case& c : cases) {
    const fs::path file = dir.path / c.file;
    std::vector<char> bytes(fs::file_size(file));
    std::ifstream(file, std::ios::binary).read(bytes.data(), std::streamsize(bytes.size()));
    auto expectError = [&](const char* what) {
      try {
        c.read();
        ADD_FAILURE() << "no error for a " << what << " " << c.file;
      } catch (const BlockStoreError& e) {
        EXPECT_NE(std::string(e.what()).find(c.file), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
      }
    };
    bytes[bytes.size() / 2] ^= 0x5a;  // one flipped byte
    std::ofstream(file, std::ios::binary | std::ios::trunc).write(bytes.data(), std::streamsize(bytes.size()));
    expectError("corrupted");
    bytes[bytes.size() / 2] ^= 0x5a;
    std::ofstream(file, std::ios::binary | std::ios::trunc).write(bytes.data(), std::streamsize(bytes.size() - 3));
    expectError("truncated");
    fs::remove(file);
    expectError("missing");
    // A renderer meeting the missing file fails instead of rendering a wrong frame.
    EXPECT_THROW(renderOutOfCore(store, *c.scene, c.method, 0), BlockStoreError) << c.file;
    // The right bytes behind a symbolic link are not the store's file.
    const fs::path target = file.string() + ".elsewhere";
    std::ofstream(target, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
    fs::create_symlink(target, file);
    expectError("symbolic link");
    fs::remove(file);
    fs::remove(target);
    std::ofstream(file, std::ios::binary | std::ios::trunc).write(bytes.data(), std::streamsize(bytes.size()));
  }
  // Restored, every file reads again.
  EXPECT_NO_THROW(renderOutOfCore(store, s, Method::CohSl3, 0));
  EXPECT_NO_THROW(renderOutOfCore(store, other, Method::Simul, 0));
}

TEST(OutOfCore, AStoreFromOtherInputsOrAnotherEncoderIsNotOpened) {
  const OocScene s = makeOocScene(4);
  StoreDir dir;
  BlockStore::build(dir.path, s.inputs, s.options, "inputs-a");
  std::string why;
  EXPECT_TRUE(BlockStore::open(dir.path, "inputs-a", &why).has_value()) << why;
  EXPECT_FALSE(BlockStore::open(dir.path, "inputs-b", &why).has_value());
  EXPECT_NE(why.find("fingerprint"), std::string::npos) << why;
  // Another encoder version.
  std::ifstream in(dir.path / "manifest.json");
  nlohmann::json j = nlohmann::json::parse(in);
  in.close();
  j["encoder_version"] = BlockStore::kEncoderVersion + 1;
  std::ofstream(dir.path / "manifest.json") << j.dump();
  EXPECT_FALSE(BlockStore::open(dir.path, "inputs-a", &why).has_value());
  EXPECT_NE(why.find("encoder_version"), std::string::npos) << why;
  // Rebuilding over it gives a store that opens again.
  BlockStore::build(dir.path, s.inputs, s.options, "inputs-a");
  EXPECT_TRUE(BlockStore::open(dir.path, "inputs-a").has_value());
}

TEST(OutOfCore, AnInterruptedBuildLeavesNoStore) {
  const auto r = scenes::makeRandomScene(11, 5);
  const Sequence& good = r.sequence;
  // A source that fails while the store streams its fourth frame.
  Sequence failing("failing", good.layout(), good.timing(), [good](int t) {
    if (t == 3) throw std::runtime_error("read error at frame 3");
    return good.frame(t);
  });
  StoreDir dir;
  StoreOptions o;
  o.blockBytes = 100;
  EXPECT_THROW(BlockStore::build(dir.path, {StoreInput{failing, r.tf}}, o, "t"), std::runtime_error);
  EXPECT_FALSE(fs::exists(dir.path));
  EXPECT_FALSE(BlockStore::open(dir.path, "t").has_value());
  // An existing folder that is not a store is never overwritten.
  fs::create_directories(dir.path);
  std::ofstream(dir.path / "notes.txt") << "mine";
  EXPECT_THROW(BlockStore::build(dir.path, {StoreInput{good, r.tf}}, o, "t"), BlockStoreError);
  EXPECT_TRUE(fs::exists(dir.path / "notes.txt"));
}

TEST(OutOfCore, SlTwoMethodsAreRefused) {
  const OocScene s = makeOocScene(5);
  StoreDir dir;
  auto store = std::make_shared<const BlockStore>(BlockStore::build(dir.path, s.inputs, s.options, "t"));
  std::vector<TransferFunction> tfs;
  for (const auto& md : s.scene.modalities) tfs.push_back(md.tf);
  RenderSettings rs = s.settings;
  for (Method m : {Method::BfSl2, Method::CohSl2}) {
    rs.method = m;
    EXPECT_THROW(OutOfCoreRenderer(store, tfs, s.scene.fusion, s.camera, rs, 0), std::invalid_argument);
  }
}

TEST(Trl, SpansDecodeAsIfEncodedAlone) {
  for (unsigned seed = 1; seed <= 40; ++seed) {
    const auto r = scenes::makeRandomScene(seed, 6);
    const int span = int(seed % 3) + 2;
    const Trl whole = Trl::build(r.sequence, r.tf, 0.0, nullptr, span);
    for (int first = 0; first < 6; first += span) {
      const int n = std::min(span, 6 - first);
      std::vector<Volume> part;
      for (int t = 0; t < n; ++t) part.push_back(r.sequence.frame(first + t));
      const Trl alone = Trl::build(Sequence::fromFrames("part", part), r.tf);
      for (int t = 0; t < n; ++t) {
        const Volume a = whole.decode(first + t), b = alone.decode(t);
        for (std::size_t v = 0; v < a.dims().count(); ++v) ASSERT_EQ(a.get(v), b.get(v)) << seed << " " << first + t;
      }
    }
  }
}

TEST(TrlCodec, RoundTripAndTruncation) {
  const auto r = scenes::makeRandomScene(9, 5);
  const Trl trl = Trl::build(r.sequence, r.tf);
  const std::vector<std::uint8_t> bytes = TrlCodec::serialize(trl);
  const Trl back = TrlCodec::deserialize(bytes);
  EXPECT_EQ(back.bytes(), trl.bytes());
  EXPECT_EQ(back.stats().codes, trl.stats().codes);
  for (int t = 0; t < trl.frames(); ++t) {
    const Volume a = trl.decode(t), b = back.decode(t);
    for (std::size_t v = 0; v < a.dims().count(); ++v) ASSERT_EQ(a.get(v), b.get(v));
  }
  EXPECT_THROW(TrlCodec::deserialize({bytes.data(), bytes.size() - 1}), std::runtime_error);
  // The cursors the reader places seek as the encoder's do.
  Trl seeking = TrlCodec::deserialize(bytes), encoded = Trl::build(r.sequence, r.tf);
  for (int t = 0; t < trl.frames(); ++t) {
    seeking.seek(t);
    encoded.seek(t);
    for (std::size_t v = 0; v < trl.dims().count(); ++v) {
      ASSERT_EQ(seeking.valueAtCursor(v), trl.valueAt(v, t)) << "frame " << t << " voxel " << v;
      ASSERT_EQ(seeking.nextChange(v), encoded.nextChange(v)) << "frame " << t << " voxel " << v;
    }
  }
  // Code lists that never end (every codeNext, the image's last bytes, set to frame 0) are refused.
  ASSERT_LE(trl.frames(), 255);
  std::vector<std::uint8_t> endless = bytes;
  const std::size_t codes = trl.stats().codes - (trl.dims().count() - trl.stats().changingVoxels);
  ASSERT_GT(codes, 0u);
  std::fill(endless.end() - std::ptrdiff_t(codes), endless.end(), std::uint8_t(0));
  try {
    TrlCodec::deserialize(endless);
    ADD_FAILURE() << "an image with endless code lists was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("code list"), std::string::npos) << e.what();
  }
  // A changing voxel whose value at frame 0 is not its first code's is refused (a seek writes
  // the value at the cursor). The values array follows the header (docs/trl.md, "Byte image"):
  // magic, dims, type, worldFromIndex, frames, statistics, two boxes with presence bytes.
  const std::size_t nv = trl.dims().count(), size = bytesPerVoxel(trl.type());
  const std::size_t header = 4 + sizeof(Dims) + 4 + sizeof(glm::dmat4) + 4 + sizeof(TrlStats) + 2 +
                             (trl.nonEmptyVoxels() ? sizeof(Box) : 0) + (trl.selectedVoxels() ? sizeof(Box) : 0);
  std::uint64_t count = 0;
  ASSERT_LE(header + 8 + nv * size, bytes.size());
  std::memcpy(&count, bytes.data() + header, 8);
  ASSERT_EQ(count, nv) << "the values array's count";
  const std::size_t values = header + 8;
  std::size_t v = 0;
  while (v < nv && !trl.isChanging(v)) ++v;
  ASSERT_LT(v, nv);
  std::vector<std::uint8_t> stale = bytes;
  stale[values + v * size + size - 1] ^= 0x40;  // the value's most significant byte
  try {
    TrlCodec::deserialize(stale);
    ADD_FAILURE() << "an image whose changing voxel does not hold its first code's value was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("changing voxel " + std::to_string(v)), std::string::npos) << e.what();
  }
}

TEST(BonOctree, FrontToBackPutsTheEyeSideFirst) {
  const std::vector<OctreeLeaf> leaves = buildBonOctree({8, 8, 8}, 1, 1.0, [](auto, auto) { return 2.0; });
  ASSERT_EQ(leaves.size(), 512u);  // split to single cells
  const auto order = frontToBack(leaves, {8, 8, 8}, 1, true, glm::vec3(9.5f, -3.0f, 4.2f), {});
  // The first leaf is the cell nearest the eye: x high, y low, z at 4.
  EXPECT_EQ(leaves[order.front()].lo, glm::ivec3(7, 0, 4));
  EXPECT_EQ(leaves[order.back()].lo, glm::ivec3(0, 7, 0));
}

TEST(OutOfCore, PhantomsEqualInCoreWithSpansAndATinyBudget) {
  for (int which = 0; which < 2; ++which) {
    const Sequence seq = which == 0 ? makeFireball(24, 7) : makeMovingball(28, 7);
    const OocScene s = singleModalityScene(seq, 3, 6000, 80, 40, 0.7);
    StoreDir dir;
    auto store = std::make_shared<const BlockStore>(BlockStore::build(dir.path, s.inputs, s.options, "p"));
    EXPECT_GT(store->blockCount(), 3u * 8u);
    const std::vector<Image> ref = renderInCore(s.scene, s.camera, s.settings);
    for (Method m : {Method::BfSl1, Method::CohSl1, Method::CohSl3, Method::Simul}) {
      RenderSettings rs = s.settings;
      rs.method = m;
      const std::size_t fixed = OutOfCoreRenderer(store, {s.scene.modalities[0].tf}, s.scene.fusion, s.camera, rs, 0).fixedBytes();
      const std::size_t blocks = 30000;  // a few blocks at a time
      std::vector<FrameStats> stats;
      const std::vector<Image> got = renderOutOfCore(store, s, m, fixed + blocks, &stats);
      ASSERT_EQ(got.size(), ref.size());
      for (std::size_t f = 0; f < ref.size(); ++f) ASSERT_TRUE(got[f] == ref[f]) << toString(m) << " frame " << f;
      std::int64_t reads = 0;
      for (const auto& st : stats) {
        EXPECT_LE(st.residentBytes, std::int64_t(blocks)) << toString(m);
        reads += st.blocksRead;
      }
      EXPECT_GT(reads, 0);
    }
  }
}

namespace {

std::string readFile(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

nlohmann::json readManifest(const fs::path& store) {
  std::ifstream in(store / "manifest.json");
  return nlohmann::json::parse(in);
}

// Writes an edited manifest as a consistent forger would: with its checksum made anew.
void writeForgedManifest(const fs::path& store, const nlohmann::json& j) {
  std::ofstream(store / "manifest.json") << manifestJson(parseManifest(j, "test")).dump(1);
}

}  // namespace

TEST(OutOfCore, AFolderThatIsNotAStoreIsRefusedAndKept) {
  const OocScene s = makeOocScene(4);
  for (const char* manifest : {R"({"name": "my web app"})", "this is not json {"}) {
    StoreDir dir;
    fs::create_directories(dir.path / "assets");
    std::ofstream(dir.path / "manifest.json") << manifest;
    std::ofstream(dir.path / "index.html") << "<html></html>";
    std::ofstream(dir.path / "assets" / "app.js") << "1;";
    EXPECT_THROW(BlockStore::open(dir.path, "t"), BlockStoreError);
    try {
      BlockStore::build(dir.path, s.inputs, s.options, "t");
      ADD_FAILURE() << "built over a folder that is not a store";
    } catch (const BlockStoreError& e) {
      EXPECT_NE(std::string(e.what()).find("not overwriting it"), std::string::npos) << e.what();
    }
    EXPECT_TRUE(fs::exists(dir.path / "index.html"));
    EXPECT_TRUE(fs::exists(dir.path / "assets" / "app.js"));
    EXPECT_EQ(readFile(dir.path / "manifest.json"), manifest);
  }
  // A real store with a file of the user's put into it is not deleted by a rebuild either.
  StoreDir dir;
  BlockStore::build(dir.path, s.inputs, s.options, "a");
  std::ofstream(dir.path / "notes.txt") << "mine";
  EXPECT_THROW(BlockStore::build(dir.path, s.inputs, s.options, "b"), BlockStoreError);
  EXPECT_TRUE(fs::exists(dir.path / "notes.txt"));
}

TEST(OutOfCore, AManifestIsCheckedEntryByEntry) {
  const OocScene s = makeOocScene(4);
  StoreDir dir;
  BlockStore::build(dir.path, s.inputs, s.options, "t");
  const nlohmann::json good = readManifest(dir.path);
  std::string why;
  // Any edit breaks the manifest's checksum: not opened (and so rebuilt), saying why.
  nlohmann::json j = good;
  bool cleared = false;
  for (auto& b : j["modalities"][0]["spans"][0]["blocks"])
    if (!cleared && !b["non_empty"].is_null()) b["non_empty"] = nullptr, cleared = true;  // a non-empty block made empty
  ASSERT_TRUE(cleared);
  std::ofstream(dir.path / "manifest.json") << j.dump();
  EXPECT_FALSE(BlockStore::open(dir.path, "t", &why).has_value());
  EXPECT_NE(why.find("manifest_checksum"), std::string::npos) << why;
  // Entries that would read outside the store, or name nothing real, are refused by JSON path
  // even with a checksum made anew.
  auto refused = [&](const std::function<void(nlohmann::json&)>& edit, const std::string& expect) {
    nlohmann::json e = good;
    edit(e);
    try {
      parseManifest(e, "store");
      ADD_FAILURE() << "accepted: " << expect;
    } catch (const BlockStoreError& err) {
      EXPECT_NE(std::string(err.what()).find(expect), std::string::npos) << err.what();
    }
  };
  const std::string b0 = "/modalities/0/spans/0/blocks/0";
  refused([](nlohmann::json& e) { e["modalities"][0]["spans"][0]["blocks"][0]["file"] = "/etc/passwd"; },
          b0 + "/file: '/etc/passwd' is not this entry's file");
  refused([](nlohmann::json& e) { e["modalities"][0]["spans"][0]["blocks"][0]["file"] = "../../etc/passwd"; },
          b0 + "/file: '../../etc/passwd'");
  refused([](nlohmann::json& e) { e["modalities"][0]["spans"][0]["blocks"][0]["path"] = "r0749"; },
          b0 + "/path: 'r0749' is not an octree path");
  refused([](nlohmann::json& e) { e["modalities"][0]["spans"][0]["blocks"][0]["hi"][0] = 1 << 24; }, b0 + "/hi/0: out of range");
  refused([](nlohmann::json& e) { e["modalities"][0]["layout"]["type"] = 7; }, "/modalities/0/layout/type: out of range");
  refused([](nlohmann::json& e) { e["modalities"][0]["frames"] = 2.5; }, "/modalities/0/frames: expected an integer");
  refused([](nlohmann::json& e) { e["modalities"][0]["spans"][0].erase("blocks"); }, "/modalities/0/spans/0/blocks: missing");
}

TEST(OutOfCore, SwappedBlockFilesAreCaughtByTheirHeaders) {
  const OocScene s = makeOocScene(3);
  StoreDir dir;
  StoreOptions o = s.options;
  o.blockBytes = 200;
  BlockStore::build(dir.path, s.inputs, o, "t");
  nlohmann::json j = readManifest(dir.path);
  auto& blocks = j["modalities"][0]["spans"][0]["blocks"];
  ASSERT_GE(blocks.size(), 2u);
  // Swap two blocks' files on disk, and their sizes and checksums in a forged manifest.
  const fs::path a = dir.path / blocks[0]["file"].get<std::string>(), b = dir.path / blocks[1]["file"].get<std::string>();
  const fs::path tmp = dir.path / "swap";
  fs::rename(a, tmp);
  fs::rename(b, a);
  fs::rename(tmp, b);
  for (const char* key : {"bytes", "raw_bytes", "checksum"}) std::swap(blocks[0][key], blocks[1][key]);
  writeForgedManifest(dir.path, j);
  auto store = BlockStore::open(dir.path, "t");
  ASSERT_TRUE(store.has_value());
  try {
    store->read(0, 0, 0);
    ADD_FAILURE() << "read a swapped block";
  } catch (const BlockStoreError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("block store " + dir.path.string()), std::string::npos) << w;
    EXPECT_NE(w.find("the file says it is"), std::string::npos) << w;
    EXPECT_NE(w.find("octree path " + blocks[0]["path"].get<std::string>()), std::string::npos) << w;
  }
}

// tvcast-mpi's shared build: parts encoded by separate "processes" (their spans' manifest
// entries through JSON) merge into the files of one build; a span missing or encoded twice is refused.
TEST(OutOfCore, AStoreBuiltInPartsHasTheFilesOfOneBuild) {
  auto filesOf = [](const fs::path& dir) {
    std::map<std::string, std::string> files;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      if (!e.is_regular_file() || e.path().filename() == "manifest.json") continue;
      std::ifstream f(e.path(), std::ios::binary);
      files[fs::relative(e.path(), dir).string()] = std::string(std::istreambuf_iterator<char>(f), {});
    }
    return files;
  };
  for (unsigned seed = 1; seed <= 12; ++seed) {
    OocScene s = makeOocScene(seed);
    int frames = 1;
    for (const auto& in : s.inputs) frames = std::max(frames, in.raw.frameCount());
    s.options.spanFrames = int(seed % 2) + 1;
    StoreDir one, parts;
    const BlockStore whole = BlockStore::build(one.path, s.inputs, s.options, "t");
    const fs::path tmp = BlockStore::beginBuild(parts.path);
    std::vector<std::vector<StoredModality>> got;
    const int cut = frames / 2;  // part 0: spans starting before `cut`, part 1: the others
    for (int p = 0; p < 2; ++p) {
      const auto part = BlockStore::encodeSpans(tmp, s.inputs, s.options, [&](int first) { return (first < cut) == (p == 0); });
      got.push_back(parsePart(nlohmann::json::parse(partJson(part).dump()), "part", s.options.spanFrames));
    }
    auto hasSpans = [](const std::vector<StoredModality>& part) {
      return std::any_of(part.begin(), part.end(), [](const StoredModality& m) { return !m.spans.empty(); });
    };
    const std::size_t full = hasSpans(got[1]) ? 1 : 0;  // a part with spans (frames / 2 may be 0)
    auto missing = got, twice = got;
    for (auto& m : missing[full]) m.spans.clear();
    EXPECT_THROW(BlockStore::commitBuild(parts.path, tmp, missing, s.options, "t", 0.0), BlockStoreError) << seed;
    twice.push_back(got[full]);
    EXPECT_THROW(BlockStore::commitBuild(parts.path, tmp, twice, s.options, "t", 0.0), BlockStoreError) << seed;
    const BlockStore merged = BlockStore::commitBuild(parts.path, tmp, got, s.options, "t", 0.0);
    EXPECT_EQ(merged.blockCount(), whole.blockCount()) << seed;
    EXPECT_EQ(filesOf(parts.path), filesOf(one.path)) << seed;
    auto manifestOf = [](const fs::path& dir) {
      nlohmann::json j = nlohmann::json::parse(std::ifstream(dir / "manifest.json"));
      j.erase("build_seconds");
      j.erase("manifest_checksum");
      return j;
    };
    EXPECT_EQ(manifestOf(parts.path), manifestOf(one.path)) << seed;
    EXPECT_TRUE(BlockStore::open(parts.path, "t").has_value()) << seed;
  }
}

// A block's base and slices keep a state for the cells with changes only (CellActivity::state);
// one whose cells contradict that is refused before any query reads a state that is not kept:
// changes of a cell never active, a cell without changes that stops being active, a live cell
// that is never active.
TEST(FrameBlock, BasesAndSlicesWhoseCellsContradictTheirStatesAreRefused) {
  const Dims d{4, 1, 1};  // cells 0..2; voxel 0 lights up at frame 1 only: cell 0 has changes, 1 and 2 none
  std::vector<Volume> frames;
  for (double x : {0.0, 200.0, 0.0}) {
    Volume v(d, VoxelType::UInt8);
    v.set(0, x);
    frames.push_back(v);
  }
  TransferFunction tf;
  tf.emptyThreshold = 1;
  tf.opacity = {{0, 0.5}, {255, 0.5}};
  Trl trl = Trl::build(Sequence::fromFrames("s", frames), tf);
  CellActivity a = CellActivity::build(trl, Classifier(tf, 1.0, {0, 255}, 256));
  ASSERT_TRUE(a.everActive(0));
  ASSERT_FALSE(a.everActive(1));
  const std::vector<std::uint8_t> base = FrameBlock::basePayload(trl, a, {}, {});
  trl.seek(0);
  a.seek(0);
  const std::vector<std::uint8_t> slice = FrameBlock::slicePayload(trl, a);
  FrameBlock::fromBase(base, d, VoxelType::UInt8, 3, false)->applySlice(0, slice);  // as written: fine
  // The base: header, values, the changing voxels' words, then per cell its last active frame,
  // then the cells with changes (arrays as a 64-bit count and their elements).
  const std::size_t lastActiveAt = 4 + sizeof(Dims) + 4 + 4 + d.count() + 8 + 8 + 8;
  const std::size_t eventsAt = lastActiveAt + 3 * 2 + 8;
  auto expectRefused = [&](const std::vector<std::uint8_t>& b, const std::vector<std::uint8_t>& s, const char* what) {
    try {
      FrameBlock::fromBase(b, d, VoxelType::UInt8, 3, false)->applySlice(0, s);
      FAIL() << "accepted: " << what;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  std::vector<std::uint8_t> neverActive = base;
  const std::uint16_t never = CellActivity::kNever;
  std::memcpy(neverActive.data() + lastActiveAt, &never, 2);  // cell 0 never active, with changes
  expectRefused(neverActive, slice, "changes of a cell never active");
  std::vector<std::uint8_t> noChanges = base;
  noChanges[eventsAt] = 0;  // cell 0 (last active at frame 1 of 3) without changes
  expectRefused(noChanges, slice, "without changes that stops being active");
  std::vector<std::uint8_t> liveNever = slice;
  liveNever[liveNever.size() - 8] |= 2;  // cell 1 live
  expectRefused(base, liveNever, "live cell that is never active");
}
